"""Status codes of the engine's solves, as an enumeration that carries its messages."""

from __future__ import annotations

import enum


class Status(enum.IntEnum):
    """Outcome of one steady state, orbit or branch (the integer goes into results as ``status``).

    ``Status(code).message`` is the code in words.
    """

    OK = 0
    MAX_STEPS = 1  # the solver hit max_steps
    SOLVER_FAILED = 2  # any other diffrax failure (step size collapse, non-finite step)
    NONFINITE = 3  # the solve "succeeded" but produced NaN/inf
    STEP_COLLAPSE = 4  # continuation only: the arclength step fell below ds_min before the end
    HB_NOT_CONVERGED = 5  # harmonic balance: Newton reached max_iterations above tol
    HB_UNVERIFIED = 6  # harmonic balance: converged, but its period check failed (truncation)
    OUT_OF_RANGE = 7  # ride: the state left the model's valid range (e.g. foam strain > strain_max)

    @property
    def message(self) -> str:
        return _MESSAGES[self]


_MESSAGES = {
    Status.OK: "ok",
    Status.MAX_STEPS: "max_steps reached",
    Status.SOLVER_FAILED: "solver failure",
    Status.NONFINITE: "non-finite state",
    Status.STEP_COLLAPSE: "step collapse",
    Status.HB_NOT_CONVERGED: "harmonic balance did not converge",
    Status.HB_UNVERIFIED: "harmonic balance failed its period check",
    Status.OUT_OF_RANGE: "left the model's valid range",
}

# Codes of one ride (a time-domain response to a floor signal).
RIDE_STATUSES = (Status.OK, Status.MAX_STEPS, Status.SOLVER_FAILED, Status.NONFINITE, Status.OUT_OF_RANGE)

# Codes of a single steady state (a branch may also end with STEP_COLLAPSE).
STEADY_STATE_STATUSES = (
    Status.OK,
    Status.MAX_STEPS,
    Status.SOLVER_FAILED,
    Status.NONFINITE,
    Status.HB_NOT_CONVERGED,
    Status.HB_UNVERIFIED,
)


def flag_meanings(statuses=tuple(Status)) -> str:
    """CF ``flag_meanings`` text of status codes, e.g. ``0=ok 1=max_steps_reached``."""
    return " ".join(f"{int(s)}={s.message.replace(' ', '_')}" for s in statuses)
