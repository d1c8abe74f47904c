"""Frequency sweeps over any model of the engine, by any steady-state solver (docs: analyses).

- ``independent``: every frequency starts from static equilibrium; frequencies are vmapped.
- ``up`` / ``down``: continuation; each frequency starts from the end of the previous one, so the
  sweep follows one branch of solutions and shows jumps and hysteresis.
- ``both``: up and down, vmapped over the two directions.

A grid of parameters is a batched model pytree; ``sweep_grid`` solves it in one compiled program.
The solver (``Transient``, ``Shooting``, ``HarmonicBalance``) decides how (``SteadyStateSolver``).
"""

from __future__ import annotations

import equinox as eqx
from jaxtyping import Array, Float

from ._continuation import Branch, ContinuationSettings
from ._hb_solver import HarmonicBalance
from ._model import Harmonic, SteadyStateModel
from ._progress import Progress, progress_token
from ._solution import Solution
from ._solvers import Shooting, SteadyStateSolver, Transient
from ._steady_state import SteadyStateSettings, check_slot

# Solver classes by name: what a config's ``sweep.method`` names (the config layer's one table).
SOLVERS: dict[str, type[SteadyStateSolver]] = {c.name: c for c in (Transient, Shooting, HarmonicBalance)}


def _solver(solver) -> SteadyStateSolver:
    """``solver``, or the default ``Transient()``; a method name is refused with the fix."""
    if solver is None:
        return Transient()
    if not isinstance(solver, SteadyStateSolver):
        raise TypeError(
            f"solver = {solver!r} is not a solver object: pass e.g. jaxseat.Shooting() or "
            "jaxseat.HarmonicBalance() (method names such as 'shooting' are for configs' sweep.method)"
        )
    return solver


def _checked(solver: SteadyStateSolver, sol: Solution) -> Solution:
    """``sol``, after checking (at trace time) that its stats are the ones ``solver.stats`` names."""
    if set(sol.stats) != set(solver.stats):
        raise TypeError(
            f"{type(solver).__name__}.stats = {solver.stats} but its Solution has {tuple(sol.stats)}"
        )
    return sol


def steady_state(
    model: SteadyStateModel,
    drive: Harmonic,
    y0: Float[Array, " n"] | None = None,
    settings: SteadyStateSettings | None = None,
    aux=None,
    *,
    continuing=False,
    solver: SteadyStateSolver | None = None,
) -> Solution:
    """One periodic steady state of ``model`` under ``drive`` by ``solver`` (default
    ``Transient()``; or ``Shooting()``, ``HarmonicBalance()``), started from ``y0`` (default the
    static equilibrium; harmonic balance starts from the linear response). ``continuing`` (bool,
    may be traced): ``y0`` is the previous point of a sweep (the transient method's shorter
    transient). Differentiable in forward mode with the default settings; for reverse mode see
    the docs (gradients).
    """
    check_slot(y0, "steady_state")
    settings = SteadyStateSettings() if settings is None else settings
    aux = model.prepare() if aux is None else aux
    solver = _solver(solver)
    return _checked(solver, solver.point(model, drive, y0, settings, aux, continuing=continuing))


def continuation(
    model: SteadyStateModel,
    accel: Float[Array, ""],
    f_start: float,
    f_end: float,
    settings: SteadyStateSettings | None = None,
    cont: ContinuationSettings | None = None,
    *,
    solver: SteadyStateSolver | None = None,
) -> Branch:
    """The branch of periodic orbits of ``model`` from ``f_start`` toward ``f_end`` (Hz) at peak
    base acceleration ``accel`` (m/s²) by pseudo-arclength continuation in the frequency, through
    folds, unstable parts included (pure JAX, vmappable).

    ``solver``: ``Shooting()`` (default; the corrector integrates one period per iteration) or
    ``HarmonicBalance()`` (the corrector solves the balance; no time integration along the
    branch). ``cont``: the step control (``ContinuationSettings``). The branch ends when it leaves
    [min(f_start, f_end), max(f_start, f_end)], fills its buffers or its step collapses
    (``Branch.status``); ``branch_events`` finds its folds and period doublings.
    """
    settings = SteadyStateSettings() if settings is None else settings
    cont = ContinuationSettings() if cont is None else cont
    solver = Shooting() if solver is None else _solver(solver)
    return solver.branch(model, accel, f_start, f_end, settings, cont)


def sweep(
    model: SteadyStateModel,
    accel: Float[Array, ""],
    freqs: Float[Array, " F"],
    settings: SteadyStateSettings | None = None,
    direction: str = "independent",
    *,
    progress: Progress | None = None,
    solver: SteadyStateSolver | None = None,
) -> Solution:
    """Steady states of one model at peak base acceleration ``accel`` (m/s²) over ``freqs`` (Hz).

    ``solver``: ``Transient()`` (default), ``Shooting()`` or ``HarmonicBalance()``, each with its
    settings as fields. ``progress`` (a ``Progress``, e.g. ``TqdmProgress``) hears ``step(i)`` as
    continuation step i begins (up/down/both sweeps).

    Returns a ``Solution`` whose leaves have leading dims (direction, freq), with the
    frequency axis always in the order of ``freqs`` (down sweeps are flipped back).
    """
    settings = SteadyStateSettings() if settings is None else settings
    solver = _solver(solver)
    return _checked(solver, solver.sweep(model, accel, freqs, settings, direction, progress))


def sweep_grid(
    models: SteadyStateModel,
    accels: Float[Array, " B"],
    freqs: Float[Array, " F"],
    settings: SteadyStateSettings,
    direction: str,
    progress: Progress | None = None,
    solver: SteadyStateSolver | None = None,
) -> Solution:
    """``sweep`` over a batch of models (leading axis of every array leaf) and levels, compiled.

    Every array leaf of ``models`` must carry the batch axis; build a batch by vmapping the
    constructor, e.g. ``jax.vmap(lambda m: FoamBlock(m, 10.0))(masses)``. Leaves of the result
    have leading dims (batch, direction, freq). ``progress`` hears each continuation step once
    (not once per grid point); one compiled program serves every reporter.
    """
    solver = _solver(solver)
    return _sweep_grid(models, accels, freqs, settings, direction, progress_token(progress), solver)


@eqx.filter_jit
def _sweep_grid(models, accels, freqs, settings, direction, token, solver) -> Solution:
    return _checked(solver, solver.grid(models, accels, freqs, settings, direction, token))
