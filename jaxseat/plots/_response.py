"""Frequency-response axes shared by every model: harmonic amplitude against excitation frequency.

``plot_response_axes`` draws one response variable of one Dataset on one matplotlib axes (the
foam block's Figs. 8 and 9 through ``plot_response_panels``, the seat's Fig. 10 through
``jaxseat.seat.plot_fig10``); the style is the one of ``jaxseat.plots._common``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from ..analyses import find_peaks
from ._common import DIRECTION_STYLE, HARMONIC_COLORS, HARMONIC_MARKERS, MM, bad_points, pyplot, save_png


def _harmonic_lines(ax, ds: xr.Dataset, var: str, harmonics: Sequence[int], log: bool) -> None:
    """One line per sweep direction and harmonic (mm); directions styled by ``DIRECTION_STYLE``."""
    freqs = ds["freq_hz"].values
    several = ds.sizes["direction"] > 1
    for d in ds["direction"].values:
        st = DIRECTION_STYLE.get(str(d), DIRECTION_STYLE["up"])
        for h in harmonics:
            a = ds[var].sel(direction=d, harmonic=h).values * MM
            m = HARMONIC_MARKERS.get(h, ".")
            color = HARMONIC_COLORS.get(h)
            ax.plot(
                freqs,
                np.where(a > 0, a, np.nan) if log else a,
                linestyle=st["linestyle"],
                color=color,
                alpha=st["alpha"],
                lw=1.0,
                marker=m,
                ms=4 if m == "o" else 5,
                mfc="none" if m == "o" or not st["fill"] else color,
                mec=color,
                mew=0.9,
                label=f"harmonic {h}" + (f" ({d})" if several else ""),
            )


def _circle_bad(ax, ds: xr.Dataset, var: str, h: int, log: bool) -> int:
    """Red circles on harmonic ``h`` where a steady state failed or did not converge; the count."""
    freqs = ds["freq_hz"].values
    bad = bad_points(ds)
    n_bad = 0
    for d in ds["direction"].values:
        b = bad.sel(direction=d).values
        if not b.any():
            continue
        a = ds[var].sel(direction=d, harmonic=h).values * MM
        positive = a[np.isfinite(a) & (a > 0)]
        floor = (positive.min() if positive.size else 1.0) if log else 0.0  # where a NaN point is drawn
        ax.plot(freqs[b], np.where(np.isfinite(a[b]), a[b], floor), "o", ms=9, mfc="none", mec="red", mew=1.3)
        n_bad += int(b.sum())
    return n_bad


def _bad_note(ax, n_bad: int, log: bool) -> None:
    """Legend entry and corner note for ``n_bad`` circled points."""
    if not n_bad:
        return
    ax.plot([], [], "o", ms=9, mfc="none", mec="red", label="failed / not converged")
    if not log:  # headroom above the data, so the note hides no point
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi + 0.14 * (hi - lo))
    ax.text(
        0.02,
        0.03 if log else 0.97,  # log axes: the headroom is at the bottom (small harmonics)
        f"{n_bad} point(s) failed / not converged",
        transform=ax.transAxes,
        color="red",
        fontsize=8,
        va="bottom" if log else "top",
        bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.8),
    )


def _mark_peaks(ax, ds: xr.Dataset, var: str, n_peaks: int) -> None:
    """The ``n_peaks`` largest harmonic-1 peaks of each direction, labeled with their frequency."""
    for d in ds["direction"].values:
        a = ds[var].sel(direction=d, harmonic=1)
        for pk in find_peaks(a["freq_hz"].values, a.values, n_peaks):
            ax.plot(pk["freq_hz"], pk["value"] * MM, "v", color="tab:red", ms=8, zorder=6)
            ax.annotate(
                f"{pk['freq_hz']:.2f} Hz",
                (pk["freq_hz"], pk["value"] * MM),
                textcoords="offset points",
                xytext=(0, 9),
                ha="center",
                fontsize=8,
                color="tab:red",
            )


def plot_response_axes(
    ax,
    ds: xr.Dataset,
    var: str = "amplitude",
    harmonics: Sequence[int] = (1, 2, 3),
    lines_hz: float | Sequence[float] | None = None,
    *,
    lines_label: str | None = None,
    log: bool = False,
    n_peaks: int = 0,
    ylabel: str | None = "displacement amplitude (mm)",
) -> int:
    """Draw the harmonic amplitudes of ``ds[var]`` (m, drawn in mm) against frequency on ``ax``.

    Args:
        ax: a matplotlib axes.
        ds: dims (direction, freq_hz, harmonic) only, with ``status`` and ``converged`` over
            (direction, freq_hz); failed or non-converged points are circled on the first of
            ``harmonics`` and counted in the axes' corner.
        var: the amplitude variable (m), e.g. ``"amplitude"`` (foam block) or ``"hip_z"`` (seat).
        harmonics: harmonic numbers to draw (markers x, +, o for 1, 2, 3).
        lines_hz: frequencies (Hz) drawn as dotted vertical lines, e.g. linearized natural
            frequencies; non-finite values are skipped.
        lines_label: legend label of those lines (None: unlabeled).
        log: logarithmic amplitude axis (non-positive amplitudes are not drawn); else linear
            from 0.
        n_peaks: mark the ``n_peaks`` largest harmonic-1 peaks
            (``jaxseat.analyses.find_peaks``) with their frequency.
        ylabel: the amplitude-axis label (None: leave it unset).

    Returns:
        The number of circled (failed / non-converged) points.
    """
    if log:
        ax.set_yscale("log")
    _harmonic_lines(ax, ds, var, harmonics, log)
    n_bad = _circle_bad(ax, ds, var, harmonics[0], log)
    if n_peaks:
        _mark_peaks(ax, ds, var, n_peaks)
    lines = np.atleast_1d(np.asarray([] if lines_hz is None else lines_hz, float))
    for i, f in enumerate(lines[np.isfinite(lines)]):
        ax.axvline(f, color="0.5", ls=":", lw=1, label=lines_label if i == 0 else None)
    _bad_note(ax, n_bad, log)
    freqs = ds["freq_hz"].values
    ax.set_xlim(freqs.min(), freqs.max())
    if not log:
        ax.set_ylim(bottom=0)
    ax.set_xlabel("excitation frequency (Hz)")
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both" if log else "major")
    if log:
        ax.grid(alpha=0.1, which="minor")
    return n_bad


def _legend(fig, harmonics, directions, any_bad, fn_label):
    """One figure-wide legend below the panels: harmonics, sweep directions, lines, bad points."""
    from matplotlib.lines import Line2D

    handles = [
        Line2D(
            [],
            [],
            color=HARMONIC_COLORS.get(h),
            marker=HARMONIC_MARKERS.get(h, "."),
            ls="none",
            mfc="none" if HARMONIC_MARKERS.get(h) == "o" else None,
            label=f"harmonic {h}",
        )
        for h in harmonics
    ]
    for d in directions:
        st = DIRECTION_STYLE.get(str(d), DIRECTION_STYLE["up"])
        handles.append(
            Line2D([], [], color="black", ls=st["linestyle"], alpha=st["alpha"], label=f"sweep {d}")
        )
    if fn_label:
        handles.append(Line2D([], [], color="0.5", ls=":", label=fn_label))
    if any_bad:
        handles.append(
            Line2D([], [], marker="o", ms=9, mfc="none", mec="red", ls="none", label="failed / not converged")
        )
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)


def plot_response_panels(
    panels: Sequence[tuple[str, xr.Dataset, float | None]],
    path: str | Path,
    title: str,
    harmonics: Sequence[int] = (1, 2, 3),
    ncols: int | None = None,
    fn_label: str | None = "linearized natural frequency",
    extra: Sequence[Callable] = (),
) -> Path:
    """A row/grid of frequency-response panels of ``amplitude`` (Figs. 8 and 9), one legend.

    ``panels``: (panel title, dataset with dims direction × freq_hz × harmonic, natural frequency
    (Hz) or None) per panel. The frequency axes start at 0 Hz. ``extra``: functions
    ``draw(ax) -> circled points`` of panels drawn first, each with its own legend (the seat's
    transmissibility and apparent mass, ``jaxseat.plots._frf_ratios.ratio_panels``).
    """
    plt = pyplot()
    n = len(extra) + len(panels)
    ncols = ncols or min(n, 3 if n == 3 else 2)
    nrows = -(-n // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.2 * ncols, 3.9 * nrows + 0.6), squeeze=False)
    any_bad = sum(draw(ax) for ax, draw in zip(axes.flat, extra, strict=False))
    for ax, (ptitle, ds, fn) in zip(list(axes.flat)[len(extra) :], panels, strict=False):
        any_bad += plot_response_axes(ax, ds, "amplitude", harmonics, fn)
        ax.set_xlim(0, ds["freq_hz"].values.max())
        ax.set_title(ptitle, fontsize=10)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    directions = list(panels[0][1]["direction"].values)
    _legend(fig, harmonics, directions, any_bad, fn_label if any(p[2] is not None for p in panels) else None)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    return save_png(fig, path)
