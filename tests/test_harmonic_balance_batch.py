"""Harmonic balance in batches: the plain-JAX LU, the saddle test, the period check flag and the
two-pass (adaptive-H) independent sweep."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st_

import jaxseat
from jaxseat.engine import (
    HarmonicBalance,
    Status,
    harmonic_balance,
    shooting,
)
from jaxseat.engine._harmonic_balance import masked_orbit
from jaxseat.engine._hb_linalg import _lu_sign, lu_factor, lu_solve

G = 9.81


@settings(max_examples=6, deadline=None)
@given(n=st_.sampled_from([1, 5, 17, 33, 45]), seed=st_.integers(0, 2**31 - 1), k=st_.integers(1, 2))
def test_lu_solves_and_gives_the_determinant_sign(n, seed, k):
    """The plain-JAX LU with partial pivoting solves A x = b to roundoff and its sign equals
    numpy's sign det A (random dense matrices, also with a zero leading pivot; sizes drawn
    from 1 to 45, the foam block's blocks at H = 8 and 2H (17, 33) among them; every size compiles
    once)."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    if n > 1:
        a[0, 0] = 0.0  # forces a row swap
    b = rng.normal(size=(n, k))
    x, sign = _lu_jit(jnp.asarray(a), jnp.asarray(b))
    assert np.max(np.abs(a @ np.asarray(x) - b)) < 1e-9 * max(1.0, np.linalg.cond(a))
    assert float(sign) == np.sign(np.linalg.det(a))


@jax.jit
def _lu_jit(a, b):
    """Solve and sign in one program: op by op, the unrolled elimination compiled every slice
    shape on its own (35 s at n = 33, against 3 s jitted)."""
    lu = lu_factor(a)
    return lu_solve(lu, b), _lu_sign(lu)


@pytest.mark.slow  # ~40 s (compiles the H and 2H balances of the two-pass sweep); the default
# suite's test_non_converging_points_are_flagged_and_the_batch_returns covers the flagging
def test_truncated_orbit_is_flagged_and_the_independent_sweep_refines_it():
    """2.5 kg elastic block at 0.2 g. At 0.5 Hz the orbit has strong superharmonics (the block's
    ~3 Hz resonance is its 6th harmonic): H = 8 converges but fails the period check (defect
    4.5e-2 > defect_tol, |X_1| 2e-3 off), so it is flagged Status.HB_UNVERIFIED, not trusted. The
    independent sweep's second pass solves it at H = 16 (and 3.0 Hz, which Newton from the linear
    response cannot reach in 12 iterations, with the homotopies): every point OK, |X_1| within
    1e-5 of tight shooting (measured 4e-7), harmonics_used 16 only where needed."""
    model = jaxseat.FoamBlock(2.5, 10.0)
    st = jaxseat.SteadyStateSettings(harmonics=2)
    accel = jnp.asarray(0.2 * G)
    hb = HarmonicBalance(floquet="none")
    one = jax.jit(harmonic_balance, static_argnums=(2, 3))(model, jaxseat.Harmonic(0.5, accel), st, hb)
    assert int(one.status) == Status.HB_UNVERIFIED and bool(one.converged)
    assert float(one.stats["period_defect"]) > hb.defect_tol
    assert not bool(masked_orbit(one).converged)
    freqs = jnp.asarray([0.5, 3.0, 5.0])
    out = jax.jit(lambda: jaxseat.sweep(model, accel, freqs, st, "independent", solver=hb))()
    tight = jaxseat.SteadyStateSettings(harmonics=2, rtol=1e-12, atol=1e-14)
    ref = jax.jit(jax.vmap(lambda f: shooting(model, jaxseat.Harmonic(f, accel), settings=tight)))(freqs)
    assert np.asarray(out.status).tolist() == [[Status.OK] * 3]
    assert np.asarray(out.stats["harmonics_used"]).tolist() == [[16, 16, 8]]
    a, b = np.abs(np.asarray(out.coeffs[0, :, 0, 1])), np.abs(np.asarray(ref.coeffs[:, 0, 1]))
    assert np.max(np.abs(a - b) / b) < 1e-5, a / b - 1
    assert float(np.max(out.stats["period_defect"])) < hb.defect_tol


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


def test_budgets_below_one_are_refused():
    model, drive = jaxseat.FoamBlock(2.5, 10.0), jaxseat.Harmonic(3.0, 0.1 * G)
    for kw in ({"iterations": 0}, {"attempts": 0}):
        with pytest.raises(ValueError, match=f"{next(iter(kw))} = 0 must be >= 1"):
            harmonic_balance(model, drive, **kw)


@pytest.mark.slow  # ~20 s (three compiles of the solve with all its retries); run by .ci/run
def test_traced_budgets_give_the_results_of_the_static_settings():
    """The sweeps' re-solve stages run one compiled solve for their quick and full phases: its
    ``iterations`` / ``attempts`` (traced) must give exactly the results of the static settings
    they stand for (quick: the first pass's 12 iterations, no retries; full: every attempt). The
    2.5 kg block at 0.2 g, started from the equilibrium; at 3.0 Hz Newton fails at H = 4, so
    there the two budgets differ."""
    model = jaxseat.FoamBlock(2.5, 10.0)
    st = jaxseat.SteadyStateSettings(harmonics=2)
    hb = HarmonicBalance(harmonics=4, samples=16, floquet="none", verify=False)
    quick_hb = dataclasses.replace(hb, max_iterations=12, retry=False, homotopy=0)
    accel = jnp.asarray(0.2 * G)
    freqs = jnp.asarray([1.0, 3.0, 5.0])
    y_eq = jnp.zeros((2 * hb.harmonics + 1, model.initial_state(model.prepare()).shape[0]))

    def solve(hb_, **budget):
        def one(f):
            o = harmonic_balance(model, jaxseat.Harmonic(f, accel), st, hb_, start=y_eq, **budget)
            return o.status, o.iterations, o.coeffs

        return jax.vmap(one)(freqs)

    traced = jax.jit(lambda it, tries: solve(hb, iterations=it, attempts=tries))
    static_quick, static_full = jax.jit(lambda: solve(quick_hb))(), jax.jit(lambda: solve(hb))()
    for got, want in ((traced(12, 1), static_quick), (traced(30, 1 << 20), static_full)):
        assert np.asarray(got[0]).tolist() == np.asarray(want[0]).tolist()
        assert np.asarray(got[1]).tolist() == np.asarray(want[1]).tolist()
        np.testing.assert_allclose(np.asarray(got[2]), np.asarray(want[2]), rtol=1e-12, atol=0)
    # 3.0 Hz does not converge at H = 4: the quick budget stops after its 12 iterations, the full
    # one runs through the retry and both homotopies
    assert np.asarray(static_quick[0]).tolist() == np.asarray(static_full[0]).tolist() == [0, 5, 0]
    assert int(static_quick[1][1]) == 12 and int(static_full[1][1]) > 100  # measured 229


@pytest.mark.slow  # ~30 s: three compiled sweeps
def test_continuation_grid_equals_one_sweep_per_model():
    """``sweep_grid(..., "both", method="harmonic_balance")`` over two blocks and levels equals
    ``sweep`` of each member: the chains run as one vmap over batch × direction and the 2H stage
    is compacted over the whole grid, so a wrong lane index or flip would mix members. Same
    statuses and harmonics used; coefficients within 1e-9 of each member's largest (batched and
    unbatched programs differ only by rounding). H = 4 leaves some orbits over the period-check
    tolerance, so the 2H stage runs."""
    freqs = jnp.asarray([2.6, 2.9, 3.2, 3.5])
    masses, levels = jnp.asarray([2.5, 1.83]), jnp.asarray([0.2, 0.1]) * G
    models = jax.vmap(lambda m: jaxseat.FoamBlock(m, 10.0))(masses)
    st = jaxseat.SteadyStateSettings(harmonics=2)
    hb = HarmonicBalance(harmonics=4, samples=32, floquet="none")
    grid = jax.jit(lambda: jaxseat.sweep_grid(models, levels, freqs, st, "both", solver=hb))()
    assert set(np.asarray(grid.stats["harmonics_used"]).ravel()) == {4, 8}  # the 2H stage ran
    run = jax.jit(lambda m, a: jaxseat.sweep(jaxseat.FoamBlock(m, 10.0), a, freqs, st, "both", solver=hb))
    for i in range(2):
        one = run(masses[i], levels[i])
        np.testing.assert_array_equal(np.asarray(grid.status[i]), np.asarray(one.status))
        np.testing.assert_array_equal(
            np.asarray(grid.stats["harmonics_used"][i]), np.asarray(one.stats["harmonics_used"])
        )
        c = np.nan_to_num(np.asarray(one.coeffs))
        np.testing.assert_allclose(
            np.nan_to_num(np.asarray(grid.coeffs[i])), c, rtol=0, atol=1e-9 * np.abs(c).max()
        )
