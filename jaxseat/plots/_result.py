"""The standard figure of any result Dataset of ``jaxseat.run`` (``jaxseat plot``).

``plot_result`` dispatches on ``ds.attrs["analysis"]`` and on the variables the Dataset holds,
never on the model's name, so a newly registered model gets a figure without code here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ..io import reference_data_path
from ..setups import get_setup, setup_names
from ._common import pyplot, save_png
from ._continuation import branch_axes
from ._frf_ratios import ratio_panels
from ._human_seat import plot_human_on_seat
from ._modes import plot_modes
from ._response import plot_response_panels
from ._ride_result import plot_ride
from ._transient import plot_transient

MAX_PANELS = 12
_MARKERS = ("o", "s", "^", "x", "v", "D")
_DASHES = ("-", "--", ":", "-.")
# Dimensions a response panel draws itself; every other dimension makes panels.
_OWN_DIMS = ("direction", "freq_hz", "harmonic", "point", "fold", "period_doubling", "output")


def _grid_points(ds: xr.Dataset, own: tuple[str, ...]):
    """(label, selection) for each combination of the grid dimensions (at most MAX_PANELS)."""
    dims = [d for d in ds["amplitude"].dims if d not in own] if "amplitude" in ds else []
    if not dims:
        return [("", {})]
    sizes = [ds.sizes[d] for d in dims]
    out = []
    for flat in range(min(int(np.prod(sizes)), MAX_PANELS)):
        idx = np.unravel_index(flat, sizes)
        sel = {d: int(i) for d, i in zip(dims, idx, strict=True)}
        label = ", ".join(
            f"{d} = {ds[d].values[i]:g}" if ds[d].dtype.kind in "fi" else f"{d} = {ds[d].values[i]}"
            for d, i in sel.items()
        )
        out.append((label, sel))
    return out


def _outputs(ds: xr.Dataset) -> list:
    return list(ds["output"].values) if "output" in ds.dims else [None]


def _displacement_vars(ds: xr.Dataset) -> list[str]:
    """Per-harmonic displacement amplitudes (m) of a result without one ``amplitude`` variable
    (the seat: hip_x, hip_z, neck_x, neck_z)."""
    return [
        k
        for k, v in ds.data_vars.items()
        if {"freq_hz", "harmonic"} <= set(v.dims) and v.attrs.get("units") == "m"
    ]


def _response(ds: xr.Dataset, path, title) -> Path:
    harmonics = [int(h) for h in ds["harmonic"].values[:3]]
    flags = [v for v in ("status", "converged") if v in ds]
    if "amplitude" in ds:
        subs = [
            (str(out) if out is not None else "", ds if out is None else ds.sel(output=out))
            for out in _outputs(ds)
        ]
    else:
        subs = [(v, ds[[v, *flags]].rename({v: "amplitude"})) for v in _displacement_vars(ds)]
    if not subs:
        raise ValueError("plot_result: the frequency response has no displacement amplitude (m) to plot")
    panels = []
    for out, sub in subs:
        for label, sel in _grid_points(sub, _OWN_DIMS):
            name = ", ".join(x for x in (out, label) if x)
            panels.append((name or "response", sub.isel(sel), None))
    panels = panels[:MAX_PANELS]
    extra = ratio_panels(ds)  # transmissibility and apparent mass, where the result has them
    return plot_response_panels(panels, path, title, harmonics=harmonics, fn_label=None, extra=extra)


def _continuation(ds: xr.Dataset, path, title) -> Path:
    plt = pyplot()
    output = str(ds["output"].values[0])
    points = _grid_points(ds, _OWN_DIMS)
    fig, ax = plt.subplots(figsize=(7.2, 4.8))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (label, sel) in enumerate(points):
        branch_axes(ax, ds.isel(sel), output, 1e3, label=label or "branch", color=colors[k % len(colors)])
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(f"{output} amplitude, harmonic 1 (mm)")
    ax.grid(alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles, strict=True))
    fig.legend(
        uniq.values(), uniq.keys(), loc="lower center", ncol=min(3, len(uniq)), fontsize=8, frameon=False
    )
    ax.set_title(title, fontsize=10)
    rows = -(-len(uniq) // 3)
    fig.tight_layout(rect=(0, 0.04 + 0.045 * rows, 1, 1))
    return save_png(fig, path)


def _per_point(ds: xr.Dataset, path, title, names: list[str]) -> Path:
    """Scalar variables against the first grid dimension (one panel per variable)."""
    plt = pyplot()
    names = [n for n in names if n in ds and ds[n].ndim >= 1][:6]
    if not names:
        raise ValueError("plot_result: the Dataset has no per-point variable to plot")
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.8), squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        da = ds[name]
        x_dim = da.dims[0]
        rest = [d for d in da.dims if d != x_dim]
        flat = da.stack(_line=rest) if rest else da.expand_dims(_line=[0])
        unit = da.attrs.get("units", "")
        scale, unit = (100.0, "%") if name == "compression" and unit == "1" else (1.0, unit)
        for i in range(flat.sizes["_line"]):
            line = flat.isel(_line=i)
            lab = ", ".join(f"{d}={line[d].values}" for d in rest) if rest else None
            # lines that coincide (e.g. a value that does not depend on one grid dimension) stay
            # visible: each has its own marker and dash, hollow markers after the first
            ax.plot(
                ds[x_dim].values,
                line.values * scale,
                marker=_MARKERS[i % len(_MARKERS)] if ds.sizes[x_dim] <= 60 else None,
                ls=_DASHES[i % len(_DASHES)],
                ms=5 + 2 * (i % 3),
                mfc=None if i == 0 else "none",
                label=lab,
            )
        ax.set_xlabel(f"{x_dim} ({ds[x_dim].attrs.get('units', '')})".replace(" ()", ""))
        ax.set_ylabel(f"{name} ({unit})" if unit not in ("", "1") else name)
        ax.grid(alpha=0.3)
        if rest and flat.sizes["_line"] <= 6:
            ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)


def _cyclic(ds: xr.Dataset, path, title) -> Path:
    from types import SimpleNamespace

    from ._foam_block import plot_cyclic

    test = SimpleNamespace(
        strain=ds["strain"].values,
        stress=ds["stress"].values,
        elastic=ds["elastic_stress"].values,
        cycle=ds["cycle"].values,
        loading=ds["loading"].values.astype(bool),
    )
    return plot_cyclic(test, path, title=title)


def plot_result(ds: xr.Dataset, path: str | Path, title: str | None = None) -> Path:
    """Write the standard PNG of a result Dataset and return its path.

    Frequency response: amplitude of harmonics 1–3 per output and grid point (at most 12 panels),
    up/down sweeps styled apart, after (where the result holds ``hip_z`` and a vertical force) the
    H-point's vertical transmissibility and the vertical apparent mass (``_frf_ratios``);
    continuation: the branches with stability and folds; equilibrium:
    the posture when the result has body points, else each per-point value against the first grid
    dimension; modes: natural frequencies per mode (and the seat's mode shapes); natural frequency;
    cyclic test: the loops; ride: the signals, SEAT values and weighted r.m.s.; transient with body
    points: point motions, angles, floor force and energies over time; seated person: the seat's
    occupant and the person side by side (the first grid point).
    """
    kind = ds.attrs.get("analysis", "")
    title = title or f"{ds.attrs.get('model', '')} {kind.replace('_', ' ')}".strip()
    if kind == "frequency_response" and "fold_freq_hz" in ds:
        return _continuation(ds, path, title)
    if kind == "frequency_response":
        return _response(ds, path, title)
    if ds.attrs.get("model") in setup_names():
        own = get_setup(ds.attrs["model"]).figure(ds, path, title)
        if own is not None:
            return own
    if kind == "modes" and "natural_frequency" in ds:
        return plot_modes(ds, path, title)
    if kind == "natural_frequency" and "natural_frequency" in ds:
        return _per_point(ds, path, title, ["natural_frequency", "damping_ratio"])
    if kind == "cyclic_test":
        return _cyclic(ds, path, title)
    if kind == "ride" and "time" in ds.dims:
        return plot_ride(ds, path, title)
    if kind == "transient" and "points" in ds and "time" in ds.dims:
        return plot_transient(ds, path, title)
    if kind == "seated_person" and "occupant" in ds.dims:
        grid = [d for d in ds["SEAT"].dims if d not in ("occupant", "input")]
        one = ds.isel({d: 0 for d in grid})
        where = ", ".join(f"{d} = {one[d].values}" for d in grid)
        one.attrs["title"] = f"{title} (the first grid point: {where})" if grid else title
        ref = reference_data_path("fairley_griffin_1989_normalized_apparent_mass")
        return plot_human_on_seat(one, path, reference=ref)
    names = [k for k, v in ds.data_vars.items() if v.dtype.kind == "f" and 1 <= v.ndim <= 2]
    return _per_point(ds, path, title, names)
