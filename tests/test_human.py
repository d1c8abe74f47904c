"""The seated human under ISO 5982 conditions: closed forms against the engine's state-space
responses and a hand-built system, limits, the fitted preset against the shipped published curves,
recovery of known tissue parameters from synthetic data, and bad input."""

import os
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat
from jaxseat.analyses import apparent_mass, transmissibility
from jaxseat.identification import fit_metrics
from jaxseat.io import ConfigError, read_biodynamic_data, reference_data_path
from jaxseat.models.human import SeatedHuman

F = jnp.linspace(0.5, 20.0, 40)
HUMAN = SeatedHuman(2.0, [10.0, 25.0, 12.0, 6.0], [1e5, 4e4, 2e5, 2e5], [2000.0, 1200.0, 2300.0, 1900.0])


def test_closed_form_equals_the_engine_state_space_responses():
    r = HUMAN.responses(F)
    np.testing.assert_allclose(apparent_mass(HUMAN, F), r["apparent_mass"], rtol=1e-10)
    head = HUMAN.output_names.index("head_z")
    np.testing.assert_allclose(transmissibility(HUMAN, F, (head,), jnp.ones(1))[0], r["sth"], rtol=1e-10)
    np.testing.assert_allclose(r["impedance"], 2j * np.pi * F * r["apparent_mass"], rtol=1e-12)


def test_responses_equal_a_hand_built_tree():
    """Absolute coordinates x (seat at x0): pelvis on the seat, viscera and upper body on the
    pelvis, head on the upper body; (K − ω²M + iωC) x = (k1 + iωc1) x0 for x0 = 1."""
    m = np.array([10.0, 25.0, 12.0, 6.0])
    k = np.array([1e5, 4e4, 2e5, 2e5])
    c = np.array([2000.0, 1200.0, 2300.0, 1900.0])
    springs = [(0, None), (1, 0), (2, 0), (3, 2)]  # (body, parent)
    am, sth = [], []
    for f in np.asarray(F):
        w = 2 * np.pi * f
        z = np.diag(-(w**2) * m).astype(complex)
        rhs = np.zeros(4, complex)
        for j, (i, p) in enumerate(springs):
            kc = k[j] + 1j * w * c[j]
            z[i, i] += kc
            if p is None:
                rhs[i] += kc
            else:
                z[p, p] += kc
                z[i, p] -= kc
                z[p, i] -= kc
        x = np.linalg.solve(z, rhs)
        force = (k[0] + 1j * w * c[0]) * (1 - x[0])  # on the body, per unit seat displacement
        am.append(2.0 + force / (-(w**2)))
        sth.append(x[3])
    r = HUMAN.responses(F)
    np.testing.assert_allclose(r["apparent_mass"], am, rtol=1e-10)
    np.testing.assert_allclose(r["sth"], sth, rtol=1e-10)


def test_apparent_mass_tends_to_the_static_mass_and_the_head_follows_the_seat():
    r = HUMAN.responses(jnp.asarray([1e-4, 1e-3]))  # 1 + O(f²): 3e-6 off at 0.01 Hz
    np.testing.assert_allclose(r["apparent_mass"], float(HUMAN.total_mass), rtol=1e-6)
    np.testing.assert_allclose(r["sth"], 1.0, rtol=1e-6)
    compress = HUMAN.prepare()
    np.testing.assert_allclose(compress[0], 9.81 * 53.0 / 1e5)  # the tissue carries everything moving


def _metrics(ds, name, target):
    t = read_biodynamic_data(reference_data_path(target))
    f = t["freq_hz"]
    m = ds[name].interp(freq_hz=f).values
    ph = ds[f"{name}_phase"].interp(freq_hz=f).values
    dph = (ph - t["phase_deg"] + 180.0) % 360.0 - 180.0
    return (
        np.sqrt(np.mean(np.log(m / t["modulus"]) ** 2)),
        np.sqrt(np.mean(dph**2)),
        abs(f[np.argmax(m)] - f[np.argmax(t["modulus"])]),
    )


def test_the_preset_matches_the_published_curves_under_iso5982_conditions():
    ds = jaxseat.run({"model": "seated_human"}, progress=False)
    assert ds["apparent_mass"].attrs["units"] == "kg" and ds["sth_phase"].attrs["units"] == "deg"
    assert float(ds["static_mass"]) == pytest.approx(55.5)
    for name, target in (
        ("normalized_apparent_mass", "fairley_griffin_1989_normalized_apparent_mass"),
        ("sth", "iso5982_sth_mean"),
    ):
        rms, phase, dpeak = _metrics(ds, name, target)
        # issue targets: 0.10, 10 deg, 0.3 Hz; measured 0.018 / 0.016, 1.0 deg, 0.1 / 0.0 Hz
        assert rms <= 0.03 and phase <= 2.0 and dpeak <= 0.15, (name, rms, phase, dpeak)


def test_body_mass_scales_the_person_and_keeps_the_normalized_responses():
    cfg = {"model": "seated_human", "human": {"body_mass": [60.0, 90.0], "head": True}}
    ds = jaxseat.run(cfg, progress=False)
    np.testing.assert_allclose(ds["static_mass"].values, 55.5 * np.array([60.0, 90.0]) / 75.0)
    n = ds["normalized_apparent_mass"].values
    np.testing.assert_allclose(n[0], n[1], rtol=1e-10)
    headless = jaxseat.run({"model": "seated_human", "human": {"head": False}}, progress=False)
    assert float(headless["static_mass"]) == pytest.approx(55.5)  # the head rides on the upper body


def test_the_fit_recovers_known_tissue_parameters_from_synthetic_data():
    truth = {"tissue_stiffness": 1.2e5, "viscera_damping": 1000.0, "spine_stiffness": 1.5e5}
    ds = jaxseat.run({"model": "seated_human", "human": truth}, progress=False)
    rng = np.random.default_rng(3)
    rows = {k: [] for k in ("freq_hz", "quantity", "modulus", "phase_deg")}
    for q in ("normalized_apparent_mass", "sth"):
        f = ds["freq_hz"].values[::4]
        noisy = ds[q].values[::4] * np.exp(0.01 * rng.standard_normal(f.size))
        rows["freq_hz"] += list(f)
        rows["quantity"] += [q] * f.size
        rows["modulus"] += list(noisy)
        rows["phase_deg"] += list(ds[f"{q}_phase"].values[::4] + 0.5 * rng.standard_normal(f.size))
    cfg = {
        "model": "seated_human",
        "fit": {
            "targets": ["synthetic"],
            "phase_weight": 1.0,
            "adam_steps": 0,
            "lbfgs_steps": 60,
            "parameters": {
                f"human.{k}": {"init": 0.7 * v, "lower": 0.1 * v, "upper": 10 * v} for k, v in truth.items()
            },
        },
    }
    res = jaxseat.fit(cfg, data={k: np.asarray(v) for k, v in rows.items()}, progress=False)
    for k, v in truth.items():
        got, se = res.params[f"human.{k}"], res.stderr[f"human.{k}"]
        assert abs(got - v) < max(4 * se, 1e-3 * v) and abs(got / v - 1) < 0.05, (k, got, se)
        assert res.identifiable[f"human.{k}"]
    assert fit_metrics(res)["sth"]["rms_log_modulus"] < 0.02


def test_bad_input_names_the_field():
    with pytest.raises(ValueError, match="SeatedHuman.stiffness must be > 0"):
        SeatedHuman(0.0, [10.0, 25.0, 12.0], [1e5, -1.0, 2e5], [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="give 3"):
        SeatedHuman(0.0, [10.0, 25.0], [1e5, 1e5], [1.0, 1.0])
    with pytest.raises(ConfigError, match="human.tissue_damping"):
        jaxseat.run({"model": "seated_human", "human": {"tissue_damping": -5.0}}, progress=False)
    with pytest.raises(ConfigError, match="human.tissue_stifness"):
        jaxseat.run({"model": "seated_human", "human": {"tissue_stifness": 5.0}}, progress=False)
    bad_weight = {
        "model": "seated_human",
        "fit": {
            "targets": ["iso5982_sth_mean"],
            "weights": {"sth_mean": 1.0},
            "parameters": {"human.tissue_stiffness": {}},
        },
    }
    with pytest.raises(ConfigError, match="fit.weights"):
        jaxseat.fit(bad_weight, progress=False)
    unknown = {k: v for k, v in bad_weight["fit"].items() if k != "weights"}
    with pytest.raises(ConfigError, match="no_such_curve"):
        jaxseat.fit({**bad_weight, "fit": {**unknown, "targets": ["no_such_curve"]}}, progress=False)


def test_the_human_is_a_differentiable_jax_model():
    def peak_sth(k_tissue):
        h = SeatedHuman(HUMAN.seat_mass, HUMAN.masses, HUMAN.stiffness.at[0].set(k_tissue), HUMAN.damping)
        return jnp.max(jnp.abs(h.responses(F)["sth"]))

    g = jax.grad(peak_sth)(1e5)
    fd = (peak_sth(1e5 * (1 + 1e-6)) - peak_sth(1e5 * (1 - 1e-6))) / (2e-1)
    np.testing.assert_allclose(g, fd, rtol=1e-5)


@pytest.mark.slow
def test_jaxseat_fit_of_the_shipped_config_meets_the_targets_within_a_minute(tmp_path):
    out = tmp_path / "fitted.toml"
    cmd = [
        sys.executable,
        "-m",
        "jaxseat",
        "fit",
        "configs/examples/seated_human_fit.toml",
        "--out",
        str(out),
        "--quiet",
    ]
    env = {**os.environ, "JAX_DISABLE_MOST_OPTIMIZATIONS": "0"}  # timed: the build users run
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    assert p.returncode == 0, p.stderr[-2000:]
    assert out.exists() and out.with_suffix(".png").exists()
    report = __import__("json").loads(out.with_suffix(".json").read_text())
    assert report["wall_time_s"] < 60.0
    fitted = jaxseat.load_config(out)
    ds = jaxseat.run(fitted, progress=False)
    for name, target in (
        ("normalized_apparent_mass", "fairley_griffin_1989_normalized_apparent_mass"),
        ("sth", "iso5982_sth_mean"),
    ):
        rms, phase, dpeak = _metrics(ds, name, target)
        assert rms <= 0.10 and phase <= 10.0 and dpeak <= 0.3


def test_biodynamics_frequencies_come_from_the_config():
    cfg = {
        "model": "seated_human",
        "analysis": {"kind": "biodynamics"},
        "biodynamics": {"freq_hz": {"start": 1.0, "stop": 3.0, "step": 1.0}},
    }
    ds = jaxseat.run(cfg)
    np.testing.assert_allclose(ds["freq_hz"].values, [1.0, 2.0, 3.0])
    with pytest.raises(jaxseat.ConfigError, match=r"biodynamics\.freq_hz"):
        jaxseat.run({**cfg, "biodynamics": {"freq_hz": [0.0, 1.0]}})
