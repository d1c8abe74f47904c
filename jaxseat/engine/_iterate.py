"""The package's one iteration loop: a ``lax.while_loop`` over a method's step, with typed state,
so every iterative solve (shooting's Newton and Broyden updates, the balance's damped Newton, both
continuation correctors, the transient method's windows; outside the engine the seat's statics,
its calibration's peak refinement and the foam identification) shares one loop, one stop rule and
one iteration count.

A method supplies only its step (linearize, solve, test): shooting's least-squares step on the
period map (or a Broyden secant update), the balance's damped step with its factorized Jacobian,
a corrector's bordered step, one more transient window. The loop stops at the first of: the
step's convergence test passed, the step failed (a failed integration, a non-finite iterate), or
``max_iterations``.

Why not ``optimistix.Newton``: the balance's step is its block-eliminated factorization (whose
sign of det J is the saddle test), a corrector's its bordered system (whose last factorization
gives the tangent), the transient's a fixed-point update; the tests are on the residual against
the integrator's noise floor, not on the step. ``benchmarks/newton.py`` measures shooting alone:
there ``optimistix.Newton`` with an SVD solve and a tolerance matched to the integrator does as
well, with LU it gives NaN on the elastic block's singular M − I, and with a tight step tolerance
it runs to ``max_steps``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool, Int, PyTree


class IterationState(eqx.Module):
    """State of ``iterate``: the iterate and what the last step found.

    Attributes:
        i: iterations counted so far (int32).
        x: the iterate (any pytree).
        done: the convergence test passed (``x`` is the converged iterate).
        ok: the last step succeeded (its integration, a finite iterate); False stops the loop.
        info: what the last step reports (a Jacobian, a factorization, accumulated solver steps).
    """

    i: Int[Array, ""]
    x: PyTree
    done: Bool[Array, ""]
    ok: Bool[Array, ""]
    info: PyTree


def iterate(
    step: Callable[[IterationState], tuple[PyTree, Any, Any, PyTree]],
    x0: PyTree,
    info0: PyTree,
    max_iterations: Int[ArrayLike, ""],
    *,
    done0: Bool[ArrayLike, ""] = False,
    ok0: Bool[ArrayLike, ""] = True,
    count_converged: bool = True,
    fixed: bool = False,
) -> IterationState:
    """Iterate ``step`` from ``x0`` while the iterate is not converged, the last step succeeded
    and fewer than ``max_iterations`` (may be traced) iterations were counted.

    Args:
        step: ``step(state) -> (x_next, done, ok, info)``: the next iterate, whether it passes
            the convergence test (a Newton step tests ``state.x`` and returns it unchanged when it
            passes; a secant or fixed-point step tests the new iterate), the step's success and
            its report (same structure and dtypes as ``info0``).
        info0: the report before any step (its shapes and dtypes fix the loop state).
        done0, ok0: the test and the success at ``x0`` (a known residual; a failed warm-up
            ends the loop before it starts).
        count_converged: count the iteration that only finds ``done`` (True: every linearization
            counts; False: only the steps taken).
        fixed: take exactly ``max_iterations`` steps in a ``fori_loop``, with no stopping rule
            (``done`` and ``ok`` are recorded, not acted on): a fixed-count iteration, reverse-mode
            differentiable (a ``while_loop`` is not).
    """
    dt = jnp.int32

    def cond(s: IterationState):
        return (s.i < max_iterations) & ~s.done & s.ok

    def body(s: IterationState) -> IterationState:
        x, done, ok, info = step(s)
        inc = jnp.ones((), dt) if count_converged else (~done).astype(dt)
        return IterationState(i=s.i + inc, x=x, done=jnp.asarray(done), ok=jnp.asarray(ok), info=info)

    init = IterationState(
        i=jnp.zeros((), dt),
        x=x0,
        done=jnp.asarray(done0, bool),
        ok=jnp.asarray(ok0, bool),
        info=info0,
    )
    if fixed:
        return jax.lax.fori_loop(0, max_iterations, lambda _, s: body(s), init)
    return jax.lax.while_loop(cond, body, init)


def zeros_like_output(fn, *args) -> PyTree:
    """Zeros shaped like ``fn(*args)`` (traced abstractly: no work), for a loop's first state."""
    return jax.tree.map(lambda s: jnp.zeros(s.shape, s.dtype), jax.eval_shape(fn, *args))
