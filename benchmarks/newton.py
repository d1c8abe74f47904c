#!/usr/bin/env python
"""Shooting's Newton against ``optimistix.Newton`` on the same period-map residual: why the
engine keeps one iteration loop of its own (``jaxseat.engine`` runs every Newton-type solve
through it) instead of ``optimistix.root_find``.

The 2.5 kg foam block (c = 10 N s/m, 0.2 g, 3.0 Hz) in its two variants: viscoelastic (the Prony
states are driven, M − I is regular) and elastic + damper (the two Prony states are never driven,
so M − I has two zero rows: the Jacobian is singular, the orbit still unique in the driven
states). From the state after 10 periods from equilibrium, r(y) = Φ_T(y) − y = 0 is solved by

- ``jaxseat.shooting(..., update="newton", warmup_cycles=0)``: least-squares Newton steps, so the
  neutral directions get no step; timed as the whole solve (with its final monodromy, the
  implicit-function step and the sampled orbit, about two more periods than the iteration);
- ``optimistix.root_find`` with ``optimistix.Newton`` and its default linear solver (LU), and
  with ``lineax.SVD()`` (least squares), at rtol 1e-10 / atol 1e-12 on the step (jaxseat: |r| ≤
  1e-10 (1 + |y|) on the residual), and with SVD at rtol 1e-7 / atol 1e-9. Optimistix's test is on
  the Newton step, which the integrator's own error (rtol 1e-9) keeps from falling below about
  1e-9 relative: the tight variants run to ``max_steps``.

Prints per case and method: converged, Newton iterations, |r| at the result, jaxpr equations,
compile and run seconds, and the run-time ratio of each optimistix variant to jaxseat's, measured
in this process. Run ``python benchmarks/newton.py``.
"""

from __future__ import annotations

import jax

jax.config.update("jax_enable_x64", True)

import time  # noqa: E402

import jax.numpy as jnp  # noqa: E402
import lineax as lx  # noqa: E402
import optimistix as optx  # noqa: E402

import jaxseat  # noqa: E402

FREQ, ACCEL = 3.0, 0.2 * jaxseat.G  # Hz, m/s²
SETTINGS = jaxseat.SteadyStateSettings(harmonics=2, rtol=1e-9, atol=1e-11)


def count_equations(jaxpr) -> int:
    """jaxpr equations, counted into sub-jaxprs (loop bodies, nested jits)."""
    n = 0
    for eqn in jaxpr.eqns:
        n += 1
        for p in eqn.params.values():
            for sub in p if isinstance(p, (list, tuple)) else (p,):
                inner = getattr(sub, "jaxpr", sub)
                if hasattr(inner, "eqns"):
                    n += count_equations(inner)
    return n


def timed(fn, *args):
    """(result, equations, compile s, run s: the best of three calls)."""
    eqns = count_equations(jax.make_jaxpr(fn)(*args).jaxpr)
    t0 = time.perf_counter()
    compiled = jax.jit(fn).lower(*args).compile()
    t_compile = time.perf_counter() - t0
    runs = []
    for _ in range(3):
        t0 = time.perf_counter()
        out = jax.block_until_ready(compiled(*args))
        runs.append(time.perf_counter() - t0)
    return out, eqns, t_compile, min(runs)


def case(viscoelastic: bool) -> None:
    model = jaxseat.FoamBlock(2.5, 10.0, viscoelastic=viscoelastic)
    drive = jaxseat.Harmonic(FREQ, ACCEL)
    aux = model.prepare()
    _, y_start, _, _ = jaxseat.integrate(model, drive, model.initial_state(aux), 10.0 / FREQ, SETTINGS, aux)

    def residual(y, args=None):
        _, y_end, _, _ = jaxseat.integrate(model, drive, y, 1.0 / FREQ, SETTINGS, aux)
        return y_end - y

    def ours(y):
        orbit = jaxseat.shooting(
            model, drive, y, SETTINGS, aux, warmup_cycles=0, update="newton", max_iterations=12
        )
        return orbit.y0, orbit.converged, orbit.iterations

    def theirs(linear_solver, rtol=1e-10, atol=1e-12):
        def solve(y):
            solver = optx.Newton(rtol=rtol, atol=atol, linear_solver=linear_solver)
            sol = optx.root_find(residual, solver, y, throw=False, max_steps=12)
            return sol.value, sol.result == optx.RESULTS.successful, sol.stats["num_steps"]

        return solve

    label = "viscoelastic (M - I regular)" if viscoelastic else "elastic + damper (M - I singular)"
    print(
        f"\n{label}: {model.initial_state(aux).shape[0]} states, start |r| = "
        f"{float(jnp.linalg.norm(residual(y_start))):.2e}"
    )
    cols = ("conv", 5), ("iters", 5), ("|r|", 9), ("eqns", 6), ("compile s", 9), ("run s", 7), ("ratio", 6)
    print(f"{'method':30s} " + " ".join(f"{c:>{w}s}" for c, w in cols))
    base = None
    for name, fn in (
        ("jaxseat.shooting (lstsq)", ours),
        ("optimistix.Newton (LU)", theirs(lx.AutoLinearSolver(well_posed=True))),
        ("optimistix.Newton (SVD)", theirs(lx.SVD())),
        ("optimistix.Newton (SVD, 1e-7)", theirs(lx.SVD(), 1e-7, 1e-9)),
    ):
        (y, conv, iters), eqns, t_c, t_r = timed(fn, y_start)
        r = float(jnp.linalg.norm(residual(y)))
        base = t_r if base is None else base
        print(
            f"{name:30s} {str(bool(conv)):>5s} {int(iters):5d} {r:9.2e} {eqns:6d} {t_c:9.2f} "
            f"{t_r:7.3f} {t_r / base:6.2f}"
        )


if __name__ == "__main__":
    case(True)
    case(False)
