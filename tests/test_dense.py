"""The plain-JAX small solves (general LU, SPD elimination, bordered Schur solve) against LAPACK (numpy),
under vmap and in both differentiation modes."""

import jax
import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from jaxseat.engine import solve_bordered, solve_small, solve_spd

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


@settings(max_examples=12, deadline=None)  # a few sizes: each new shape compiles anew
@given(n=st.sampled_from([1, 5, 8]), k=st.sampled_from([1, 2]), seed=st.integers(0, 2**31 - 1))
def test_spd_and_bordered_solves_match_lapack(n, k, seed):
    """solve_spd on an SPD matrix and solve_bordered on [A −U; Vᵀ 0], one and several right-hand
    sides, against numpy's LAPACK on the assembled systems."""
    rng = np.random.default_rng(seed)
    l = rng.normal(size=(n, n))
    a = l @ l.T + n * np.eye(n)
    b = rng.normal(size=(n, k))
    np.testing.assert_allclose(
        np.asarray(jax.jit(solve_spd)(jnp.asarray(a), jnp.asarray(b))),
        np.linalg.solve(a, b),
        rtol=1e-11,
        atol=1e-13,
    )
    m = min(k, n)  # border rows
    u, v = rng.normal(size=(n, m)), rng.normal(size=(n, m))
    big = np.block([[a, -u], [v.T, np.zeros((m, m))]])
    r, c = rng.normal(size=(n, 2)), rng.normal(size=(m, 2))
    want = np.linalg.solve(big, np.concatenate([r, c]))
    x, lam = jax.jit(solve_bordered)(*(jnp.asarray(z) for z in (a, u, v, r, c)))
    cond = np.linalg.cond(big)
    np.testing.assert_allclose(np.asarray(x), want[:n], rtol=0, atol=1e-13 * cond * (1 + np.abs(want).max()))
    np.testing.assert_allclose(
        np.asarray(lam), want[n:], rtol=0, atol=1e-13 * cond * (1 + np.abs(want).max())
    )
    x1, lam1 = jax.jit(solve_bordered)(*(jnp.asarray(z) for z in (a, u, v, r[:, 0], c[:, 0])))
    np.testing.assert_allclose(np.asarray(x1), np.asarray(x)[:, 0], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(np.asarray(lam1), np.asarray(lam)[:, 0], rtol=1e-13, atol=1e-15)


def test_complex_and_unrolled_small_solves():
    """The linear shortcut solves complex systems; unrolling changes the program, not the result."""
    rng = np.random.default_rng(3)
    a = rng.normal(size=(9, 9)) + 1j * rng.normal(size=(9, 9))
    b = rng.normal(size=9) + 1j * rng.normal(size=9)
    want = np.linalg.solve(a, b)
    got = np.asarray(jax.jit(solve_small)(jnp.asarray(a), jnp.asarray(b)))
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-13)
    unrolled = np.asarray(
        jax.jit(lambda a, b: solve_small(a, b, unroll=True))(jnp.asarray(a), jnp.asarray(b))
    )
    np.testing.assert_allclose(unrolled, got, rtol=1e-14, atol=1e-15)


def test_bordered_solve_differentiates_as_lapack():
    rng = np.random.default_rng(4)
    l = rng.normal(size=(5, 5))
    a = jnp.asarray(l @ l.T + 5 * np.eye(5))
    u = jnp.asarray(rng.normal(size=(5, 1)))
    r = jnp.asarray(rng.normal(size=5))

    def ours(s):
        x, lam = solve_bordered(a * s, u, u, r, jnp.ones(1))
        return jnp.concatenate([x, lam])

    def lapack(s):
        big = jnp.block([[a * s, -u], [u.T, jnp.zeros((1, 1))]])
        return jnp.linalg.solve(big, jnp.concatenate([r, jnp.ones(1)]))

    for diff in (jax.jacfwd, jax.jacrev):
        np.testing.assert_allclose(
            np.asarray(jax.jit(diff(ours))(1.3)),
            np.asarray(jax.jit(diff(lapack))(1.3)),
            rtol=1e-11,
            atol=1e-13,
        )
