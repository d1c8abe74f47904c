"""The standard figure of a ride result (time histories, SEAT and weighted r.m.s. per grid point).

A ride that left the model's valid range (status 7, e.g. a foam strain beyond ``strain_max``)
stopped there and has NaN metrics: the figure marks it in red where its metrics would be, with the
time it left (``out_of_range_time``), and lists it below the panels.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ..analyses import MAX_LISTED, left_text, out_of_range_rides, value_text
from ..engine import Status
from ._common import pyplot, save_png

_MARKERS = ("o", "s", "^", "x", "v", "D")
_LEFT = "left the valid range (metrics NaN)"


def _mark_left(ax, ds: xr.Dataset, name: str, rides) -> None:
    """Red crosses at the bottom of a metric panel where a ride that left the range has no value,
    each labeled with its other grid values and the time it left."""
    x_dim = ds[name].dims[0]
    if not rides or x_dim not in rides[0][0]:
        return
    trans = ax.get_xaxis_transform()  # x in data, y in axes fraction
    lo, hi = ax.get_xlim()
    stacked: dict = {}
    for where, t in rides:
        x = where[x_dim]
        k = stacked.get(x, 0)
        stacked[x] = k + 1
        first = k == 0 and _LEFT not in ax.get_legend_handles_labels()[1]
        ax.plot(
            [x],
            [0.04],
            "X",
            color="red",
            ms=9,
            transform=trans,
            clip_on=False,
            label=_LEFT if first else None,
        )
        rest = ", ".join(f"{d} {value_text(v)}" for d, v in where.items() if d != x_dim)
        right = float(x) > 0.5 * (lo + hi) if isinstance(x, float | int) else False
        ax.annotate(
            (f"{rest}: " if rest else "") + (f"t = {t:.3g} s" if np.isfinite(t) else "t not recorded"),
            (x, 0.04),
            xycoords=trans,
            textcoords="offset points",
            xytext=(-7 if right else 7, 8 + 9 * k),
            ha="right" if right else "left",
            fontsize=7,
            color="red",
        )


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
    if "status" in ds and int(ds["status"].isel(at)) == int(Status.OUT_OF_RANGE):
        t = float(ds["out_of_range_time"].isel(at)) if "out_of_range_time" in ds else np.nan
        if np.isfinite(t):
            ax.axvline(
                max(t, float(ds["time"].values[0])),
                color="red",
                ls="--",
                lw=1.2,
                label=f"left the valid range, t = {t:.3g} s" + (" (lead-in)" if t < 0 else ""),
            )
        ax.text(
            0.02,
            0.04,
            "the ride stopped there: no model signals, metrics NaN",
            color="red",
            fontsize=8,
            transform=ax.transAxes,
        )
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"acceleration ({ds[names[0]].attrs.get('units', '')})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return ", ".join(f"{d} = {ds[d].values[0]}" for d in grid)


def _metric_panel(ax, ds: xr.Dataset, names: list[str], ylabel: str, rides=()) -> None:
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
    _mark_left(ax, ds, names[0], rides)
    if np.issubdtype(np.asarray(x).dtype, np.integer):
        ax.set_xticks(x)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def plot_ride(ds: xr.Dataset, path: str | Path, title: str | None = None) -> Path:
    """Signals (first grid point), SEAT values and weighted r.m.s. of a ride result."""
    plt = pyplot()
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
    rides = out_of_range_rides(ds)
    k = 1
    if seats:
        _metric_panel(axes[k], ds, seats, "SEAT (seat / floor, weighted)", rides)
        axes[k].set_title("seat effective amplitude transmissibility", fontsize=9)
        k += 1
    if rms:
        _metric_panel(axes[k], ds, [rms], f"weighted r.m.s. ({ds[rms].attrs.get('units', '')})", rides)
        axes[k].set_title("frequency-weighted r.m.s. per signal", fontsize=9)
    fig.suptitle(title or "ride", fontsize=10)
    bottom = 0.0
    if rides:
        listed = "; ".join(left_text(w, t) for w, t in rides[:MAX_LISTED])
        more = f"; and {len(rides) - MAX_LISTED} more" if len(rides) > MAX_LISTED else ""
        fig.text(
            0.01,
            0.01,
            "left the model's valid range (status 7, e.g. a foam strain beyond strain_max; "
            f"the ride stopped there, its metrics are NaN): {listed}{more}",
            color="red",
            fontsize=8,
            wrap=True,
        )
        bottom = 0.07
    fig.tight_layout(rect=(0, bottom, 1, 1))
    return save_png(fig, path)
