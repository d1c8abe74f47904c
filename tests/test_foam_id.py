"""Two-stage foam identification: recovery of Table 1 from simulated cyclic records.

Synthetic records come from :func:`jaxseat.cyclic_test` (exact solution of the Prony ODE on the
triangle). "1 % noise" means: each stress sample is multiplied by (1 + 0.01·z), z ~ N(0, 1) i.i.d.
from ``numpy.random.default_rng(seed)``; the strain and time are noise-free. Curve errors are rms of
(model − clean stress) along the clean strain history, relative to the rms of the clean stress.
"""

import tomllib

import numpy as np
import pytest

import jaxseat as js
from jaxseat.cli import fit_foam_command
from jaxseat.identification import (
    find_cycles,
    joint_refine,
    prony_states,
    prony_states_diffrax,
    stress_prediction,
    two_stage_fit,
)
from jaxseat.io import CyclicDataError, read_cyclic_csv, write_cyclic_csv, write_foam_toml

FOAM = js.table1()
A, ALPHA = np.asarray(FOAM.a), np.asarray(FOAM.alpha)
PEAK = 0.667
RATE_152 = 2 * PEAK / 152.0  # 1/s: the paper's 152 s single cycle (Table 1)


def record(rate=RATE_152, cycles=1, points_per_half=400):
    ct = js.cyclic_test(
        FOAM, strain_rate=rate, strain_peak=PEAK, cycles=cycles, points_per_half=points_per_half
    )
    return np.asarray(ct.time), np.asarray(ct.strain), np.asarray(ct.stress)


def noisy(stress, seed, level=0.01):
    return stress * (1.0 + level * np.random.default_rng(seed).standard_normal(stress.shape))


def curve_error(foam, t, e, clean):
    pred = np.asarray(stress_prediction(foam, t, e))
    return np.sqrt(np.mean((pred - clean) ** 2)) / np.sqrt(np.mean(clean**2))


def rel(x, ref):
    return np.asarray(x) / ref - 1.0


# --- building blocks ------------------------------------------------------------------------------
@pytest.mark.parametrize("rate,cycles", [(RATE_152, 1), (0.0043, 3)])
def test_prediction_reproduces_cyclic_test(rate, cycles):
    """The sampled-history predictor equals the exact simulator; the diffrax states agree with it."""
    t, e, s = record(rate, cycles)
    np.testing.assert_allclose(np.asarray(stress_prediction(FOAM, t, e)), s, rtol=0, atol=1e-9 * s.max())
    if cycles == 1:
        exact = np.asarray(prony_states(FOAM, t, e))
        via_diffrax = np.asarray(prony_states_diffrax(FOAM.a, FOAM.alpha, t, e))
        assert np.abs(via_diffrax - exact).max() < 1e-4  # Pa; measured 1e-7 Pa (adaptive Tsit5, rtol 1e-8)


def test_find_cycles_ignores_strain_noise():
    t, e, _ = record(0.0043, 3, points_per_half=200)
    wiggly = e + 2e-4 * np.random.default_rng(1).standard_normal(e.shape)  # 0.03 % of the range
    for strain in (e, wiggly):
        cyc = find_cycles(strain)
        assert len(cyc) == 3
        for load, unload in cyc:
            assert abs(strain[load[-1]] - PEAK) < 1e-3 and load[-1] == unload[0]
            assert np.all(np.diff(e[load]) > 0) and np.all(np.diff(e[unload]) < 0)
    assert find_cycles(np.linspace(0, PEAK, 50)) == []


# --- recovery -------------------------------------------------------------------------------------
@pytest.mark.parametrize("rate,cycles", [(RATE_152, 1), (0.0043, 3)])
def test_noise_free_recovery(rate, cycles):
    """Exact data: measured |Δa/a|, |Δα/α| ≤ 3e-10 and curve error ~1e-12; bounds 1e-7 and 1e-9."""
    t, e, s = record(rate, cycles)
    fit = two_stage_fit(t, e, s)
    assert np.abs(rel(fit.foam.a, A)).max() < 1e-7
    assert np.abs(rel(fit.foam.alpha, ALPHA)).max() < 1e-7
    assert curve_error(fit.foam, t, e, s) < 1e-9
    assert fit.rms < 1e-6 * s.max() and fit.rms_stage1 < 1e-6 * s.max()
    assert fit.cycles_used == cycles


@pytest.mark.parametrize(
    "rate,cycles,seeds",
    # the 8-seed single cycle (~9 s) with the slow tests, for the default suite's 5 minutes
    [pytest.param(RATE_152, 1, range(8), marks=pytest.mark.slow), (0.0043, 3, range(4))],
)
def test_one_percent_noise_recovery(rate, cycles, seeds):
    """1 % noise: the curve is reconstructed well; a1, α1 are recovered to about 10 %.

    Measured, 152 s cycle, seeds 0–7: curve error 0.08–0.23 %; |Δa1/a1| median 4.4 %, max 10.2 %;
    |Δα1/α1| median 4.8 %, max 16.1 % (seed 0: +9.9 %, −16.1 %). The Cramér–Rao std of α1 for this
    record is 7.8 %, so a 10 % bound on one seed holds only ~80 % of the time; the median over
    seeds is the meaningful check. 3 cycles at 0.0043 1/s, seeds 0–3: curve error 0.10–0.11 %,
    |Δa1/a1| ≤ 3.4 %, |Δα1/α1| ≤ 7.3 %. a2, α2 are not identifiable at this noise level
    (Cramér–Rao std 94 % and 49 % for the 152 s cycle): not asserted.
    """
    t, e, s = record(rate, cycles)
    err_a1, err_al1 = [], []
    for seed in seeds:
        fit = two_stage_fit(t, e, noisy(s, seed))
        assert curve_error(fit.foam, t, e, s) < 0.02
        err_a1.append(abs(rel(fit.foam.a, A)[0]))
        err_al1.append(abs(rel(fit.foam.alpha, ALPHA)[0]))
        assert np.all(np.asarray(fit.foam.alpha) > 0) and fit.foam.alpha[0] > fit.foam.alpha[1]
    assert np.median(err_a1) < 0.10 and np.median(err_al1) < 0.10
    if cycles == 3:  # the Fig. 1 protocol carries more information: every seed within 10 %
        assert max(err_a1) < 0.10 and max(err_al1) < 0.10
    # No degenerate (cancelling) pair of Prony terms on any seed: errors stay within ~4 Cramér–Rao stds.
    assert max(err_a1) < 0.25 and max(err_al1) < 0.35


# --- joint refinement -----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def noisy_record():
    t, e, s = record()
    return t, e, s, noisy(s, seed=0)


@pytest.mark.slow  # ~14 s; the CLI backend test below runs the joint refinement in the default suite
def test_joint_refinement_does_not_worsen(noisy_record):
    t, e, clean, s = noisy_record
    fit = two_stage_fit(t, e, s)
    refined = joint_refine(t, e, s, fit, adam_steps=40, lbfgs_steps=30)
    assert refined.method == "two_stage+joint"
    # The diffrax loss starts at the two-stage rms and strictly improves in-sample
    # (measured on this record: 60.210 -> 60.107 Pa, i.e. -0.17 %).
    assert refined.joint_rms_before == pytest.approx(fit.rms, rel=1e-6)
    assert refined.joint_rms_after < refined.joint_rms_before
    assert refined.rms <= fit.rms * (1 + 1e-6)
    # Out of sample (against the clean curve) it stays within the 2 % bound.
    assert curve_error(refined.foam, t, e, clean) < 0.02


# --- files and the CLI backend ---------------------------------------------------------------------
def test_csv_and_toml_round_trip(tmp_path, noisy_record):
    t, e, _, s = noisy_record
    path = write_cyclic_csv(tmp_path / "rec.csv", t, e, s)
    t2, e2, s2 = read_cyclic_csv(path)
    np.testing.assert_array_equal(t2, t)
    np.testing.assert_array_equal(e2, e)
    np.testing.assert_array_equal(s2, s)
    fit = two_stage_fit(t, e, s)
    toml = write_foam_toml(fit.foam, tmp_path / "foam.toml", "test\nsecond line")
    text = toml.read_text()
    assert text.startswith("# test\n# second line\n") and "foam" in tomllib.loads(text)
    spec = js.load_config({"model": "foam", "analysis": {"kind": "cyclic_test"}, "foam": {"file": str(toml)}})
    for key in ("k", "a", "alpha"):
        np.testing.assert_array_equal(spec.foam[key], np.asarray(getattr(fit.foam, key)))  # bit-exact
    assert spec.foam["strain_max"] == 0.70


def test_cli_backend_writes_loadable_toml_and_png(tmp_path, noisy_record, capsys):
    t, e, clean, s = noisy_record
    data = write_cyclic_csv(tmp_path / "rec.csv", t, e, s)
    out = tmp_path / "fitted" / "foam.toml"
    assert (
        fit_foam_command(str(data), str(out), plot=None, joint=True, n_prony=2, strain_max=0.70, quiet=False)
        == 0
    )
    printed = capsys.readouterr().out
    assert "alpha" in printed and "joint refinement improved" in printed
    png = out.with_suffix(".png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    spec = js.load_config({"model": "foam", "analysis": {"kind": "cyclic_test"}, "foam": {"file": str(out)}})
    foam = js.FoamParams(spec.foam["k"], spec.foam["a"], spec.foam["alpha"], spec.foam["strain_max"])
    assert curve_error(foam, t, e, clean) < 0.02
    js.run(spec)  # the written law passes the run-time checks (monotone polynomial up to strain_max)


def test_cli_lowers_strain_max_past_the_polynomial_peak(tmp_path, noisy_record, capsys):
    """Asked for ε_max = 0.95, far beyond the data (66.7 %), the backend writes a smaller, valid one."""
    t, e, _, s = noisy_record
    data = write_cyclic_csv(tmp_path / "rec.csv", t, e, s)
    out = tmp_path / "foam.toml"
    assert fit_foam_command(str(data), str(out), strain_max=0.95) == 0
    assert "warning" in capsys.readouterr().err
    spec = js.load_config({"model": "foam", "analysis": {"kind": "cyclic_test"}, "foam": {"file": str(out)}})
    assert 0.5 < spec.foam["strain_max"] < 0.95
    assert "strain_max lowered from 0.95" in out.read_text()
    js.run(spec)


# --- bad input ------------------------------------------------------------------------------------
def _write(tmp_path, text):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    return path


def _rows(t, e, s):
    return "".join(f"{float(a)!r},{float(b)!r},{float(c)!r}\n" for a, b, c in zip(t, e, s, strict=True))


def test_bad_input_is_named(tmp_path):
    t, e, s = record(points_per_half=20)
    with pytest.raises(CyclicDataError, match="missing column.*'stress_pa'"):
        read_cyclic_csv(_write(tmp_path, "time_s,strain,force_n\n" + _rows(t, e, s)))
    with pytest.raises(CyclicDataError, match="header row is required"):
        read_cyclic_csv(_write(tmp_path, _rows(t, e, s)))
    t_bad = t.copy()
    t_bad[10] = t_bad[8]
    with pytest.raises(CyclicDataError, match="'time_s' is not strictly increasing: data row 11"):
        read_cyclic_csv(_write(tmp_path, "time_s,strain,stress_pa\n" + _rows(t_bad, e, s)))
    with pytest.raises(CyclicDataError, match="never reverses.*no unloading branch"):
        read_cyclic_csv(_write(tmp_path, "time_s,strain,stress_pa\n" + _rows(t[:21], e[:21], s[:21])))
    with pytest.raises(CyclicDataError, match="line 3: column 'strain' has 'abc'"):
        read_cyclic_csv(_write(tmp_path, "time_s,strain,stress_pa\n0,0,0\n1,abc,2\n" + _rows(t, e, s)))
    with pytest.raises(CyclicDataError, match="at least 20"):
        read_cyclic_csv(_write(tmp_path, "time_s,strain,stress_pa\n" + _rows(t[:5], e[:5], s[:5])))
    # Extra columns are ignored, and the order of the columns is free.
    ok = _write(
        tmp_path,
        "note,stress_pa,strain,time_s\n"
        + "".join(f"x,{float(c)!r},{float(b)!r},{float(a)!r}\n" for a, b, c in zip(t, e, s, strict=True)),
    )
    np.testing.assert_array_equal(read_cyclic_csv(ok)[2], s)
    with pytest.raises(ValueError, match="never reverses"):
        two_stage_fit(t[:21], e[:21], s[:21])
