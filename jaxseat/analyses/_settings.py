"""Engine settings of a run: steady-state and continuation step control from the config."""

from __future__ import annotations

from ..engine import SOLVERS, ContinuationSettings, SteadyStateSettings, SteadyStateSolver
from ..io import ConfigError, RunSpec


def steady_settings(spec: RunSpec) -> SteadyStateSettings:
    """The run's ``SteadyStateSettings``."""
    try:
        return SteadyStateSettings(harmonics=spec.harmonics, **spec.steady_state)
    except ValueError as e:
        raise ConfigError(str(e)) from None


def continuation_settings(spec: RunSpec) -> ContinuationSettings:
    """The run's ``ContinuationSettings`` (``[continuation]``)."""
    try:
        return ContinuationSettings(**spec.continuation)
    except ValueError as e:
        raise ConfigError(str(e)) from None


def steady_solver(spec: RunSpec) -> SteadyStateSolver:
    """The run's solver object (``sweep.method``), with its settings section (e.g.
    ``[harmonic_balance]``) as its fields."""
    try:  # the method's own section, validated by the config layer
        return SOLVERS[spec.method](**spec.solver_settings)
    except ValueError as e:
        raise ConfigError(str(e)) from None
