"""The fitted person on the calibrated seat, beside the mannequin the seat was calibrated with:
``configs/examples/seat_frf_calibrated.toml`` run as ``analysis.kind = "seated_person"``
(``human_on_seat.png``, ``.nc``; the docs set the numbers beside published figures)."""

from __future__ import annotations

import time
import tomllib
from pathlib import Path

import numpy as np
import xarray as xr

from .. import plots
from ..analyses import find_peaks, run
from ..io import reference_data_path, to_netcdf
from ._common import logger, rounded

CALIBRATED_CONFIG = Path(__file__).resolve().parents[2] / "configs" / "examples" / "seat_frf_calibrated.toml"


def human_seat_config(path: Path = CALIBRATED_CONFIG) -> dict:
    """The calibrated seat's config with ``analysis.kind = "seated_person"`` (the preset person,
    scaled to the mannequin's supported mass; SEAT under every input class and a class-C road at
    80 km/h)."""
    if not Path(path).is_file():
        raise FileNotFoundError(
            f"{path}: the calibrated seat config is missing; run from a source checkout "
            "(pip install -e .) or write it with experiments/calibrate_seat.py"
        )
    with open(path, "rb") as fh:
        cfg = tomllib.load(fh)
    for key in ("excitation", "sweep"):  # the frequency response's; a linear analysis needs neither
        cfg.pop(key, None)
    cfg["analysis"] = {"kind": "seated_person"}
    return cfg


def _peak(f: np.ndarray, v: np.ndarray, band=(0.5, 20.0)) -> tuple[float, float]:
    p = find_peaks(f, v, n=1, band=band)
    return (p[0]["freq_hz"], p[0]["value"]) if p else (float("nan"), float("nan"))


def human_seat_summary(ds: xr.Dataset) -> dict:
    """Key numbers per occupant: peaks (Hz, modulus), the 1-60 Hz mean |T|, SEAT per input."""
    f = ds["freq_hz"].values
    band = (f >= 1.0) & (f <= 60.0)
    out: dict = {
        "supported_mass_kg": rounded(ds["supported_mass"].sel(occupant="mannequin")),
        "person_body_mass_kg": rounded(ds["person_body_mass"]),
    }
    for occ in ds["occupant"].values:
        row = ds.sel(occupant=occ)
        entry = {}
        for name in ("hpoint_transmissibility", "head_transmissibility", "normalized_apparent_mass"):
            fp, vp = _peak(f, row[name].values)
            entry[f"{name}_peak"] = {"freq_hz": rounded(fp), "value": rounded(vp)}
        entry["mean_hpoint_transmissibility_1_60hz"] = rounded(
            np.mean(row["hpoint_transmissibility"].values[band])
        )
        entry["SEAT"] = {
            str(k): rounded(v) for k, v in zip(ds["input"].values, row["SEAT"].values, strict=True)
        }
        out[str(occ)] = entry
    return out


def reproduce_human_seat(outdir: Path, progress: bool = True) -> dict:
    """Write ``human_on_seat.png`` and ``.nc`` into ``outdir``; return the key numbers."""
    outdir = Path(outdir)
    log = logger(progress)
    t0 = time.perf_counter()
    ds = run(human_seat_config(), progress=False)
    ds.attrs["title"] = "the fitted person on the calibrated seat, beside the mannequin (linear)"
    to_netcdf(ds, outdir / "human_on_seat.nc")
    summary = human_seat_summary(ds)
    target = reference_data_path("fairley_griffin_1989_normalized_apparent_mass")
    plots.plot_human_on_seat(ds, outdir / "human_on_seat.png", reference=target)
    summary["wall_time_s"] = rounded(time.perf_counter() - t0)
    log("human_on_seat.png", t0)
    return summary
