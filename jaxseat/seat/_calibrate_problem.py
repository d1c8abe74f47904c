"""The seat calibration's problem on the one optimizer driver: starts, host checks, results.

Every trial point the driver proposes is checked on the host (``_Problem.verify``: the Newton
equilibrium converged, is stable and plausible by ``seat_equilibrium(..., settle_first=False)``, and
did not jump to another branch), and the next objective of a start begins Newton from the
equilibrium of its last accepted point, which travels with the point as the driver's ``aux``
(parameter continuation).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..identification import (
    Bounded,
    OptimizerSettings,
    Optimum,
    drive,
    latin_hypercube,
    physical,
    unconstrained,
)
from ._calibrate_objective import objective_value_and_grad
from ._calibrate_parameters import apply_parameters
from ._settle import EquilibriumError
from ._statics import EquilibriumReport, seat_equilibrium

BRANCH_STEP_M = 0.005  # largest hip move (m) between accepted iterates: more is a branch jump
BRANCH_STEP_RAD = 0.05  # largest segment rotation (rad, ≈ 3°) between accepted iterates


@dataclasses.dataclass
class StartResult:
    """One optimizer run: start and end values (physical), loss history, and its fate."""

    start: np.ndarray
    theta: np.ndarray
    loss: float
    history: list[float]
    accepted: int
    rejected: int
    lbfgs_steps: int
    ok: bool
    message: str
    q: np.ndarray | None = None
    wall_time_s: float = 0.0


class _Problem:
    """The objective in the optimizer's unconstrained coordinates u (θ = T(u), elementwise)."""

    def __init__(self, base, names, params, targets, settings):
        self.base, self.names, self.params = base, tuple(names), params
        self.targets, self.settings = tuple(targets), settings

    def value_and_grad(self, u, q_guess):
        theta, dtheta = jax.jvp(lambda uu: physical(self.params, uu), (u,), (jnp.ones_like(u),))
        m = eqx.tree_at(lambda mm: mm.q_guess, self.base, jnp.asarray(q_guess))
        (v, aux), g = objective_value_and_grad(theta, m, self.names, self.targets, self.settings)
        return (v, aux), g * dtheta

    def model(self, theta, q_guess=None):
        m = apply_parameters(self.base, self.names, theta)
        return m if q_guess is None else eqx.tree_at(lambda mm: mm.q_guess, m, jnp.asarray(q_guess))

    def verify(self, u, value, grad, aux, q_prev=None) -> EquilibriumReport | None:
        """The checked equilibrium of an iterate, or None if it is not acceptable: not finite, not
        converged, unstable, implausible, or (given ``q_prev``, the last accepted equilibrium) a
        jump to another branch (hip moved > ``BRANCH_STEP_M`` or an angle > ``BRANCH_STEP_RAD``)."""
        if not (np.isfinite(float(value)) and np.all(np.isfinite(np.asarray(grad)))):
            return None
        if not float(aux["residual"]) < 1e-7:
            return None
        theta = np.asarray(physical(self.params, u))
        q = np.asarray(aux["q"])
        if q_prev is not None:
            dq = np.abs(q - np.asarray(q_prev))
            if dq[:2].max() > BRANCH_STEP_M or dq[2:].max() > BRANCH_STEP_RAD:
                return None
        try:
            rep = seat_equilibrium(self.model(theta, q), jnp.asarray(q), settle_first=False)
        except EquilibriumError:
            return None
        if np.max(np.abs(rep.q - q)) > 1e-6:  # Newton polished onto another branch
            return None
        return rep


def _summary_peaks(targets, aux) -> list[dict]:
    out = []
    for j, t in enumerate(targets):
        f = float(aux["peak_hz"][j])
        out.append(
            dict(
                label=t.label,
                output=t.output,
                target_hz=t.freq_hz,
                freq_hz=f,
                error_hz=f - t.freq_hz,
                found=bool(aux["found"][j]),
                mode=t.mode + 1,
                mode_hz=float(aux["mode_hz"][t.mode]),
                amp_mm=float(np.exp(float(aux["peak_log_amp"][j]) / 2) * 1e3),
                prominence=float(aux["prominence"][j]),
            )
        )
    return out


def _host(tree):
    return jax.tree.map(lambda x: np.asarray(x), tree)


class _Starts:
    """The problem as the driver's ``evaluate``/``accept`` over a batch of starts (a host loop:
    each start has its own continuation equilibrium)."""

    def __init__(self, prob: _Problem, q0: list[np.ndarray]):
        self.prob, self.q0 = prob, [np.asarray(q) for q in q0]
        self.seconds = np.zeros(len(q0))

    def _q(self, aux, i) -> np.ndarray:
        """The equilibrium a trial of start i begins Newton from (its last accepted one)."""
        return self.q0[i] if aux[i] is None or "rep" not in aux[i] else aux[i]["rep"].q

    def evaluate(self, u, rows, aux):
        n = u.shape[0]
        loss, grad, new = np.full(n, np.inf), np.zeros_like(u), [None] * n
        for i in np.flatnonzero(rows):
            t0 = time.perf_counter()
            (v, a), g = self.prob.value_and_grad(jnp.asarray(u[i]), jnp.asarray(self._q(aux, i)))
            loss[i], grad[i], new[i] = float(v), np.asarray(g), _host(a)
            self.seconds[i] += time.perf_counter() - t0
        return loss, grad, new

    def accept(self, u, loss, grad, new, rows, aux):
        ok = np.zeros(u.shape[0], bool)
        for i in np.flatnonzero(rows):
            t0 = time.perf_counter()
            rep = self.prob.verify(u[i], loss[i], grad[i], new[i], self._q(aux, i))
            if rep is not None:
                new[i]["rep"] = rep  # travels with the point: the next trials start from it
                ok[i] = True
            self.seconds[i] += time.perf_counter() - t0
        return ok


def _trimmed(history: np.ndarray) -> list[float]:
    """A start's loss per iteration, up to its last change (the driver pads finished starts)."""
    h = np.asarray(history, dtype=float)
    if h.size == 0 or not np.isfinite(h[0]):
        return []
    change = np.flatnonzero(h != h[-1])
    return [float(x) for x in h[: (change[-1] + 2 if change.size else 1)]]


def optimize_starts(
    prob: _Problem,
    thetas: np.ndarray,
    q0: list[np.ndarray],
    settings: OptimizerSettings,
    log: Callable[[str], None] = lambda _msg: None,
) -> tuple[list[StartResult], Optimum]:
    """Run the driver from every start (θ (S, P) physical, with start equilibria ``q0``)."""
    starts = _Starts(prob, q0)

    def progress(stage, k, total, best):
        if stage == "adam" and (k - 1) % 25 == 0 or k == total:
            log(f"  {stage} {k:4d}/{total}  best loss {best:.4e}")

    u0 = np.asarray(unconstrained(prob.params, jnp.asarray(thetas)))
    opt = drive(
        starts.evaluate,
        u0,
        settings,
        accept=starts.accept,
        progress=progress,
        physical=lambda u: np.asarray(physical(prob.params, jnp.asarray(u))),
    )
    out = []
    for i in range(u0.shape[0]):
        aux = opt.aux[i]
        ok = bool(np.isfinite(opt.loss_starts[i])) and aux is not None and "rep" in aux
        out.append(
            StartResult(
                start=np.asarray(thetas[i]),
                theta=np.asarray(opt.theta_starts[i]) if ok else np.asarray(thetas[i]),
                loss=float(opt.loss_starts[i]),
                history=_trimmed(opt.history_starts[:, i]),
                accepted=int(opt.adam_accepted[i]),
                rejected=int(opt.adam_rejected[i]),
                lbfgs_steps=int(opt.lbfgs_accepted[i]),
                ok=ok,
                message=opt.messages[i],
                q=np.asarray(aux["rep"].q) if ok else None,
                wall_time_s=float(starts.seconds[i]),
            )
        )
    return out, opt


def _significant(x: float, digits: int) -> float:
    return float(f"{x:.{digits}g}")


def _start_points(params: tuple[Bounded, ...], n: int, spread: float, seed: int) -> np.ndarray:
    """n Latin-hypercube points inside ``spread`` × each range, centred on the start value."""
    local = []
    for b in params:
        half = 0.5 * spread * (b.upper - b.lower)
        lo, hi = max(b.lower, b.init - half), min(b.upper, b.init + half)
        local.append(Bounded(b.name, 0.5 * (lo + hi), lo, hi, "sigmoid"))
    return latin_hypercube(tuple(local), n, seed=seed) if n > 0 else np.zeros((0, len(params)))


def _finish(prob: _Problem, theta, q, digits: int):
    """Round θ to ``digits`` significant digits and re-evaluate and re-check it there."""
    theta = np.asarray([_significant(x, digits) for x in theta])
    u = unconstrained(prob.params, jnp.asarray(theta))
    (loss, aux), g = prob.value_and_grad(u, jnp.asarray(q))
    rep = prob.verify(u, loss, g, aux, q)
    return theta, float(loss), _host(aux), rep


def _diagnostics(aux) -> dict:
    keys = (
        "loss_peaks",
        "loss_modes",
        "loss_missing",
        "loss_ratio",
        "loss_prominence",
        "vertical_over_fore_aft",
        "penalty",
    )
    out: dict[str, Any] = {k: float(aux[k]) for k in keys}
    out["penalties"] = {k: float(v) for k, v in aux["penalties"].items()}
    return out


def _max_error(aux, targets) -> float:
    if not bool(np.all(aux["found"])):
        return math.inf
    return float(np.max(np.abs(np.asarray(aux["peak_hz"]) - np.asarray([t.freq_hz for t in targets]))))
