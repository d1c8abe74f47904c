"""Transmissibility and apparent-mass panels of the standard frequency-response figure.

A frequency response that holds the H-point's vertical displacement relative to the seat
(``hip_z`` with ``hip_z_phase``, the seat; or an ``output`` named ``hip_z`` of ``amplitude`` /
``phase``) gets a panel of the H-point's vertical transmissibility: its absolute acceleration over
the base acceleration, harmonic 1, from the closed form of
``jaxseat.analyses.normalized_apparent_mass`` (for a relative displacement X about a base
acceleration ``a sin ωt`` the absolute acceleration over the base's is ``1 − i ω² X / a``). One
that holds the vertical force on the occupant (``apparent_mass`` in kg, the seat; or an ``output``
named ``force_z``) gets a panel of the vertical apparent mass: force amplitude / base acceleration
amplitude (kg), ``accel_g`` · ``jaxseat.engine.G``, the acceleration the engine applied. Both
tend to 1 and to the supported mass at 0 Hz. A result under a fore-aft base excitation gets neither.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import xarray as xr

from ..analyses import normalized_apparent_mass
from ..engine import G
from ._common import DIRECTION_STYLE, bad_points, pyplot

MAX_LINES = 12
_LINE_DIMS = ("freq_hz", "direction")  # drawn along and styled; every other dimension makes lines


def _vertical(ds: xr.Dataset) -> bool:
    return not str(ds.attrs.get("excitation_axis", "z")).startswith("x")


def _relative(ds: xr.Dataset, name: str) -> xr.Dataset | None:
    """(amplitude, phase) of the relative displacement ``name`` as a single-output Dataset."""
    if f"{name}_phase" in ds and ds[name].attrs.get("units") == "m":
        return xr.Dataset({"amplitude": ds[name], "phase": ds[f"{name}_phase"]})
    if "output" in ds.dims and name in ds["output"].values and {"amplitude", "phase"} <= set(ds):
        return ds[["amplitude", "phase"]].sel(output=name, drop=True)
    return None


def hip_transmissibility(ds: xr.Dataset) -> xr.DataArray | None:
    """|T| (1): H-point absolute vertical acceleration / base acceleration, harmonic 1, from the
    relative displacement ``hip_z`` (see the module docstring); None without one."""
    rel = _relative(ds, "hip_z")
    if rel is None or "accel_g" not in ds.coords or not _vertical(ds):
        return None
    # normalized_apparent_mass of a single relative displacement is |1 - i w^2 X / a|: the point's
    # absolute acceleration over the base's, i.e. its transmissibility
    t = normalized_apparent_mass(rel)
    return t.rename("hip_transmissibility").assign_attrs(
        units="1", long_name="H-point vertical absolute acceleration / base acceleration (harmonic 1)"
    )


def vertical_apparent_mass(ds: xr.Dataset) -> xr.DataArray | None:
    """|M| (kg): vertical force on the occupant / base acceleration, harmonic 1; None without it."""
    if not _vertical(ds):
        return None
    if "apparent_mass" in ds and ds["apparent_mass"].attrs.get("units") == "kg":
        m = ds["apparent_mass"]
    elif "output" in ds.dims and "force_z" in ds["output"].values and "accel_g" in ds.coords:
        force = ds["amplitude"].sel(output="force_z", harmonic=1, drop=True)
        m = force / (ds["accel_g"] * G)
    else:
        return None
    return m.rename("vertical_apparent_mass").assign_attrs(
        units="kg", long_name="vertical force on the occupant / base acceleration"
    )


def _lines(da: xr.DataArray, bad: xr.DataArray):
    """(label, curve, its bad points) per combination of the dimensions that are not drawn; the
    curves keep ``freq_hz`` and ``direction``."""
    dims = [d for d in da.dims if d not in _LINE_DIMS]
    bad = bad.broadcast_like(da).transpose(*da.dims)
    if not dims:
        return [("", da, bad)]
    curves, flags = da.stack(_line=dims), bad.stack(_line=dims)
    out = []
    for i in range(min(curves.sizes["_line"], MAX_LINES)):
        line = curves.isel(_line=i)
        values = [line[d].values.item() for d in dims]
        label = ", ".join(
            f"{d} = {v:g}" if isinstance(v, float | int) else f"{d} = {v}"
            for d, v in zip(dims, values, strict=True)
        )
        out.append((label, line, flags.isel(_line=i)))
    return out


def plot_ratio_axes(ax, ds: xr.Dataset, da: xr.DataArray, ylabel: str, title: str, unity: float | None):
    """Draw ``da`` (dims freq_hz, [direction], grid…) against frequency on ``ax``, a line per grid
    point (at most 12) and sweep direction, failed or non-converged points circled in red; a dotted
    horizontal line at ``unity`` (e.g. the low-frequency limit 1 of a transmissibility). Returns
    the number of circled points."""
    bad = bad_points(ds) if {"status", "converged"} <= set(ds) else xr.zeros_like(da, dtype=bool)
    freqs = da["freq_hz"].values
    colors = pyplot().rcParams["axes.prop_cycle"].by_key()["color"]
    n_bad = 0
    for k, (label, line, flags) in enumerate(_lines(da, bad)):
        directions = line["direction"].values if "direction" in line.dims else [None]
        for d in directions:
            y = (line.sel(direction=d) if d is not None else line).values
            b = np.asarray((flags.sel(direction=d) if d is not None else flags).values, bool)
            st = DIRECTION_STYLE.get(str(d), DIRECTION_STYLE["up"])
            name = (label or "response") + (f" ({d})" if len(directions) > 1 else "")
            c = colors[k % len(colors)]
            ax.plot(
                freqs, y, color=c, ls=st["linestyle"], alpha=st["alpha"], lw=1.1, marker=".", ms=4, label=name
            )
            if b.any():
                ax.plot(freqs[b], np.nan_to_num(y[b]), "o", ms=9, mfc="none", mec="red", mew=1.3)
                n_bad += int(b.sum())
    if unity is not None:
        ax.axhline(unity, color="0.5", ls=":", lw=1)
    if n_bad:
        ax.plot([], [], "o", ms=9, mfc="none", mec="red", ls="none", label="failed / not converged")
    ax.set_xlim(min(0.0, freqs.min()), freqs.max())  # from 0 Hz, as the response panels
    ax.set_ylim(bottom=0)
    ax.set_xlabel("excitation frequency (Hz)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return n_bad


def ratio_panels(ds: xr.Dataset) -> list[Callable]:
    """Drawing functions ``draw(ax) -> circled points`` of the transmissibility and apparent-mass
    panels ``ds`` supports (none for a result without ``hip_z`` / a vertical force)."""
    out = []
    t = hip_transmissibility(ds)
    if t is not None:
        out.append(
            lambda ax: plot_ratio_axes(
                ax, ds, t, "|T| = |z̈_H| / |z̈_base| (1)", "H-point vertical transmissibility (harmonic 1)", 1.0
            )
        )
    m = vertical_apparent_mass(ds)
    if m is not None:
        out.append(
            lambda ax: plot_ratio_axes(
                ax, ds, m, "|M| = |F_z| / |z̈_base| (kg)", "vertical apparent mass (harmonic 1)", None
            )
        )
    return out
