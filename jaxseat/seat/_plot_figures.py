"""Response figures of the seat-occupant part of the seed paper (Figs. 10–12) and its modes table.

Every function takes labeled results of ``jaxseat.run`` with ``model = "seat_occupant"``
(``xarray.Dataset``), writes one PNG (or, for ``modes_table``, one Markdown file) and returns
its path. The style follows ``jaxseat.plots._common``: harmonics 1, 2, 3 drawn with x, + and o;
failed or non-converged steady states circled in red. The posture figure and the seat geometry are
in ``jaxseat.seat._plot_geometry``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from ..plots import MM, STICK_NAMES, bad_points, plot_response_axes, points_by_letter, pyplot, save_png
from ._plot_geometry import STICK_POINTS, _draw_seat, _finish_geometry_axes, _window, seat_geometry

STH_MARKERS = ("*", "s", "x", "^", "v", "D")  # 0.02 g (*), 0.05 g (open square), 0.1 g (x), then more
STH_COLORS = ("black", "tab:blue", "tab:red", "tab:green", "tab:purple", "tab:brown")
PHASE_COLORS = ("tab:red", "tab:orange", "tab:green", "tab:blue")


def _level(ds: xr.Dataset, accel_g: float | None) -> xr.Dataset:
    if "accel_g" in ds.dims:
        return ds.sel(accel_g=accel_g if accel_g is not None else ds["accel_g"].values[0])
    return ds


# --- Fig. 10 ---------------------------------------------------------------------------------
def plot_fig10(
    fr_ds: xr.Dataset,
    path: str | Path,
    accel_g: float = 0.02,
    harmonics: Sequence[int] = (1, 2, 3),
    modes_hz: Sequence[float] | None = None,
    n_peaks: int = 2,
    floor_decades: float = 5.0,
    title: str | None = None,
) -> Path:
    """H-point displacement relative to the seat against frequency (Fig. 10): vertical (``hip_z``)
    and fore-aft (``hip_x``) harmonic amplitudes on a log axis, the ``n_peaks`` largest local
    maxima of harmonic 1 marked with their frequency; ``modes_hz`` drawn as dotted lines. The
    axis spans ``floor_decades`` decades below the largest harmonic-1 amplitude."""
    plt = pyplot()
    ds = _level(fr_ds, accel_g)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    for ax, var, label in zip(axes, ("hip_z", "hip_x"), ("(a) vertical ζ", "(b) fore-aft ξ"), strict=True):
        plot_response_axes(
            ax,
            ds,
            var,
            harmonics,
            modes_hz,
            lines_label="linearized modes (viscoelastic)",
            log=True,
            n_peaks=n_peaks,
            ylabel="amplitude (mm)" if var == "hip_z" else None,
        )
        ax.set_title(f"{label}: H-point relative displacement", fontsize=10)
    h1 = np.concatenate([ds[v].sel(harmonic=1).values.ravel() for v in ("hip_z", "hip_x")]) * MM
    if np.isfinite(h1).any():
        top = float(np.nanmax(h1))
        axes[0].set_ylim(top * 10**-floor_decades, top * 4)  # headroom for the peak labels
    axes[1].legend(fontsize=8, loc="lower right")
    lvl = float(ds["accel_g"]) if "accel_g" in ds.coords else accel_g
    fig.suptitle(title or f"Fig. 10: H-point frequency response, {lvl:g} g base acceleration", fontsize=11)
    fig.tight_layout()
    return save_png(fig, path)


# --- Fig. 11 -----------------------------------------------------------------------------------
def _nice_scale(x: float) -> float:
    """The largest of 1, 2, 5 × 10^k not above ``x``."""
    if not np.isfinite(x) or x <= 0:
        return 1.0
    k = np.floor(np.log10(x))
    for m in (5, 2, 1):
        if m * 10**k <= x:
            return float(m * 10**k)
    return float(10**k)


def _deflection_panel(ax, d: xr.Dataset, x_eq, geo: dict, lims, phases_deg, display_motion: float):
    """One Fig. 11 panel at the frequency of ``d`` (one grid point): the displaced stick figures,
    the moving seat, the point paths and the equilibrium; returns whether the point is bad."""
    x_lim, z_lim = lims
    amp_by, ph_by = points_by_letter(d["point_motion"]), points_by_letter(d["point_motion_phase"])
    amp = np.array([amp_by[p] for p in STICK_POINTS])  # (4, 2)
    ph = np.array([ph_by[p] for p in STICK_POINTS])
    X = amp * np.exp(1j * ph)
    zb = complex(float(d["base_amplitude"]) * 1j)  # z = (a/w^2) cos(wt + pi/2)
    s = _nice_scale(display_motion / np.nanmax(amp)) if np.isfinite(amp).any() else 1.0
    for j, phi in enumerate(np.deg2rad(np.asarray(phases_deg, float))):
        rot = np.exp(1j * phi)
        xk = x_eq + s * np.real(X * rot)
        color = PHASE_COLORS[j % len(PHASE_COLORS)]
        shift = s * np.real(zb * rot)
        _draw_seat(ax, geo, x_lim, z_lim, shift=shift, thickness=False, color=color, lw=0.7, alpha=0.6)
        ax.plot(
            xk[:, 0], xk[:, 1], color=color, lw=1.6, marker="o", ms=3.5, label=f"φ = {np.rad2deg(phi):.0f}°"
        )
    cyc = np.linspace(0, 2 * np.pi, 73)
    for i in range(len(STICK_POINTS)):
        path_xy = x_eq[i][:, None] + s * np.real(X[i][:, None] * np.exp(1j * cyc)[None])
        ax.plot(path_xy[0], path_xy[1], color="0.35", lw=0.7, ls=":")
    _draw_seat(ax, geo, x_lim, z_lim, thickness=False)
    ax.plot(
        x_eq[:, 0],
        x_eq[:, 1],
        color="black",
        lw=2.4,
        marker="o",
        ms=5,
        mfc="white",
        zorder=5,
        label="equilibrium",
    )
    for p, xy in zip(STICK_POINTS, x_eq, strict=True):
        ax.annotate(
            STICK_NAMES[p], xy, textcoords="offset points", xytext=(-12, 6), fontsize=8, weight="bold"
        )
    amps_mm = ", ".join(
        f"{STICK_NAMES[p]} {np.hypot(*a) * MM:.2f}" for p, a in zip(STICK_POINTS, amp, strict=True)
    )
    ax.text(
        0.98,
        0.98,
        f"display scale s = ×{s:g}\n|X| (mm): {amps_mm}\nbase |z| = {abs(zb) * MM:.3f} mm",
        transform=ax.transAxes,
        ha="right",
        va="top",
        fontsize=8,
        bbox=dict(boxstyle="round", fc="white", ec="0.7"),
    )
    _finish_geometry_axes(ax, x_lim, z_lim)
    return bool(bad_points(d)) if "status" in d else False


def plot_fig11(
    fr_ds: xr.Dataset,
    path: str | Path,
    freqs: Sequence[float],
    accel_g: float = 0.02,
    phases_deg: Sequence[float] = (0, 90, 180, 270),
    display_motion: float = 0.06,
    title: str | None = None,
) -> Path:
    """Operating deflection shapes (Fig. 11) at each of ``freqs`` (Hz, nearest grid frequency).

    Each panel draws the equilibrium stick figure A–B–C–D (black) and the displaced figure
    x = x_eq + s·Re(X e^{iφ}) at the phases ``phases_deg``, X being the harmonic-1 complex
    amplitude of the absolute motion (``point_motion``); the seat and floor, which move with the
    base, are shifted by s·Re(Z e^{iφ}) in the same colour. The display scale s is the 1-2-5 value
    that draws the largest point amplitude at about ``display_motion`` metres. Thin grey ellipses
    are the point paths over a cycle.
    """
    plt = pyplot()
    ds = _level(fr_ds, accel_g)
    if "direction" in ds.dims:
        ds = ds.isel(direction=0)
    geo = seat_geometry(fr_ds)
    eqp = ds["equilibrium_points"]
    eq_by = points_by_letter(eqp, "all_point")
    x_eq = np.array([eq_by[p] for p in STICK_POINTS])
    lims = _window(eqp.values)
    n = len(freqs)
    ncols = n if n <= 3 else 2
    nrows = -(-n // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.6 * ncols, 4.6 * nrows + 0.5), squeeze=False)
    for k, (ax, f) in enumerate(zip(axes.flat, freqs, strict=False)):
        d = ds.sel(freq_hz=f, method="nearest")
        bad = _deflection_panel(ax, d, x_eq, geo, lims, phases_deg, display_motion)
        ax.set_title(
            f"({'abcdefgh'[k]}) {float(d['freq_hz']):.2f} Hz"
            + ("  [steady state failed / not converged]" if bad else ""),
            fontsize=10,
            color="red" if bad else "black",
        )
        if k == 0:
            ax.legend(loc="lower left", fontsize=8)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    lvl = float(ds["accel_g"]) if "accel_g" in ds.coords else accel_g
    fig.suptitle(
        title or f"Fig. 11: operating deflection shapes (harmonic 1, absolute motion), {lvl:g} g", fontsize=11
    )
    fig.tight_layout()
    return save_png(fig, path)


# --- Fig. 12 -----------------------------------------------------------------------------------
def plot_fig12(fr_ds: xr.Dataset, path: str | Path, title: str | None = None) -> Path:
    """Seat-to-head transmissibility (Fig. 12): |A_neck,z| / |z| for each base level (markers
    *, □, x), and in a second panel the cross-axis ratio |A_neck,x| / |z|."""
    plt = pyplot()
    ds = fr_ds
    if "direction" in ds.dims:
        ds = ds.isel(direction=0)
    levels = ds["accel_g"].values if "accel_g" in ds.dims else [None]
    freqs = ds["freq_hz"].values
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    n_bad = 0
    for i, g in enumerate(levels):
        d = ds.sel(accel_g=g) if g is not None else ds
        m, c = STH_MARKERS[i % len(STH_MARKERS)], STH_COLORS[i % len(STH_COLORS)]
        lab = f"{g:g} g" if g is not None else "response"
        bad = bad_points(d).values
        n_bad += int(bad.sum())
        for ax, var in zip(axes, ("sth_vertical", "sth_fore_aft"), strict=True):
            v = d[var].values
            ax.plot(
                freqs,
                v,
                color=c,
                lw=0.9,
                marker=m,
                ms=6 if m == "*" else 4.5,
                mfc="none" if m == "s" else c,
                mec=c,
                label=lab,
            )
            if bad.any():
                ax.plot(freqs[bad], np.nan_to_num(v[bad]), "o", ms=10, mfc="none", mec="red", mew=1.3)
    for ax in axes:
        ax.set_xlim(freqs.min(), freqs.max())
        ax.set_ylim(bottom=0)
        ax.set_xlabel("excitation frequency (Hz)")
        ax.grid(alpha=0.3)
    if n_bad:
        axes[0].plot([], [], "o", ms=10, mfc="none", mec="red", label="failed / not converged")
    axes[0].set_ylabel("|A_neck,z| / |z|")
    axes[0].set_title("(a) vertical seat-to-head transmissibility", fontsize=10)
    axes[1].set_ylabel("|A_neck,x| / |z|")
    axes[1].set_title("(b) fore-aft neck motion per vertical base motion", fontsize=10)
    axes[0].legend(fontsize=8)
    fig.suptitle(title or "Fig. 12: seat-to-head (neck point) transmissibility", fontsize=11)
    fig.tight_layout()
    return save_png(fig, path)


# --- modes table -------------------------------------------------------------------------------
def modes_table(modes_ds: xr.Dataset, path_md: str | Path, title: str | None = None) -> Path:
    """Markdown table of the natural frequencies: both variants (elastic only; with the
    instantaneous Prony modulus), both methods (linearization on the constraint tangent space;
    FFT peaks of the undamped impulse response)."""
    fn, fi = modes_ds["natural_frequency"], modes_ds["impulse_frequency"]
    for d in [d for d in fn.dims if d not in ("variant", "mode")]:
        fn, fi = fn.isel({d: 0}), fi.isel({d: 0})
    variants = [str(v) for v in fn["variant"].values]
    labels = modes_ds["mode_label"] if "mode_label" in modes_ds else None
    for d in [d for d in (labels.dims if labels is not None else ()) if d not in ("variant", "mode")]:
        labels = labels.isel({d: 0})
    cols = ("linearized (Hz)", "impulse FFT (Hz)") + (("dominant motion",) if labels is not None else ())
    head = ["mode"] + [f"{v}: {m}" for v in variants for m in cols]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def cell(x):
        return f"{float(x):.3f}" if np.isfinite(x) else "–"

    for mode in fn["mode"].values:
        cells = [str(int(mode))]
        for v in variants:
            cells += [cell(fn.sel(variant=v, mode=mode)), cell(fi.sel(variant=v, mode=mode))]
            if labels is not None:
                cells.append(str(labels.sel(variant=v, mode=mode).values))
        rows.append("| " + " | ".join(cells) + " |")
    diff = float(np.nanmax(np.abs(fn.values - fi.values)))
    text = [
        f"# {title or 'Seat-occupant natural frequencies (undamped, at the static equilibrium)'}",
        "",
        "- elastic: the foam's elastic polynomial only; viscoelastic: plus the instantaneous Prony",
        "  modulus a1 + a2 on the contacting elements.",
        "- linearized: eigenvalues of the reduced mass and stiffness on the constraint tangent space;",
        "  impulse FFT: spectral peaks of the undamped impulse response.",
        "- dominant motion: the motion that moves a body point furthest in the mode shape (see the",
        "  docs: model/seat_results).",
        "",
        *rows,
        "",
        f"Largest difference between the two methods: {diff:.2e} Hz.",
        "",
    ]
    path = Path(path_md)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(text))
    return path
