"""Pseudo-arclength continuation of harmonic-balance orbits in the excitation frequency.

The march of ``_arclength`` (the one shooting's continuation uses, and the same ``Branch``
result, so ``branch_events`` finds folds and period doublings unchanged) with the balance's
corrector: unknowns u = (Y, f), the state's
Fourier coefficients and the frequency (Hz), residual R(Y; f) = 0 of
``jaxseat.engine._harmonic_balance``. No time integration along the branch.

Each Newton step of the corrector solves the bordered system [J R_f; wᵀ] by the bordering lemma
with the balance's own factorization of J (dense or by block elimination): J z₁ = −R,
J z₂ = −R_f, Δf = −(arc + ⟨w, z₁⟩)/(⟨w, z₂⟩ + w_f), ΔY = z₁ + Δf z₂; R_f = ∂R/∂f comes from one
forward-mode pass. The tangent is (z₂, 1), normalized in the scaled metric (each state's
coefficients divided by √n times its size on the branch so far, the frequency by the frequency
range) and oriented like the previous one; its frequency component df/ds is the fold test. At a
fold J itself is singular; steps straddle it (the test changes sign between two points) and the
Hermite interpolation of ``branch_events`` locates it.

Stability of every point afterwards: Floquet multipliers by ``hb.floquet`` (one monodromy per
point, or Hill's method), the period-doubling test sign det(M + I) = sign Π(μ_i + 1).
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array

from ._arclength import Corrector, March, march
from ._continuation import Branch, ContinuationSettings, assemble_branch
from ._harmonic_balance import (
    _floquet,
    balance_solve,
    converged_test,
    newton_tol,
    orbit_diagnostics,
    residual,
    residual_coupling,
    state_scale,
    structure_of,
)
from ._hb_form import balance_problem, physical_state
from ._hb_linalg import Basis, basis, factor, solve
from ._iterate import IterationState, iterate, zeros_like_output
from ._model import Harmonic, SteadyStateModel
from ._model import outputs as model_outputs
from ._results import Status
from ._steady_state import SteadyStateSettings, harmonic_coefficients


class BalanceCorrector(Corrector):
    """The harmonic-balance corrector: unknowns u = (Y, f), the balance's residual R(Y; f), each
    Newton step by the bordering lemma with the balance's factorization of J."""

    model: SteadyStateModel
    accel: Array
    aux: object
    b: Basis
    structure: tuple[int, int] = eqx.field(static=True)
    y_eq: Array
    atol: float = eqx.field(static=True)
    tol: float = eqx.field(static=True)
    iterations: int = eqx.field(static=True)
    sigma_f: float = eqx.field(static=True)

    def linearize(self, y, f):
        """(R, factorization of J, R_f) at (Y, f)."""
        drive = Harmonic(f, self.accel)
        r, cpl = residual_coupling(self.model, drive, self.aux, y, self.b)
        fac = factor(cpl, self.b, drive.omega, self.structure, state_scale(y, self.y_eq, self.atol))
        _, r_f = jax.jvp(
            lambda ff: residual(self.model, Harmonic(ff, self.accel), self.aux, y, self.b),
            (f,),
            (jnp.ones((), y.dtype),),
        )
        return r, fac, r_f

    def dot(self, ty, tf, uy, uf, sig):
        dy = jnp.broadcast_to(sig * jnp.sqrt(sig.shape[0]), (self.b.E.shape[1], sig.shape[0]))
        return jnp.sum(ty * uy / dy**2) + tf * uf / self.sigma_f**2

    def inner(self, a, b, sig):
        return self.dot(*a, *b, sig)

    def freq(self, u):
        return u[1]

    def rescale(self, sig, u):
        return jnp.maximum(sig, state_scale(u[0], self.y_eq, self.atol))

    def tangent(self, lin, t_prev, sig):
        fac, r_f = lin
        z2 = solve(fac, r_f, self.b, self.structure)
        ty, tf = z2, jnp.ones((), z2.dtype)
        norm = jnp.sqrt(self.dot(ty, tf, ty, tf, sig))
        sgn = jnp.sign(self.dot(ty, tf, *t_prev, sig))
        sgn = jnp.where(sgn == 0, 1.0, sgn)
        return ty * sgn / norm, tf * sgn / norm

    def correct(self, u_pred, t, sig):
        y_p, f_p = u_pred
        b, structure = self.b, self.structure

        def step(s: IterationState):
            y, f = s.x
            r, fac, r_f = self.linearize(y, f)
            arc = self.dot(*t, y - y_p, f - f_p, sig)
            z1, z2 = solve(fac, r, b, structure), solve(fac, r_f, b, structure)
            wy_z1, wy_z2 = self.dot(t[0], 0.0, z1, 0.0, sig), self.dot(t[0], 0.0, z2, 0.0, sig)
            d_f = -(arc + wy_z1) / (wy_z2 + self.dot(0.0, t[1], 0.0, 1.0, sig))
            d_y = z1 + d_f * z2
            conv = converged_test(r, d_y, y, self.y_eq, self.tol, self.atol)
            done = conv & (jnp.abs(arc) <= 1e-6)
            x = (jnp.where(done, y, y + d_y), jnp.where(done, f, f + d_f))
            return x, done, True, (fac, r_f)

        lin0 = zeros_like_output(self.linearize, y_p, f_p)[1:]
        c = iterate(step, u_pred, lin0, self.iterations)
        y, f = c.x
        return c.x, c.info, c.i, c.done & jnp.all(jnp.isfinite(y)) & jnp.isfinite(f)


def hb_continuation(
    model: SteadyStateModel,
    accel,
    f_start: float,
    f_end: float,
    settings: SteadyStateSettings,
    cont: ContinuationSettings,
    hb,
) -> Branch:
    """``continuation`` by harmonic balance (what ``HarmonicBalance().branch`` runs): the branch
    of harmonic-balance orbits from ``f_start`` toward ``f_end`` (Hz) at peak base acceleration
    ``accel`` (m/s²).

    The first orbit is ``harmonic_balance`` at ``f_start`` from the equilibrium; corrector
    convergence is hb_residual ≤ ``hb.tol`` (the ``cont.newton_tol`` of shooting does not apply).
    ``Branch.points.y0`` holds each orbit's phase-0 state; ``Branch.points.iterations`` the
    corrector iterations.
    """
    model, aux = balance_problem(model)
    y_eq = model.initial_state(aux)
    n, dt = y_eq.shape[0], y_eq.dtype
    m = 2 * hb.harmonics + 1
    b = basis(hb.harmonics, hb.samples, dt)
    sense = 1.0 if f_end >= f_start else -1.0
    accel = jnp.asarray(accel, dt)
    corrector = BalanceCorrector(
        model,
        accel,
        aux,
        b,
        structure_of(model, n),
        y_eq,
        settings.atol,
        newton_tol(hb, dt),
        cont.newton_iterations,
        abs(f_end - f_start),
    )

    first = balance_solve(model, Harmonic(jnp.asarray(f_start, dt), accel), settings, hb, aux=aux)
    y_first = first.stats["state_coeffs"]
    f0 = jnp.asarray(f_start, dt)
    sig0 = state_scale(y_first, y_eq, settings.atol)
    _, fac0, rf0 = corrector.linearize(y_first, f0)
    e_f = (jnp.zeros((m, n), dt), jnp.asarray(sense, dt))
    t0 = corrector.tangent((fac0, rf0), e_f, sig0)
    ok0 = (first.status == Status.OK) & first.converged
    status = jnp.where(ok0, Status.OK, jnp.maximum(first.status, 1))
    u0, lin0 = (y_first, f0), (fac0, rf0)
    c = march(corrector, cont, u0, t0, sig0, lin0, first.iterations, ok0, status, f_start, f_end)
    return _branch(model, accel, aux, c, b, settings, hb, y_first, f0)


def _branch(model, accel, aux, c: March, b, settings, hb, y_first, f0) -> Branch:
    """Outputs, strain flags and Floquet multipliers of every point; buffers masked to validity."""
    ys_buf, fs_buf = c.points.u
    model_c, aux_c = jax.lax.stop_gradient((model, aux))

    def point(y, f):
        ok = jnp.all(jnp.isfinite(y)) & jnp.isfinite(f)
        y, f = jnp.where(ok, y, y_first), jnp.where(ok, f, f0)
        drive = Harmonic(f, accel)
        ys = b.E @ y
        outs = jax.vmap(lambda t, yy: model_outputs(model, t, yy, drive, aux))(b.tau / drive.omega, ys)
        coeffs = harmonic_coefficients(outs, hb.samples, settings.harmonics)
        diag = orbit_diagnostics(model_c, aux_c, ys)
        mult, _, _ = _floquet(
            model_c, drive, aux_c, y, ys[0], settings, dataclasses.replace(hb, verify=False), b
        )
        return coeffs, diag, mult, physical_state(model_c, ys[0], aux_c)

    coeffs, diag, mult, y0s = jax.vmap(point)(ys_buf, fs_buf)
    pd = jnp.sign(jnp.real(jnp.prod(mult + 1.0, axis=1)))
    return assemble_branch(c, fs_buf, pd, y0s, coeffs, diag, mult)
