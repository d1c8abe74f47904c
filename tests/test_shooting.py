"""Shooting (Newton on the period map) against long transient integration and closed forms."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

import jaxseat
from jaxseat.engine._shooting import shooting

TIGHT = dict(harmonics=3, rtol=1e-11, atol=1e-13)


def test_shooting_matches_long_transient_with_creep():
    """Viscoelastic block (creep time ~10 s) at 0.05 g, 5.5 Hz: shooting and a 12-τ transient
    agree on harmonics 1–3 within 1e-6 of the harmonic-1 amplitude (measured 4.9e-9)."""
    model = jaxseat.FoamBlock(2.5, 12.0, viscoelastic=True)
    drive = jaxseat.Harmonic(jnp.asarray(5.5), jnp.asarray(0.05 * 9.81))
    orbit = jax.jit(lambda: shooting(model, drive, settings=jaxseat.SteadyStateSettings(**TIGHT)))()
    ref_settings = jaxseat.SteadyStateSettings(
        **TIGHT, tol=1e-10, transient_time_constants=12.0, max_windows=40
    )
    ref = jax.jit(lambda: jaxseat.steady_state(model, drive, settings=ref_settings))()
    a, b = np.abs(np.asarray(orbit.coeffs[0, 1:])), np.abs(np.asarray(ref.coeffs[0, 1:]))
    assert np.max(np.abs(a - b)) / b[0] < 1e-6
    assert bool(orbit.converged) and bool(orbit.stable) and int(orbit.iterations) <= 8
    # The creep mode gives a multiplier just inside the unit circle.
    assert 0.9 < float(orbit.floquet_max) < 1.0


def test_floquet_multipliers_of_a_nearly_linear_block():
    """At 1e-5 g the elastic block is linear: its two multipliers have modulus e^{-(c/2m) T}."""
    c, m, f = 10.0, 2.5, 3.0
    model = jaxseat.FoamBlock(m, c)
    drive = jaxseat.Harmonic(jnp.asarray(f), jnp.asarray(1e-5 * 9.81))
    orbit = jax.jit(lambda: shooting(model, drive, settings=jaxseat.SteadyStateSettings(**TIGHT)))()
    mods = np.sort(np.abs(np.asarray(orbit.multipliers)))
    expected = np.exp(-(c / (2 * m)) / f)
    # The two Prony states are inert (viscoelastic = 0): neutral multipliers, exactly 1.
    np.testing.assert_allclose(mods[:2], expected, rtol=1e-6)
    np.testing.assert_allclose(mods[2:], 1.0, rtol=1e-12)
    assert bool(orbit.stable) and bool(orbit.converged)


def test_run_with_shooting_matches_transient_and_reports_stability():
    """`[sweep] method = "shooting"` through run(): same amplitudes as the transient method
    (elastic block, up sweep), plus `stable` and `floquet_max` per point; the seat refuses it."""
    import pytest

    from jaxseat.io._config import ConfigError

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
    with pytest.raises(ConfigError, match="sweep.method"):
        jaxseat.load_config({"model": "seat_occupant", "sweep": {"freq_hz": [5.0], "method": "shooting"}})
