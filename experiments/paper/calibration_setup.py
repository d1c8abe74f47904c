"""Experiment (b) of the paper: its targets, stages and nonlinear check of the seat calibration.

The paper's Fig. 10 (0.02 g, c = 40 N s/m) puts the H-point peaks at 6.25 Hz and 10.75 Hz
vertically and at 6.75 Hz and 10.75 Hz fore-aft, the vertical response about 10× the fore-aft one.
The geometry that sets the foam stiffness seen by each mode is not published, so it is calibrated
(``jaxseat.seat.calibrate_seat``) to those peaks. The four undamped modes assign
each target to a mode: the 10.75 Hz peaks to the highest (bounce) mode, the 6.25 / 6.75 Hz peaks
to modes 2–3. Mode 1, the fore-aft rocking on the rigid back (≈2.7 Hz for the defaults), has no
counterpart in Fig. 10 and is left out.

Stage 1 fits ``STAGE1`` on the four peak frequencies; stage 2 adds the element stations
(``STAGE2``) with a weak amplitude-ratio term and the prominence floor (``REFINE``). The
result is checked with the nonlinear engine (``verification_config``,
``nonlinear_peak_summary``).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from jaxseat.analyses import find_peaks
from jaxseat.seat import DEFAULT_NAMES, ObjectiveSettings, PeakTarget
from jaxseat.setups import load_config

PAPER_TARGETS = (
    PeakTarget("hip_z", 6.25, (1, 2), 1, "vertical, lower"),
    PeakTarget("hip_x", 6.75, (1, 2), 2, "fore-aft, lower"),
    PeakTarget("hip_z", 10.75, (3,), 3, "vertical, upper (bounce)"),
    PeakTarget("hip_x", 10.75, (3,), 3, "fore-aft, upper (bounce)"),
)
OUTPUTS = ("hip_x", "hip_z")
STAGE1 = DEFAULT_NAMES
STAGE2 = (
    "seat.stations_bottom_first",
    "seat.stations_bottom_last",
    "seat.stations_back_first",
    "seat.stations_back_last",
)
REFINE = ObjectiveSettings(ratio_weight=0.003, ratio_target=10.0, prominence_weight=1.0, prominence_min=1.2)
# calibrate_seat options of the experiment (4-8 min on 2 CPU cores)
FIT_OPTIONS = dict(starts=4, steps=150, lbfgs_steps=40, refine_steps=300)
LEVEL_G = 0.02
SWEEP = {"freq_hz": {"start": 2.0, "stop": 16.0, "step": 0.25}, "direction": "up", "harmonics": 3}
LINEAR_GRID = np.round(np.arange(2.0, 16.0 + 1e-9, 0.02), 10)


def default_base_config() -> dict:
    """The default (uncalibrated) seat config, as resolved by ``load_config``."""
    raw = load_config({"model": "seat_occupant", "analysis": {"kind": "equilibrium"}}).raw
    return {
        **{k: copy.deepcopy(raw[k]) for k in ("model", "occupant", "seat", "foam")},
        "analysis": {"kind": "equilibrium"},
    }


def verification_config(cfg: dict) -> dict:
    """The nonlinear check of a seat config: 0.02 g, up sweep 2-16 Hz in 0.25 Hz steps."""
    out = {k: copy.deepcopy(v) for k, v in cfg.items() if k in ("model", "occupant", "seat", "foam")}
    out.update(
        excitation={"accel_g": LEVEL_G},
        sweep=copy.deepcopy(SWEEP),
        analysis={"kind": "frequency_response"},
        run={"progress": False},
    )
    return out


def _target_peak(f, v, target: PeakTarget, fm: np.ndarray) -> dict:
    """The largest local maximum of one harmonic-1 curve inside its target's band (see
    ``nonlinear_peak_summary``)."""
    mids = 0.5 * (fm[1:] + fm[:-1])
    lo, hi = np.concatenate([[0.0], mids]), np.concatenate([mids, [np.inf]])
    band = (lo[min(target.modes)], hi[max(target.modes)])
    row: dict[str, Any] = dict(
        label=target.label, output=target.output, target_hz=target.freq_hz, band_hz=list(band)
    )
    cand = find_peaks(f, v, band=band)
    if not cand:
        row.update(found=False)
        return row
    p = max(cand, key=lambda p: p["value"])
    i = p["index"]
    la, lb, lc = np.log(v[i - 1 : i + 2])
    shift = 0.5 * (la - lc) / (la - 2 * lb + lc) if la - 2 * lb + lc < 0 else 0.0
    fi = float(f[i] + shift * (f[1] - f[0]))
    w_lo = fm[min(target.modes) - 1] if min(target.modes) > 0 else 0.0
    w_hi = fm[max(target.modes) + 1] if max(target.modes) + 1 < fm.size else np.inf
    sides = [x.min() for x in (v[(f >= w_lo) & (f < f[i])], v[(f > f[i]) & (f <= w_hi)]) if x.size]
    row.update(
        prominence=float(v[i] / max(sides)) if sides else math.inf,
        found=True,
        freq_hz=p["freq_hz"],
        error_hz=p["freq_hz"] - target.freq_hz,
        interpolated_hz=fi,
        interpolated_error_hz=fi - target.freq_hz,
        amp_mm=p["value"] * 1e3,
    )
    return row


def nonlinear_peak_summary(
    ds, targets: Sequence[PeakTarget], modes_hz: Sequence[float], accel_g: float = LEVEL_G
) -> dict:
    """Harmonic-1 H-point peaks of a frequency-response Dataset of ``jaxseat.run`` (first
    sweep direction) against the targets (Hz, mm).

    Per output: every interior local maximum (``jaxseat.analyses.find_peaks``) and the two
    largest. Per target: the largest local maximum inside the band of its modes (mid-points of
    ``modes_hz``, the linear modes of the same seat), its grid frequency, a log-parabolic
    interpolation over its neighbours, the errors against the target, and its prominence (peak /
    higher of the neighbouring minima, searched up to the modes next to the band). Also the ratio
    of the largest hip_z to the largest hip_x amplitude, the convergence flags and the lift-off.
    """
    d = ds.isel(direction=0)
    if "accel_g" in d.dims:
        d = d.sel(accel_g=accel_g, method="nearest")
    out: dict[str, Any] = {"per_output": {}, "targets": []}
    curves = {v: d[v].sel(harmonic=1) for v in OUTPUTS}
    for v, a in curves.items():
        f, y = a["freq_hz"].values, a.values
        out["per_output"][v] = {
            "local_maxima": [{"freq_hz": p["freq_hz"], "amp_mm": p["value"] * 1e3} for p in find_peaks(f, y)],
            "two_largest_hz": [p["freq_hz"] for p in find_peaks(f, y, 2)],
            "max_mm": float(a.max()) * 1e3,
        }
    fm = np.asarray(modes_hz, dtype=float)
    for t in targets:
        a = curves[t.output]
        out["targets"].append(_target_peak(a["freq_hz"].values, a.values, t, fm))
    out["vertical_over_fore_aft"] = float(curves["hip_z"].max() / curves["hip_x"].max())
    quality = {"points": int(d["converged"].size), "converged": int(d["converged"].astype(bool).sum())}
    quality["failed"] = int((d["status"] != 0).sum()) if "status" in d else 0
    if "liftoff_fraction" in d:
        quality["max_liftoff_fraction"] = float(d["liftoff_fraction"].max())
    if "max_strain" in d:
        quality["max_strain"] = float(d["max_strain"].max())
    out["quality"] = quality
    out["wall_time_s"] = float(ds.attrs.get("wall_time_s", np.nan))
    return out
