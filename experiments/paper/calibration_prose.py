"""The seat-calibration report as text: tables from the numbers, prose from templates.

The prose lives in ``templates/calibration.md`` (the report) and ``templates/calibration_discussion.toml``
(the discussion's paragraphs), both ``string.Template`` texts; this module only formats numbers,
builds the tables and picks the paragraphs that apply.
"""

from __future__ import annotations

import functools
import tomllib
from pathlib import Path
from string import Template

from .calibration_setup import REFINE


@functools.cache
def _templates() -> tuple[Template, dict[str, Template]]:
    root = Path(__file__).resolve().parent / "templates"
    report = Template((root / "calibration.md").read_text(encoding="utf-8"))
    paragraphs = tomllib.loads((root / "calibration_discussion.toml").read_text(encoding="utf-8"))
    return report, {k: Template(v) for k, v in paragraphs.items()}


def _say(key: str, **values) -> str:
    return _templates()[1][key].substitute(**values)


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def _peaks_cell(rows: list[dict]) -> str:
    return ", ".join(f"{p['freq_hz']:.2f} ({p['amp_mm']:.3f})" for p in rows) or "none"


def _hz_list(xs) -> str:
    return ", ".join(f"{x:.2f}" for x in xs)


def _parameter_table(s: dict) -> str:
    rows = []
    for n, p in s["parameters"].items():
        lo, hi = p["bounds"]
        rows.append(
            [f"`{n}`", f"{lo:g} - {hi:g}", p["reason"], f"{p['before']:.4g}", f"{p['after']:.6g}"]
            + [f"{p['after'] - p['before']:+.4g}", p["near_bound"] or "-"]
        )
    head = ["parameter", "bounds", "reason for the bounds", "before", "after", "change", "near a bound"]
    return _table(head, rows)


def _linear_tables(s: dict) -> tuple[str, str]:
    lin = s["linear"]
    rows = [
        [f"{a['output']} {a['target_hz']:g} Hz ({a['label']})", f"{b['freq_hz']:.3f}", f"{a['freq_hz']:.4f}"]
        + [f"{a['error_hz']:+.4f}", f"mode {a['mode']}: {a['mode_hz']:.3f}"]
        + [f"{b['prominence']:.2f} / {a['prominence']:.2f}"]
        for b, a in zip(lin["before"]["targets"], lin["after"]["targets"], strict=True)
    ]
    head = ["target", "before (Hz)", "after (Hz)", "error after (Hz)", "mode (after, Hz)"]
    peaks = _table(head + ["prominence before / after"], rows)
    before, after = lin["before"]["all"], lin["after"]["all"]
    rows = [[v, _peaks_cell(before[v]), _peaks_cell(after[v])] for v in ("hip_z", "hip_x")]
    ratio = "vertical_over_fore_aft"
    rows.append(["largest hip_z / largest hip_x", f"{before[ratio]:.2f}", f"{after[ratio]:.2f}"])
    return peaks, _table(["", "before", "after"], rows)


def _nonlinear_tables(s: dict) -> tuple[str, str, str]:
    nb, na = s["nonlinear"].get("before"), s["nonlinear"]["after"]
    rows = []
    for i, a in enumerate(na["targets"]):
        b = nb["targets"][i] if nb else {}
        bcell = f"{b['freq_hz']:.2f}" if b.get("found") else ("none in band" if nb else "not run")
        first = [f"{a['output']} {a['target_hz']:g} Hz", bcell]
        if a.get("found"):
            rows.append(
                first
                + [f"{a['freq_hz']:.2f}", f"{a['error_hz']:+.2f}", f"{a['interpolated_hz']:.3f}"]
                + [f"{a['interpolated_error_hz']:+.3f}", f"{a['amp_mm']:.4f}", f"{a['prominence']:.2f}"]
            )
        else:
            rows.append(first + ["none in band", "", "", "", "", ""])
    head = ["target", "before, grid (Hz)", "after, grid (Hz)", "error after (Hz)"]
    head += ["after, log-parabolic (Hz)", "error (Hz)", "amplitude after (mm)", "prominence after"]
    rows2 = []
    for v in ("hip_z", "hip_x"):
        pb, pa = (nb["per_output"][v] if nb else None), na["per_output"][v]
        rows2.append(
            [v, _peaks_cell(pb["local_maxima"]) if pb else "not run", _peaks_cell(pa["local_maxima"])]
            + [_hz_list(pb["two_largest_hz"]) if pb else "-", _hz_list(pa["two_largest_hz"])]
        )
    ratio = f"{nb['vertical_over_fore_aft']:.2f}" if nb else "-"
    rows2.append(["largest hip_z / largest hip_x", ratio, f"{na['vertical_over_fore_aft']:.2f}", "", ""])
    maxima = _table(["", "before", "after", "two largest, before", "two largest, after"], rows2)
    quality = ""
    for key, d in (("before", nb), ("after", na)):
        if d:
            q = d["quality"]
            quality += (
                f"\n{key}: {q['converged']} of {q['points']} points converged, {q['failed']} failed, "
                f"largest strain {q.get('max_strain', float('nan')):.3f}, largest lift-off fraction "
                f"{q.get('max_liftoff_fraction', float('nan')):.3f}, wall time {d['wall_time_s']:.0f} s.\n"
            )
    return _table(head, rows), maxima, quality


def _starts_table(s: dict) -> tuple[str, str]:
    rows = [
        [f"{i}{' (kept)' if i == s['best_start'] else ''}", f"{r['loss']:.3e}"]
        + [f"{r['accepted']} / {r['rejected']}", str(r["lbfgs_steps"]), r["message"]]
        for i, r in enumerate(s["starts"])
    ]
    head = ["start", "final loss", "accepted / rejected Adam steps", "L-BFGS steps", "note"]
    skipped = ""
    if s["skipped_candidates"]:
        skipped = (
            f"\n{len(s['skipped_candidates'])} start candidates had no stable, plausible equilibrium "
            "and were skipped.\n"
        )
    return _table(head, rows), skipped


def _run_times(s: dict) -> str:
    t, st = s["wall_time_s"], s["stages"]
    lines = [
        f"- calibration: {t['calibration']:.0f} s (stage 1 {st[0]['wall_time_s']:.0f} s incl. compiling, "
        f"stage 2 {st[-1]['wall_time_s']:.0f} s)",
        f"- nonlinear check, calibrated seat: {t['nonlinear_after']:.0f} s",
    ]
    if t.get("nonlinear_before") is not None:
        lines.append(f"- nonlinear check, default seat: {t['nonlinear_before']:.0f} s")
    return "\n".join(lines + [f"- total: {t['total']:.0f} s"])


def report_text(summary: dict) -> str:
    """The Markdown report of a calibration summary (all numbers from ``summary``)."""
    s, st = summary, summary["stages"]
    linear, linear_maxima = _linear_tables(s)
    nonlinear, nonlinear_maxima, quality = _nonlinear_tables(s)
    starts, skipped = _starts_table(s)
    return _templates()[0].substitute(
        config_path=s["config_path"],
        n_stage1=len(st[0]["names"]),
        ratio_weight=f"{REFINE.ratio_weight:g}",
        stage2_fate="kept" if st[-1]["kept"] else "discarded",
        error_1=f"{st[0]['max_error_hz']:.4f}",
        error_2=f"{st[-1]['max_error_hz']:.4f}",
        ratio_1=f"{st[0]['vertical_over_fore_aft']:.2f}",
        ratio_2=f"{st[-1]['vertical_over_fore_aft']:.2f}",
        prominence_1=f"{st[0]['min_prominence']:.2f}",
        prominence_2=f"{st[-1]['min_prominence']:.2f}",
        parameter_table=_parameter_table(s),
        linear_table=linear,
        modes_before=_hz_list(s["linear"]["before"]["modes_hz"]),
        modes_after=_hz_list(s["linear"]["after"]["modes_hz"]),
        linear_maxima_table=linear_maxima,
        nonlinear_table=nonlinear,
        nonlinear_maxima_table=nonlinear_maxima,
        quality=quality,
        equilibrium=s["equilibrium_after_summary"],
        starts_table=starts,
        skipped=skipped,
        run_times=_run_times(s),
        discussion="\n".join(s["discussion"]),
    )


def _shift(nl: dict | None, lin: dict) -> list[float]:
    """Nonlinear minus linear peak frequency per target (Hz), where both exist."""
    if not nl:
        return []
    return [
        n["freq_hz"] - li["freq_hz"]
        for n, li in zip(nl["targets"], lin["targets"], strict=True)
        if n.get("found") and li.get("found")
    ]


def _moves(params: dict) -> str:
    """The four largest moves relative to the bounds."""

    def frac(p):
        return (p["after"] - p["before"]) / (p["bounds"][1] - p["bounds"][0])

    moved = sorted(params.items(), key=lambda kv: -abs(frac(kv[1])))
    return ", ".join(
        _say(
            "move",
            name=n,
            before=f"{p['before']:.4g}",
            after=f"{p['after']:.4g}",
            percent=f"{100 * frac(p):+.0f}",
        )
        for n, p in moved[:4]
    )


def _physics(s: dict) -> list[str]:
    """What moved, why the bottom foam thinned, and which bounds are active."""
    params = s["parameters"]
    out = [_say("moved", moves=_moves(params))]
    tb = params.get("seat.foam_thickness_bottom")
    f4 = s["linear"]["before"]["modes_hz"][3]
    if tb and tb["after"] < tb["before"]:
        out.append(
            _say(
                "thin_bottom",
                f4=f"{f4:.2f}",
                stiffening=f"{(10.75 / f4) ** 2:.2f}",
                t_before=f"{1e3 * tb['before']:.0f}",
                t_after=f"{1e3 * tb['after']:.1f}",
            )
        )
    near = [f"`{n}` ({p['near_bound']})" for n, p in params.items() if p["near_bound"]]
    out.append(_say("bounds_active", near=", ".join(near)) if near else _say("bounds_interior"))
    return out


def _nonlinear_check(s: dict) -> str:
    """The paragraph on the nonlinear check of the calibrated seat."""
    na, nb = s["nonlinear"]["after"], s["nonlinear"].get("before")
    found = [r for r in na["targets"] if r.get("found")]
    missing = [f"{r['output']} {r['target_hz']:g} Hz" for r in na["targets"] if not r.get("found")]
    text = ""
    if found and not missing:
        err = max(abs(r["error_hz"]) for r in found)
        where = _say("nl_on_grid") if err < 1e-9 else _say("nl_near_grid", error=f"{err:.2f}")
        interp = max(abs(r["interpolated_error_hz"]) for r in found)
        text += _say("nl_found", where=where, interpolated=f"{interp:.3f}")
    weak = [
        f"{r['output']} {r['target_hz']:g} Hz ({r['prominence']:.2f})" for r in found if r["prominence"] < 1.2
    ]
    if weak:
        text += _say("nl_weak", peaks=", ".join(weak))
    if missing:
        text += _say("nl_missing", targets=", ".join(missing))
    sa, sb = _shift(na, s["linear"]["after"]), _shift(nb, s["linear"]["before"])
    if sa:
        lift = na["quality"].get("max_liftoff_fraction", float("nan"))
        text += _say("nl_shift", low=f"{min(sa):+.2f}", high=f"{max(sa):+.2f}", liftoff=f"{lift:.3f}")
        text += (
            _say("nl_shift_default", low=f"{min(sb):+.2f}", high=f"{max(sb):+.2f}")
            if sb
            else _say("nl_shift_end")
        )
    return _say("nonlinear", sentences=text)


def _gaps(s: dict) -> list[str]:
    """What the calibrated seat does not match (empty if everything does)."""
    na = s["nonlinear"]["after"]
    gaps = []
    if na["vertical_over_fore_aft"] < 9.0:
        gaps.append(_say("gap_ratio", ratio=f"{na['vertical_over_fore_aft']:.1f}"))
    found = [r for r in na["targets"] if r.get("found")]
    for r in found:
        if r["prominence"] < 1.5:
            gaps.append(
                _say(
                    "gap_weak",
                    output=r["output"],
                    target=f"{r['target_hz']:g}",
                    prominence=f"{r['prominence']:.2f}",
                )
            )
    for r in found:
        if abs(r["error_hz"]) > 0.125:
            gaps.append(
                _say(
                    "gap_off", output=r["output"], target=f"{r['target_hz']:g}", error=f"{r['error_hz']:+.2f}"
                )
            )
    for r in na["targets"]:
        if not r.get("found"):
            gaps.append(_say("gap_missing", target=f"{r['output']} {r['target_hz']:g} Hz"))
    if not gaps:
        return []
    text = "; ".join(gaps)
    return [_say("not_matched", gaps=text[0].upper() + text[1:])]


def discussion(summary: dict) -> list[str]:
    """Data-driven discussion paragraphs (each statement computed from ``summary``)."""
    s = summary
    na = s["nonlinear"]["after"]
    out = _physics(s) + [_nonlinear_check(s)]
    two = _hz_list(na["per_output"]["hip_x"]["two_largest_hz"])
    matched = any(abs(f - 6.75) <= 0.25 for f in na["per_output"]["hip_x"]["two_largest_hz"])
    out.append(_say("fore_aft_matched" if matched else "fore_aft_rocking", peaks=two))
    out.append(
        _say(
            "ratio",
            linear=f"{s['linear']['after']['all']['vertical_over_fore_aft']:.1f}",
            nonlinear=f"{na['vertical_over_fore_aft']:.1f}",
            default=f"{s['linear']['before']['all']['vertical_over_fore_aft']:.1f}",
            weight=f"{REFINE.ratio_weight:g}",
        )
    )
    out += _gaps(s)
    n = len(s["parameters"])
    out.append(_say("identifiability", n=n, free=n - 5))
    out.append(_say("not_checked"))
    return out
