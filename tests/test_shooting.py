"""Shooting (Newton on the period map) against long transient integration and closed forms."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat
from jaxseat.engine._shooting import shooting

TIGHT = dict(harmonics=3, rtol=1e-11, atol=1e-13)


@pytest.mark.slow  # ~17 s; shooting against harmonic balance and Floquet tests stay in the default suite
def test_shooting_matches_long_transient_with_creep():
    """Viscoelastic block (creep time ~10 s) at 0.05 g, 5.5 Hz: shooting and a 12-τ transient
    agree on harmonics 1–3 within 1e-6 of the harmonic-1 amplitude (measured 4.9e-9; 7 secant
    iterations, 5.2 k solver steps of which 640 carry tangents, against 213 k)."""
    model = jaxseat.FoamBlock(2.5, 12.0, viscoelastic=True)
    drive = jaxseat.Harmonic(jnp.asarray(5.5), jnp.asarray(0.05 * 9.81))
    orbit = jax.jit(lambda: shooting(model, drive, settings=jaxseat.SteadyStateSettings(**TIGHT)))()
    ref_settings = jaxseat.SteadyStateSettings(
        **TIGHT, tol=1e-10, transient_time_constants=12.0, max_windows=40
    )
    ref = jax.jit(lambda: jaxseat.steady_state(model, drive, settings=ref_settings))()
    a, b = np.abs(np.asarray(orbit.coeffs[0, 1:])), np.abs(np.asarray(ref.coeffs[0, 1:]))
    assert np.max(np.abs(a - b)) / b[0] < 1e-6
    assert bool(orbit.converged) and bool(orbit.stats["stable"]) and int(orbit.iterations) <= 8
    # The creep mode gives a multiplier just inside the unit circle.
    assert 0.9 < float(orbit.stats["floquet_max"]) < 1.0


def test_floquet_multipliers_of_a_nearly_linear_block():
    """At 1e-5 g the elastic block is linear: its two multipliers have modulus e^{-(c/2m) T}."""
    c, m, f = 10.0, 2.5, 3.0
    model = jaxseat.FoamBlock(m, c)
    drive = jaxseat.Harmonic(jnp.asarray(f), jnp.asarray(1e-5 * 9.81))
    orbit = jax.jit(lambda: shooting(model, drive, settings=jaxseat.SteadyStateSettings(**TIGHT)))()
    mods = np.sort(np.abs(np.asarray(orbit.stats["multipliers"])))
    expected = np.exp(-(c / (2 * m)) / f)
    # The two Prony states are inert (viscoelastic = 0): neutral multipliers, exactly 1.
    np.testing.assert_allclose(mods[:2], expected, rtol=1e-6)
    np.testing.assert_allclose(mods[2:], 1.0, rtol=1e-12)
    assert bool(orbit.stats["stable"]) and bool(orbit.converged)


@pytest.mark.slow  # ~27 s CPU on one core; run by .ci/run with the slow tests
def test_run_with_shooting_matches_transient_and_reports_stability():
    """`[sweep] method = "shooting"` through run(): same amplitudes as the transient method
    (elastic block, up sweep), plus `stable` and `floquet_max` per point; unknown methods fail."""
    import pytest

    from jaxseat import ConfigError

    base = {
        "model": "foam_block",
        "foam_block": {"mass": 2.5, "damping": 12.0},
        "excitation": {"accel_g": 0.05},
        "sweep": {"freq_hz": [2.5, 3.5, 4.5], "direction": "up", "harmonics": 2},
        "steady_state": {"rtol": 1e-10, "atol": 1e-12, "tol": 1e-9, "max_windows": 30},
        "run": {"progress": False},
    }
    tr = jaxseat.run(base)
    sh = jaxseat.run({**base, "sweep": {**base["sweep"], "method": "shooting"}})
    a, b = sh["amplitude"].values, tr["amplitude"].values
    assert np.max(np.abs(a - b)) / np.max(b) < 1e-6
    assert bool(sh["stable"].all()) and float(sh["floquet_max"].max()) < 1.0 + 1e-9
    assert "floquet_max" not in tr
    spec = jaxseat.load_config({"model": "seat_occupant", "sweep": {"freq_hz": [5.0], "method": "shooting"}})
    assert spec.method == "shooting"
    with pytest.raises(ConfigError, match="sweep.method"):
        jaxseat.load_config({"model": "foam_block", "sweep": {"freq_hz": [5.0], "method": "newton"}})


def _block_amplitude(c, settings):
    model = jaxseat.FoamBlock(2.5, c, viscoelastic=True)
    drive = jaxseat.Harmonic(jnp.asarray(3.2), jnp.asarray(0.1 * 9.81))
    return jnp.abs(shooting(model, drive, settings=settings).coeffs[0, 1])


@pytest.mark.slow  # ~29 s CPU on one core; run by .ci/run with the slow tests
def test_implicit_derivative_matches_finite_differences_in_both_modes():
    """d|X_1|/dc of the viscoelastic block (0.1 g, 3.2 Hz) by the implicit function theorem:
    forward mode matches central differences (h = 1e-3 N s/m) within 1e-5 (measured 2.7e-7),
    and reverse mode (``adjoint = "recursive"``) equals forward mode within 1e-9 (measured 7e-12).
    Reverse mode through ``lax.while_loop`` would raise, so it passing shows the Newton iterations
    are not differentiated."""
    fwd = jaxseat.SteadyStateSettings(**TIGHT)
    rev = jaxseat.SteadyStateSettings(**TIGHT, adjoint="recursive")
    c0, h = 12.0, 1e-3
    value = jax.jit(lambda c: _block_amplitude(c, fwd))
    _, tangent = jax.jit(lambda c: jax.jvp(lambda x: _block_amplitude(x, fwd), (c,), (1.0,)))(c0)
    fd = (value(c0 + h) - value(c0 - h)) / (2 * h)
    assert abs(float(fd - tangent)) < 1e-5 * abs(float(tangent))
    grad = jax.jit(jax.grad(lambda c: _block_amplitude(c, rev)))(c0)
    assert abs(float(grad - tangent)) < 1e-9 * abs(float(tangent))


@pytest.mark.slow  # ~47 s CPU on one core; run by .ci/run with the slow tests
def test_seat_shooting_matches_long_transient_and_baumgarte_multipliers():
    """Seat (Prony terms on, settled equilibrium) at 0.02 g, 4 Hz, with Baumgarte a = 20, b = 12 1/s.

    - The constraint directions are not neutral: e^{(−a ± √(a² − b²))T} = e^{−1}, e^{−9} are
      Floquet multipliers (measured to 3e-14 and 1.2e-10 relative; asserted 1e-6).
    - Harmonics 1–3 of all 12 outputs agree with a 12-τ transient (τ ≈ 9.5 s) within 1e-6 of each
      output's harmonic-1 amplitude (measured ≤ 1.1e-9), with 4.3 k solver steps (634 of them
      carrying the 38 tangents) against 128 k.
    """
    from jaxseat import SeatOccupant

    rep = jaxseat.seat_equilibrium(SeatOccupant())
    a, b, f = 20.0, 12.0, 4.0
    model = SeatOccupant(q_guess=rep.q, baumgarte_a=a, baumgarte_b=b)
    drive = jaxseat.Harmonic(jnp.asarray(f), jnp.asarray(0.02 * 9.81))
    st = jaxseat.SteadyStateSettings(harmonics=3, rtol=1e-10, atol=1e-12)
    orbit = jax.jit(lambda: shooting(model, drive, settings=st))()
    assert bool(orbit.converged) and bool(orbit.stats["stable"])
    mult = np.asarray(orbit.stats["multipliers"])
    root = np.sqrt(a * a - b * b)
    for lam in (-a + root, -a - root):
        expected = np.exp(lam / f)
        assert np.min(np.abs(mult - expected)) < 1e-6 * expected
    ref_st = jaxseat.SteadyStateSettings(
        harmonics=3, rtol=1e-10, atol=1e-12, tol=1e-9, transient_time_constants=12.0, max_windows=40
    )
    ref = jax.jit(lambda: jaxseat.steady_state(model, drive, settings=ref_st))()
    assert bool(ref.converged)
    sh, tr = np.abs(np.asarray(orbit.coeffs[:, 1:])), np.abs(np.asarray(ref.coeffs[:, 1:]))
    assert np.max(np.abs(sh - tr) / tr[:, :1]) < 1e-6
    assert int(orbit.steps) * 10 < int(ref.steps)


@pytest.mark.slow  # ~22 s CPU on one core; run by .ci/run with the slow tests
def test_shooting_sweeps_jump_where_transient_sweeps_do():
    """2.5 kg, c = 10 N s/m, 0.2 g, up and down over 3.0–3.4 Hz (two stable orbits between the
    folds at 3.096 and 3.263 Hz): past each fold the secant iteration from the previous orbit
    fails or finds the unstable orbit, the retry after a transient lands on the stable branch,
    and the amplitudes equal the transient method's in both directions within 1e-4 (its own
    convergence tolerance is 1e-6 here); every point is converged and stable."""
    freqs = jnp.round(jnp.arange(3.0, 3.41, 0.05), 10)
    model = jaxseat.FoamBlock(2.5, 10.0)
    st = jaxseat.SteadyStateSettings(harmonics=2, rtol=1e-9, atol=1e-11, tol=1e-6, max_windows=40)
    accel = jnp.asarray(0.2 * 9.81)
    sh = jax.jit(lambda: jaxseat.sweep(model, accel, freqs, st, "both", solver=jaxseat.Shooting()))()
    tr = jax.jit(lambda: jaxseat.sweep(model, accel, freqs, st, "both"))()
    a, b = np.abs(np.asarray(sh.coeffs[:, :, 0, 1])), np.abs(np.asarray(tr.coeffs[:, :, 0, 1]))
    assert bool(sh.converged.all()) and bool((np.asarray(sh.stats["floquet_max"]) <= 1 + 1e-9).all())
    assert np.max(np.abs(a - b) / b) < 1e-4
    # The two directions differ inside the hysteresis range (3.1–3.25 Hz), so the test has teeth.
    assert np.max(np.abs(a[0] - a[1]) / a[0]) > 0.1
