"""Pseudo-arclength continuation of harmonic-balance orbits in the excitation frequency.

The same predictor–corrector as ``jaxseat.engine._continuation`` (and the same
``Branch`` result, so ``branch_events`` finds folds and
period doublings unchanged), but on the balance's residual: unknowns u = (Y, f), the state's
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

import jax
import jax.numpy as jnp

from ._continuation import Branch, ContinuationSettings, branch_points
from ._harmonic_balance import (
    BalanceSettings,
    _floquet,
    converged_test,
    harmonic_balance,
    orbit_diagnostics,
    residual,
    residual_coupling,
    state_scale,
    structure_of,
)
from ._hb_form import balance_problem, physical_state
from ._hb_linalg import basis, factor, solve
from ._model import Harmonic, SteadyStateModel
from ._model import outputs as model_outputs
from ._results import Status
from ._steady_state import SteadyStateSettings, harmonic_coefficients


def hb_continuation(
    model: SteadyStateModel,
    accel,
    f_start: float,
    f_end: float,
    settings: SteadyStateSettings | None = None,
    cont: ContinuationSettings | None = None,
    hb: BalanceSettings | None = None,
) -> Branch:
    """Trace the branch of harmonic-balance orbits from ``f_start`` toward ``f_end`` (Hz) at peak
    base acceleration ``accel`` (m/s²), through folds (pure JAX, vmappable).

    The first orbit is ``harmonic_balance`` at ``f_start`` from the equilibrium; corrector
    convergence is hb_residual ≤ ``hb.tol`` (the ``cont.newton_tol`` of shooting does not apply).
    ``Branch.points.y0`` holds each orbit's phase-0 state; ``Branch.points.iterations`` the
    corrector iterations.
    """
    settings = SteadyStateSettings() if settings is None else settings
    cont = ContinuationSettings() if cont is None else cont
    hb = BalanceSettings() if hb is None else hb
    model, aux = balance_problem(model)
    y_eq = model.initial_state(aux)
    n, dt = y_eq.shape[0], y_eq.dtype
    m = 2 * hb.harmonics + 1
    b = basis(hb.harmonics, hb.samples, dt)
    structure = structure_of(model, n)
    P = cont.max_points
    f_lo, f_hi = min(f_start, f_end), max(f_start, f_end)
    sigma_f = f_hi - f_lo
    sense = 1.0 if f_end >= f_start else -1.0
    accel = jnp.asarray(accel, dt)
    tol = max(hb.tol, 100 * float(jnp.finfo(dt).eps))

    first = harmonic_balance(model, Harmonic(jnp.asarray(f_start, dt), accel), settings, hb, aux=aux)
    y_first = first.stats["state_coeffs"]

    def linearize(y, f):
        """(R, factorization of J, R_f) at (Y, f)."""
        drive = Harmonic(f, accel)
        r, cpl = residual_coupling(model, drive, aux, y, b)
        fac = factor(cpl, b, drive.omega, structure, state_scale(y, y_eq, settings.atol))
        _, r_f = jax.jvp(
            lambda ff: residual(model, Harmonic(ff, accel), aux, y, b), (f,), (jnp.ones((), dt),)
        )
        return r, fac, r_f

    def metric(sig):
        return jnp.broadcast_to(sig * jnp.sqrt(n), (m, n)), sigma_f

    def dot(ty, tf, uy, uf, sig):
        dy, df = metric(sig)
        return jnp.sum(ty * uy / dy**2) + tf * uf / df**2

    def tangent(fac, r_f, t_prev, sig):
        z2 = solve(fac, r_f, b, structure)
        ty, tf = z2, jnp.ones((), dt)
        norm = jnp.sqrt(dot(ty, tf, ty, tf, sig))
        sgn = jnp.sign(dot(ty, tf, *t_prev, sig))
        sgn = jnp.where(sgn == 0, 1.0, sgn)
        return ty * sgn / norm, tf * sgn / norm

    def corrector(y_p, f_p, t_k, sig):
        def cond(c):
            return (c["i"] < cont.newton_iterations) & ~c["done"]

        def body(c):
            y, f = c["y"], c["f"]
            r, fac, r_f = linearize(y, f)
            arc = dot(*t_k, y - y_p, f - f_p, sig)
            z1, z2 = solve(fac, r, b, structure), solve(fac, r_f, b, structure)
            wy_z1, wy_z2 = dot(t_k[0], 0.0, z1, 0.0, sig), dot(t_k[0], 0.0, z2, 0.0, sig)
            d_f = -(arc + wy_z1) / (wy_z2 + dot(0.0, t_k[1], 0.0, 1.0, sig))
            d_y = z1 + d_f * z2
            conv = converged_test(r, d_y, y, y_eq, tol, settings.atol)
            done = conv & (jnp.abs(arc) <= 1e-6)
            return dict(
                i=c["i"] + 1,
                y=jnp.where(done, y, y + d_y),
                f=jnp.where(done, f, f + d_f),
                done=done,
                fac=fac,
                r_f=r_f,
            )

        fac0 = jax.eval_shape(linearize, y_p, f_p)
        zeros = jax.tree.map(lambda x: jnp.zeros(x.shape, x.dtype), fac0)
        init = dict(i=jnp.asarray(0), y=y_p, f=f_p, done=jnp.asarray(False), fac=zeros[1], r_f=zeros[2])
        c = jax.lax.while_loop(cond, body, init)
        ok = c["done"] & jnp.all(jnp.isfinite(c["y"])) & jnp.isfinite(c["f"])
        return c["y"], c["f"], c["fac"], c["r_f"], c["i"], ok

    f0 = jnp.asarray(f_start, dt)
    sig0 = state_scale(y_first, y_eq, settings.atol)
    _, fac0, rf0 = linearize(y_first, f0)
    e_f = (jnp.zeros((m, n), dt), jnp.asarray(sense, dt))
    t0 = tangent(fac0, rf0, e_f, sig0)
    ok0 = (first.status == Status.OK) & first.converged
    nan = jnp.asarray(jnp.nan, dt)
    bufs = dict(
        y=jnp.full((P, m, n), nan).at[0].set(y_first),
        f=jnp.full((P,), nan).at[0].set(f0),
        s=jnp.full((P,), nan).at[0].set(0.0),
        dfds=jnp.full((P,), nan).at[0].set(t0[1]),
        newton=jnp.zeros((P,), jnp.int32).at[0].set(first.iterations.astype(jnp.int32)),
    )
    carry0 = dict(
        k=jnp.asarray(1),
        y=y_first,
        f=f0,
        t=t0,
        ds=jnp.asarray(cont.ds0, dt),
        s=jnp.asarray(0.0, dt),
        sig=sig0,
        done=~ok0,
        status=jnp.where(ok0, Status.OK, jnp.maximum(first.status, 1)),
        reached=jnp.asarray(False),
        bufs=bufs,
    )

    def body(c):
        y_p, f_p = c["y"] + c["ds"] * c["t"][0], c["f"] + c["ds"] * c["t"][1]
        y_new, f_new, fac, r_f, iters, ok = corrector(y_p, f_p, c["t"], c["sig"])
        t_new = tangent(fac, r_f, c["t"], c["sig"])
        ok = ok & (dot(*t_new, *c["t"], c["sig"]) >= jnp.cos(cont.max_turn))
        grow = jnp.where(iters <= 3, 1.5, 1.0)
        ds_next = jnp.where(ok, jnp.minimum(grow * c["ds"], cont.ds_max), 0.5 * c["ds"])
        collapse = ~ok & (ds_next < cont.ds_min)
        out = ok & ((f_new > f_hi) | (f_new < f_lo))
        k, bb, s_new = c["k"], c["bufs"], c["s"] + c["ds"]

        def put(buf, val):
            return jnp.where(ok, buf.at[k].set(val), buf)

        bufs = dict(
            y=put(bb["y"], y_new),
            f=put(bb["f"], f_new),
            s=put(bb["s"], s_new),
            dfds=put(bb["dfds"], t_new[1]),
            newton=put(bb["newton"], iters.astype(jnp.int32)),
        )
        sig = jnp.where(ok, jnp.maximum(c["sig"], state_scale(y_new, y_eq, settings.atol)), c["sig"])
        keep = jnp.where
        return dict(
            k=keep(ok, k + 1, k),
            y=keep(ok, y_new, c["y"]),
            f=keep(ok, f_new, c["f"]),
            t=(keep(ok, t_new[0], c["t"][0]), keep(ok, t_new[1], c["t"][1])),
            ds=jnp.maximum(ds_next, cont.ds_min),
            s=keep(ok, s_new, c["s"]),
            sig=sig,
            done=out | collapse,
            status=keep(collapse, Status.STEP_COLLAPSE, c["status"]),
            reached=out & (sense * (f_new - f_start) > 0),
            bufs=bufs,
        )

    c = jax.lax.while_loop(lambda c: ~c["done"] & (c["k"] < P), body, carry0)
    return _branch(model, accel, aux, c, b, settings, hb, y_first, f0)


def _branch(model, accel, aux, c, b, settings, hb, y_first, f0) -> Branch:
    """Outputs, strain flags and Floquet multipliers of every point; buffers masked to validity."""
    bb = c["bufs"]
    P = bb["f"].shape[0]
    valid = jnp.arange(P) < c["k"]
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

    coeffs, diag, mult, y0s = jax.vmap(point)(bb["y"], bb["f"])
    fmax = jnp.max(jnp.abs(mult), axis=1)
    pd = jnp.sign(jnp.real(jnp.prod(mult + 1.0, axis=1)))

    def mask(x, fill):
        return jnp.where(valid.reshape((P,) + (1,) * (x.ndim - 1)), x, fill)

    nan = jnp.nan
    return Branch(
        freq_hz=mask(bb["f"], nan),
        arclength=mask(bb["s"], nan),
        dfds=mask(bb["dfds"], nan),
        pd_sign=mask(pd, nan),
        valid=valid,
        n_points=c["k"],
        status=c["status"],
        reached_end=c["reached"],
        points=branch_points(valid, y0s, coeffs, diag, bb["newton"], mult, fmax),
    )
