"""Periodic steady states by shooting, with Floquet multipliers (issue 5, first part).

Solve r(y₀) = Φ_T(y₀) − y₀ = 0 by Newton's method, where Φ_T is the diffrax flow over one
excitation period T. The Jacobian of Φ_T is the monodromy matrix, taken in forward mode
(``jax.jacfwd`` through the ``ForwardMode`` solve). Its eigenvalues are the Floquet multipliers:
the orbit is stable when all lie inside the unit circle. A slow creep mode (Prony terms) gives a
multiplier e^{−T/τ} close to, but below, 1, so I − M stays invertible and Newton converges in a
few iterations, where the transient method needs many creep time constants.

Scope of this first part: models whose state has no constraint manifold (the foam block). The
seat's floor-pan constraint makes I − M singular in the constraint direction; that case needs a
bordered or least-squares Newton step and is not handled yet.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Complex, Float, Int

from ._model import Harmonic, SteadyStateModel
from ._steady_state import (
    STATUS_NONFINITE,
    STATUS_OK,
    SteadyState,
    SteadyStateSettings,
    harmonic_coefficients,
    integrate,
)


class PeriodicOrbit(eqx.Module):
    """A periodic orbit found by shooting.

    Attributes:
        coeffs: complex harmonic coefficients (n_out, H+1) from one period of the orbit.
        y0: state on the orbit at excitation phase 0.
        residual: |Φ_T(y₀) − y₀| (state units) at the end.
        iterations: Newton iterations taken.
        converged: residual ≤ tol·(1 + |y₀|).
        multipliers: Floquet multipliers (eigenvalues of the monodromy matrix).
        floquet_max: largest multiplier modulus; stable: no multiplier outside the unit circle
            (floquet_max ≤ 1 + 1e-9: neutral multipliers of inert states count as stable).
        status: STATUS_* of the last solve.
    """

    coeffs: Complex[Array, "n_out H1"]
    y0: Float[Array, " n"]
    max_strain: Float[Array, ""]
    liftoff_fraction: Float[Array, ""]
    out_of_range_fraction: Float[Array, ""]
    residual: Float[Array, ""]
    iterations: Int[Array, ""]
    converged: Bool[Array, ""]
    multipliers: Complex[Array, " n"]
    floquet_max: Float[Array, ""]
    stable: Bool[Array, ""]
    status: Int[Array, ""]


def shooting(
    model: SteadyStateModel,
    drive: Harmonic,
    y0: Float[Array, " n"] | None = None,
    settings: SteadyStateSettings | None = None,
    aux=None,
    warmup_cycles: int = 5,
    max_iterations: int = 12,
    tol: float = 1e-10,
) -> PeriodicOrbit:
    """Periodic orbit of ``model`` under ``drive`` by Newton shooting (pure JAX, vmappable).

    Args:
        y0: start (default: equilibrium), first integrated for ``warmup_cycles`` periods.
        settings: integrator tolerances, harmonics and samples per cycle (``SteadyStateSettings``).
        max_iterations: Newton iterations at most; tol: relative residual target.
    """
    settings = SteadyStateSettings() if settings is None else settings
    aux = model.prepare() if aux is None else aux
    y_eq = model.initial_state(aux)
    y = y_eq if y0 is None else y0
    period = 1.0 / drive.freq_hz
    _, y, status0, _ = integrate(model, drive, y, warmup_cycles * period, settings, aux)

    def flow(v):
        """Φ_T(v), with (Φ_T(v), status) as jacfwd's aux: one solve gives both."""
        _, v_end, status, _ = integrate(model, drive, v, period, settings, aux)
        return v_end, (v_end, status)

    def cond(c):
        return (c["i"] < max_iterations) & ~c["done"] & (c["status"] == STATUS_OK)

    def body(c):
        mono, (v_end, status) = jax.jacfwd(flow, has_aux=True)(c["y"])
        r = v_end - c["y"]
        # Least-squares Newton step: a neutral direction (multiplier 1: inert states such as the
        # Prony states of the elastic variant, or a constraint direction) has no residual and
        # gets no step, where a plain solve would divide by zero.
        step = jnp.linalg.lstsq(mono - jnp.eye(r.shape[0]), -r)[0]
        done = jnp.linalg.norm(r) <= tol * (1.0 + jnp.linalg.norm(c["y"]))
        y_new = jnp.where(done, c["y"], c["y"] + step)
        return dict(i=c["i"] + 1, y=y_new, done=done, status=status, res=jnp.linalg.norm(r))

    init = dict(i=jnp.asarray(0), y=y, done=jnp.asarray(False), status=status0, res=jnp.asarray(jnp.inf))
    c = jax.lax.while_loop(cond, body, init)
    y_orbit = c["y"]
    mono, _ = jax.jacfwd(flow, has_aux=True)(y_orbit)
    mult = jnp.linalg.eigvals(mono)
    n = settings.samples_per_cycle
    ts = jnp.arange(n) * (period / n)
    ys, y_end, status, _ = integrate(model, drive, y_orbit, period, settings, aux, ts)
    outs = jax.vmap(lambda t, yy: model.outputs(t, yy, drive, aux))(ts, ys)
    coeffs = harmonic_coefficients(outs, n, settings.harmonics)
    strains = jax.vmap(lambda yy: model.strains(yy, aux))(ys)
    dt = y_eq.dtype
    if strains.shape[1]:
        contact_eq = model.strains(y_eq, aux) > 0
        peak = jnp.max(strains)
        lift = jnp.mean(jnp.any((strains <= 0) & contact_eq[None, :], axis=1).astype(dt))
        over = jnp.mean(jnp.any(strains > model.strain_max(), axis=1).astype(dt))
    else:
        peak, lift, over = (jnp.asarray(jnp.nan, dt),) * 3
    residual = jnp.linalg.norm(y_end - y_orbit)
    ok = status == STATUS_OK
    fmax = jnp.max(jnp.abs(mult))
    return PeriodicOrbit(
        coeffs=jnp.where(ok, coeffs, jnp.nan),
        y0=y_orbit,
        max_strain=peak,
        liftoff_fraction=lift,
        out_of_range_fraction=over,
        residual=residual,
        iterations=c["i"],
        converged=ok & (residual <= 10 * tol * (1.0 + jnp.linalg.norm(y_orbit))),
        multipliers=mult,
        floquet_max=fmax,
        stable=fmax <= 1.0 + 1e-9,
        status=status,
    )


def shooting_steady_state(
    model: SteadyStateModel, drive: Harmonic, y0, settings: SteadyStateSettings, aux, continuing=False
) -> SteadyState:
    """:func:`shooting` in the engine's :class:`SteadyState` layout (``windows`` = Newton
    iterations, ``steps`` = 0: not counted). A continuation step warms up for one period only."""
    del continuing  # the warm-up below is already short
    orbit = shooting(model, drive, y0, settings, aux, warmup_cycles=2)
    ok = (orbit.status == STATUS_OK) & jnp.all(jnp.isfinite(orbit.y0))
    nan = jnp.asarray(jnp.nan, orbit.y0.dtype)
    return SteadyState(
        coeffs=jnp.where(ok, orbit.coeffs, jnp.nan),
        converged=orbit.converged & ok,
        status=jnp.where(ok, orbit.status, jnp.maximum(orbit.status, STATUS_NONFINITE)),
        y_end=jnp.where(ok, orbit.y0, jnp.nan),
        windows=orbit.iterations,
        steps=jnp.asarray(0),
        max_strain=jnp.where(ok, orbit.max_strain, nan),
        liftoff_fraction=jnp.where(ok, orbit.liftoff_fraction, nan),
        out_of_range_fraction=jnp.where(ok, orbit.out_of_range_fraction, nan),
        floquet_max=jnp.where(ok, orbit.floquet_max, nan),
    )
