"""Seat-geometry calibration (experiment (b)): the objective's gradient, the peak location, and
the calibrated config written by ``experiments/calibrate_seat.py``.

One compiled objective (two parameters, the model's values traced) serves all tests; the default
seat is settled once per module.
"""

import re
import sys
import tomllib
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat
from jaxseat import seat as sc
from jaxseat.seat._statics import linear_response, seat_equilibrium, storage_natural_frequencies

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
sys.path.insert(0, str(EXPERIMENTS))  # the paper's experiments: experiments/paper

from paper.calibration_config import calibrated_config_toml  # noqa: E402
from paper.calibration_setup import PAPER_TARGETS  # noqa: E402

CALIBRATED = Path(__file__).resolve().parents[1] / "configs" / "examples" / "seat_frf_calibrated.toml"
NAMES = ("seat.foam_thickness_bottom", "seat.profile_depth_back")
HEADER = re.compile(r"#\s+(hip_[xz])\s+([\d.]+) Hz -> ([\d.]+) Hz \(residual ([-+][\d.]+) Hz\)")


@pytest.fixture(scope="module")
def default_seat():
    base, _ = sc.base_model_from_config(None)
    rep = sc.settle_equilibrium(base)
    return eqx.tree_at(lambda m: m.q_guess, base, jnp.asarray(rep.q)), rep


def _objective(model, theta):
    return sc.objective_value_and_grad(jnp.asarray(theta, dtype=float), model, NAMES, PAPER_TARGETS)


@pytest.mark.slow  # ~23 s CPU on one core; run by .ci/run with the slow tests
def test_objective_gradient_matches_central_differences(default_seat):
    """d loss / d(t_bottom, h_back) by autodiff (implicit equilibrium and peak derivatives) against
    central differences with h = 1e-6 m; the located peaks are interior maxima, so the loss is
    smooth there. Observed relative error about 1e-8; asserted ≤ 1e-4."""
    model, _ = default_seat
    theta0 = np.asarray(sc.parameter_values(model, NAMES))
    (loss, aux), grad = _objective(model, theta0)
    assert np.all(np.asarray(aux["found"]))
    assert float(aux["penalty"]) == 0.0
    h = 1e-6
    fd = []
    for i in range(len(NAMES)):
        e = np.zeros(len(NAMES))
        e[i] = h
        fd.append(
            (float(_objective(model, theta0 + e)[0][0]) - float(_objective(model, theta0 - e)[0][0]))
            / (2 * h)
        )
    grad, fd = np.asarray(grad), np.asarray(fd)
    rel = np.abs(grad - fd) / np.abs(grad)
    assert np.all(np.abs(grad) > 1e-3), grad
    assert rel.max() <= 1e-4, (grad, fd, rel)


@eqx.filter_jit
def _both_frfs(model, eq, freqs):
    accel = 0.02 * jaxseat.G
    ref = jax.vmap(lambda f: linear_response(model, eq, f, accel))(freqs)
    out = []
    for fade in (0.0, sc.ObjectiveSettings().contact_fade):
        pieces = sc.linear_pieces(model, eq, fade)
        out.append(jax.vmap(lambda f, p=pieces: sc.pieces_response(model, p, f, accel))(freqs))
    return ref, out


def test_frf_pieces_equal_linear_response(default_seat):
    """The objective's closed form (matrices built once) is ``linear_response``; with the smooth
    contact weight too, since no default strain lies in (0, 0.01)."""
    model, rep = default_seat
    eq = rep.equilibrium
    eps = np.asarray(model.element_strains(eq.q))
    assert not np.any((eps > 0) & (eps < sc.ObjectiveSettings().contact_fade))
    ref, outs = _both_frfs(model, eq, jnp.asarray([2.7, 6.1, 10.75]))
    for out in outs:
        np.testing.assert_allclose(np.asarray(out), np.asarray(ref), rtol=1e-10, atol=1e-16)


@pytest.mark.slow  # ~30 s on one core; run by .ci/run with the slow tests
def test_located_peaks_of_default_seat_agree_with_linear_modes(default_seat):
    """Each located linear peak of the default seat lies within 0.15 Hz (about 2 %; damping and
    neighbouring modes shift a displacement peak) of a natural frequency with the storage modulus,
    the 10.75 Hz targets at the bounce mode (mode 4, 8.19 Hz)."""
    model, rep = default_seat
    (_, aux), _ = _objective(model, np.asarray(sc.parameter_values(model, NAMES)))
    fn = np.asarray(eqx.filter_jit(storage_natural_frequencies)(model, rep.equilibrium))
    peaks = np.asarray(aux["peak_hz"])
    for t, f in zip(PAPER_TARGETS, peaks, strict=True):
        modes = fn[list(t.modes)]
        assert np.min(np.abs(modes - f)) <= 0.15, (t, f, fn)
    assert abs(peaks[2] - fn[3]) <= 0.05 and abs(peaks[3] - fn[3]) <= 0.15
    # and the objective's own (instantaneous-modulus) modes are the storage ones to 1e-3 Hz
    np.testing.assert_allclose(np.asarray(aux["mode_hz"]), fn, atol=1e-3)


@pytest.mark.slow  # ~25 s (three seat sweeps); test_calibrate_seat_runs_on_the_driver covers the driver
@pytest.mark.skipif(not CALIBRATED.exists(), reason="run experiments/calibrate_seat.py first")
def test_calibrated_config_is_stable_plausible_and_on_target(default_seat):
    """The calibrated TOML loads, its equilibrium (``jaxseat.run``, analysis "equilibrium") is
    converged, stable and plausible, and its linear peaks, recomputed here from the file, match the
    peaks and residuals its header reports."""
    text = CALIBRATED.read_text()
    reported = [(o, float(t), float(f), float(r)) for o, t, f, r in HEADER.findall(text)]
    assert len(reported) == len(PAPER_TARGETS)
    cfg = tomllib.loads(text)
    jaxseat.load_config(cfg)
    eq_cfg = {**cfg, "analysis": {"kind": "equilibrium"}, "run": {"progress": False}}
    ds = jaxseat.run(eq_cfg, progress=False)
    assert bool(ds["converged"]) and bool(ds["stable"]) and bool(ds["plausible"])
    model, _ = sc.base_model_from_config(cfg)
    q = jnp.asarray(ds["q"].values)
    model = eqx.tree_at(lambda m: m.q_guess, model, q)
    rep = seat_equilibrium(model, q, settle_first=False)
    assert rep.stable and rep.plausible
    (_, aux), _ = _objective(model, np.asarray(sc.parameter_values(model, NAMES)))
    assert np.all(np.asarray(aux["found"]))
    for t, (out, target, f_rep, res), f in zip(
        PAPER_TARGETS, reported, np.asarray(aux["peak_hz"]), strict=True
    ):
        assert (out, target) == (t.output, t.freq_hz)
        assert abs(f - f_rep) <= 1e-3
        assert abs(f - target) <= abs(res) + 1e-3


@pytest.mark.slow  # ~30 s; default: test_frf_pieces_equal_linear_response (the objective's pieces)
def test_calibrate_seat_runs_on_the_driver():
    """Two starts, a few Adam and L-BFGS steps on the two parameters above (the compiled objective
    is shared with the tests above): the loss falls, the fit re-verifies as stable and plausible,
    the loss history stays within the driver's rise limit of its running minimum, the best start
    is the kept one, and the calibrated config is a loadable TOML."""
    res = sc.calibrate_seat(None, NAMES, targets=PAPER_TARGETS, starts=2, steps=8, lbfgs_steps=4)
    assert res.loss_final < res.loss_initial
    assert res.equilibrium_after.stable and res.equilibrium_after.plausible
    h = np.asarray(res.loss_history)
    assert h.size > 1 and np.max(h / np.minimum.accumulate(h)) <= 2.0
    assert len(res.starts) == 2 and all(r.ok for r in res.starts)
    assert res.starts[res.best_start].loss == min(r.loss for r in res.starts)
    cfg = tomllib.loads(calibrated_config_toml(res))
    assert cfg["seat"]["foam_thickness"]["bottom"] == pytest.approx(res.fitted[NAMES[0]])
    jaxseat.load_config(cfg)


@pytest.mark.slow  # 3.5-4.5 min on 2 cores: a short calibration plus one nonlinear sweep
def test_calibration_report_end_to_end(tmp_path):
    """The experiment's pipeline with a very short fit: calibrated TOML (loadable, header
    residuals as in the JSON), the report from its templates (every placeholder filled), the
    JSON summary and the figure."""
    from paper.calibration_report import calibrate_seat_report

    summary = calibrate_seat_report(
        tmp_path,
        progress=False,
        compare_default=False,
        root=tmp_path,
        fit_options=dict(starts=1, steps=3, lbfgs_steps=2, refine_steps=3),
    )
    text = (tmp_path / "seat_calibration.md").read_text()
    assert "$" not in text and "## Discussion" in text
    assert all(p in text for p in summary["discussion"])
    cfg_text = (tmp_path / "seat_frf_calibrated.toml").read_text()
    jaxseat.load_config(tomllib.loads(cfg_text))
    assert summary["config_path"] == "seat_frf_calibrated.toml"
    residuals = [float(r) for *_, r in HEADER.findall(cfg_text)]
    expected = [p["error_hz"] for p in summary["linear"]["after"]["targets"]]
    np.testing.assert_allclose(residuals, expected, atol=1e-5)
    assert (tmp_path / "seat_calibration.png").stat().st_size > 10_000
    assert (tmp_path / "seat_calibration.json").exists()
