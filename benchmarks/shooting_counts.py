"""Right-hand-side evaluation counts of jaxseat's shooting method, for the benchmarks.

A shooting steady state carries two step counts (:class:`jaxseat.Solution`): ``steps``, the
primal solver steps of every solve, and ``stats["tangent_steps"]``, the part of them whose solves also push
the n monodromy tangent directions through the solver (``jax.jacfwd``). With the default Broyden
update those are the monodromy at the start state and at the converged orbit (and the converged
orbit of a retry); in an up/down sweep, after the first frequency, only the converged orbit's. The
benchmarks count

    primal RHS evaluations         = STAGES × steps,
    RHS evaluations with tangents  = STAGES × (steps + n · tangent_steps),

with STAGES = 6 new stage evaluations per attempted Tsit5 (or RK45) step (FSAL) and each tangent
direction counted as one more RHS evaluation per stage (a JVP of the vector field costs about one
evaluation).

:func:`point_counts` and :func:`sweep_counts` solve the same orbits as ``jaxseat.sweep(...,
solver=jaxseat.Shooting())`` (an independent point; continuation sweeps) with the public
:func:`jaxseat.shooting`, whose :class:`~jaxseat.Solution` holds both counts (the sweep's
``Solution.stats`` now holds ``tangent_steps`` too). The benchmarks use them only in a
separate, untimed counting pass and print at how many points its ``steps`` equal the timed run's:
a change of the sweep's shooting plan shows up there. Being another compiled program, the pass can
differ by rounding, and adaptive step counts follow: on a 2-mass, fold-crossing 0.2 g up/down
sweep of 5 frequencies, 4 of 20 points differed by 0.1–4 % (the library's own jitted and eager
sweeps differ likewise). An exact count would read the timed sweep's own
``stats["tangent_steps"]``.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

import jaxseat

STAGES = 6  # new RHS evaluations per attempted Tsit5 / RK45 step (FSAL)


def _counts(orbit) -> dict:
    return {"steps": orbit.steps, "tangent_steps": orbit.stats["tangent_steps"]}


def point_counts(model, accel, freq, settings: jaxseat.SteadyStateSettings) -> dict:
    """Step counts of the orbit ``jaxseat.sweep(model, accel, [freq], settings, "independent",
    solver=jaxseat.Shooting())`` solves: from equilibrium, no warm-up, one retry after
    ``ceil(transient_cycles)`` periods. Returns {"steps", "tangent_steps"} (vmappable)."""
    aux = model.prepare()
    orbit = jaxseat.shooting(
        model,
        jaxseat.Harmonic(freq, accel),
        model.initial_state(aux),
        settings,
        aux,
        warmup_cycles=0,
        retry_cycles=math.ceil(settings.transient_cycles),
    )
    return _counts(orbit)


def _one_way_counts(model, accel, freqs, settings: jaxseat.SteadyStateSettings) -> dict:
    """Step counts (per frequency, in the order of ``freqs``) of one shooting continuation sweep
    as ``jaxseat.sweep(..., solver=jaxseat.Shooting())`` runs it: each orbit starts from the previous one
    and its Broyden iteration from the previous monodromy; a failed point restarts the next from
    equilibrium with the last good monodromy."""
    aux = model.prepare()
    y_eq = model.initial_state(aux)
    retry = math.ceil(settings.transient_cycles)

    def orbit_at(f, y, mono=None):
        drive = jaxseat.Harmonic(f, accel)
        return jaxseat.shooting(
            model, drive, y, settings, aux, warmup_cycles=0, monodromy0=mono, retry_cycles=retry
        )

    first = orbit_at(freqs[0], y_eq)
    ok0 = (first.status == jaxseat.Status.OK) & first.converged
    carry0 = (jnp.where(ok0, first.y0, y_eq), first.stats["monodromy"])

    def step(carry, f):
        y, mono = carry
        orbit = orbit_at(f, y, mono)
        ok = (orbit.status == jaxseat.Status.OK) & orbit.converged
        carry = (jnp.where(ok, orbit.y0, y_eq), jnp.where(ok, orbit.stats["monodromy"], mono))
        return carry, _counts(orbit)

    _, rest = jax.lax.scan(step, carry0, freqs[1:])
    return jax.tree.map(lambda a, b: jnp.concatenate([a[None], b]), _counts(first), rest)


def sweep_counts(model, accel, freqs, settings: jaxseat.SteadyStateSettings, direction: str = "up") -> dict:
    """Step counts of the shooting continuation sweeps of ``jaxseat.sweep(model, accel, freqs,
    settings, direction, solver=jaxseat.Shooting())`` (``direction`` "up", "down" or "both").

    Returns {"steps", "tangent_steps"}, each with dims (direction, freq) as the sweep's leaves,
    the frequency axis in the order of ``freqs`` (vmappable)."""
    runs = {"up": ["up"], "down": ["down"], "both": ["up", "down"]}[direction]
    out = []
    for d in runs:
        c = _one_way_counts(model, accel, freqs if d == "up" else freqs[::-1], settings)
        out.append(c if d == "up" else jax.tree.map(lambda x: x[::-1], c))
    return jax.tree.map(lambda *xs: jnp.stack(xs), *out)


def rhs_evaluations(steps, tangent_steps, n_state: int) -> tuple[np.ndarray, np.ndarray]:
    """(primal, with tangents) RHS evaluations per steady state, as described in the module doc."""
    steps = np.asarray(steps, dtype=float)
    tangent = np.asarray(tangent_steps, dtype=float)
    return STAGES * steps, STAGES * (steps + n_state * tangent)
