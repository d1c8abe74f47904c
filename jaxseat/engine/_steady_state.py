"""Periodic steady state by time integration, and harmonic extraction (docs: analyses).

One steady state: integrate a whole number of excitation periods of transient (the largest of a
cycle count, a duration and a multiple of the model's relaxation time; shorter for later points
of a continuation sweep), then windows of ``window_cycles`` periods until the harmonic
coefficients of two successive windows agree within ``tol`` (or ``max_windows`` is reached).
Because every solve covers whole periods and starts at excitation phase 0, the final state of one
frequency is a phase-continuous start for the next (continuation sweeps).
"""

from __future__ import annotations

import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ._fields import at_least, check_settings, one_of, positive, setting
from ._iterate import IterationState, iterate
from ._mode_guard import reverse_mode_error
from ._model import Harmonic, SteadyStateModel, field
from ._model import outputs as model_outputs
from ._results import Status
from ._solution import Solution, failed_as_nan

# Integer aliases of the status codes of a steady state (``Status`` carries their messages).

_SOLVERS = {
    "tsit5": diffrax.Tsit5,
    "dopri5": diffrax.Dopri5,
    "dopri8": diffrax.Dopri8,
}
NONNEG = at_least(0)


class SteadyStateSettings(eqx.Module):
    """How a steady state is computed. All fields are static (changing one recompiles).

    Attributes:
        harmonics: number H of harmonics extracted (1..H), plus the mean (h = 0).
        transient_cycles: minimum transient length in excitation periods.
        transient_seconds: minimum transient length in seconds (s); the largest of the three
            lengths applies, rounded up to whole periods.
        transient_time_constants: the transient also lasts at least this many of the model's
            slowest relaxation time (``model.relaxation_time(aux)``, s), e.g. the foam's creep mode.
        continuation_cycles, continuation_seconds, continuation_time_constants: transient of every
            continuation step after the first (it starts from the previous frequency's steady
            state, so it needs far less); the largest of the three applies. The time-constant
            term lets slow creep (viscoelastic foam) settle after each frequency step; for the
            elastic block τ = 2m/c is a fraction of a second and the cycle count governs.
        window_cycles: periods per analysis window N_p.
        max_windows: most windows tried before giving up on convergence (≥ 2).
        samples_per_cycle: samples n per period for the DFT (must exceed 2·H).
        tol: convergence: max_h |X_h − X_h'| ≤ tol·max_h |X_h| + atol_ss per output, for two
            successive windows (h = 0..H, complex coefficients).
        atol_ss: absolute floor of that test, in output units.
        rtol, atol: the integrator's step-size tolerances (relative, absolute in state units).
        solver: "tsit5" | "dopri5" | "dopri8".
        max_steps: step limit per solve (transient or one window).
        adjoint: how diffrax differentiates a solve: "forward" (``diffrax.ForwardMode``:
            forward-mode derivatives, ``jax.jvp``/``jax.jacfwd``, which the convergence loop of
            ``steady_state`` also needs; the fitters use it) or "recursive"
            (``RecursiveCheckpointAdjoint``: reverse mode through ``integrate`` alone).
    """

    harmonics: int = eqx.field(static=True, default=3)
    transient_cycles: float = setting(20.0, "periods", ">= 0", NONNEG, "shortest transient")
    transient_seconds: float = setting(5.0, "s", ">= 0", NONNEG, "shortest transient")
    transient_time_constants: float = setting(
        5.0, "model relaxation times", ">= 0", NONNEG, "shortest transient"
    )
    continuation_cycles: float = setting(4.0, "periods", ">= 0", NONNEG, "transient of later sweep steps")
    continuation_seconds: float = setting(0.0, "s", ">= 0", NONNEG, "transient of later sweep steps")
    continuation_time_constants: float = setting(
        1.0, "model relaxation times", ">= 0", NONNEG, "transient of later sweep steps"
    )
    window_cycles: int = setting(4, "periods", ">= 1", at_least(1), "periods per analysis window")
    max_windows: int = setting(16, "", ">= 2", at_least(2), "most windows before giving up")
    samples_per_cycle: int = setting(64, "", ">= 4", at_least(4), "samples per period for the DFT")
    tol: float = setting(1e-4, "relative", "> 0", positive, "agreement of two windows' harmonics")
    atol_ss: float = setting(1e-12, "output units", ">= 0", NONNEG, "absolute floor of that test")
    rtol: float = setting(1e-8, "relative", "> 0", positive, "integrator relative tolerance")
    atol: float = setting(1e-10, "state units", "> 0", positive, "integrator absolute tolerance")
    solver: str = setting("tsit5", "", *one_of(_SOLVERS), "integrator")
    max_steps: int = setting(200_000, "", ">= 1", at_least(1), "step limit per solve")
    adjoint: str = eqx.field(static=True, default="forward")

    def __check_init__(self):
        if self.harmonics < 1:
            raise ValueError("steady_state.harmonics must be >= 1")
        check_settings(self, "steady_state")
        if self.samples_per_cycle <= 2 * self.harmonics:
            raise ValueError(
                f"steady_state.samples_per_cycle = {self.samples_per_cycle} must exceed "
                f"2*harmonics = {2 * self.harmonics} (Nyquist)"
            )
        if self.adjoint not in ("forward", "recursive"):
            raise ValueError(f"steady_state.adjoint = {self.adjoint!r}; choose 'forward' or 'recursive'")


def _rhs(t, y, args):
    model, drive, aux = args
    return field(model, t, y, drive, aux)


def _status(result, y) -> Array:
    code = jnp.where(
        result == diffrax.RESULTS.successful,
        Status.OK,
        jnp.where(result == diffrax.RESULTS.max_steps_reached, Status.MAX_STEPS, Status.SOLVER_FAILED),
    )
    return jnp.where((code == Status.OK) & ~jnp.all(jnp.isfinite(y)), Status.NONFINITE, code)


# What to change when a derivative mode meets a solver that cannot serve it (docs: gradients).
REVERSE_THROUGH_FORWARD = (
    "jax.grad (reverse mode) cannot pass diffrax's ForwardMode, which SteadyStateSettings("
    "adjoint='forward') (the default) selects. For jax.grad set SteadyStateSettings(adjoint='recursive'): "
    "it serves jaxseat.integrate and jaxseat.shooting. jaxseat.steady_state supports forward mode only "
    "(jax.jacfwd, jax.jvp with the default adjoint)."
)
FORWARD_THROUGH_RECURSIVE = (
    "jax.jacfwd / jax.jvp (forward mode) cannot pass diffrax's RecursiveCheckpointAdjoint, which "
    "SteadyStateSettings(adjoint='recursive') selects; use adjoint='forward' (the default) for forward mode."
)
REVERSE_THROUGH_LOOP = (
    "jax.grad (reverse mode) cannot pass the window-convergence loop of jaxseat.steady_state (its "
    "length depends on the solution). Use forward mode (jax.jacfwd, jax.jvp) with the default "
    "SteadyStateSettings(adjoint='forward'), or jaxseat.shooting with SteadyStateSettings("
    "adjoint='recursive') for jax.grad."
)


def _is_mode_error(e: Exception, words: str) -> bool:
    return words in str(e)


def check_slot(y0, where: str) -> None:
    if isinstance(y0, SteadyStateSettings):
        raise TypeError(
            f"{where}(model, drive, settings): the third argument is y0 (the start state); "
            f"pass the settings by keyword: {where}(model, drive, settings=...)"
        )


def integrate(
    model: SteadyStateModel,
    drive: Harmonic,
    y0: Float[Array, " n"],
    t1,
    settings: SteadyStateSettings,
    aux=None,
    ts: Float[Array, " T"] | None = None,
):
    """Integrate from t = 0 to t1 (s) with diffrax; returns (ys, y(t1), status, steps).

    ``ys`` holds the states at ``ts`` (or is None). Never raises on solver failure: the status code
    says what happened, so a failure at one grid point does not stop a vmapped batch.
    """
    if aux is None:
        aux = model.prepare()
    period = 1.0 / drive.freq_hz
    saveat = diffrax.SaveAt(ts=ts, t1=True) if ts is not None else diffrax.SaveAt(t1=True)
    controller = diffrax.PIDController(rtol=settings.rtol, atol=settings.atol)
    try:
        sol = _diffeqsolve(model, drive, aux, y0, t1, period, saveat, controller, settings)
    except TypeError as e:
        if _is_mode_error(e, "can't apply forward-mode autodiff"):
            raise TypeError(FORWARD_THROUGH_RECURSIVE) from e
        raise
    y_end = sol.ys[-1]
    ys = sol.ys[:-1] if ts is not None else None
    if settings.adjoint == "forward":
        ys, y_end = reverse_mode_error((ys, y_end), REVERSE_THROUGH_FORWARD)
    steps = sol.stats["num_steps"] + sol.stats["num_rejected_steps"]
    return ys, y_end, _status(sol.result, y_end), steps


def _diffeqsolve(model, drive, aux, y0, t1, period, saveat, controller, settings):
    return diffrax.diffeqsolve(
        diffrax.ODETerm(_rhs),
        _SOLVERS[settings.solver](),
        t0=0.0,
        t1=t1,
        dt0=period / 32.0,
        y0=y0,
        args=(model, drive, aux),
        saveat=saveat,
        stepsize_controller=controller,
        max_steps=settings.max_steps,
        adjoint=diffrax.ForwardMode()
        if settings.adjoint == "forward"
        else diffrax.RecursiveCheckpointAdjoint(),
        throw=False,
    )


def harmonic_coefficients(x: Float[Array, "M n_out"], samples_per_cycle: int, harmonics: int):
    """X_h = (2/M) Σ_k x_k e^{−i h 2π k/n} for h = 1..H and the mean for h = 0 (docs: model).

    ``x`` holds M = N_p·n samples at t_k = k·T/n covering whole periods. Returns (n_out, H+1).
    """
    m = x.shape[0]
    k = jnp.arange(m)
    h = jnp.arange(harmonics + 1)
    basis = jnp.exp(-2j * jnp.pi * h[:, None] * k[None, :] / samples_per_cycle)
    weight = jnp.where(h == 0, 1.0 / m, 2.0 / m)[:, None]
    return ((weight * basis) @ x.astype(basis.dtype)).T


def transient_steady_state(model: SteadyStateModel, drive: Harmonic, y0, settings, aux, continuing=False):
    """Periodic steady state of ``model`` under ``drive`` by the transient method (``Transient``;
    ``steady_state`` is the public entry), from ``y0`` (None: the equilibrium) with the model's
    prepared ``aux``. ``continuing`` (bool, may be traced) selects the shorter continuation
    transient. Differentiable in forward mode (``jax.jacfwd``, ``jax.jvp``) with the default
    settings; ``jax.grad`` raises a ValueError that names the alternatives (docs: gradients).
    """
    y_eq = model.initial_state(aux)
    y0 = y_eq if y0 is None else y0
    f = drive.freq_hz
    period = 1.0 / f
    n = settings.samples_per_cycle
    npts = settings.window_cycles * n
    ts = jnp.arange(npts) * (period / n)
    t_window = settings.window_cycles * period
    tau = model.relaxation_time(aux)
    seconds = jnp.maximum(settings.transient_seconds, settings.transient_time_constants * tau)
    n_first = jnp.maximum(math.ceil(settings.transient_cycles), jnp.ceil(seconds * f))
    seconds_cont = jnp.maximum(settings.continuation_seconds, settings.continuation_time_constants * tau)
    n_cont = jnp.maximum(math.ceil(settings.continuation_cycles), jnp.ceil(seconds_cont * f))
    n_tr = jnp.where(continuing, n_cont, n_first)
    n_out = len(model.output_names)

    def window(y):
        ys, y_end, status, steps = integrate(model, drive, y, t_window, settings, aux, ts)
        outs = jax.vmap(lambda t, yy: model_outputs(model, t, yy, drive, aux))(ts, ys)
        coeffs = harmonic_coefficients(outs, n, settings.harmonics)
        return y_end, status, steps, coeffs, model.diagnostics(ys, aux)

    # A non-finite start (e.g. no equilibrium: non-finite diagnostics there) is flagged at once
    # instead of burning max_steps, which under vmap would hold up the whole batch.
    diag_eq = model.diagnostics(y_eq[None], aux)
    bad_start = ~(jnp.all(jnp.isfinite(y0)) & jnp.all(jnp.isfinite(y_eq)) & jnp.all(jnp.isfinite(diag_eq)))
    t_tr = jnp.where(bad_start, 0.0, n_tr * period)
    _, y_start, status0, steps0 = integrate(model, drive, y0, t_tr, settings, aux)
    status0 = jnp.where(bad_start, Status.NONFINITE, status0)

    cplx = jnp.result_type(y_eq.dtype, jnp.complex64)
    # The iterate: the state at the window's end, its harmonics and diagnostics.
    x0 = (
        y_start,
        jnp.full((n_out, settings.harmonics + 1), jnp.nan, cplx),
        jnp.full(diag_eq.shape, jnp.nan, y_eq.dtype),
    )

    def step(s: IterationState):
        y_end, status, steps, coeffs, diag = window(s.x[0])
        diff = jnp.max(jnp.abs(coeffs - s.x[1]), axis=1)
        scale = jnp.max(jnp.abs(coeffs), axis=1)
        conv = (s.i > 0) & jnp.all(diff <= settings.tol * scale + settings.atol_ss)
        ok = status == Status.OK
        return (y_end, coeffs, diag), conv & ok, ok, (status, s.info[1] + steps)

    c = iterate(step, x0, (status0, steps0), settings.max_windows, ok0=status0 == Status.OK)
    (y_last, coeffs, diag), (status, steps) = c.x, c.info
    out = Solution(
        coeffs=coeffs,
        y0=y_last,
        status=status,
        converged=c.done,
        iterations=c.i,
        steps=steps,
        diagnostics=diag,
    )
    out = failed_as_nan(out, status == Status.OK)
    return reverse_mode_error(out, REVERSE_THROUGH_LOOP)
