"""Periodic steady states by shooting, with Floquet multipliers (issue 5).

Solve r(y₀) = Φ_T(y₀) − y₀ = 0 by Newton's method, where Φ_T is the diffrax flow over one
excitation period T. The Jacobian of Φ_T is the monodromy matrix M, taken in forward mode
(``jax.jacfwd`` through a ``diffrax.ForwardMode`` solve). Its eigenvalues are the Floquet
multipliers: the orbit is stable when all lie inside the unit circle. A slow creep mode (Prony
terms) gives a multiplier e^{−T/τ} close to, but below, 1, so I − M stays invertible and Newton
converges in a few iterations, where the transient method needs many creep time constants. By
default the iteration is Broyden's secant method: M (n tangent directions through the solve) is
taken once at the start, or taken over from the previous orbit of a sweep, and corrected by
rank-one secant updates from plain period solves; M is taken afresh at the converged orbit.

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
import functools

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int

from ._iterate import IterationState, iterate
from ._mode_guard import reverse_mode_error
from ._model import Harmonic, SteadyStateModel
from ._model import outputs as model_outputs
from ._results import Status
from ._solution import Solution, failed_as_nan
from ._steady_state import (
    SteadyStateSettings,
    check_slot,
    harmonic_coefficients,
    integrate,
)


def sample_orbit(model: SteadyStateModel, drive: Harmonic, y0, settings: SteadyStateSettings, aux):
    """One sampled period from y0 at phase 0: (harmonic coefficients, the model's diagnostics,
    y(T), status, solver steps)."""
    period = 1.0 / drive.freq_hz
    n = settings.samples_per_cycle
    ts = jnp.arange(n) * (period / n)
    ys, y_end, status, steps = integrate(model, drive, y0, period, settings, aux, ts)
    outs = jax.vmap(lambda t, yy: model_outputs(model, t, yy, drive, aux))(ts, ys)
    coeffs = harmonic_coefficients(outs, n, settings.harmonics)
    return coeffs, model.diagnostics(ys, aux), y_end, status, steps


REVERSE_SHOOTING = (
    "jax.grad (reverse mode) through jaxseat.shooting needs SteadyStateSettings(adjoint='recursive'); "
    "the default adjoint='forward' serves forward mode (jax.jacfwd, jax.jvp)."
)


@functools.partial(jax.custom_jvp, nondiff_argnums=(0,))
def _ift_step(settings: SteadyStateSettings, model, drive, aux, y_star, mono):
    """Zero in value (y* is converged); its tangent is the implicit-function derivative
    dy/dp = −(M − I)⁺ ∂Φ_T/∂p · dp of the orbit, from one forward-mode solve with the tangents."""
    return jnp.zeros_like(y_star)


@_ift_step.defjvp
def _ift_step_jvp(settings, primals, tangents):
    model, drive, aux, y_star, mono = primals
    d_model, d_drive, d_aux, _, _ = tangents

    def phi(m, d, a):
        return integrate(m, d, y_star, 1.0 / d.freq_hz, settings, a)[1]

    _, d_phi = jax.jvp(phi, (model, drive, aux), (d_model, d_drive, d_aux))
    eye = jnp.eye(y_star.shape[0], dtype=y_star.dtype)
    return jnp.zeros_like(y_star), -jnp.linalg.lstsq(mono - eye, d_phi)[0]


def _forward(settings: SteadyStateSettings) -> SteadyStateSettings:
    """``settings`` with forward-mode solves (what ``jax.jacfwd`` of the flow needs)."""
    return settings if settings.adjoint == "forward" else dataclasses.replace(settings, adjoint="forward")


def _period_flow(model, drive, aux, settings: SteadyStateSettings, v, t1=None):
    """Φ_T(v) over one period from phase 0 (forward mode), with (Φ_T(v), status, steps) as
    ``jax.jacfwd``'s aux: one solve gives the value and the monodromy. ``t1`` overrides T."""
    t1 = 1.0 / drive.freq_hz if t1 is None else t1
    _, v_end, status, steps = integrate(model, drive, v, t1, _forward(settings), aux)
    return v_end, (v_end, status, steps)


def monodromy(model: SteadyStateModel, drive: Harmonic, y0, settings: SteadyStateSettings, aux, t1=None):
    """Monodromy matrix ∂Φ_T/∂y₀ at y₀ (n tangents through one forward-mode period solve).

    Returns (M, Φ_T(y₀), status, steps); the eigenvalues of M are the Floquet multipliers.
    ``t1`` (s) overrides the period (e.g. 0 to skip a lane with a non-finite start). Not
    differentiable in the parameters: pass stop-gradient copies.
    """
    mono, (y_end, status, steps) = jax.jacfwd(
        lambda v: _period_flow(model, drive, aux, settings, v, t1), has_aux=True
    )(y0)
    return mono, y_end, status, steps


class _Attempt(eqx.Module):
    """One shooting attempt (and the retry loop's running totals): the orbit's phase-0 state y,
    its monodromy, Newton iterations, integrator steps (all, and those carrying the n monodromy
    tangents) and whether it is accepted (converged, finite and stable)."""

    y: Float[Array, " n"]
    mono: Float[Array, "n n"]
    i: Int[Array, ""]
    steps: Int[Array, ""]
    tangent: Int[Array, ""]
    good: Bool[Array, ""]


def shooting(
    model: SteadyStateModel,
    drive: Harmonic,
    y0: Float[Array, " n"] | None = None,
    settings: SteadyStateSettings | None = None,
    aux=None,
    *,
    warmup_cycles: int = 5,
    max_iterations: int | None = None,
    tol: float = 1e-10,
    update: str = "broyden",
    monodromy0: Float[Array, "n n"] | None = None,
    retry_cycles: int = 0,
) -> Solution:
    """Periodic orbit of ``model`` under ``drive`` by Newton shooting (pure JAX, vmappable).

    Args:
        y0: start (default: equilibrium), first integrated for ``warmup_cycles`` periods.
        settings: integrator tolerances, harmonics and samples per cycle (``SteadyStateSettings``).
        max_iterations: iterations at most (default 12 for "newton", 30 for "broyden").
        tol: target |Φ_T(y₀) − y₀| ≤ tol·(1 + |y₀|).
        update: "newton" takes the monodromy matrix by ``jax.jacfwd`` (n tangent directions
            through the solve) at every iterate; "broyden" (default) takes it once at the start
            (or uses ``monodromy0``, e.g. the previous orbit of a continuation sweep) and then
            makes rank-one secant updates from plain period solves. Either way the monodromy is
            taken afresh at the converged orbit, for the multipliers and the derivatives.
        retry_cycles: if > 0 and the result did not converge or is unstable, start once more
            from ``y0`` after this many periods of transient (with a fresh monodromy): a sweep
            that passes a fold then lands on the stable branch, as the physical sweep does.

    Returns a ``Solution`` (``y0`` the orbit's state at phase 0, ``iterations`` the Newton
    iterations, ``converged`` residual ≤ 10·tol·(1 + |y₀|), ``steps`` those of all solves: warm-up,
    one period per iteration, the final monodromy, the implicit-function step and the sampled
    period) with ``stats``:

    - ``residual``: |Φ_T(y₀) − y₀| (state units) at the end;
    - ``multipliers``: Floquet multipliers (eigenvalues of the monodromy matrix), (n,);
    - ``floquet_max``: their largest modulus; ``stable``: floquet_max ≤ 1 + 1e-9 (neutral
      multipliers of inert states count as stable);
    - ``tangent_steps``: the part of ``steps`` whose solves carry the n monodromy tangents
      (RHS work ≈ stages × (steps + n·tangent_steps));
    - ``monodromy``: ∂Φ_T/∂y₀ at the converged orbit (n, n), no parameter tangents.

    Differentiable in the model's parameters by the implicit function theorem (module docstring):
    forward mode (``jax.jacfwd``) with the default ``adjoint="forward"``, reverse mode
    (``jax.grad``) with ``SteadyStateSettings(adjoint="recursive")``; the other pairing raises an
    error that names the setting (docs: gradients).
    """
    check_slot(y0, "shooting")
    if update not in ("newton", "broyden"):
        raise ValueError(f"shooting update = {update!r}; choose 'newton' or 'broyden'")
    if max_iterations is None:
        max_iterations = 12 if update == "newton" else 30
    settings = SteadyStateSettings() if settings is None else settings
    aux = model.prepare() if aux is None else aux
    y_eq = model.initial_state(aux)
    y = y_eq if y0 is None else y0
    # The iterations see no parameter tangents: only the final frozen-Jacobian step below does.
    model_c, drive_c, aux_c, y = jax.lax.stop_gradient((model, drive, aux, y))
    period_c = 1.0 / drive_c.freq_hz
    fwd = _forward(settings)
    eye = jnp.eye(y.shape[0], dtype=y.dtype)

    def flow(v):
        """Φ_T(v), with (Φ_T(v), status, steps) as jacfwd's aux: one solve gives all."""
        return _period_flow(model_c, drive_c, aux_c, fwd, v)

    def small(r, v):
        return jnp.linalg.norm(r) <= tol * (1.0 + jnp.linalg.norm(v))

    def newton_step(s: IterationState):
        mono, (v_end, status, steps) = jax.jacfwd(flow, has_aux=True)(s.x)
        r = v_end - s.x
        # Least-squares Newton step: a neutral direction (multiplier 1, e.g. the inert Prony
        # states of the elastic variant) has no residual and gets no step.
        step = jnp.linalg.lstsq(mono - eye, -r)[0]
        done = small(r, s.x)
        return jnp.where(done, s.x, s.x + step), done, status == Status.OK, s.info + steps

    def broyden_step(s: IterationState):
        # Secant (Broyden) step with the least-squares solve of the current Jacobian estimate;
        # the iterate is (y, its residual, the estimate).
        y, r, bm = s.x
        step = jnp.linalg.lstsq(bm, -r)[0]
        y_new = y + step
        _, (v_end, status, steps) = flow(y_new)
        r_new = v_end - y_new
        den = jnp.maximum(step @ step, 1e-300)
        bm = bm + jnp.outer(r_new - r - bm @ step, step) / den
        return (y_new, r_new, bm), small(r_new, y_new), status == Status.OK, s.info + steps

    def attempt(y_start, n_warm, mono_start, r_start, use_r) -> _Attempt:
        """Warm up for n_warm periods, iterate (Broyden from mono_start; with use_r, r_start is
        the residual at the start and no period is spent on it), take the monodromy at the
        result."""
        _, y_w, status_w, steps_w = integrate(model_c, drive_c, y_start, n_warm * period_c, settings, aux_c)
        if update == "newton":
            c = iterate(newton_step, y_w, steps_w, max_iterations, ok0=status_w == Status.OK)
            y_found, tangent = c.x, c.info - steps_w
        else:
            # A zero-length solve where the residual is already known (lanes differ under vmap).
            _, v0, st0, steps_0 = integrate(
                model_c, drive_c, y_w, jnp.where(use_r, 0.0, period_c), fwd, aux_c
            )
            r0 = jnp.where(use_r, r_start, v0 - y_w)
            x0 = (y_w, r0, mono_start - eye)
            ok0 = jnp.maximum(status_w, st0) == Status.OK
            c = iterate(broyden_step, x0, steps_w + steps_0, max_iterations, done0=small(r0, y_w), ok0=ok0)
            y_found, tangent = c.x[0], jnp.zeros_like(c.info)
        mono, (_, _, steps_m) = jax.jacfwd(flow, has_aux=True)(y_found)
        fmax = jnp.max(jnp.abs(jnp.linalg.eigvals(mono)))
        good = c.done & c.ok & jnp.all(jnp.isfinite(y_found))
        return _Attempt(
            y=y_found,
            mono=mono,
            i=c.i,
            steps=c.info + steps_m,
            tangent=tangent + steps_m,
            good=good & (fmax <= 1.0 + 1e-9),
        )

    n_warm = warmup_cycles
    r_init = jnp.zeros_like(y)
    if monodromy0 is not None:
        mono_init, steps_init = jax.lax.stop_gradient(monodromy0), jnp.asarray(0)
    elif update == "broyden":
        mono_init, (v_init, _, steps_init) = jax.jacfwd(flow, has_aux=True)(y)
        r_init = v_init - y
    else:
        mono_init, steps_init = eye, jnp.asarray(0)
    # The initial jacfwd's value is the first residual when attempt 0 starts at y itself.
    r_known = update == "broyden" and monodromy0 is None and warmup_cycles == 0

    # Attempt 0 from y after n_warm periods; if it fails or lands on an unstable orbit and
    # retry_cycles > 0, attempt 1 after retry_cycles periods of transient, which settle on a
    # stable orbit (e.g. after a sweep's jump past a fold), from the last monodromy. One traced
    # attempt serves both (half the compile of two copies).
    def try_again(c: tuple[_Attempt, Array]):
        last, tries = c
        first = tries == 0
        warm = jnp.where(first, n_warm, retry_cycles)
        m_start = jnp.where(first | ~jnp.all(jnp.isfinite(last.mono)), mono_init, last.mono)
        r = attempt(y, warm, m_start, r_init, first & r_known)
        total = _Attempt(r.y, r.mono, last.i + r.i, last.steps + r.steps, last.tangent + r.tangent, r.good)
        return total, tries + 1

    n_tries = 2 if retry_cycles > 0 else 1
    init = _Attempt(y, mono_init, jnp.asarray(0), steps_init, steps_init, jnp.asarray(False))
    res, _ = jax.lax.while_loop(
        lambda c: (c[1] == 0) | (~c[0].good & (c[1] < n_tries)), try_again, (init, jnp.asarray(0))
    )
    y_star, mono = res.y, res.mono
    mult = jnp.linalg.eigvals(mono)
    # Implicit-function step: Φ_T with the live parameters, the Jacobian frozen at y*.
    if settings.adjoint == "forward":
        # Forward mode: a custom JVP adds the step's tangent only when one is asked for, so a
        # plain solve pays no extra period.
        y_orbit = y_star + _ift_step(settings, model, drive, aux, y_star, mono)
        steps_p = jnp.zeros_like(res.steps)
    else:  # reverse mode needs the step traced: one more period with the live parameters
        _, v_end, _, steps_p = integrate(model, drive, y_star, 1.0 / drive.freq_hz, settings, aux)
        y_orbit = y_star + jnp.linalg.lstsq(mono - eye, y_star - v_end)[0]
    coeffs, diag, y_end, status, steps_o = sample_orbit(model, drive, y_orbit, settings, aux)
    residual = jax.lax.stop_gradient(jnp.linalg.norm(y_end - y_orbit))
    ok = status == Status.OK
    fmax = jnp.max(jnp.abs(mult))
    orbit = Solution(
        coeffs=jnp.where(ok, coeffs, jnp.nan),
        y0=y_orbit,
        status=status,
        converged=ok & (residual <= 10 * tol * (1.0 + jnp.linalg.norm(y_star))),
        iterations=res.i,
        steps=res.steps + steps_p + steps_o,
        diagnostics=diag,
        stats=dict(
            residual=residual,
            multipliers=mult,
            floquet_max=fmax,
            stable=fmax <= 1.0 + 1e-9,
            tangent_steps=res.tangent,
            monodromy=mono,
        ),
    )
    if settings.adjoint == "forward":
        orbit = reverse_mode_error(orbit, REVERSE_SHOOTING)
    return orbit


def masked_orbit(orbit: Solution) -> Solution:
    """A ``shooting`` orbit as the solver returns it: NaN where the status is not OK or the
    orbit is not finite (that status raised to at least Status.NONFINITE)."""
    ok = (orbit.status == Status.OK) & jnp.all(jnp.isfinite(orbit.y0))
    return failed_as_nan(orbit, ok, jnp.where(ok, orbit.status, jnp.maximum(orbit.status, Status.NONFINITE)))
