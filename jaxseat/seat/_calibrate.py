"""Calibration of seat geometry to target resonances of the H-point frequency response.

Fits a chosen subset of the seat-occupant geometry (``PARAMETERS``: foam thicknesses, profile
depths, element stations, centre-of-mass fractions) so that the closed-form linear H-point FRF
(``_seat_objective``) peaks at the given ``PeakTarget`` frequencies.

The optimizer works in the unconstrained coordinates of ``_transforms`` (smooth sigmoid maps
onto the bounds, no clipping) on the one driver (``jaxseat.identification.drive``: Adam with
step-size control, then L-BFGS with a host line search), from several starts at once: the base
values and Latin-hypercube points near them, each with its own checked equilibrium
(``_seat_problem``). An optional refinement stage then fits more parameters from the best
first-stage fit, with other objective settings, and is kept only if it does not lose the peaks.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ..identification import OptimizerSettings, unconstrained
from ._calibrate_linear import base_model_from_config, continue_equilibrium, linear_peaks, settle_equilibrium
from ._calibrate_objective import ObjectiveSettings
from ._calibrate_parameters import (
    DEFAULT_NAMES,
    PeakTarget,
    apply_parameters,
    apply_to_config,
    bounded_parameters,
    parameter_values,
)
from ._calibrate_problem import (
    StartResult,
    _diagnostics,
    _finish,
    _host,
    _max_error,
    _Problem,
    _start_points,
    _summary_peaks,
    optimize_starts,
)
from ._settle import EquilibriumError
from ._statics import EquilibriumReport


@dataclasses.dataclass
class CalibrationResult:
    """Outcome of ``calibrate_seat`` (host values; frequencies Hz, lengths m).

    Attributes:
        names, bounds: the fitted config addresses (all stages) and their (lower, upper) bounds.
        initial, fitted: parameter values before (base config) and after.
        loss_history: loss per driver iteration of the best start (Adam, then L-BFGS), then of
            the refinement stage if one was kept; ``stages`` tells where each stage starts.
        loss_initial, loss_final: loss of the first stage's objective at the base values, and of
            the last kept stage's objective at the fit.
        targets: the targets.
        peaks_before, peaks_after: per target {label, output, target_hz, freq_hz, error_hz,
            found, mode, mode_hz, amp_mm}: the linear FRF peaks located by the objective.
        linear_before, linear_after: all local maxima of the linear FRF (``linear_peaks``).
        modes_before, modes_after: natural frequencies with the instantaneous Prony modulus (Hz).
        equilibrium_before, equilibrium_after: checked equilibria.
        config: the full grouped ``seat_occupant`` config of the calibrated seat (loadable).
        starts: every start of the first stage (``StartResult``); ``best_start`` the kept one.
        stages: per stage {names, settings, history_start, loss_initial, loss_final, kept,
            message, wall_time_s}.
        diagnostics_after: loss parts at the fit.
        wall_time_s: total time of the calibration (s).
    """

    names: tuple[str, ...]
    bounds: dict[str, tuple[float, float]]
    initial: dict[str, float]
    fitted: dict[str, float]
    loss_history: list[float]
    loss_initial: float
    loss_final: float
    targets: tuple[PeakTarget, ...]
    peaks_before: list[dict]
    peaks_after: list[dict]
    linear_before: dict
    linear_after: dict
    modes_before: list[float]
    modes_after: list[float]
    equilibrium_before: EquilibriumReport
    equilibrium_after: EquilibriumReport
    config: dict
    starts: list[StartResult]
    best_start: int
    stages: list[dict]
    diagnostics_after: dict
    wall_time_s: float

    def residuals_hz(self) -> dict[str, float]:
        """{target label: located linear peak − target (Hz)} at the fit."""
        return {p["label"]: p["error_hz"] for p in self.peaks_after}


def _optimizer(steps: int, lbfgs_steps: int, learning_rate: float) -> OptimizerSettings:
    """Driver settings of a calibration stage (the loss is O(1e-5..1): an absolute-ish ftol)."""
    return OptimizerSettings(
        adam_steps=steps, learning_rate=learning_rate, lbfgs_steps=lbfgs_steps, ftol=1e-13, gtol=0.0
    )


def _candidates(prob: _Problem, init, q_init, starts: int, spread: float, seed: int, log):
    """Up to ``starts`` start points with their equilibria: the base values, then Latin-hypercube
    candidates settled from the generic posture or continued from the base (skipped if neither
    gives a stable, plausible equilibrium). Returns (θ (S, P), [q0], skipped)."""
    names = prob.names
    thetas, qs, skipped = [np.asarray(init)], [np.asarray(q_init)], []
    for th in _start_points(prob.params, 4 * max(starts - 1, 0), spread, seed):
        if len(thetas) >= starts:
            break
        try:
            q0 = settle_equilibrium(prob.model(th)).q
        except EquilibriumError:
            try:
                q0 = continue_equilibrium(prob.base, names, init, q_init, th).q
            except EquilibriumError as e:
                skipped.append({"theta": th.tolist(), "reason": str(e).splitlines()[0][:160]})
                log("  skipped: no stable, plausible equilibrium at this candidate")
                continue
        thetas.append(np.asarray(th))
        qs.append(np.asarray(q0))
    for i, th in enumerate(thetas):
        log(f"start {i}: {dict(zip(names, np.round(th, 4).tolist(), strict=True))}")
    return np.stack(thetas), qs, skipped


def _stage(prob: _Problem, loss_initial, final, kept, message, t0) -> dict:
    """The record of one stage (``final``: its (θ, loss, aux, rep) at the fit, or None)."""
    aux = None if final is None else final[2]
    return dict(
        names=list(prob.names),
        settings=dataclasses.asdict(prob.settings),
        history_start=0,
        loss_initial=loss_initial,
        loss_final=math.nan if final is None else final[1],
        kept=kept,
        message=message,
        max_error_hz=math.inf if aux is None else _max_error(aux, prob.targets),
        vertical_over_fore_aft=math.nan if aux is None else float(aux["vertical_over_fore_aft"]),
        min_prominence=math.nan if aux is None else float(np.min(aux["prominence"])),
        wall_time_s=time.perf_counter() - t0,
    )


def _refinement_kept(aux1, aux2, rep2, settings: ObjectiveSettings, targets, tolerance_hz: float) -> bool:
    """Whether a refinement stage keeps the first stage's peaks (see ``calibrate_seat``)."""
    err1, err2 = _max_error(aux1, targets), _max_error(aux2, targets)
    r1 = abs(math.log(aux1["vertical_over_fore_aft"] / settings.ratio_target))
    r2 = abs(math.log(aux2["vertical_over_fore_aft"] / settings.ratio_target))
    # the prominence term is a soft hinge: allow it to sit 1 % under its floor
    floor = 0.99 * min(float(np.min(aux1["prominence"])), settings.prominence_min)
    return (
        rep2 is not None
        and err2 <= max(err1, tolerance_hz)
        and float(np.min(aux2["prominence"])) >= floor
        and (r2 < r1 or settings.ratio_weight == 0)
    )


def _refine(prob1: _Problem, first, extra, bounds, settings2, optimizer, tolerance_hz, digits, log):
    """The optional second stage from the first stage's fit ``first`` = (θ, loss, aux, rep):
    returns (its stage record, its (problem, fit) if kept else None, its loss history)."""
    t0 = time.perf_counter()
    theta1, _, aux1, rep1 = first
    names2 = prob1.names + extra
    base2 = apply_parameters(prob1.base, prob1.names, theta1)
    base2 = eqx.tree_at(lambda m: m.q_guess, base2, jnp.asarray(rep1.q))
    params2 = bounded_parameters(names2, np.asarray(parameter_values(base2, names2)), bounds)
    prob2 = _Problem(base2, names2, params2, prob1.targets, settings2)
    log(f"refine with {list(extra)} and {settings2}")
    (r2,), _ = optimize_starts(prob2, np.asarray([[b.init for b in params2]]), [rep1.q], optimizer, log)
    fit2 = _finish(prob2, r2.theta, r2.q, digits) if r2.ok else None
    kept = fit2 is not None and _refinement_kept(
        aux1, fit2[2], fit2[3], settings2, prob1.targets, tolerance_hz
    )
    loss0 = r2.history[0] if r2.ok else math.nan
    stage = _stage(prob2, loss0, fit2, kept, r2.message, t0)
    stage["loss_final"] = r2.loss
    log(f"  -> refinement {'kept' if kept else 'discarded'} ({r2.message})")
    return stage, ((prob2, fit2) if kept else None), r2.history


def _first_problem(base, names, bounds, targets, settings):
    """The first stage's problem around the checked equilibrium of the base values, and the
    objective there: (problem, equilibrium, loss, aux)."""
    params = bounded_parameters(names, np.asarray(parameter_values(base, names)), bounds)
    init_in = np.asarray([b.init for b in params])
    rep0 = settle_equilibrium(apply_parameters(base, names, init_in))
    base = eqx.tree_at(lambda m: m.q_guess, base, jnp.asarray(rep0.q))
    prob = _Problem(base, names, params, targets, settings)
    (loss0, aux0), _ = prob.value_and_grad(unconstrained(params, jnp.asarray(init_in)), jnp.asarray(rep0.q))
    return prob, rep0, float(loss0), _host(aux0)


def calibrate_seat(
    base_config: dict | None = None,
    names: Sequence[str] = DEFAULT_NAMES,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    *,
    targets: Sequence[PeakTarget],
    starts: int = 4,
    steps: int = 150,
    lbfgs_steps: int = 40,
    learning_rate: float = 0.05,
    seed: int = 0,
    start_spread: float = 0.5,
    digits: int = 6,
    settings: ObjectiveSettings | None = None,
    refine_names: Sequence[str] = (),
    refine_settings: ObjectiveSettings | None = None,
    refine_steps: int = 300,
    refine_learning_rate: float = 0.02,
    refine_tolerance_hz: float = 0.06,
    progress: bool = False,
) -> CalibrationResult:
    """Fit the named geometry parameters so the linear H-point FRF peaks land on the targets.

    Args:
        base_config: a single-seat ``seat_occupant`` config (dict); default the model's defaults.
        names: config addresses to fit (keys of ``PARAMETERS``).
        bounds: {name: (lower, upper)} overriding ``PARAMETERS`` (physical units).
        targets: the target peaks (e.g. the paper's Fig. 10 peaks,
            ``experiments/paper/calibration_setup.py``).
        starts: driver starts: the base values, then Latin-hypercube points. Candidates are drawn
            within ``start_spread`` × each range around the base value (most of the full box has
            no stable, plausible seated equilibrium), each settled from the generic posture or
            reached by continuation from the base; up to 4× as many candidates are tried, and
            those without a stable, plausible equilibrium are skipped.
        steps: Adam iterations.
        lbfgs_steps: at most this many L-BFGS iterations after Adam.
        learning_rate: Adam step in the unconstrained coordinates.
        seed: Latin-hypercube seed.
        start_spread: fraction of each range spanned by the start candidates.
        digits: significant digits of the reported (and re-evaluated) fitted values.
        settings: objective settings of the first stage (default ``ObjectiveSettings``).
        refine_names: optional second stage from the best first-stage fit: ``names`` plus these,
            with ``refine_settings`` (e.g. an amplitude-ratio term), one start, ``refine_steps``
            Adam steps at ``refine_learning_rate`` and L-BFGS. It is kept only if it is stable and
            plausible, finds every target peak, its largest peak error stays within
            max(first-stage error, ``refine_tolerance_hz``), no peak is less prominent than
            0.99 × min(first stage, ``prominence_min``), and (with a ratio term) the vertical/fore-aft
            ratio moved toward its target.
        progress: print progress.

    Returns:
        ``CalibrationResult`` of the best stable, plausible run (lowest loss), evaluated at
        the fitted values rounded to ``digits`` significant digits (those go into the config).
    """
    t0 = time.perf_counter()

    def log(msg):
        if progress:
            print(f"[calibrate] {msg}", flush=True)

    settings = ObjectiveSettings() if settings is None else settings
    base, raw = base_model_from_config(base_config)
    prob, rep0, loss0, aux0 = _first_problem(base, tuple(names), bounds, tuple(targets), settings)
    names, init_in = prob.names, np.asarray([b.init for b in prob.params])
    log(
        f"base: loss {float(loss0):.4e}, peaks {np.round(aux0['peak_hz'], 3)}, "
        f"modes {np.round(aux0['mode_hz'], 3)}"
    )

    thetas, q0s, skipped = _candidates(prob, init_in, rep0.q, starts, start_spread, seed, log)
    results, _ = optimize_starts(prob, thetas, q0s, _optimizer(steps, lbfgs_steps, learning_rate), log)
    for i, r in enumerate(results):
        log(f"  start {i} -> loss {r.loss:.4e} ({r.message}; {r.wall_time_s:.1f} s)")
    good = [i for i, r in enumerate(results) if r.ok and np.isfinite(r.loss)]
    if not good:
        raise EquilibriumError("calibrate_seat: no start reached a stable, plausible equilibrium")
    best = min(good, key=lambda i: results[i].loss)
    first = _finish(prob, results[best].theta, results[best].q, digits)
    if first[3] is None:
        raise EquilibriumError("calibrate_seat: the best fit does not re-verify as stable and plausible")
    stages = [_stage(prob, float(loss0), first, True, results[best].message, t0)]
    history = list(results[best].history)
    final_prob, final = prob, first
    if refine_names:
        extra = tuple(n for n in refine_names if n not in names)
        settings2 = settings if refine_settings is None else refine_settings
        optimizer2 = _optimizer(refine_steps, lbfgs_steps, refine_learning_rate)
        stage2, kept, hist2 = _refine(
            prob, first, extra, bounds, settings2, optimizer2, refine_tolerance_hz, digits, log
        )
        stage2["history_start"] = len(history)
        stages.append(stage2)
        if kept is not None:
            (final_prob, final), history = kept, history + list(hist2)
    before = (rep0, aux0, float(loss0))
    return _result(
        raw, base_config, prob, final_prob, final, before, history, stages, results, best, skipped, t0
    )


def _result(
    raw,
    base_config,
    prob1: _Problem,
    fprob: _Problem,
    final,
    before,
    history,
    stages,
    results,
    best,
    skipped,
    t0,
):
    """The ``CalibrationResult`` of the kept stage ``final`` = (θ, loss, aux, rep) of ``fprob``;
    ``before`` = (equilibrium, aux, loss) of the first stage's problem ``prob1`` at its start."""
    rep0, aux0, loss0 = before
    theta, loss, aux, rep = final
    all_names = fprob.names
    init_all = np.asarray(parameter_values(base_model_from_config(base_config)[0], all_names))
    m_before = prob1.model(np.asarray([b.init for b in prob1.params]), rep0.q)
    m_after = fprob.model(theta, rep.q)
    diag = _diagnostics(aux)
    diag["skipped_candidates"] = skipped
    return CalibrationResult(
        names=all_names,
        bounds={b.name: (b.lower, b.upper) for b in fprob.params},
        initial=dict(zip(all_names, map(float, init_all), strict=True)),
        fitted=dict(zip(all_names, map(float, theta), strict=True)),
        loss_history=history,
        loss_initial=loss0,
        loss_final=loss,
        targets=fprob.targets,
        peaks_before=_summary_peaks(fprob.targets, aux0),
        peaks_after=_summary_peaks(fprob.targets, aux),
        linear_before=linear_peaks(m_before, rep0.equilibrium, prob1.settings),
        linear_after=linear_peaks(m_after, rep.equilibrium, prob1.settings),
        modes_before=[float(x) for x in aux0["mode_hz"]],
        modes_after=[float(x) for x in aux["mode_hz"]],
        equilibrium_before=rep0,
        equilibrium_after=rep,
        config=apply_to_config(raw, all_names, theta),
        starts=results,
        best_start=best,
        stages=stages,
        diagnostics_after=diag,
        wall_time_s=time.perf_counter() - t0,
    )
