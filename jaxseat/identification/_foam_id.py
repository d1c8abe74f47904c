"""Two-stage identification of the foam law from a cyclic compression record (Puri's two stages).

The record (time s, strain 1, stress Pa; see ``_foam_record``) is cut into cycles at its
strain turning points. *All* full cycles are used by default (``cycles="all"``); ``cycles="last"``
keeps only the last one.

- **Stage 1.** On every loading sample inside the strain overlap of the two branches, the unloading
  stress is interpolated linearly at the same strain and Δσ(ε) = σ_load − σ_unload is formed. The
  elastic part cancels, so Δσ depends on the Prony terms only. The model Δσ is built from the Prony
  states along the *measured* history (exact update for piecewise-linear strain,
  s ← s·e^{−αΔt} + (a·ε̇/α)(1 − e^{−αΔt})) and passed through the same interpolation. The model is
  linear in a for fixed α, so the fit is a variable-projection Levenberg–Marquardt search over
  α, with a solved by linear least squares at each α; it is restarted from every descending
  combination of log-spaced α guesses and the best is kept. Samples touching the no-tension floor
  (σ ≤ ``stress_floor``) are excluded: there the measured stress is clipped and Δσ no longer equals
  the Prony difference.

  *Rates.* α_N is bounded by a log-sigmoid and the others by their log-gaps
  log(α_i/α_{i+1}) > log(``min_ratio``) through a softplus (``_transforms``): α > 0 and the
  terms stay ordered and separated. Without the separation, 1 % noise often drives the two rates
  together with huge, cancelling a's (a1 ≈ −a2 ≈ 10⁶–10⁷ Pa), which fit the noise marginally
  better and mean nothing.

  *Weights.* By default (``weights="relative"``) each Δσ point is weighted by
  1/√(σ_load² + σ_unload² + (``noise_floor``·max σ)²), the inverse noise std when the stress noise
  is proportional to the stress (the floor keeps near-zero stresses from dominating). On a 152 s
  cycle with 1 % noise this cuts the spread of α1 over noise draws several-fold compared with
  ``weights="uniform"``, which can land on sign-flipped Prony pairs.
- **Stage 2.** The reconstructed Prony stress Σ s_i is subtracted from σ on all samples with ε > 0
  and σ > ``stress_floor``, and Σ_j k_j ε^j (j = 1..n_poly, no constant) is fitted by linear least
  squares with columns (ε/ε_peak)^j.
- **Joint refinement** (optional, ``jaxseat.identification.joint_refine`` in ``_foam_joint``)
  refines all of (k, a, α) on the stress residual of the whole record.

Identifiability: for Table 1 and one 152 s cycle at 1 % noise the Cramér–Rao standard deviations
of (a1, a2, α1, α2) from the Δσ data are (2 %, 94 %, 8 %, 49 %): the small, slow second term is not
determined by such a record, only its contribution to the loop width is
(``experiments/fit_foam_two_stage.py``).

All functions are pure; float64 is assumed (enable it before calling).
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import ArrayLike, Float

from ..engine import IterationState, iterate
from ..foam import DEFAULT_STRAIN_MAX, FoamParams
from ._foam_record import (
    _delta_operator,
    _DeltaOperator,
    _increments,
    _rms,
    _unit_response,
    find_cycles,
    monotone_limit,
    prony_states,
    stress_prediction,
    turning_points,
)
from ._transforms import Bounded, physical, unconstrained

__all__ = [
    "FoamFit",
    "find_cycles",
    "monotone_limit",
    "prony_states",
    "stress_prediction",
    "turning_points",
    "two_stage_fit",
]

ALPHA_GRID = tuple(np.geomspace(0.01, 10.0, 7))  # 1/s, multi-start guesses of the decay rates


@dataclass(frozen=True)
class FoamFit:
    """Result of an identification.

    Attributes:
        foam: the identified foam law.
        rms: rms of (model stress − recorded stress) over all samples, Pa (model from
            ``stress_prediction``, with the no-tension clip).
        rms_stage1: rms of the stage-1 Δσ residual, Pa.
        rms_stage2: rms of the stage-2 linear least-squares residual on its samples, Pa.
        delta_strain: strains of the stage-1 data points (1).
        delta_data: measured Δσ = σ_load − σ_unload at those strains, Pa.
        delta_model: Δσ of the fitted Prony terms there, Pa.
        iterations: Levenberg–Marquardt trials (accepted and rejected) of the winning start.
        n_starts: number of stage-1 starts.
        cycles_used: number of cycles whose branches entered stage 1.
        method: ``"two_stage"`` or ``"two_stage+joint"``.
        joint_rms_before, joint_rms_after: record rms (Pa) before and after joint refinement,
            both computed with the diffrax integration used by the refinement (None if not run).
        joint_steps: optimizer steps of the joint refinement (Adam + L-BFGS).
        delta_operator: the loading-minus-unloading interpolation that produced ``delta_data``.
    """

    foam: FoamParams
    rms: float
    rms_stage1: float
    rms_stage2: float
    delta_strain: np.ndarray
    delta_data: np.ndarray
    delta_model: np.ndarray
    iterations: int
    n_starts: int
    cycles_used: int
    method: str = "two_stage"
    joint_rms_before: float | None = None
    joint_rms_after: float | None = None
    joint_steps: int = 0
    delta_operator: _DeltaOperator | None = None


# --- stage 1: Prony terms on Δσ -------------------------------------------------------------------
def _alpha_starts(n_prony: int, alpha_init, min_ratio: float) -> np.ndarray:
    if alpha_init is not None:
        starts = -np.sort(-np.atleast_2d(np.asarray(alpha_init, dtype=float)), axis=-1)
        if starts.shape[-1] != n_prony or np.any(starts <= 0):
            raise ValueError(
                f"alpha_init must be positive with {n_prony} value(s) per start, got {alpha_init!r}"
            )
        if np.any(starts[:, :-1] <= min_ratio * starts[:, 1:]):
            raise ValueError(f"alpha_init: successive rates must differ by more than min_ratio = {min_ratio}")
        return starts
    combos = list(itertools.combinations(sorted(ALPHA_GRID, reverse=True), n_prony))
    starts = np.asarray(combos, dtype=float)
    return starts[np.all(starts[:, :-1] > min_ratio * starts[:, 1:], axis=1)]


def _rate_bounds(n: int, alpha_bounds, min_ratio: float) -> tuple[Bounded, ...]:
    """Unknowns of the decay rates: log-gaps log(α_i/α_{i+1}) > log(min_ratio), then α_N in the bounds."""
    lo, hi = alpha_bounds
    g = math.log(min_ratio)
    gaps = tuple(Bounded(f"log_gap_{i + 1}", g + 1.0, g, math.inf, "softplus") for i in range(n - 1))
    return (*gaps, Bounded(f"alpha_{n}", math.sqrt(lo * hi), lo, hi, "log_sigmoid"))


def _rates(theta):
    """α (decreasing) from (log-gaps, α_N)."""
    tail = jnp.cumsum(theta[..., :-1][..., ::-1], axis=-1)[..., ::-1]
    return theta[..., -1:] * jnp.exp(jnp.concatenate([tail, jnp.zeros_like(theta[..., -1:])], axis=-1))


def _rates_inverse(alpha):
    alpha = jnp.asarray(alpha)
    return jnp.concatenate([jnp.log(alpha[..., :-1] / alpha[..., 1:]), alpha[..., -1:]], axis=-1)


@functools.partial(jax.jit, static_argnames=("n", "alpha_bounds", "min_ratio", "max_iter", "tol"))
def _stage1_core(dt, rate, il, j0, j1, w, y, weight, starts, *, n, alpha_bounds, min_ratio, max_iter, tol):
    """Variable-projection Levenberg–Marquardt from every start; returns (a, α, Δσ model, iterations)."""
    bounds = _rate_bounds(n, alpha_bounds, min_ratio)
    op = _DeltaOperator(il, j0, j1, w)
    yw = y * weight
    y_scale = jnp.sqrt(jnp.mean(yw**2))

    def solve_a(u):
        alpha = _rates(physical(bounds, u))
        phi = op(_unit_response(alpha, dt, rate)) * weight[:, None]  # (M, N), weighted rows
        norm = jnp.sqrt(jnp.sum(phi**2, axis=0)) + 1e-300
        ps = phi / norm
        gram = ps.T @ ps
        c = jnp.linalg.solve(gram + 1e-12 * jnp.eye(n), ps.T @ yw)
        return alpha, c / norm, phi

    def resid_aux(u):
        alpha, a, phi = solve_a(u)
        r = (phi @ a - yw) / y_scale
        return r, (r, alpha, a)

    def lm(u0):
        # Each iteration evaluates residual and Jacobian once, at the trial point, and accepts or
        # rejects it; the first trial is the start itself (accepted against f = inf).
        def step(s: IterationState):
            u, f, jac, r, alpha, a, lam, u_try = s.x
            it = s.i
            jac_t, (r_t, alpha_t, a_t) = jax.jacfwd(resid_aux, has_aux=True)(u_try)
            f_t = 0.5 * r_t @ r_t
            ok = jnp.isfinite(f_t) & (f_t < f)
            small = ok & jnp.isfinite(f) & (f - f_t <= tol * f)
            lam = jnp.where(it == 0, lam, jnp.where(ok, lam / 3.0, lam * 4.0))
            u, f, jac, r, alpha, a = (
                jnp.where(ok, new, old)
                for new, old in zip(
                    (u_try, f_t, jac_t, r_t, alpha_t, a_t), (u, f, jac, r, alpha, a), strict=True
                )
            )
            h = jac.T @ jac
            g = jac.T @ r
            damp = lam * (jnp.diag(h) + 1e-9 * jnp.trace(h) / n + 1e-30)
            u_try = u - jnp.linalg.solve(h + jnp.diag(damp), g)
            done = small | (lam > 1e12) | (jnp.max(jnp.abs(g)) <= 1e-14 * (1.0 + f))
            return (u, f, jac, r, alpha, a, lam, u_try), done, True, s.info

        m = yw.shape[0]
        init = (
            u0,
            jnp.asarray(jnp.inf),
            jnp.zeros((m, n)),
            jnp.zeros(m),
            jnp.zeros(n),
            jnp.zeros(n),
            jnp.asarray(1e-3),
            u0,
        )
        c = iterate(step, init, (), max_iter + 1)
        _, f, _, r, alpha, a, _, _ = c.x
        return f, r, alpha, a, c.i - 1

    f, r, alpha, a, it = jax.vmap(lm)(unconstrained(bounds, _rates_inverse(starts)))
    best = jnp.argmin(jnp.where(jnp.isfinite(f), f, jnp.inf))
    return a[best], alpha[best], (r[best] * y_scale + yw) / weight, it[best]


# --- stage 2: elastic polynomial ------------------------------------------------------------------
def _vandermonde(eps, n_poly, scale):
    x = np.asarray(eps, float)[:, None] / scale
    return x ** np.arange(1, n_poly + 1)


def _stage2(strain, stress, viscous, n_poly, stress_floor):
    e, s = np.asarray(strain, float), np.asarray(stress, float)
    use = (e > 0) & (s > stress_floor)
    if use.sum() < n_poly + 1:
        raise ValueError(
            f"stage 2: only {int(use.sum())} samples in contact, need more than n_poly = {n_poly}"
        )
    scale = float(e[use].max())
    v = _vandermonde(e[use], n_poly, scale)
    target = s[use] - np.asarray(viscous)[use]
    c, *_ = np.linalg.lstsq(v, target, rcond=None)
    k = c / scale ** np.arange(1, n_poly + 1)
    return k, _rms(v @ c - target)


def _record(time, strain, stress) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The record as float arrays, checked: 1-D, equal lengths, time strictly increasing."""
    t, e, s = (np.asarray(x, float) for x in (time, strain, stress))
    if not (t.shape == e.shape == s.shape and t.ndim == 1):
        raise ValueError(
            f"time, strain and stress must be 1-D of equal length, got {t.shape}, {e.shape}, {s.shape}"
        )
    if np.any(np.diff(t) <= 0):
        raise ValueError("time must be strictly increasing")
    return t, e, s


def _stage1_weights(op: _DeltaOperator, s: np.ndarray, weights: str, noise_floor: float) -> np.ndarray:
    """Weights of the Δσ points (module docstring, *Weights*)."""
    if weights == "uniform":
        return np.ones(op.il.shape, dtype=float)
    if weights == "relative":
        sl, su = s[op.il], op.w * s[op.j0] + (1 - op.w) * s[op.j1]
        return 1.0 / np.sqrt(sl**2 + su**2 + (noise_floor * np.abs(s).max()) ** 2)
    raise ValueError(f"weights = {weights!r}; choose 'relative' or 'uniform'")


def two_stage_fit(
    time: Float[ArrayLike, " T"],
    strain: Float[ArrayLike, " T"],
    stress: Float[ArrayLike, " T"],
    n_prony: int = 2,
    n_poly: int = 9,
    strain_max: float = DEFAULT_STRAIN_MAX,
    alpha_init: ArrayLike | None = None,
    cycles: str = "all",
    weights: str = "relative",
    noise_floor: float = 0.02,
    stress_floor: float = 0.0,
    alpha_bounds: tuple[float, float] = (1e-4, 1e3),
    min_ratio: float = 2.0,
    max_iter: int = 200,
    tol: float = 1e-12,
    rel_tol: float = 0.01,
) -> FoamFit:
    """Two-stage identification (module docstring) of a foam law from a cyclic record.

    Args:
        time: sample times (s), strictly increasing; the foam is at rest at ``time[0]``.
        strain: compressive strain (1) at the samples.
        stress: measured stress (Pa) at the samples.
        n_prony: number of Prony terms N.
        n_poly: degree M of the elastic polynomial (no constant term).
        strain_max: valid range ε_max written into the result (not used by the fit).
        alpha_init: α start values (1/s), shape (N,) or (starts, N); default: every descending
            N-combination of 7 log-spaced rates 0.01 … 10 1/s.
        cycles: ``"all"`` (every full cycle enters stage 1) or ``"last"``.
        weights: stage-1 weighting, ``"relative"`` (noise ∝ stress) or ``"uniform"``.
        noise_floor: floor of the relative weights, as a fraction of max σ.
        stress_floor: samples with σ ≤ this (Pa) count as out of contact / clipped.
        alpha_bounds: (lower, upper) of the slowest rate α_N (1/s).
        min_ratio: smallest allowed ratio α_i/α_{i+1} of successive rates (≥ 1).
        max_iter: Levenberg–Marquardt iteration limit.
        tol: relative cost-decrease tolerance of Levenberg–Marquardt.
        rel_tol: turning-point hysteresis as a fraction of the strain range.

    Returns:
        A ``FoamFit``; the Prony terms are ordered by decreasing α.
    """
    t, e, s = _record(time, strain, stress)
    found = find_cycles(e, rel_tol)
    if not found:
        raise ValueError("the strain never reverses: no unloading branch to subtract from the loading branch")
    if cycles not in ("all", "last"):
        raise ValueError(f"cycles = {cycles!r}; choose 'all' or 'last'")
    used = found if cycles == "all" else found[-1:]
    op = _delta_operator(e, s, used, stress_floor)
    if op.il.size < 2 * n_prony + 2:
        raise ValueError(f"stage 1: only {op.il.size} points where both branches are in contact")
    y = op(s)
    dt, rate = _increments(t, e)
    if min_ratio < 1:
        raise ValueError(f"min_ratio = {min_ratio} must be >= 1")
    starts = _alpha_starts(n_prony, alpha_init, min_ratio)
    if starts.shape[0] == 0:
        raise ValueError(f"n_prony = {n_prony}: no start rates on the default grid; give alpha_init")
    weight = _stage1_weights(op, s, weights, noise_floor)
    a, alpha, dmodel, it = _stage1_core(
        dt,
        rate,
        *(jnp.asarray(x) for x in (op.il, op.j0, op.j1, op.w, y, weight, starts)),
        n=n_prony,
        alpha_bounds=tuple(map(float, alpha_bounds)),
        min_ratio=float(min_ratio),
        max_iter=int(max_iter),
        tol=float(tol),
    )
    a, alpha, dmodel, it = np.asarray(a), np.asarray(alpha), np.asarray(dmodel), int(it)
    order = np.argsort(-alpha)
    a, alpha = a[order], alpha[order]
    prony = FoamParams(np.zeros(1), a, alpha, strain_max)
    viscous = np.asarray(jnp.sum(prony_states(prony, t, e), axis=-1))
    k, rms2 = _stage2(e, s, viscous, n_poly, stress_floor)
    foam = FoamParams(k, a, alpha, strain_max)
    return FoamFit(
        foam=foam,
        rms=_rms(np.asarray(stress_prediction(foam, t, e)) - s),
        rms_stage1=_rms(dmodel - y),
        rms_stage2=rms2,
        delta_strain=e[op.il],
        delta_data=np.asarray(y),
        delta_model=dmodel,
        iterations=it,
        n_starts=starts.shape[0],
        cycles_used=len(used),
        delta_operator=op,
    )
