"""The plain-JAX small solve of the equations of motion against LAPACK (numpy), with pivoting,
under vmap and in both differentiation modes."""

import jax
import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from jaxseat.engine import solve_small

_solve = jax.jit(solve_small)  # one compile per size


@settings(max_examples=25, deadline=None)
@given(n=st.integers(1, 9), seed=st.integers(0, 2**31 - 1))
def test_solve_small_matches_lapack(n, seed):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(n, n)), rng.normal(size=n)
    if n > 1:
        a[0, 0] = 0.0  # the first pivot must come from another row
    want = np.linalg.solve(a, b)
    got = np.asarray(_solve(jnp.asarray(a), jnp.asarray(b)))
    cond = np.linalg.cond(a)
    assert np.linalg.norm(got - want) <= 1e-13 * cond * max(1.0, np.linalg.norm(want))


def test_bordered_system_batched_and_differentiated():
    # the seat's shape: [M −Bᵀ; B 0] with M symmetric positive definite (zero last diagonal)
    rng = np.random.default_rng(1)
    l = rng.normal(size=(6, 6))
    mass = l @ l.T + 6 * np.eye(6)
    bvec = rng.normal(size=6)
    mat = np.block([[mass, -bvec[:, None]], [bvec[None], np.zeros((1, 1))]])
    rhs = rng.normal(size=(5, 7))
    got = jax.jit(jax.vmap(solve_small, in_axes=(None, 0)))(jnp.asarray(mat), jnp.asarray(rhs))
    np.testing.assert_allclose(np.asarray(got), np.linalg.solve(mat, rhs.T).T, rtol=1e-12, atol=1e-14)

    def f(s, fn):  # a parameter that scales the mass block
        m = jnp.asarray(mat).at[:6, :6].multiply(s)
        return fn(m, jnp.asarray(rhs[0]))

    for diff in (jax.jacfwd, jax.jacrev):
        np.testing.assert_allclose(
            np.asarray(jax.jit(diff(lambda s: f(s, solve_small)))(1.3)),
            np.asarray(jax.jit(diff(lambda s: f(s, jnp.linalg.solve)))(1.3)),
            rtol=1e-11,
            atol=1e-13,
        )
