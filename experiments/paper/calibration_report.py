"""Experiment (b), run and report: calibrate the unpublished seat geometry to the Fig. 10 peaks.

The fit (``jaxseat.seat.calibrate_seat``) runs on the closed-form linear FRF in two
stages (``calibration_setup``):

1. foam thickness, profile depths and centre-of-mass fractions (7 values) on the four peak
   frequencies, from the defaults and three Latin-hypercube starts;
2. from that fit, also the element stations (4 values), with a weak term on the vertical /
   fore-aft amplitude ratio (target 10); kept only if every peak stays within 0.06 Hz.

``calibrate_seat_report`` writes the calibrated config, checks the result with the nonlinear
engine (``jaxseat.run`` at 0.02 g, up sweep 2-16 Hz in 0.25 Hz steps, for the calibrated and the
default seat) and writes ``<out_dir>/seat_calibration.{md,json,png}`` (prose from the templates
of ``calibration_prose``). Called by ``experiments/calibrate_seat.py`` and by
``jaxseat reproduce --with-fits``.
"""

from __future__ import annotations

import copy
import json
import time
import tomllib
from pathlib import Path

import numpy as np

from jaxseat.analyses import run
from jaxseat.seat import (
    PARAMETERS,
    CalibrationResult,
    base_model_from_config,
    calibrate_seat,
    linear_frf,
    plot_calibration,
)
from jaxseat.setups import load_config

from .calibration_config import calibrated_config_toml
from .calibration_prose import discussion, report_text
from .calibration_setup import (
    FIT_OPTIONS,
    LEVEL_G,
    LINEAR_GRID,
    PAPER_TARGETS,
    REFINE,
    STAGE1,
    STAGE2,
    default_base_config,
    nonlinear_peak_summary,
    verification_config,
)


def _json(x):
    if isinstance(x, dict):
        return {str(k): _json(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_json(v) for v in x]
    if isinstance(x, np.ndarray):
        return _json(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def _equilibrium(rep) -> dict:
    nb = rep.n_bottom
    return {
        "q": rep.q.tolist(),
        "theta_deg": np.rad2deg(rep.q[2:]).tolist(),
        "hip_above_pan_m": rep.hip_above_pan,
        "hip_in_front_of_back_m": rep.hip_in_front_of_back,
        "floor_force_N": rep.floor_force,
        "strain_bottom": rep.strains[:nb].tolist(),
        "strain_back": rep.strains[nb:].tolist(),
        "stable": rep.stable,
        "plausible": rep.plausible,
        "checks": rep.checks,
        "reduced_stiffness_eigenvalues": rep.reduced_stiffness_eigenvalues.tolist(),
    }


def _near_bound(x: float, lo: float, hi: float, frac: float = 0.03) -> str:
    if x - lo <= frac * (hi - lo):
        return "lower"
    if hi - x <= frac * (hi - lo):
        return "upper"
    return ""


def _shown(path: Path, root: Path | None) -> str:
    """``path`` as written in the report: relative to ``root`` where it lies below it."""
    if root is None:
        return str(path)
    try:
        return str(path.resolve().relative_to(Path(root).resolve()))
    except ValueError:
        return str(path)


def _start_rows(res: CalibrationResult) -> list[dict]:
    keys = ("loss", "accepted", "rejected", "lbfgs_steps", "message", "wall_time_s")
    return [
        {"start": r.start.tolist(), "theta": r.theta.tolist(), **{k: getattr(r, k) for k in keys}}
        for r in res.starts
    ]


def _summary(res: CalibrationResult, config_shown: str, nl_after, nl_before, times: dict) -> dict:
    """Every number of the report (also written as JSON)."""
    return {
        "config_path": config_shown,
        "targets": [
            {"output": t.output, "freq_hz": t.freq_hz, "label": t.label, "mode": t.mode + 1}
            for t in res.targets
        ],
        "parameters": {
            n: {
                "bounds": list(res.bounds[n]),
                "reason": PARAMETERS[n].reason,
                "before": res.initial[n],
                "after": res.fitted[n],
                "near_bound": _near_bound(res.fitted[n], *res.bounds[n]),
            }
            for n in res.names
        },
        "linear": {
            "before": {"targets": res.peaks_before, "modes_hz": res.modes_before, "all": res.linear_before},
            "after": {"targets": res.peaks_after, "modes_hz": res.modes_after, "all": res.linear_after},
        },
        "nonlinear": {"after": nl_after, **({"before": nl_before} if nl_before else {})},
        "equilibrium_before": _equilibrium(res.equilibrium_before),
        "equilibrium_after": _equilibrium(res.equilibrium_after),
        "equilibrium_after_summary": res.equilibrium_after.summary(),
        "loss": {"initial": res.loss_initial, "final": res.loss_final, "history": res.loss_history},
        "diagnostics_after": {k: v for k, v in res.diagnostics_after.items() if k != "skipped_candidates"},
        "stages": res.stages,
        "starts": _start_rows(res),
        "best_start": res.best_start,
        "skipped_candidates": res.diagnostics_after.get("skipped_candidates", []),
        "wall_time_s": times,
    }


def _timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0


def calibrate_seat_report(
    out_dir: str | Path = "results/fits",
    progress: bool = True,
    compare_default: bool = True,
    config_path: str | Path | None = None,
    base_config: dict | None = None,
    root: str | Path | None = None,
    fit_options: dict | None = None,
) -> dict:
    """Calibrate, write the calibrated config, verify with the nonlinear engine, write the report.

    ``base_config`` is the uncalibrated seat config (default: the model's defaults, which
    ``configs/examples/seat_frf.toml`` spells out); ``config_path`` is where the calibrated
    config goes (default ``<out_dir>/seat_frf_calibrated.toml``); paths in the report and the
    config header are shown relative to ``root`` (default: as given). ``fit_options`` override
    the experiment's ``jaxseat.seat.calibrate_seat`` options (e.g. fewer steps for
    a quick check). Returns the summary written to ``<out_dir>/seat_calibration.json``.
    """
    t_total = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    config_path = Path(config_path) if config_path is not None else out_dir / "seat_frf_calibrated.toml"

    def log(msg):
        if progress:
            print(f"[calibrate_seat] {msg}", flush=True)

    base_cfg = default_base_config() if base_config is None else copy.deepcopy(base_config)
    options = {**FIT_OPTIONS, **(fit_options or {})}
    res, t_cal = _timed(
        calibrate_seat,
        base_cfg,
        names=STAGE1,
        targets=PAPER_TARGETS,
        refine_names=STAGE2,
        refine_settings=REFINE,
        progress=progress,
        **options,
    )
    log(f"calibrated in {t_cal:.0f} s: {res.fitted}")
    report_md = out_dir / "seat_calibration.md"
    config_path.write_text(calibrated_config_toml(res, report=_shown(report_md, root)))
    with open(config_path, "rb") as fh:
        cal_cfg = tomllib.load(fh)
    load_config(cal_cfg)  # the file must load
    log(f"wrote {config_path}")
    lin = {
        "before": linear_frf(
            base_model_from_config(base_cfg)[0], res.equilibrium_before.equilibrium, LINEAR_GRID
        ),
        "after": linear_frf(
            base_model_from_config(cal_cfg)[0], res.equilibrium_after.equilibrium, LINEAR_GRID
        ),
    }
    ds_after, t_after = _timed(run, verification_config(cal_cfg), progress=False)
    log(f"nonlinear check of the calibrated seat: {t_after:.0f} s")
    ds_before, t_before = None, None
    if compare_default:
        ds_before, t_before = _timed(run, verification_config(base_cfg), progress=False)
        log(f"nonlinear check of the default seat: {t_before:.0f} s")
    nl_after = nonlinear_peak_summary(ds_after, res.targets, res.modes_after, LEVEL_G)
    nl_before = (
        nonlinear_peak_summary(ds_before, res.targets, res.modes_before, LEVEL_G) if ds_before else None
    )
    nonlinear = {"before": ds_before, "after": ds_after}
    plot_calibration(out_dir / "seat_calibration.png", LINEAR_GRID, lin, nonlinear, res.targets, LEVEL_G)
    times = {"calibration": t_cal, "nonlinear_after": t_after, "nonlinear_before": t_before}
    summary = _summary(res, _shown(config_path, root), nl_after, nl_before, times)
    summary["wall_time_s"]["total"] = time.perf_counter() - t_total
    summary["discussion"] = discussion(summary)
    report_md.write_text(report_text(summary) + "\n")
    (out_dir / "seat_calibration.json").write_text(json.dumps(_json(summary), indent=1) + "\n")
    total = summary["wall_time_s"]["total"]
    log(f"wrote {report_md}, seat_calibration.json, seat_calibration.png ({total:.0f} s)")
    return summary
