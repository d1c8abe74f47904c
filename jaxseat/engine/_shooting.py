"""Periodic steady states by shooting, with Floquet multipliers (issue 5).

Solve r(y₀) = Φ_T(y₀) − y₀ = 0 by Newton's method, where Φ_T is the diffrax flow over one
excitation period T. The Jacobian of Φ_T is the monodromy matrix M, taken in forward mode
(``jax.jacfwd`` through a ``diffrax.ForwardMode`` solve). Its eigenvalues are the Floquet
multipliers: the orbit is stable when all lie inside the unit circle. A slow creep mode (Prony
terms) gives a multiplier e^{−T/τ} close to, but below, 1, so I − M stays invertible and Newton
converges in a few iterations, where the transient method needs many creep time constants.

The seat's floor-pan constraint. With Baumgarte stabilization every trajectory of the engine's
ODE obeys φ̈ + 2a φ̇ + b² φ = 0 for φ(q(t)), a linear ODE whose only T-periodic solution is φ ≡ 0
(a, b > 0). So every periodic orbit of the ODE lies on the constraint manifold, and the two
constraint directions are not neutral: their multipliers are the eigenvalues of the 2×2 matrix
exp(A_c T), A_c = [[0, 1], [−b², −2a]], i.e. e^{(−a ± √(a² − b²))T} (≈ e^{−20 T} for the default
a = b = 20 1/s). I − M is therefore regular, and we solve in the full state space rather than on
a parametrized manifold or with a bordered system (the test checks those two multipliers). The
Newton step is least squares all the same: it leaves truly neutral directions alone (the inert
Prony states of an elastic variant, multiplier exactly 1) where a plain solve would divide by zero.

Derivatives. The Newton loop runs on stop-gradient copies of the model, drive and start. At the
converged y* one more Newton step with the frozen Jacobian, y = y* − (M − I)⁺ (Φ_T(y*; p) − y*),
in which only Φ_T carries parameter tangents, gives dy/dp = −(M − I)⁻¹ ∂Φ_T/∂p: the implicit
function theorem, in forward and in reverse mode, without differentiating the iterations. The
monodromy is always taken with forward mode; the other solves use ``settings.adjoint``, so
``jax.grad`` works with ``adjoint = "recursive"``.
"""

from __future__ import annotations

import dataclasses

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
        steps: solver steps (accepted + rejected) of all solves: warm-up, one period per Newton
            iteration (each carrying n tangent directions for the monodromy), the final
            monodromy, the implicit-function step and the sampled period.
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
    steps: Int[Array, ""]


def sample_orbit(model: SteadyStateModel, drive: Harmonic, y0, settings: SteadyStateSettings, aux):
    """One sampled period from y0 at phase 0: (harmonic coefficients, peak strain, lift-off and
    out-of-range fractions, y(T), status, solver steps)."""
    period = 1.0 / drive.freq_hz
    n = settings.samples_per_cycle
    ts = jnp.arange(n) * (period / n)
    ys, y_end, status, steps = integrate(model, drive, y0, period, settings, aux, ts)
    outs = jax.vmap(lambda t, yy: model.outputs(t, yy, drive, aux))(ts, ys)
    coeffs = harmonic_coefficients(outs, n, settings.harmonics)
    strains = jax.vmap(lambda yy: model.strains(yy, aux))(ys)
    dt = y0.dtype
    if strains.shape[1]:
        contact_eq = model.strains(model.initial_state(aux), aux) > 0
        peak = jnp.max(strains)
        lift = jnp.mean(jnp.any((strains <= 0) & contact_eq[None, :], axis=1).astype(dt))
        over = jnp.mean(jnp.any(strains > model.strain_max(), axis=1).astype(dt))
    else:
        peak, lift, over = (jnp.asarray(jnp.nan, dt),) * 3
    return coeffs, peak, lift, over, y_end, status, steps


def _forward(settings: SteadyStateSettings) -> SteadyStateSettings:
    """``settings`` with forward-mode solves (what ``jax.jacfwd`` of the flow needs)."""
    return settings if settings.adjoint == "forward" else dataclasses.replace(settings, adjoint="forward")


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

    Differentiable in the model's parameters by the implicit function theorem (module docstring).
    """
    settings = SteadyStateSettings() if settings is None else settings
    aux = model.prepare() if aux is None else aux
    y_eq = model.initial_state(aux)
    y = y_eq if y0 is None else y0
    # The iterations see no parameter tangents: only the final frozen-Jacobian step below does.
    model_c, drive_c, aux_c, y = jax.lax.stop_gradient((model, drive, aux, y))
    period_c = 1.0 / drive_c.freq_hz
    fwd = _forward(settings)
    _, y, status0, steps0 = integrate(model_c, drive_c, y, warmup_cycles * period_c, settings, aux_c)

    def flow(v):
        """Φ_T(v), with (Φ_T(v), status, steps) as jacfwd's aux: one solve gives all."""
        _, v_end, status, steps = integrate(model_c, drive_c, v, period_c, fwd, aux_c)
        return v_end, (v_end, status, steps)

    def cond(c):
        return (c["i"] < max_iterations) & ~c["done"] & (c["status"] == STATUS_OK)

    def body(c):
        mono, (v_end, status, steps) = jax.jacfwd(flow, has_aux=True)(c["y"])
        r = v_end - c["y"]
        # Least-squares Newton step: a neutral direction (multiplier 1, e.g. the inert Prony
        # states of the elastic variant) has no residual and gets no step.
        step = jnp.linalg.lstsq(mono - jnp.eye(r.shape[0]), -r)[0]
        done = jnp.linalg.norm(r) <= tol * (1.0 + jnp.linalg.norm(c["y"]))
        y_new = jnp.where(done, c["y"], c["y"] + step)
        return dict(i=c["i"] + 1, y=y_new, done=done, status=status, steps=c["steps"] + steps)

    init = dict(i=jnp.asarray(0), y=y, done=jnp.asarray(False), status=status0, steps=steps0)
    c = jax.lax.while_loop(cond, body, init)
    y_star = c["y"]
    mono, (_, _, steps_m) = jax.jacfwd(flow, has_aux=True)(y_star)
    mult = jnp.linalg.eigvals(mono)
    # Implicit-function step: Φ_T with the live parameters, the Jacobian frozen at y*.
    period = 1.0 / drive.freq_hz
    _, v_end, _, steps_p = integrate(model, drive, y_star, period, settings, aux)
    y_orbit = y_star + jnp.linalg.lstsq(mono - jnp.eye(y_star.shape[0]), y_star - v_end)[0]
    coeffs, peak, lift, over, y_end, status, steps_o = sample_orbit(model, drive, y_orbit, settings, aux)
    residual = jax.lax.stop_gradient(jnp.linalg.norm(y_end - y_orbit))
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
        converged=ok & (residual <= 10 * tol * (1.0 + jnp.linalg.norm(y_star))),
        multipliers=mult,
        floquet_max=fmax,
        stable=fmax <= 1.0 + 1e-9,
        status=status,
        steps=c["steps"] + steps_m + steps_p + steps_o,
    )


def shooting_steady_state(
    model: SteadyStateModel, drive: Harmonic, y0, settings: SteadyStateSettings, aux, continuing=False
) -> SteadyState:
    """:func:`shooting` in the engine's :class:`SteadyState` layout (``windows`` = Newton
    iterations, ``steps`` = solver steps of every solve). Warms up for two periods."""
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
        steps=orbit.steps,
        max_strain=jnp.where(ok, orbit.max_strain, nan),
        liftoff_fraction=jnp.where(ok, orbit.liftoff_fraction, nan),
        out_of_range_fraction=jnp.where(ok, orbit.out_of_range_fraction, nan),
        floquet_max=jnp.where(ok, orbit.floquet_max, nan),
    )
