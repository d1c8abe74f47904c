"""Harmonic balance in batches: the plain-JAX LU, the saddle test, the period check flag and the
two-pass (adaptive-H) independent sweep."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st_

import jaxseat
from jaxseat.engine import (
    STATUS_HB_UNVERIFIED,
    STATUS_OK,
    HarmonicBalanceSettings,
    harmonic_balance,
    shooting,
)
from jaxseat.engine._hb_linalg import _lu_sign, lu_factor, lu_solve

G = 9.81


@settings(max_examples=6, deadline=None)
@given(n=st_.sampled_from([1, 5, 33, 45]), seed=st_.integers(0, 2**31 - 1), k=st_.integers(1, 2))
def test_lu_solves_and_gives_the_determinant_sign(n, seed, k):
    """The plain-JAX LU with partial pivoting solves A x = b to roundoff and its sign equals
    numpy's sign det A (random dense matrices, also with a zero leading pivot; sizes on both sides of
    UNROLL_MAX = 40, the unrolled and the looped elimination; every size compiles anew)."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    if n > 1:
        a[0, 0] = 0.0  # forces a row swap
    b = rng.normal(size=(n, k))
    lu = lu_factor(jnp.asarray(a))
    x = np.asarray(lu_solve(lu, jnp.asarray(b)))
    assert np.max(np.abs(a @ x - b)) < 1e-9 * max(1.0, np.linalg.cond(a))
    assert float(_lu_sign(lu)) == np.sign(np.linalg.det(a))


@pytest.mark.slow  # ~40 s (compiles the H and 2H balances of the two-pass sweep); the default
# suite's test_non_converging_points_are_flagged_and_the_batch_returns covers the flagging
def test_truncated_orbit_is_flagged_and_the_independent_sweep_refines_it():
    """2.5 kg elastic block at 0.2 g. At 0.5 Hz the orbit has strong superharmonics (the block's
    ~3 Hz resonance is its 6th harmonic): H = 8 converges but fails the period check (defect
    4.5e-2 > defect_tol, |X_1| 2e-3 off), so it is flagged STATUS_HB_UNVERIFIED, not trusted. The
    independent sweep's second pass solves it at H = 16 (and 3.0 Hz, which Newton from the linear
    response cannot reach in 12 iterations, with the homotopies): every point OK, |X_1| within
    1e-5 of tight shooting (measured 4e-7), harmonics_used 16 only where needed."""
    model = jaxseat.FoamBlock(2.5, 10.0)
    st = jaxseat.SteadyStateSettings(harmonics=2)
    accel = jnp.asarray(0.2 * G)
    hb = HarmonicBalanceSettings(floquet="none")
    one = jax.jit(harmonic_balance, static_argnums=(2, 3))(model, jaxseat.Harmonic(0.5, accel), st, hb)
    assert int(one.status) == STATUS_HB_UNVERIFIED and bool(one.converged)
    assert float(one.period_defect) > hb.defect_tol
    assert not bool(one.to_steady_state().converged)
    freqs = jnp.asarray([0.5, 3.0, 5.0])
    out = jax.jit(
        lambda: jaxseat.sweep(model, accel, freqs, st, "independent", method="harmonic_balance", hb=hb)
    )()
    tight = jaxseat.SteadyStateSettings(harmonics=2, rtol=1e-12, atol=1e-14)
    ref = jax.jit(jax.vmap(lambda f: shooting(model, jaxseat.Harmonic(f, accel), settings=tight)))(freqs)
    assert np.asarray(out.status).tolist() == [[STATUS_OK] * 3]
    assert np.asarray(out.harmonics_used).tolist() == [[16, 16, 8]]
    a, b = np.abs(np.asarray(out.coeffs[0, :, 0, 1])), np.abs(np.asarray(ref.coeffs[:, 0, 1]))
    assert np.max(np.abs(a - b) / b) < 1e-5, a / b - 1
    assert float(np.max(out.period_defect)) < hb.defect_tol


def test_neighbour_starts_pick_the_nearest_converged_frequency_of_the_row():
    """The second pass restarts an unconverged point from the converged point of its own row
    nearest in frequency (unsorted frequencies; a row with none keeps its own coefficients)."""
    from jaxseat.engine._hb_sweep import neighbour_starts

    freqs = jnp.asarray([3.0, 1.0, 2.0, 5.0, 4.2])
    status = jnp.asarray([[5, 0, 5, 6, 5], [5, 5, 5, 5, 5]])  # 6 (unverified) did converge
    coeffs = jnp.arange(10.0).reshape(2, 5, 1, 1) * jnp.ones((1, 1, 3, 2))
    got = np.asarray(neighbour_starts(coeffs, status, freqs))[..., 0, 0]
    # row 0: 3.0 -> 1.0 (|2.0|) vs 5.0 (|2.0|): the lower one; 2.0 -> 1.0; 4.2 -> 5.0
    assert got[0].tolist() == [1.0, 1.0, 1.0, 3.0, 3.0]
    assert got[1].tolist() == [5.0, 6.0, 7.0, 8.0, 9.0]
