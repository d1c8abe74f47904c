"""The calibrated seat of experiment (b) as a TOML config in the layout of the example configs.

The calibrated values are marked, and a header gives the targets and the residuals of the linear
peaks, so that the file documents itself (a test recomputes the header's numbers from it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import tomli_w

from jaxseat.seat import CalibrationResult
from jaxseat.setups import load_config

SCRIPT = "experiments/calibrate_seat.py"


def _fmt(x) -> str:
    return repr(float(x))


def _inline(d: Mapping[str, Any]) -> str:
    def val(v):
        if isinstance(v, list | tuple):
            return "[" + ", ".join(_fmt(x) for x in v) + "]"
        return _fmt(v)

    return "{ " + ", ".join(f"{k} = {val(v)}" for k, v in d.items()) + " }"


def _line(text: str, comment: str, width: int = 68) -> str:
    return text + " " * max(2, width - len(text)) + "# " + comment


def _mark(group: str, subs: Sequence[str], names: Sequence[str], prefix: str) -> str:
    """'calibrated (...)' for a grouped config line, naming the fitted members if not all."""
    fitted = [k for k in subs if f"{prefix}.{group}_{k}" in names or f"{prefix}.{group}_{k}_first" in names]
    if not fitted:
        return ""
    which = "" if len(fitted) == len(subs) else f" ({', '.join(fitted)}; the rest assumed)"
    return f"calibrated ({SCRIPT}){which}"


def _header(result: CalibrationResult, report: str) -> list[str]:
    lines = [
        "# Seat-occupant H-point frequency response, seat geometry calibrated to the paper's Fig. 10.",
        f"# Calibrated by {SCRIPT} (jaxseat.seat.calibrate_seat): the unpublished",
        '# geometry marked "calibrated" was fitted, within stated bounds, so that the closed-form linear',
        "# H-point FRF at 0.02 g (complex Prony modulus, c = 40 N s/m) peaks at the paper's frequencies.",
        "# Targets and linear residuals (located peak - target):",
    ]
    for p in result.peaks_after:
        lines.append(
            f"#   {p['output']}  {p['target_hz']:g} Hz -> {p['freq_hz']:.5f} Hz "
            f"(residual {p['error_hz']:+.5f} Hz)  {p['label']}"
        )
    ratio = result.linear_after["vertical_over_fore_aft"]
    return lines + [
        f"# Largest vertical / largest fore-aft linear amplitude: {ratio:.2f} (paper: about 10).",
        f"# Nonlinear check at 0.02 g (jaxseat.run, 0.25 Hz steps) and discussion: {report}.",
        '# Values marked "assumed" are not published in the paper; they are the model\'s defaults.',
    ]


def _body(cfg: dict, names: Sequence[str], defaults: dict) -> list[str]:
    """The [occupant] and [seat] tables, calibrated values marked; ``defaults``: the default seat."""
    occ, seat = cfg["occupant"], cfg["seat"]
    lines = [
        "[occupant]",
        _line(f"mass = {_inline(occ['mass'])}", "kg, Table 2"),
        _line(f"inertia = {_inline(occ['inertia'])}", "kg m^2 about each centre of mass"),
        _line(f"length = {_inline(occ['length'])}", "m"),
    ]
    mark = _mark("com_fraction", ("torso", "femur", "shin"), names, "occupant")
    text = f"com_fraction = {_inline(occ['com_fraction'])}"
    lines += [_line(text, (mark or "assumed") + ": CoM distance / length"), "", "[seat]"]
    mark = _mark("foam_thickness", ("bottom", "back"), names, "seat")
    lines.append(_line(f"foam_thickness = {_inline(seat['foam_thickness'])}", "m, " + (mark or "assumed")))
    mark = _mark("profile_depth", ("bottom", "back"), names, "seat")
    depth = "m, polynomial in s (m), " + (mark + ": constant term" if mark else "assumed")
    lines.append(_line(f"profile_depth = {_inline(seat['profile_depth'])}", depth))
    mark = _mark("stations", ("bottom", "back"), names, "seat")
    lines.append(_line(f"stations = {_inline(seat['stations'])}", "m from the hip, " + (mark or "assumed")))
    lines += [
        _line(f"damping = {_fmt(seat['damping'])}", "N s/m per element, Table 2"),
        _line(f"viscoelastic = {str(bool(seat['viscoelastic'])).lower()}", "Prony terms on"),
        _line(f'friction = "{seat["friction"]}"', "none | coulomb | paper"),
        _line(f"angles = {_inline(seat['angles'])}", "degrees, Table 2"),
        _line(f"baumgarte = {_inline(seat['baumgarte'])}", "1/s, assumed"),
    ]
    lines += [f"{g} = {_inline(seat[g])}" for g in ("area", "mu", "floor") if seat[g] != defaults[g]]
    for key in ("slip_velocity", "floor_friction"):
        if seat[key] != defaults[key]:
            value = str(seat[key]).lower() if isinstance(seat[key], bool) else _fmt(seat[key])
            lines.append(f"{key} = {value}")
    if seat["elements"] != defaults["elements"]:
        lines.append("elements = { " + ", ".join(f"{k} = {v}" for k, v in seat["elements"].items()) + " }")
    return lines


def _run_tables(cfg: dict) -> list[str]:
    """The [excitation], [sweep] and [analysis] tables."""
    exc = cfg["excitation"]["accel_g"]
    exc_text = ("[" + ", ".join(f"{x:g}" for x in exc) + "]") if isinstance(exc, list) else f"{exc:g}"
    lines = ["", "[excitation]"]
    lines.append(_line(f"accel_g = {exc_text}", "peak base acceleration; a list is a grid dimension", 34))
    sw = cfg["sweep"]
    if "freq_hz" in sw:
        f = np.asarray(sw["freq_hz"], dtype=float)
        step = float(np.round(f[1] - f[0], 10)) if f.size > 1 else 0.0
        if f.size > 2 and np.allclose(np.diff(f), step):
            freq = f"{{ start = {_fmt(f[0])}, stop = {_fmt(f[-1])}, step = {_fmt(step)} }}"
        else:
            freq = "[" + ", ".join(f"{x:g}" for x in f) + "]"
        lines += ["", "[sweep]", f"freq_hz = {freq}"]
        note = "continuation: each frequency starts from the previous one"
        lines.append(_line(f'direction = "{sw["direction"]}"', note, 34))
        lines.append(f"harmonics = {sw['harmonics']}")
    kind = _line(f'kind = "{cfg["analysis"]["kind"]}"', "or equilibrium | modes | transient", 34)
    return lines + ["", "[analysis]", kind]


def calibrated_config_toml(
    result: CalibrationResult, report: str = "results/fits/seat_calibration.md"
) -> str:
    """TOML text of the calibrated seat in the layout of ``configs/examples/seat_frf.toml``: the
    calibrated values marked, a header with the targets and the linear residuals."""
    cfg = result.config
    base = load_config({"model": "seat_occupant", "analysis": {"kind": "equilibrium"}}).raw
    lines = _header(result, report) + [f'model = "{cfg["model"]}"', ""]
    lines += _body(cfg, result.names, base["seat"]) + _run_tables(cfg)
    out = "\n".join(lines) + "\n"
    for section in ("foam", "steady_state", "run"):
        if cfg.get(section) != base.get(section):
            out += "\n" + tomli_w.dumps({section: cfg[section]})
    return out
