"""The seated human's softening law (the level dependence): off, it is the linear model exactly; at
vanishing amplitude, the linear model with its small-amplitude stiffness; its force law's slope at
zero; and the apparent-mass resonance falling with the level to Fairley & Griffin's trend."""

import tomllib
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat
from jaxseat.engine import HarmonicBalance, SteadyStateSettings, sweep
from jaxseat.io import ConfigError
from jaxseat.models.human import SOFT_JOINTS, SOFTENING_PRESET, SeatedHuman, quasi_static_force

SOFT = SeatedHuman.preset(softening=True)
LINEAR = SeatedHuman.preset()
RMS = np.array([0.25, 0.5, 1.0, 2.0])  # m/s^2
TARGET_HZ = 6.0 * (4.0 / 6.0) ** (np.log(RMS / 0.25) / np.log(8.0))  # 6, 5.24, 4.58, 4.0
CONFIG = Path(__file__).resolve().parents[1] / "configs" / "examples" / "seated_human_softening.toml"


def small_amplitude_linear(h: SeatedHuman) -> SeatedHuman:
    k, c = np.asarray(h.stiffness).copy(), np.asarray(h.damping).copy()
    k[list(SOFT_JOINTS)] *= float(h.softening_gain)
    c[list(SOFT_JOINTS)] *= float(h.softening_gain)
    return SeatedHuman(h.seat_mass, h.masses, k, c)


def peak_hz(f, a):
    i = int(np.clip(np.argmax(a), 1, len(a) - 2))
    y0, y1, y2 = a[i - 1 : i + 2]
    return f[i] + 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2) * (f[1] - f[0])


def test_softening_off_is_the_linear_model_exactly():
    assert LINEAR.soft_joints == () and SOFT.soft_joints == SOFT_JOINTS
    y = jnp.asarray(np.random.default_rng(0).normal(size=8)) * 1e-3
    drive = jaxseat.engine.Harmonic(4.0, 1.0)
    aux = LINEAR.prepare()
    u, v = y[:4], y[4:]
    e = jnp.asarray(LINEAR.incidence())
    spring = LINEAR.stiffness * (e @ u) + LINEAR.damping * (e @ v)
    acc = -(e.T @ spring) / LINEAR.masses - drive.acceleration(0.1)
    assert np.array_equal(LINEAR.vector_field(0.1, y, drive, aux), jnp.concatenate([v, acc]))
    base = jaxseat.run({"model": "seated_human"}, progress=False)
    off = {"softening": False, "softening_gain": 7.0, "softening_exponent": 0.9}  # ignored when off
    same = jaxseat.run({"model": "seated_human", "human": off}, progress=False)
    for name in ("normalized_apparent_mass", "sth_phase", "static_mass"):
        assert np.array_equal(base[name].values, same[name].values)


def test_at_vanishing_amplitude_it_is_the_linear_model_with_the_small_amplitude_stiffness():
    f = jnp.asarray([3.0, 5.0, 7.0, 11.0])
    lin = small_amplitude_linear(SOFT)
    r_soft, r_lin = SOFT.responses(f), lin.responses(f)
    np.testing.assert_allclose(r_soft["apparent_mass"], r_lin["apparent_mass"], rtol=1e-12)
    assert float(lin.stiffness[0]) > 2.0 * float(LINEAR.stiffness[0])
    accel = 1e-5  # m/s^2 peak: joint deflections ~1e-9 m against a softening length of 2e-5 m
    # no period check: at 1e-9 m the orbit is below the integrator's absolute tolerance
    hb = HarmonicBalance(harmonics=4, samples=16, floquet="none", refine=False, verify=False)
    ss = sweep(SOFT, accel, f, SteadyStateSettings(harmonics=1), "up", solver=hb)
    assert np.all(np.asarray(ss.status) == 0)
    force = np.asarray(ss.coeffs[0, :, 0, 1])  # harmonic 1 of force_z
    np.testing.assert_allclose(np.abs(force) / accel, np.abs(r_lin["apparent_mass"]), rtol=1e-6)


def test_the_force_law_has_the_small_amplitude_stiffness_at_zero():
    k0 = float(SOFT.stiffness[0] * SOFT.softening_gain)
    d0, p = SOFT.softening_length, SOFT.softening_exponent
    slope = jax.grad(lambda d: quasi_static_force(d, k0, d0, p))
    assert float(slope(0.0)) == pytest.approx(k0, rel=1e-14)
    for d in (1e-5, 1e-4, 2e-3):  # F'(δ) = k0 (1 + (1-p) x^2) (1 + x^2)^(-p/2-1), x = δ/δ0
        x2 = (d / d0) ** 2
        closed = k0 * (1 + (1 - p) * x2) * (1 + x2) ** (-p / 2 - 1)
        assert float(slope(d)) == pytest.approx(float(closed), rel=1e-12)
    # the joints' tension in the model: ∂T/∂δ at rest is k0 (soft joints) or k
    n = SOFT.n_bodies
    jac = jax.jacfwd(lambda s: SOFT.joint_tension(s, jnp.zeros(n), jnp.zeros(len(SOFT_JOINTS))))(jnp.zeros(n))
    k_small, _ = SOFT.small_amplitude()
    np.testing.assert_allclose(np.diag(jac), k_small, rtol=1e-14)
    assert float(k_small[0]) == pytest.approx(k0)


def test_quasi_linear_estimate_falls_with_level_to_the_trend():
    """Closed form at each level's equivalent stiffness (ripple neglected, fixed point on the soft
    joints' r.m.s. deflections): monotonic fall, within 0.5 Hz of the trend (no HB needed)."""
    f = jnp.asarray(np.round(np.arange(2.5, 8.0001, 0.05), 10))
    w2 = (2 * np.pi * f) ** 2
    e = jnp.asarray(SOFT.incidence())
    idx = np.asarray(SOFT_JOINTS)
    k0, c0 = SOFT.small_amplitude()
    p, d0 = SOFT.softening_exponent, SOFT.softening_length

    @jax.jit
    def at_level(a_peak):
        def one(fk, w2k):
            def step(fac, _):
                h = SeatedHuman(
                    SOFT.seat_mass, SOFT.masses, k0.at[idx].multiply(fac), c0.at[idx].multiply(fac)
                )
                r = h.responses(fk[None])
                u = (1.0 - r["transmissibility"][:, 0]) / w2k
                rms = jnp.abs(e @ u)[idx] * a_peak / jnp.sqrt(2.0)
                new = (1.0 + (rms / d0) ** 2) ** (-0.5 * p)
                return 0.5 * fac + 0.5 * new, jnp.abs(r["normalized_apparent_mass"][0])

            _, am = jax.lax.scan(step, jnp.ones(len(idx)), None, length=60)
            return am[-1]

        return jax.vmap(one)(f, w2)

    peaks = np.array([peak_hz(np.asarray(f), np.asarray(at_level(a * np.sqrt(2)))) for a in RMS])
    assert np.all(np.diff(peaks) < 0)
    np.testing.assert_allclose(peaks, TARGET_HZ, atol=0.5)


def test_the_softening_keys_are_validated_and_listed():
    with pytest.raises(ConfigError, match="softening_exponent"):
        jaxseat.run({"model": "seated_human", "human": {"softening": True, "softening_exponent": 1.2}})
    with pytest.raises(ConfigError, match="softening_length"):
        jaxseat.run({"model": "seated_human", "human": {"softening_length": 0.0}})
    from jaxseat.cli import config_reference_markdown

    text = config_reference_markdown()
    for key in ("softening", *SOFTENING_PRESET):
        assert f"`{key}`" in text or f"human.{key}" in text


@pytest.mark.slow
def test_hb_sweeps_move_the_resonance_from_6_to_4_hz():
    """The shipped example config: harmonic-balance up sweeps at 0.25, 0.5, 1 and 2 m/s² r.m.s.;
    the normalized apparent-mass resonance falls monotonically, within 0.5 Hz of the trend (the
    fit left 0.01 Hz), and with the default HB settings (H = 8, N = 64, refine) the same."""
    with open(CONFIG, "rb") as fh:
        cfg = tomllib.load(fh)
    for hb in (None, {"floquet": "none"}):
        if hb is not None:
            cfg["harmonic_balance"] = hb
        ds = jaxseat.run(cfg, progress=False)
        assert np.all(ds["status"].values == 0)
        amp = ds["amplitude"].sel(output="force_z", harmonic=1, direction="up").values
        am = amp / (ds["accel_g"].values[:, None] * 9.81) / float(np.sum(SOFT.masses) + SOFT.seat_mass)
        f = ds["freq_hz"].values
        peaks = np.array([peak_hz(f, row) for row in am])
        assert np.all(np.diff(peaks) < 0)
        np.testing.assert_allclose(peaks, TARGET_HZ, atol=0.05)
