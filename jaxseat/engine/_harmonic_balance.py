"""Periodic steady states by harmonic balance with alternating frequency–time evaluation.

Unknowns: the real Fourier coefficients of the model's whole first-order state y (coordinates,
velocities, Prony states), Y = (Y₀, a₁..a_H, b₁..b_H) with y(τ) = Y₀ + Σ_k a_k cos kτ + b_k sin kτ
in phase time τ = ω t. Keeping every state as an unknown makes the balance exact wherever the
model's ODE is: the Prony relaxation through foam lift-off is part of the vector field, and the
seat's Baumgarte-stabilized foot constraint φ̈ + 2aφ̇ + b²φ = 0 has φ ≡ 0 as its only periodic
solution, so a balanced orbit lies on the constraint manifold (to the truncation error).

Residual (alternating frequency–time): synthesize y at N equally spaced phases τ_j = 2πj/N,
evaluate the model's own vector field there and project back,
R(Y) = D̃ Y − P·f(τ_j/ω, E Y)/ω, with E (N × 2H+1) the synthesis matrix, P = E⁺ its projection
(the real DFT, exact for N > 2H) and D̃ the phase-time derivative (cos k ↦ −k sin k). Its Jacobian
is assembled from per-sample state Jacobians A_j = ∂f/∂y (``jax.jacfwd`` vmapped over the N
samples): ∂R/∂Y = D̃ ⊗ I − Σ_j P_{·j} E_{j·} ⊗ A_j/ω. Newton solves it in state-scaled variables
(each state divided by its size on the current orbit, so metres and pascals mix sensibly), with a
backtracking line search on the scaled residual. It starts from the static equilibrium, so the first
Newton step is the linear response about it: for the foam block, whose A does not depend on time at
fixed state, exactly the closed form (ikω − A) Y_k = F_k. A row of ∂R/∂Y that is identically zero
(the mean of a state that nothing drives, e.g. the inert Prony states of the elastic block) is
pinned: that unknown keeps its start value.

Per orbit: ``hb_residual`` = max over states of |R_state| / (|Y_state − Y_eq,state| + atol), the
harmonics of the model outputs from the N samples, the Floquet multipliers from one monodromy
integration at the orbit's phase-0 state (reusing shooting's), whose end state also gives the
a-posteriori ``period_defect``, or from Hill's method (eigenvalues of the balance's Jacobian).

Derivatives: Newton runs on stop-gradient copies; at the converged Y* one more step with the
Jacobian frozen, Y = Y* − J⁻¹ R(Y*; p), in which only R carries parameter tangents, gives
dY/dp = −J⁻¹ ∂R/∂p (implicit function theorem) in forward and reverse mode.
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float, Int

from ._hb_form import balance_problem, physical_state
from ._hb_linalg import Basis, Factorization, basis, coupling, dense_jacobian, factor, hill_multipliers, solve
from ._iterate import IterationState, iterate, zeros_like_output
from ._model import Harmonic, SteadyStateModel, field, field_jacobian
from ._model import outputs as model_outputs
from ._results import Status
from ._shooting import monodromy
from ._solution import Solution, failed_as_nan
from ._steady_state import (
    SteadyStateSettings,
    harmonic_coefficients,
    integrate,
)

FLOQUET_METHODS = ("monodromy", "hill", "none")


def check_harmonics(settings: SteadyStateSettings, hb) -> None:
    """Raise ValueError if the balance keeps fewer harmonics than the outputs ask for."""
    if hb.harmonics < settings.harmonics:
        raise ValueError(
            f"harmonic_balance.harmonics = {hb.harmonics} is below the {settings.harmonics} output "
            "harmonics (sweep.harmonics); raise harmonic_balance.harmonics"
        )


def masked_orbit(orbit: Solution) -> Solution:
    """A ``harmonic_balance`` orbit as the solver returns it: NaN where the status is not OK."""
    return failed_as_nan(orbit, orbit.status == Status.OK)


def equilibrium_coeffs(y_eq: Float[Array, " n"], harmonics: int) -> Float[Array, "M n"]:
    """The constant orbit at y_eq (the start of an independent solve)."""
    return jnp.zeros((2 * harmonics + 1, y_eq.shape[0]), y_eq.dtype).at[0].set(y_eq)


def residual(model: SteadyStateModel, drive: Harmonic, aux, y_coeffs, b: Basis):
    """Phase-time balance residual R = D Y − P f(τ/ω, E Y)/ω, same units as Y, shape (M, n)."""
    omega = drive.omega
    ys = b.E @ y_coeffs
    fs = jax.vmap(lambda t, y: field(model, t, y, drive, aux))(b.tau / omega, ys)
    return b.D @ y_coeffs - b.P @ fs / omega


def residual_coupling(model: SteadyStateModel, drive: Harmonic, aux, y_coeffs, b: Basis):
    """(R, C): the residual and the coupling C[k, l] = Σ_j P[k, j] E[j, l] ∂f/∂y(τ_j) of its
    Jacobian J = D ⊗ I − C/ω (one forward-mode Jacobian per sample, vmapped: ``field_jacobian``)."""
    omega = drive.omega
    ys = b.E @ y_coeffs
    fs, jac_s = jax.vmap(lambda t, y: field_jacobian(model, t, y, drive, aux))(b.tau / omega, ys)
    return b.D @ y_coeffs - b.P @ fs / omega, coupling(jac_s, b)


def state_scale(y_coeffs, y_eq, atol) -> Float[Array, " n"]:
    """Size of each state on the orbit: |Y_state − Y_eq,state| (2-norm over coefficients) + atol."""
    dev = y_coeffs.at[0].add(-y_eq)
    return jnp.linalg.norm(dev, axis=0) + atol


def relative_residual(r, sig) -> Array:
    """max over states of |R_state| / size of the state (the ``hb_residual``)."""
    return jnp.max(jnp.linalg.norm(r, axis=0) / sig)


def converged_test(r, step, y, y_eq, tol, atol) -> Array:
    """Per state |R| ≤ tol·|Y − Y_eq| + atol, or the Newton correction |Δ| below the same bound:
    mixed relative/absolute like the integrator's test (state units); the correction test covers
    the residual's roundoff floor (e.g. the foam polynomial's cancellation) at tiny amplitudes."""
    bound = tol * (state_scale(y, y_eq, 0.0)) + atol
    return (jnp.max(jnp.linalg.norm(r, axis=0) / bound) <= 1.0) | (
        jnp.max(jnp.linalg.norm(step, axis=0) / bound) <= 1.0
    )


def structure_of(model: SteadyStateModel, n: int) -> tuple[int, int]:
    """The model's ``state_structure``, checked."""
    nq, ns = model.state_structure() if hasattr(model, "state_structure") else (0, 0)
    if nq and 2 * nq + ns != n:
        raise ValueError(
            f"{type(model).__name__}.state_structure() = {(nq, ns)} does not add up to its {n} states"
        )
    return nq, ns


def newton_tol(hb, dtype) -> float:
    """Newton's relative tolerance: ``hb.tol``, raised to 100·ε of the float type if below."""
    return max(hb.tol, 100 * float(jnp.finfo(dtype).eps))


class BalanceStep(eqx.Module):
    """What one Newton iteration on the balance leaves (``IterationState.info``).

    Attributes:
        fac: the factorized Jacobian at the iterate (``factor``; its ``sign`` is sign det J).
        sig: the state sizes of the residual measure there (``state_scale``).
        r: the relative residual there (``relative_residual``: the ``hb_residual``).
    """

    fac: Factorization
    sig: Float[Array, " n"]
    r: Float[Array, ""]


def newton_step(model, drive, aux, y, y_eq, b: Basis, hb, atol, structure):
    """One damped Newton iteration on the balance at ``y`` (M, n), no parameter tangents, in the
    step form of ``iterate``: (the next iterate (``y`` itself where it already passes the
    convergence test), that test, finiteness, the ``BalanceStep`` at ``y``)."""
    tol = newton_tol(hb, y.dtype)
    omega = drive.omega
    r, cpl = residual_coupling(model, drive, aux, y, b)
    sig = state_scale(y, y_eq, atol)
    res = relative_residual(r, sig)
    fac = factor(cpl, b, omega, structure, sig)
    step = solve(fac, r, b, structure)
    done = converged_test(r, step, y, y_eq, tol, atol)

    def trial(lam):  # each iterate measured against its own size: a scale-free merit
        y_t = y + lam * step
        return relative_residual(residual(model, drive, aux, y_t, b), state_scale(y_t, y_eq, atol))

    def ls_cond(s):  # k = −1: the full step is still to be tried
        return (s[0] < 0) | ((s[0] < hb.line_search) & ~(s[2] <= (1.0 - 1e-4 * s[1]) * res))

    def ls_body(s):  # (k, lam, r): one trace of the residual for the full and the halved steps
        lam = 0.5 * s[1]
        return s[0] + 1, lam, trial(lam)

    dt = y.dtype
    ls0 = (jnp.asarray(-1), jnp.asarray(2.0, dt), jnp.asarray(jnp.inf, dt))
    lam = jax.lax.while_loop(ls_cond, ls_body, ls0)[1]
    y_new = jnp.where(done, y, y + lam * step)
    finite = jnp.all(jnp.isfinite(y_new)) & jnp.isfinite(res)
    return y_new, done, finite, BalanceStep(fac, sig, res)


def balance_newton(
    model, drive, aux, y_start, y_eq, b: Basis, hb, atol, structure, iterations=None
) -> IterationState:
    """Damped Newton on the balance from ``y_start`` (M, n); no parameter tangents (pass
    stop-gradient copies), at most ``iterations`` iterations (may be traced; default
    ``hb.max_iterations``), counting the steps taken. ``info`` is the ``BalanceStep`` of the
    final iterate, ``ok`` its finiteness."""
    m, n = y_start.shape
    dt = y_start.dtype
    limit = hb.max_iterations if iterations is None else iterations

    def step(s: IterationState):
        return newton_step(model, drive, aux, s.x, y_eq, b, hb, atol, structure)

    cpl0 = jnp.zeros((m, m, n, n), dt)
    fac0 = zeros_like_output(lambda: factor(cpl0, b, drive.omega, structure, jnp.ones(n, dt)))
    info0 = BalanceStep(fac0, jnp.ones(n, dt), jnp.asarray(jnp.inf, dt))
    ok0 = jnp.all(jnp.isfinite(y_start))
    return iterate(step, y_start, info0, limit, ok0=ok0, count_converged=False)


def orbit_diagnostics(model: SteadyStateModel, aux, ys):
    """The model's diagnostics (``model.diagnostics``) over sampled states ys (N, n) of an orbit."""
    return model.diagnostics(ys, aux)


def _floquet(model, drive, aux, y_coeffs, y0, settings: SteadyStateSettings, hb, b: Basis, ok=True):
    """(multipliers, Φ_T(y₀) or None, steps) of the orbit (stop-gradient inputs). Lanes with
    ``ok`` False (an unconverged Newton) integrate for zero time: from a wild iterate the period
    could run to max_steps and hold up a whole vmapped batch; steps are capped by
    ``hb.verify_max_steps``."""
    n = y0.shape[0]
    settings = dataclasses.replace(settings, max_steps=min(settings.max_steps, hb.verify_max_steps))
    nan_mult = jnp.full((n,), jnp.nan + 0j, jnp.result_type(y0.dtype, jnp.complex64))
    steps = jnp.asarray(0, jnp.int32)
    y_end = None
    finite = jnp.all(jnp.isfinite(y0)) & ok
    t1 = jnp.where(finite, 1.0 / drive.freq_hz, 0.0)
    y0 = jnp.where(finite, y0, 0.0)
    if hb.floquet == "monodromy":
        mono, y_end, status, steps = monodromy(model, drive, y0, settings, aux, t1)
        good = finite & (status == Status.OK) & jnp.all(jnp.isfinite(mono))
        mult = jnp.where(good, jnp.linalg.eigvals(jnp.where(good, mono, 0.0)), nan_mult)
        y_end = jnp.where(good, y_end, jnp.nan)
    elif hb.floquet == "hill":
        _, cpl = residual_coupling(model, drive, aux, y_coeffs, b)
        jac = dense_jacobian(cpl, b, drive.omega)
        mult = hill_multipliers(jnp.where(jnp.all(jnp.isfinite(jac)), jac, 0.0), n)
        mult = jnp.where(finite, mult, nan_mult)
    else:
        mult = nan_mult
    if hb.verify and y_end is None:
        _, y_end, status, steps = integrate(model, drive, y0, t1, settings, aux)
        y_end = jnp.where(finite & (status == Status.OK), y_end, jnp.nan)
    return mult, y_end, steps.astype(jnp.int32)


class _Attempts(eqx.Module):
    """Loop state of the retry schedule: the last attempt's Newton, whether it is accepted, the
    attempts and the Newton iterations of all, and the first converged full-level orbit."""

    last: IterationState
    good: Array
    tries: Array
    i: Array
    best: IterationState


def _schedule(hb, has_start: bool):
    """Attempts (accel factor, freq factor, start: 0 given / 1 equilibrium / 2 last, final): from
    ``start``; then (sweeps) from the equilibrium; then two homotopies from the equilibrium over
    ``hb.homotopy`` levels each, every level started from the last: in the amplitude (accel·j/L)
    and in the frequency (f/2 → f, which follows the resonant branch of a hardening system where
    the amplitude homotopy meets a fold). Only a full-level attempt can end the loop."""
    sched = [(1.0, 1.0, 0, True)]
    if has_start and hb.retry:
        sched.append((1.0, 1.0, 1, True))
    lv = hb.homotopy
    for j in range(lv):
        sched.append(((j + 1) / lv, 1.0, 1 if j == 0 else 2, j + 1 == lv))
    for j in range(lv):
        sched.append((1.0, 0.5 + 0.5 * (j + 1) / lv, 1 if j == 0 else 2, j + 1 == lv))
    return sched


def balance_solve(
    model: SteadyStateModel,
    drive: Harmonic,
    settings: SteadyStateSettings,
    hb,
    *,
    aux=None,
    start: Float[Array, "M n"] | None = None,
    iterations: Int[ArrayLike, ""] | None = None,
    attempts: Int[ArrayLike, ""] | None = None,
) -> Solution:
    """``harmonic_balance`` with its settings given: ``hb`` a ``HarmonicBalance`` solver (read
    by attribute; this module does not import the solver class, which imports it)."""
    check_harmonics(settings, hb)
    for name, v in (("iterations", iterations), ("attempts", attempts)):
        if isinstance(v, int) and v < 1:
            raise ValueError(f"harmonic_balance: {name} = {v} must be >= 1 (or None: from hb)")
    model, aux = balance_problem(model, aux)
    y_eq = model.initial_state(aux)
    dt = y_eq.dtype
    b = basis(hb.harmonics, hb.samples, dt)
    n = y_eq.shape[0]
    structure = structure_of(model, n)
    model_c, drive_c, aux_c, y_eq_c = jax.lax.stop_gradient((model, drive, aux, y_eq))
    y_const = equilibrium_coeffs(y_eq_c, hb.harmonics)
    start_c = y_const if start is None else jax.lax.stop_gradient(start).astype(dt)
    sched = _schedule(hb, start is not None)
    levels = jnp.asarray([x[:2] for x in sched], dt)
    origin = jnp.asarray([x[2] for x in sched])
    counts = jnp.asarray([x[3] for x in sched])
    n_try = len(sched) if attempts is None else jnp.clip(attempts, 1, len(sched))

    def attempt(y_start, level):
        # Newton only: the one integration (Floquet, verification) follows at the accepted orbit.
        drive_l = Harmonic(drive_c.freq_hz * level[1], drive_c.accel * level[0], drive_c.phase)
        atol = settings.atol
        return balance_newton(model_c, drive_l, aux_c, y_start, y_eq_c, b, hb, atol, structure, iterations)

    def again(c: _Attempts) -> _Attempts:
        k = c.tries
        y_s = jnp.where(origin[k] == 0, start_c, jnp.where(origin[k] == 1, y_const, c.last.x))
        y_s = jnp.where(jnp.all(jnp.isfinite(y_s)), y_s, y_const)
        r = attempt(y_s, levels[k])
        good = r.done & r.ok & (r.info.fac.sign > 0) & counts[k]
        # The first converged full-level orbit (maybe a saddle) is kept if nothing better follows.
        keep = c.best.done | ~(counts[k] & r.done & r.ok)
        best = jax.tree.map(lambda old, new: jnp.where(keep, old, new), c.best, r)
        return _Attempts(last=r, good=good, tries=k + 1, i=c.i + r.i, best=best)

    zero = zeros_like_output(attempt, start_c, levels[0])
    init = _Attempts(last=zero, good=jnp.asarray(False), tries=jnp.asarray(0), i=zero.i, best=zero)
    res = jax.lax.while_loop(lambda c: (c.tries == 0) | (~c.good & (c.tries < n_try)), again, init)
    use_best = ~res.good & res.best.done
    fin = jax.tree.map(lambda a, b_: jnp.where(use_best, a, b_), res.best, res.last)
    y_star, sig = fin.x, fin.info.sig
    # Implicit-function step: the live residual through the frozen factorized Jacobian.
    r_live = residual(model, drive, aux, y_star, b)
    y_coeffs = y_star + solve(fin.info.fac, r_live, b, structure)
    ys = b.E @ y_coeffs
    ts = b.tau / drive.omega
    outs = jax.vmap(lambda t, yy: model_outputs(model, t, yy, drive, aux))(ts, ys)
    coeffs = harmonic_coefficients(outs, hb.samples, settings.harmonics)
    ys_c = jax.lax.stop_gradient(ys)
    diag = orbit_diagnostics(model_c, aux_c, ys_c)
    finite = fin.ok & jnp.all(jnp.isfinite(ys))
    converged = fin.done & finite
    y0_c = b.E[0] @ y_star
    mult, y_end, steps = _floquet(model_c, drive_c, aux_c, y_star, y0_c, settings, hb, b, converged)
    if y_end is not None:
        span = jnp.max(ys_c, axis=0) - jnp.min(ys_c, axis=0) + settings.atol
        defect = jnp.max(jnp.abs(y_end - y0_c) / span)
        verified = defect <= hb.defect_tol  # False also where the verification period failed
    else:
        defect, verified = jnp.asarray(jnp.nan, dt), jnp.asarray(True)
    top = jnp.max(jnp.hypot(y_star[hb.harmonics], y_star[2 * hb.harmonics]) / sig)
    status = jnp.where(verified, Status.OK, Status.HB_UNVERIFIED)
    status = jnp.where(~finite, Status.NONFINITE, jnp.where(~fin.done, Status.HB_NOT_CONVERGED, status))
    fmax = jnp.max(jnp.abs(mult))
    return Solution(
        coeffs=coeffs,
        y0=physical_state(model, ys[0], aux),
        status=status.astype(jnp.int32),
        converged=converged,
        iterations=res.i,
        steps=steps,
        diagnostics=diag,
        stats=dict(
            state_coeffs=y_coeffs,
            hb_residual=fin.info.r,
            top_harmonic=top,
            harmonics_used=jnp.asarray(hb.harmonics, jnp.int32),
            period_defect=defect,
            multipliers=mult,
            floquet_max=fmax,
            stable=fmax <= 1.0 + 1e-9,
        ),
    )
