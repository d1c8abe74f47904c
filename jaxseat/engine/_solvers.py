"""Steady-state solvers as objects, as diffrax takes ``solver=``: a solver's fields are its
settings (static, with defaults), and its methods are what the sweeps, grids and branches call,
so no code below the config layer tests a method name.

- ``Transient``: integrate through the transient, then windows until two agree
  (``transient_steady_state``; its settings are the transient fields of ``SteadyStateSettings``).
- ``Shooting``: Newton (or Broyden) on the period map, with Floquet multipliers (``shooting``).
- ``HarmonicBalance`` (``jaxseat.engine``'s harmonic-balance module): Newton on the Fourier
  coefficients of the orbit.

A sweep over frequencies is ``solver.sweep``: ``independent`` points vmapped, ``up`` / ``down``
chains (each point starts from the previous one, so the sweep follows one branch and shows jumps
and hysteresis), ``both`` the two chains vmapped. A batch of models is ``solver.grid``.
"""

from __future__ import annotations

import math
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp

from ._continuation import shooting_continuation
from ._fields import check_settings, one_of, positive, setting
from ._model import Harmonic, SteadyStateModel
from ._progress import report_step
from ._results import Status
from ._shooting import masked_orbit, shooting
from ._solution import Solution
from ._steady_state import SteadyStateSettings, transient_steady_state

DIRECTIONS = ("independent", "up", "down", "both")


def direction_labels(direction: str) -> tuple[str, ...]:
    """Coordinate labels of the ``direction`` dimension for a sweep mode."""
    if direction not in DIRECTIONS:
        raise ValueError(f"sweep.direction = {direction!r}; choose one of {DIRECTIONS}")
    return ("up", "down") if direction == "both" else (direction,)


class SteadyStateSolver(eqx.Module):
    """Base of the steady-state solvers.

    Class attributes:
        name: the solver's name in configs and datasets (``sweep.method``).
        stats: the keys of its ``Solution.stats`` (the method's own numbers beyond the shared
            fields): e.g. ``floquet_max`` for the periodic-orbit solvers.
    """

    name: ClassVar[str] = ""
    stats: ClassVar[tuple[str, ...]] = ()

    def point(
        self,
        model: SteadyStateModel,
        drive: Harmonic,
        y0,
        settings: SteadyStateSettings,
        aux,
        continuing=False,
    ) -> Solution:
        """One steady state from ``y0`` (None: the static equilibrium); ``continuing``: ``y0`` is the
        previous point of a sweep (a shorter transient where the solver has one)."""
        raise NotImplementedError

    def chain(self, model, accel, freqs, settings, aux, report=None) -> Solution:
        """A continuation sweep over ``freqs`` in the given order, each point started from the
        last one's end state (a failed point restarts the next from the equilibrium);
        ``report(i)`` is called inside the trace at step i. Stacked Solutions."""
        y_eq = model.initial_state(aux)

        def step(y, xs):
            f, i = xs
            if report is not None:
                report(i)  # i is not batched, so the host sees one call per frequency step
            ss = self.point(model, Harmonic(f, accel), y, settings, aux, continuing=i > 0)
            # A failed point restarts the next one from equilibrium instead of propagating NaN.
            return jnp.where(ss.status == Status.OK, ss.y0, y_eq), ss

        return jax.lax.scan(step, y_eq, (freqs, jnp.arange(freqs.shape[0])))[1]

    def sweep(self, model, accel, freqs, settings: SteadyStateSettings, direction: str, progress=None):
        """Steady states over ``freqs`` (see ``jaxseat.engine.sweep``): leading dims (direction,
        freq), the frequency axis in the order of ``freqs``."""
        labels = direction_labels(direction)
        aux = model.prepare()
        if direction == "independent":
            y_eq = model.initial_state(aux)
            out = jax.vmap(lambda f: self.point(model, Harmonic(f, accel), y_eq, settings, aux))(freqs)
            return jax.tree.map(lambda x: x[None], out)
        orders = {"up": freqs, "down": freqs[::-1]}
        stacked = jnp.stack([orders[d] for d in labels])
        report = lambda i: report_step(progress, i)  # noqa: E731

        out = jax.vmap(lambda fs: self.chain(model, accel, fs, settings, aux, report))(stacked)
        flip = [d == "down" for d in labels]
        return jax.tree.map(
            lambda x: jnp.stack([x[i, ::-1] if flip[i] else x[i] for i in range(len(labels))]), out
        )

    def grid(self, models, accels, freqs, settings: SteadyStateSettings, direction: str, progress=None):
        """``sweep`` over a batch of models (leading axis of every array leaf) and levels (m/s²):
        leading dims (batch, direction, freq)."""
        return jax.vmap(lambda m, a: self.sweep(m, a, freqs, settings, direction, progress))(models, accels)

    def branch(self, model, accel, f_start: float, f_end: float, settings, cont):
        """The branch of periodic orbits from ``f_start`` to ``f_end`` (Hz) through folds."""
        raise ValueError(
            f"{type(self).__name__} cannot trace a branch: pass solver=Shooting() or HarmonicBalance() "
            f"(in a config, sweep.method = 'shooting' or 'harmonic_balance', not {self.name!r})"
        )


class Transient(SteadyStateSolver):
    """Integrate through the transient, then analysis windows until two successive ones agree
    (``transient_steady_state``). Its settings are the transient and window fields of
    ``SteadyStateSettings``; it has none of its own."""

    name: ClassVar[str] = "transient"

    def point(self, model, drive, y0, settings, aux, continuing=False) -> Solution:
        return transient_steady_state(model, drive, y0, settings, aux, continuing=continuing)


class Shooting(SteadyStateSolver):
    """Newton shooting on the period map, with Floquet multipliers (``shooting``).

    In sweeps no point is warmed up (the secant iteration gets there in fewer periods; measured on
    200 foam-block frequencies from equilibrium: 8 % (elastic) and 16 % (viscoelastic) fewer
    solver steps than 2 warm-up periods, and fewer retries); a failed or unstable point is
    retried after ``ceil(settings.transient_cycles)`` periods of transient, which lands on the
    stable branch past a fold. Up/down chains start each Broyden iteration from the previous
    orbit's monodromy matrix.

    Attributes:
        tol: target |Φ_T(y₀) − y₀| ≤ tol·(1 + |y₀|) (state units).
        update: "broyden" (one monodromy, then secant updates) or "newton" (a monodromy per
            iterate).
        max_iterations: iterations at most (None: 12 for "newton", 30 for "broyden").
    """

    name: ClassVar[str] = "shooting"
    stats: ClassVar[tuple[str, ...]] = (
        "residual",
        "multipliers",
        "floquet_max",
        "stable",
        "tangent_steps",
        "monodromy",
    )
    tol: float = setting(1e-10, "relative", "> 0", positive, "period-map residual, relative to 1 + |y0|")
    update: str = setting(
        "broyden",
        "",
        *one_of(("broyden", "newton")),
        "Jacobian: one monodromy then secant updates, or one per step",
    )
    max_iterations: int | None = eqx.field(static=True, default=None)

    def __check_init__(self):
        check_settings(self, "shooting")
        if self.max_iterations is not None and self.max_iterations < 1:
            raise ValueError(f"shooting.max_iterations = {self.max_iterations} must be >= 1 (or None)")

    def _solve(self, model, drive, y0, settings, aux, **kw):
        retry = math.ceil(settings.transient_cycles)
        return shooting(
            model,
            drive,
            y0,
            settings,
            aux,
            warmup_cycles=0,
            max_iterations=self.max_iterations,
            tol=self.tol,
            update=self.update,
            retry_cycles=retry,
            **kw,
        )

    def point(self, model, drive, y0, settings, aux, continuing=False) -> Solution:
        del continuing  # no warm-up either way
        return masked_orbit(self._solve(model, drive, y0, settings, aux))

    def chain(self, model, accel, freqs, settings, aux, report=None) -> Solution:
        y_eq = model.initial_state(aux)
        if report is not None:
            report(0)
        first = self._solve(model, Harmonic(freqs[0], accel), y_eq, settings, aux)

        def step(carry, xs):
            y, mono = carry
            f, i = xs
            if report is not None:
                report(i)
            orbit = self._solve(model, Harmonic(f, accel), y, settings, aux, monodromy0=mono)
            ok = (orbit.status == Status.OK) & orbit.converged
            # A failed point restarts the next one from equilibrium (with the last good Jacobian).
            carry = (jnp.where(ok, orbit.y0, y_eq), jnp.where(ok, orbit.stats["monodromy"], mono))
            return carry, masked_orbit(orbit)

        ok0 = (first.status == Status.OK) & first.converged
        carry0 = (jnp.where(ok0, first.y0, y_eq), first.stats["monodromy"])
        _, rest = jax.lax.scan(step, carry0, (freqs[1:], jnp.arange(1, freqs.shape[0])))
        head = masked_orbit(first)
        return jax.tree.map(lambda a, b: jnp.concatenate([a[None], b]), head, rest)

    def branch(self, model, accel, f_start, f_end, settings, cont):
        return shooting_continuation(model, accel, f_start, f_end, settings, cont)
