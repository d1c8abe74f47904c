"""Right-hand-side evaluation counts of jaxseat's shooting method, for the benchmarks.

A shooting steady state carries two step counts (``jaxseat.engine._shooting.PeriodicOrbit``):
``steps``, the primal solver steps of every solve, and ``tangent_steps``, the part of them whose
solves also push the n monodromy tangent directions through the solver (``jax.jacfwd``). With the
default Broyden update those are the monodromy at the start state and at the converged orbit (and
the converged orbit of a retry); in an up/down sweep, after the first frequency, only the
converged orbit's. The benchmarks count

    primal RHS evaluations         = STAGES × steps,
    RHS evaluations with tangents  = STAGES × (steps + n · tangent_steps),

with STAGES = 6 new stage evaluations per attempted Tsit5 (or RK45) step (FSAL) and each tangent
direction counted as one more RHS evaluation per stage (a JVP of the vector field costs about one
evaluation).

The engine's ``SteadyState``, which sweeps return, keeps ``steps`` but has no field for
``tangent_steps``. Inside :func:`tangent_steps_returned` the shooting module's
``orbit_steady_state`` returns the pair ``(SteadyState, tangent_steps)`` instead, so a sweep traced
(freshly jitted) inside the block returns that pair for every point. The benchmarks use it only in
a separate, untimed counting pass; their timed runs use the library unchanged.
"""

from __future__ import annotations

import contextlib

import numpy as np

from jaxseat.engine import _shooting

STAGES = 6  # new RHS evaluations per attempted Tsit5 / RK45 step (FSAL)


@contextlib.contextmanager
def tangent_steps_returned():
    """While active, shooting results are ``(SteadyState, tangent_steps)`` pairs (trace inside)."""
    original = _shooting.orbit_steady_state
    _shooting.orbit_steady_state = lambda orbit: (original(orbit), orbit.tangent_steps)
    try:
        yield
    finally:
        _shooting.orbit_steady_state = original


def rhs_evaluations(steps, tangent_steps, n_state: int) -> tuple[np.ndarray, np.ndarray]:
    """(primal, with tangents) RHS evaluations per steady state, as described in the module doc."""
    steps = np.asarray(steps, dtype=float)
    tangent = np.asarray(tangent_steps, dtype=float)
    return STAGES * steps, STAGES * (steps + n_state * tangent)
