"""The fitted person on the calibrated seat, beside the mannequin the seat was calibrated with.

The run of ``configs/examples/seat_frf_calibrated.toml`` (geometry fitted so that the mannequin's
H-point response peaks at the paper's frequencies) with ``analysis.kind = "seated_person"``: the
seat linearized about its static equilibrium with the mannequin, its dynamic stiffness at the
H-point carrying the fitted person, scaled to the mannequin's supported mass so that the foam sits
at the same preload. Written: ``human_on_seat.png`` (H-point and floor-to-head transmissibility,
normalized apparent mass, SEAT), ``human_on_seat.nc`` and the table ``human_on_seat.md`` with the
published figures it is compared with (``templates/human_on_seat.md``).
"""

from __future__ import annotations

import time
import tomllib
from pathlib import Path
from string import Template

import numpy as np
import xarray as xr

from .. import plots
from ..analyses import find_peaks, run
from ..io import reference_data_path, to_netcdf
from ._common import logger, rounded

CALIBRATED_CONFIG = Path(__file__).resolve().parents[2] / "configs" / "examples" / "seat_frf_calibrated.toml"
# the table's text, with the published figures it sets beside the model (each with its source)
TABLE = Path(__file__).resolve().parent / "templates" / "human_on_seat.md"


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


def human_seat_table(summary: dict) -> str:
    """Markdown table (``templates/human_on_seat.md``): mannequin, person and published figures."""
    m, h = summary["mannequin"], summary["person"]
    cells = {
        "supported_mass": f"{summary['supported_mass_kg']:.2f}",
        "body_mass": f"{summary['person_body_mass_kg']:.1f}",
    }
    for who, e in (("mannequin", m), ("person", h)):
        for key, name in (("hpoint", "hpoint_transmissibility"), ("head", "head_transmissibility"),
                          ("nam", "normalized_apparent_mass")):  # fmt: skip
            cells[f"{who}_{key}"] = (
                f"{e[name + '_peak']['value']:.2f} at {e[name + '_peak']['freq_hz']:.2f} Hz"
            )
        cells[f"{who}_mean"] = f"{e['mean_hpoint_transmissibility_1_60hz']:.2f}"
    rows = (f"\n| SEAT (Wk), {k} | {m['SEAT'][k]:.2f} | {h['SEAT'][k]:.2f} |  |" for k in m["SEAT"])
    return Template(TABLE.read_text(encoding="utf-8")).substitute(cells, seat_rows="".join(rows))


def reproduce_human_seat(outdir: Path, progress: bool = True) -> dict:
    """Write ``human_on_seat.png``/``.nc``/``.md`` into ``outdir``; return the key numbers."""
    outdir = Path(outdir)
    log = logger(progress)
    t0 = time.perf_counter()
    ds = run(human_seat_config(), progress=False)
    ds.attrs["title"] = "the fitted person on the calibrated seat, beside the mannequin (linear)"
    to_netcdf(ds, outdir / "human_on_seat.nc")
    summary = human_seat_summary(ds)
    target = reference_data_path("fairley_griffin_1989_normalized_apparent_mass")
    plots.plot_human_on_seat(ds, outdir / "human_on_seat.png", reference=target)
    (outdir / "human_on_seat.md").write_text(human_seat_table(summary))
    summary["wall_time_s"] = rounded(time.perf_counter() - t0)
    log("human_on_seat.png, human_on_seat.md", t0)
    return summary
