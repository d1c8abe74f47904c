"""The standard figure of a ride result (time histories, SEAT and weighted r.m.s. per grid point)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ._common import _pyplot, _save

_MARKERS = ("o", "s", "^", "x", "v", "D")


def _x_axis(da: xr.DataArray):
    """(x values, x label, flattened lines) of a per-point variable: its first dimension, the
    others flattened into lines."""
    x_dim = da.dims[0]
    rest = [d for d in da.dims if d != x_dim]
    flat = da.stack(_line=rest) if rest else da.expand_dims(_line=[0])
    unit = da[x_dim].attrs.get("units", "")
    return da[x_dim].values, f"{x_dim} ({unit})" if unit not in ("", "1") else x_dim, flat, rest


def _time_panel(ax, ds: xr.Dataset, names: list[str]) -> str:
    grid = [d for d in ds[names[0]].dims if d != "time"]
    at = {d: 0 for d in grid}
    for k, name in enumerate(names):
        ax.plot(
            ds["time"].values, ds[name].isel(at).values, lw=0.8, alpha=0.9 if k == 0 else 0.75, label=name
        )
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"acceleration ({ds[names[0]].attrs.get('units', '')})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return ", ".join(f"{d} = {ds[d].values[0]}" for d in grid)


def _metric_panel(ax, ds: xr.Dataset, names: list[str], ylabel: str) -> None:
    for k, name in enumerate(names):
        x, xlabel, flat, rest = _x_axis(ds[name])
        for i in range(flat.sizes["_line"]):
            line = flat.isel(_line=i)
            lab = name + (" " + ", ".join(str(line[d].values) for d in rest) if rest else "")
            j = k + i
            ax.plot(
                x,
                line.values,
                marker=_MARKERS[j % len(_MARKERS)],
                ls="-" if j == 0 else "--",
                ms=6,
                mfc=None if j == 0 else "none",
                label=lab,
            )
        ax.set_xlabel(xlabel)
    if np.issubdtype(np.asarray(x).dtype, np.integer):
        ax.set_xticks(x)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def plot_ride(ds: xr.Dataset, path: str | Path, title: str | None = None) -> Path:
    """Signals (first grid point), SEAT values and weighted r.m.s. of a ride result."""
    plt = _pyplot()
    signals = [k for k, v in ds.data_vars.items() if "time" in v.dims and v.dtype.kind == "f"]
    seats = [k for k in ("SEAT", "SEAT_vdv", "SEAT_linear") if k in ds and ds[k].ndim >= 1]
    rms = "weighted_rms" if "weighted_rms" in ds and ds["weighted_rms"].ndim >= 1 else None
    n = 1 + bool(seats) + bool(rms)
    fig, axes = plt.subplots(
        1, n, figsize=(5.0 + 4.0 * n, 4.2), squeeze=False, width_ratios=[2] + [1] * (n - 1)
    )
    axes = list(axes[0])
    where = _time_panel(axes[0], ds, signals[:4]) if signals else ""
    axes[0].set_title(f"signals at {where}" if where else "signals", fontsize=9)
    k = 1
    if seats:
        _metric_panel(axes[k], ds, seats, "SEAT (seat / floor, weighted)")
        axes[k].set_title("seat effective amplitude transmissibility", fontsize=9)
        k += 1
    if rms:
        _metric_panel(axes[k], ds, [rms], f"weighted r.m.s. ({ds[rms].attrs.get('units', '')})")
        axes[k].set_title("frequency-weighted r.m.s. per signal", fontsize=9)
    fig.suptitle(title or "ride", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)
