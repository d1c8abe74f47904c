"""Helpers shared by the paper's figures: their run configs (``configs/*.toml``, each one a
``jaxseat run`` config), rounding of reported numbers, writing the data and the resolved config
behind a figure, and progress lines."""

from __future__ import annotations

import time
import tomllib
from collections.abc import Callable
from pathlib import Path

import xarray as xr

from ..io import to_netcdf

CONFIGS = Path(__file__).resolve().parent / "configs"


def config_path(name: str) -> Path:
    """The shipped run config ``configs/<name>.toml`` of a figure."""
    return CONFIGS / f"{name}.toml"


def config(name: str) -> dict:
    """The shipped run config ``configs/<name>.toml`` as a dict."""
    with open(config_path(name), "rb") as fh:
        return tomllib.load(fh)


def rounded(x) -> float:
    """``x`` as a float rounded to 6 decimals (the precision of ``summary.json``)."""
    return round(float(x), 6)


def write_config(ds: xr.Dataset, path: Path, note: str) -> Path:
    """Write the resolved TOML config of the run behind ``ds`` to ``path``, headed by ``note``."""
    path.write_text(f"# {note}\n{ds.attrs['config']}")
    return path


def write_dataset(ds: xr.Dataset, stem: Path, note: str) -> None:
    """Write ``ds`` (a slice of a run) to ``stem``.nc and its run's config to ``stem``.toml;
    ``note`` says which slice (``attrs["selection"]``)."""
    ds = ds.copy()
    ds.attrs["selection"] = note
    to_netcdf(ds, stem.with_suffix(".nc"))
    write_config(ds, stem.with_suffix(".toml"), f"resolved config of the run behind {stem.name}: {note}")


def logger(progress: bool, prefix: str = "reproduce") -> Callable[[str, float], None]:
    """A ``log(message, t0)`` that prints the message and the seconds since ``t0`` when
    ``progress`` is on."""

    def log(msg: str, t0: float) -> None:
        if progress:
            print(f"[{prefix}] {msg}  ({time.perf_counter() - t0:.1f} s)", flush=True)

    return log
