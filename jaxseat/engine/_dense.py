"""Small dense linear solves in plain JAX ops: no LAPACK custom call, and programs that trace
small (every elimination is one ``fori_loop`` body in the jaxpr, whatever the size).

No LAPACK: jaxlib 0.10 runs a batched ``jnp.linalg.solve`` on CPU as LAPACK ``getrf`` spread over
XLA's intra-op thread pool; when two such batched factorizations run at once (independent
operations of one compiled program, e.g. a vmapped equation of motion inside an integrator) each
waits for tasks queued behind the other, and on a 2-core machine the program deadlocks (every pool
thread blocked in ``ParallelBatchMap``, no CPU used). OpenBLAS threads for n ≥ 33 also make tiny
factorizations far slower on a loaded machine (docs: performance).

Loops: a Python loop over the rows would grow the jaxpr as n² equations, traced again by every
program that calls the equations of motion. A ``fori_loop`` keeps one body; ``unroll=True`` has
XLA unroll it when lowering, which for the seat's 5–7 rows both compiles and runs faster than the
rolled loop (figures in docs: performance, compile cost). Under ``vmap`` the loops batch; both
differentiation modes go through them.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float


def lu_factor(a: Float[Array, "n n"], unroll: bool = False):
    """LU with partial pivoting: (LU packed, row permutation, sign det P), n rank-1 updates in a
    ``fori_loop`` (``unroll``: unrolled when lowered, for a handful of rows). An elimination
    unrolled over the static size ran the foam-block 10⁴ grid 8–12 % faster but compiled 26 s
    longer (first call 77 s against 51 s)."""
    n = a.shape[-1]
    rows = jnp.arange(n)

    def body(k, c):
        a, perm, sign = c
        p = jnp.argmax(jnp.where(rows >= k, jnp.abs(a[:, k]), -1.0))
        swap = jnp.where(rows == k, p, jnp.where(rows == p, k, rows))
        a, perm = a[swap], perm[swap]
        sign = jnp.where(p != k, -sign, sign)
        below = rows > k
        lk = jnp.where(below, a[:, k] / a[k, k], 0.0)
        a = a - jnp.outer(lk, jnp.where(below, a[k], 0.0))
        a = a.at[:, k].set(jnp.where(below, lk, a[:, k]))
        return a, perm, sign

    return jax.lax.fori_loop(0, n, body, (a, rows, jnp.ones((), a.dtype)), unroll=unroll)


def lu_solve(lu, b: Array, unroll: bool = False) -> Array:
    """x with A x = b (b of shape (n,) or (n, k)) from ``lu_factor``'s result, by forward and
    back substitution in ``fori_loop``s (XLA's triangular solve on CPU is BLAS trsm, see above)."""
    mat, perm, _ = lu
    n = mat.shape[-1]
    cols = jnp.arange(n)
    y = b[perm]

    def fwd(i, y):  # unit lower triangle
        return y.at[i].add(-jnp.where(cols < i, mat[i], 0.0) @ y)

    def bwd(j, x):
        i = n - 1 - j
        return x.at[i].set((x[i] - jnp.where(cols > i, mat[i], 0.0) @ x) / mat[i, i])

    y = jax.lax.fori_loop(0, n, fwd, y, unroll=unroll)
    return jax.lax.fori_loop(0, n, bwd, y, unroll=unroll)


def solve_small(a: Float[Array, "n n"], b: Array, unroll: bool = False) -> Array:
    """x with a x = b (b of shape (n,) or (n, k)) for a general small a, by LU with partial
    pivoting (``lu_factor``); as accurate as LAPACK's ``getrf``/``getrs``. ``unroll``: the
    loops unrolled when lowered (for a handful of rows: smaller and faster to compile there)."""
    return lu_solve(lu_factor(a, unroll), b, unroll)


def solve_spd(a: Float[Array, "n n"], b: Array) -> Array:
    """x with a x = b for a symmetric positive definite a (b of shape (n,) or (n, k)), by
    Gauss–Jordan elimination without pivoting (stable for SPD a) in one ``fori_loop`` of n
    rank-1 updates of the augmented matrix [a | b]."""
    n = a.shape[-1]
    aug = jnp.concatenate([a, b.reshape(n, -1)], axis=1)
    rows = jnp.arange(n)

    def body(k, m):
        pivot_row = m[k] / m[k, k]
        col = m[:, k] - (rows == k).astype(m.dtype)  # row k becomes the scaled pivot row
        return m - col[:, None] * pivot_row[None, :]

    return jax.lax.fori_loop(0, n, body, aug, unroll=True)[:, n:].reshape(b.shape)


def solve_bordered(
    a: Float[Array, "n n"], u: Float[Array, "n k"], v: Float[Array, "n k"], r: Array, c: Array
) -> tuple[Array, Array]:
    """(x, λ) of the bordered system ``[a −u; vᵀ 0] [x; λ] = [r; c]``, a symmetric positive definite.

    By the Schur complement on the k border rows: ``a [y_r y_u] = [r u]`` (one ``solve_spd``),
    then (vᵀ y_u) λ = c − vᵀ y_r and x = y_r + y_u λ. ``r`` (n,) or (n, m) and ``c`` (k,) or (k, m):
    several right-hand sides at once. Meant for k ≪ n (here one floor constraint)."""
    n, k = u.shape
    many = r.ndim == 2
    rr, cc = (r, c) if many else (r[:, None], c[:, None])
    y = solve_spd(a, jnp.concatenate([rr, u], axis=1))
    y_r, y_u = y[:, : rr.shape[1]], y[:, rr.shape[1] :]
    schur = v.T @ y_u
    rhs = cc - v.T @ y_r
    lam = rhs / schur if k == 1 else solve_small(schur, rhs)
    x = y_r + y_u @ lam
    return (x, lam) if many else (x[:, 0], lam[:, 0])
