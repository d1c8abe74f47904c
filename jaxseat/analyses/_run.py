"""The library's front door: ``run(config)`` turns a validated config into a labeled Dataset.

``run`` is the only reader of the setups registry among the analyses: it looks up the model's
setup, runs the frequency response, the ride and the seated person itself (any model) and hands
every other analysis kind to the setup.
"""

from __future__ import annotations

from importlib.metadata import version
from pathlib import Path

import jax
import xarray as xr

from ..io import RunSpec, to_netcdf
from ..setups import get_setup, load_config
from ._frequency_response import frequency_response
from ._ride import ride
from ._seated_body import seated_person


def _attrs(spec: RunSpec, elapsed: float | None = None) -> dict:
    a = {
        "model": spec.model,
        "analysis": spec.analysis,
        "config": spec.toml(),
        "jaxseat_version": version("jaxseat"),
        "float64": int(jax.config.jax_enable_x64),
    }
    if elapsed is not None:
        a["wall_time_s"] = elapsed
    return a


def run(
    config: str | Path | dict, out: str | Path | None = None, *, progress: bool | None = None
) -> xr.Dataset:
    """Run a configuration (TOML path or dict) and return a labeled ``xarray.Dataset``.

    Args:
        config: the run description (see the docs: configuration), or a validated ``RunSpec``.
        out: optional NetCDF path; long runs write finished chunks next to it as they go, so an
            interrupted run keeps its work and resumes when started again with the same config.
        progress: show a progress bar (default: the config's ``run.progress``).
    """
    spec = config if isinstance(config, RunSpec) else load_config(config)
    show = spec.run["progress"] if progress is None else progress
    setup = get_setup(spec.model)
    if spec.analysis == "frequency_response":
        ds = frequency_response(setup, spec, Path(out) if out else None, show)
    elif spec.analysis == "ride":
        ds = ride(setup, spec, Path(out) if out else None, show)
    elif spec.analysis == "seated_person":
        ds = seated_person(setup, spec)
    else:
        ds = setup.analyse(spec)
    wall = ds.attrs.pop("wall_time_s", None)
    ds.attrs.update(_attrs(spec, wall))
    ds.attrs.update(setup.result_attrs(spec))
    if out is not None:
        to_netcdf(ds, out)
    return ds
