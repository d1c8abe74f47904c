"""Figures of the foam law and the foam block (seed paper Figs. 1, 6 and 7).

Every function takes labeled results (``xarray.Dataset`` from ``jaxseat.run``, or a
``jaxseat.CyclicTest``), writes one PNG and returns its path. The frequency responses of
Figs. 8 and 9 are drawn by ``jaxseat.plots.plot_response_panels``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from ._common import pyplot, save_png


# --- Fig. 1 ------------------------------------------------------------------------------------
def _branch(strain, stress, grid):
    """Stress of one monotone branch interpolated onto ``grid`` (NaN outside)."""
    order = np.argsort(strain)
    return np.interp(grid, strain[order], stress[order], left=np.nan, right=np.nan)


def plot_cyclic(test, path: str | Path, title: str | None = None) -> Path:
    """Stress–strain loops of a cyclic compression test (Fig. 1).

    Left: the loops; cycle 1 solid black, cycle 2 solid gray, cycle 3 dashed black (later cycles:
    dotted); the elastic polynomial σ_e is drawn thin for reference. Right: the loop width
    (loading minus unloading stress at equal strain) per cycle, which the loops alone hide.
    """
    plt = pyplot()
    strain = np.asarray(test.strain)
    stress = np.asarray(test.stress) / 1e3
    elastic = np.asarray(test.elastic) / 1e3
    cycle = np.asarray(test.cycle)
    loading = np.asarray(test.loading)
    styles = [("black", "-"), ("0.6", "-"), ("black", "--")]
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4.3), gridspec_kw={"width_ratios": [3, 2]})
    grid = np.linspace(0.0, strain.max(), 400)
    for c in np.unique(cycle):
        idx = np.flatnonzero(cycle == c)
        idx = np.concatenate([[max(idx[0] - 1, 0)], idx])  # the sample that starts the cycle closes it
        color, ls = styles[c] if c < len(styles) else ("black", ":")
        ax.plot(strain[idx] * 100, stress[idx], color=color, linestyle=ls, lw=1.6, label=f"cycle {c + 1}")
        up = (cycle == c) & loading
        down = (cycle == c) & ~loading
        width = _branch(strain[up], stress[up], grid) - _branch(strain[down], stress[down], grid)
        ax2.plot(grid * 100, width, color=color, linestyle=ls, lw=1.6, label=f"cycle {c + 1}")
    order = np.argsort(strain)
    ax.plot(strain[order] * 100, elastic[order], color="tab:red", lw=0.8, alpha=0.7, label="elastic part σₑ")
    for a in (ax, ax2):
        a.set_xlabel("compressive strain (%)")
        a.set_xlim(left=0)
        a.grid(alpha=0.3)
    ax.set_ylabel("stress (kPa)")
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper left")
    ax.set_title(title or "Cyclic compression test (Table 1 foam model)", fontsize=10)
    ax2.set_ylabel("loading − unloading stress (kPa)")
    ax2.set_title("loop width per cycle", fontsize=10)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    return save_png(fig, path)


# --- Figs. 6 and 7 -----------------------------------------------------------------------------
def _marked(ax, x, y, labels, fmt, color="tab:red"):
    ax.plot(x, y, "o", color=color, ms=6, zorder=5)
    for xi, yi, lab in zip(x, y, labels, strict=True):
        ax.annotate(fmt.format(lab, yi), (xi, yi), textcoords="offset points", xytext=(8, -4), fontsize=8)


def plot_compression(
    ds: xr.Dataset, marked: Sequence[float], path: str | Path, title: str | None = None
) -> Path:
    """Static compression (%) against block mass, with ``marked`` masses labeled (Fig. 6)."""
    plt = pyplot()
    comp = ds["compression"]
    for d in [d for d in comp.dims if d != "mass"]:
        comp = comp.isel({d: 0})
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(comp["mass"], comp * 100, color="black", lw=1.5)
    cm = comp.sel(mass=list(marked))
    _marked(ax, cm["mass"].values, cm.values * 100, cm["mass"].values, "{:g} kg: {:.1f} %")
    ax.set_xlabel("block mass (kg)")
    ax.set_ylabel("static compression (%)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.set_title(title or "Foam-block static compression", fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)


def plot_natural_frequency(
    ds: xr.Dataset, marked: Sequence[float], path: str | Path, title: str | None = None
) -> Path:
    """Linearized natural frequency against mass (Fig. 7).

    Draws the elastic-only form √(k/m)/2π and, where ``ds`` has a ``viscoelastic`` dimension, the
    dynamic form |λ|/2π of the model with the Prony terms (``viscoelastic = true``), else the
    dynamic form of whatever model ``ds`` holds. The ``marked`` masses are labeled.
    """
    plt = pyplot()
    fn = ds["natural_frequency"]
    if "viscoelastic" in fn.dims:
        el = fn.sel(form="elastic").isel(viscoelastic=0)
        dyn = fn.sel(form="dynamic").sel(viscoelastic=True)
        dyn_label = "dynamic |λ|/2π, Prony terms included (viscoelastic)"
    else:
        el = fn.sel(form="elastic")
        dyn = fn.sel(form="dynamic")
        dyn_label = "dynamic |λ|/2π of the state matrix"
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(el["mass"], el, color="black", lw=1.5, label="elastic only √(k/m)/2π (elastic + damper)")
    ax.plot(dyn["mass"], dyn, color="tab:blue", lw=1.5, ls="--", label=dyn_label)
    e4 = el.sel(mass=list(marked))
    d4 = dyn.sel(mass=list(marked))
    ax.plot(e4["mass"], e4, "o", color="black", ms=6, zorder=5)
    ax.plot(d4["mass"], d4, "s", color="tab:blue", ms=6, zorder=5)
    rows = ["  mass    elastic   dynamic"] + [
        f"{m:5.2f} kg  {e:5.2f} Hz  {d:5.2f} Hz"
        for m, e, d in zip(e4["mass"].values, e4.values, d4.values, strict=True)
    ]
    ax.text(
        0.97,
        0.62,
        "\n".join(rows),
        transform=ax.transAxes,
        ha="right",
        va="top",
        family="monospace",
        fontsize=8,
        bbox=dict(boxstyle="round", fc="white", ec="0.7"),
    )
    ax.set_xlabel("block mass (kg)")
    ax.set_ylabel("natural frequency (Hz)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or "Linearized natural frequency of the foam block", fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)
