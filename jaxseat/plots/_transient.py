"""Figure of a transient time history with body points (the seat): point motions, body angles,
the floor force and the energy terms, each against time."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ._common import MM, STICK_NAMES, points_by_letter, pyplot, save_png


def _points_panel(ax, ds: xr.Dataset) -> None:
    t = ds["time"].values
    pts = ds["points"].transpose("point", "time", "axis")
    by = points_by_letter(pts)
    for letter, name in STICK_NAMES.items():
        if letter not in by:
            continue
        xz = by[letter]
        for k, (axis, ls) in enumerate((("x", "--"), ("z", "-"))):
            ax.plot(t, (xz[:, k] - xz[0, k]) * MM, ls=ls, lw=1.0, label=f"{name} {axis}")
    ax.set_ylabel("point motion from t = 0 (mm)")
    ax.set_title("body points (seat frame; x dashed, z solid)", fontsize=9)
    ax.legend(fontsize=7, ncol=2)


def _angles_panel(ax, ds: xr.Dataset) -> None:
    t = ds["time"].values
    ang = ds["segment_angle"]
    for s in ang["segment"].values:
        a = ang.sel(segment=s).values
        ax.plot(t, a - a[0], lw=1.0, label=str(s))
    ax.set_ylabel(f"angle from t = 0 ({ang.attrs.get('units', 'deg')})")
    ax.set_title("body angles", fontsize=9)
    ax.legend(fontsize=7)


def _energy_panel(ax, ds: xr.Dataset) -> None:
    t = ds["time"].values
    for name in ("kinetic_energy", "gravity_energy", "foam_energy", "total_energy"):
        if name in ds:
            e = ds[name].values
            ax.plot(t, e - e[0], lw=1.6 if name == "total_energy" else 1.0, label=name.replace("_", " "))
    ax.set_ylabel("energy from t = 0 (J)")
    ax.set_title("energy terms (seat frame)", fontsize=9)
    ax.legend(fontsize=7)


def plot_transient(ds: xr.Dataset, path: str | Path, title: str | None = None) -> Path:
    """Point motions and body angles relative to the start, the floor force and the energies."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    _points_panel(axes[0, 0], ds)
    if "segment_angle" in ds:
        _angles_panel(axes[0, 1], ds)
    if "floor_force" in ds:
        axes[1, 0].plot(ds["time"].values, ds["floor_force"].values, color="black", lw=1.0)
        axes[1, 0].set_ylabel(f"floor force ({ds['floor_force'].attrs.get('units', 'N')})")
        axes[1, 0].set_title("floor normal force on the foot", fontsize=9)
    _energy_panel(axes[1, 1], ds)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    bad = "" if int(ds.attrs.get("solver_ok", 1)) else " (solver failed: NaN)"
    if not np.isfinite(ds["points"].values).any():
        bad = " (no finite values)"
    fig.suptitle((title or "transient") + bad, fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)
