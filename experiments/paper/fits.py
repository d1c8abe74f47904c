"""The identification experiments of the paper, written to ``results/fits/`` (``reproduce_fits``;
``jaxseat reproduce --with-fits`` runs it from a source checkout):

- (a) foam-block damping fitted to the paper's 2.5 kg peaks (3.5 Hz at 0.01 g, 2.8 Hz at 0.2 g),
  with the elastic + damper model and with the full viscoelastic model (c and a Prony scale),
  each checked by up and down sweeps at 0.01, 0.1 and 0.2 g (``sdof_damping_fit.*``);
- (b) the seat's unpublished geometry calibrated to the paper's H-point peaks
  (``seat_calibration.*`` and the calibrated config ``seat_frf_calibrated.toml``; the experiment
  script ``experiments/calibrate_seat.py`` writes the same config into ``configs/examples/``);
- (c) the seat designed by gradient for minimal SEAT under EM6 and a class-C road at 60 km/h,
  verified by nonlinear rides (``seat_design.*``, ``seat_design.seat_design``);
- (d) the posture and occupant study (``posture/``, ``posture.posture_study``).

The two-stage foam identification on a synthetic cyclic record is a separate script
(``experiments/fit_foam_two_stage.py``): it takes seconds and reproduces no figure.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from jaxseat.analyses import run
from jaxseat.plots import plot_sdof_fit

from . import sdof_fit as _sdof_fit
from .calibration_report import calibrate_seat_report
from .posture import posture_study
from .seat_design import seat_design


def _log(progress: bool, msg: str):
    if progress:
        print(f"[fits] {msg}", flush=True)


def sdof_experiment(outdir: Path, progress: bool = True) -> dict:
    """Experiment (a); returns the numbers written to ``sdof_damping_fit.json``."""
    outdir.mkdir(parents=True, exist_ok=True)
    results, datasets = {}, {}
    for variant in ("elastic", "viscoelastic"):
        t0 = time.perf_counter()
        r = _sdof_fit.fit_variant(variant)
        cfg = _sdof_fit.verification_config(variant, r["params"])
        ds = run(cfg, out=outdir / f"sdof_damping_fit_{variant}.nc", progress=False)
        r["verification_peaks"] = _sdof_fit.sweep_peaks(ds)
        r["verification_wall_time_s"] = float(ds.attrs.get("wall_time_s", float("nan")))
        results[variant], datasets[variant] = r, ds
        _log(
            progress,
            f"(a) {variant}: {r['params']} -> peaks {r['peak_hz']} ({time.perf_counter() - t0:.0f} s)",
        )
    plot_sdof_fit(datasets, results, _sdof_fit.PAPER_PEAKS_HZ, outdir / "sdof_damping_fit.png")
    (outdir / "sdof_damping_fit.json").write_text(json.dumps(results, indent=1))
    return results


def reproduce_fits(outdir: Path, progress: bool = True) -> dict:
    """All identification experiments; returns their key numbers."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    summary = {"sdof_damping_fit": sdof_experiment(outdir, progress)}
    t0 = time.perf_counter()
    cal = calibrate_seat_report(outdir, progress=progress, compare_default=True)
    summary["seat_calibration"] = {
        "parameters": {k: {"before": v["before"], "after": v["after"]} for k, v in cal["parameters"].items()},
        "nonlinear_after": cal["nonlinear"]["after"],
        "wall_time_s": time.perf_counter() - t0,
    }
    summary["posture_study"] = posture_study(outdir / "posture", progress=progress)
    summary["seat_design"] = seat_design(outdir, progress)
    (outdir / "summary.json").write_text(json.dumps(summary, indent=1, default=_plain))
    return summary


def _plain(x):
    """JSON fallback for numpy scalars and arrays."""
    return np.asarray(x).tolist()
