"""Small dense linear solves in plain JAX ops (no LAPACK call).

jaxlib 0.10 runs a batched ``jnp.linalg.solve`` on CPU as LAPACK ``getrf`` spread over XLA's
intra-op thread pool; when two such batched factorizations run at once (independent operations of
one compiled program, e.g. a vmapped equation of motion inside an integrator) each waits for tasks
queued behind the other, and on a 2-core machine the program deadlocks (seen in seat rides: every
pool thread blocked in ``ParallelBatchMap``, no CPU used). The equations of motion solve a system
of a handful of unknowns, which Gaussian elimination unrolled over the static size does in a few
vectorized operations: no custom call, batched by ``vmap``, differentiable in both modes.
"""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array, Float


def solve_small(a: Float[Array, "n n"], b: Float[Array, " n"]) -> Float[Array, " n"]:
    """x with a x = b, by Gaussian elimination with partial pivoting unrolled over the static size
    n (meant for n ≲ 16: the program grows as n²); as accurate as LAPACK's ``getrf``/``getrs``."""
    n = a.shape[-1]
    m = jnp.concatenate([a, b[:, None]], axis=1)
    rows = jnp.arange(n)
    for k in range(n):
        p = jnp.argmax(jnp.where(rows >= k, jnp.abs(m[:, k]), -1.0))
        swap = jnp.where(rows == k, p, jnp.where(rows == p, k, rows))
        m = m[swap]
        factor = jnp.where(rows > k, m[:, k] / m[k, k], 0.0)
        m = m - factor[:, None] * m[k][None, :]
    x = jnp.zeros(n, m.dtype)
    for i in reversed(range(n)):
        x = x.at[i].set((m[i, n] - m[i, i + 1 : n] @ x[i + 1 :]) / m[i, i])
    return x
