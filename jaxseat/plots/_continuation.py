"""Plot a traced branch (stable solid, unstable dashed, folds marked), optionally over up/down sweeps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ._common import pyplot, save_png


def _runs(mask: np.ndarray):
    """(start, stop) index pairs of the runs of True in ``mask``; neighbours overlap by one point
    so that the stable and unstable pieces join."""
    out, i, n = [], 0, len(mask)
    while i < n:
        if mask[i]:
            j = i
            while j + 1 < n and mask[j + 1]:
                j += 1
            out.append((max(i - 1, 0), min(j + 2, n)))
            i = j + 1
        else:
            i += 1
    return out


def branch_axes(ax, branch: xr.Dataset, output: str, scale: float = 1.0, label: str | None = None, color="k"):
    """Draw one branch (a Dataset without grid dims) on ``ax``: harmonic-1 amplitude of ``output``."""
    n = int(branch["n_points"])
    f = branch["freq_hz"].values[:n]
    a = branch["amplitude"].sel(output=output, harmonic=1).values[:n] * scale
    stable = branch["stable"].values[:n].astype(bool)
    for mask, style, lw, what in ((stable, "-", 1.6, "stable"), (~stable, "--", 1.2, "unstable")):
        for k, (i, j) in enumerate(_runs(mask)):
            name = f"{label or 'branch'}, {what}" if k == 0 else None
            ax.plot(f[i:j], a[i:j], style, color=color, lw=lw, label=name)
    ff = branch["fold_freq_hz"].values
    fa = branch["fold_amplitude"].values * scale
    ok = np.isfinite(ff)
    if ok.any():
        ax.plot(ff[ok], fa[ok], "D", color="tab:red", ms=7, mfc="none", mew=1.6, label="fold (continuation)")
        for x in ff[ok]:
            ax.axvline(x, color="tab:red", lw=0.6, alpha=0.5)
    pd = branch["period_doubling_freq_hz"].values
    if np.isfinite(pd).any():
        for x in pd[np.isfinite(pd)]:
            ax.axvline(x, color="tab:purple", lw=0.8, ls=":", label="period doubling")


def sweep_jumps(freqs: np.ndarray, amp: np.ndarray) -> int:
    """Index j of the largest amplitude drop between freqs[j] and freqs[j+1]."""
    return int(np.nanargmin(np.diff(amp)))


def plot_branch(
    branch: xr.Dataset,
    path: str | Path,
    output: str | None = None,
    sweep: xr.Dataset | None = None,
    scale: float = 1e3,
    unit: str = "mm",
    title: str | None = None,
    zoom: tuple[float, float] | None = None,
) -> Path:
    """PNG of one branch (no grid dims left); with ``sweep`` (same model and level, dims
    (direction, freq_hz)), its up/down amplitudes and their jumps are drawn over it. ``zoom``
    adds a second panel over that frequency range (Hz)."""
    plt = pyplot()
    output = output or str(branch["output"].values[0])
    panels = 2 if zoom else 1
    fig, axes = plt.subplots(1, panels, figsize=(6.2 * panels, 4.4), squeeze=False)
    for k, ax in enumerate(axes[0]):
        branch_axes(ax, branch, output, scale)
        if sweep is not None:
            amp = sweep["amplitude"]
            if "output" in amp.dims:
                amp = amp.sel(output=output)
            amp = amp.sel(harmonic=1)
            f = sweep["freq_hz"].values
            for d, mk, col in (("up", "^", "tab:blue"), ("down", "v", "tab:green")):
                if d not in sweep["direction"].values:
                    continue
                y = amp.sel(direction=d).values * scale
                ax.plot(f, y, mk, color=col, ms=3.5, label=f"{d} sweep (transient)")
                j = sweep_jumps(f, y)
                ax.annotate(
                    "",
                    xy=(f[j + 1], y[j + 1]) if d == "up" else (f[j], y[j]),
                    xytext=(f[j], y[j]) if d == "up" else (f[j + 1], y[j + 1]),
                    arrowprops=dict(arrowstyle="->", color=col, lw=1.4),
                )
        if k == 1:
            ax.set_xlim(*zoom)
            nb = int(branch["n_points"])
            f_b = branch["freq_hz"].values[:nb]
            a_b = branch["amplitude"].sel(output=output, harmonic=1).values[:nb] * scale
            sel = (f_b >= zoom[0]) & (f_b <= zoom[1])
            if sel.any():
                lo, hi = float(a_b[sel].min()), float(a_b[sel].max())
                pad = 0.08 * (hi - lo) + 1e-12
                ax.set_ylim(lo - pad, hi + pad)
            ax.set_title(f"zoom {zoom[0]:g}–{zoom[1]:g} Hz", fontsize=9)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel(f"{output} amplitude, harmonic 1 ({unit})")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7, loc="upper right")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)
