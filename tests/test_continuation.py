"""Pseudo-arclength continuation: folds against sweep jumps, linear closed form, the seat, config."""

from __future__ import annotations

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat
from jaxseat import ConfigError
from jaxseat.engine import ContinuationSettings, branch_events, continuation

G = 9.81
STEADY = {"rtol": 1e-9, "atol": 1e-11}


@pytest.mark.slow  # ~35 s CPU; HB continuation folds are checked in the default suite
def test_folds_sit_at_the_jumps_of_up_and_down_sweeps(tmp_path):
    """2.5 kg block, c = 10 N s/m (elastic + damper), 0.1 and 0.2 g, branch 2 → 4.5 Hz.

    At 0.2 g the branch has two folds (measured 3.0962 and 3.2628 Hz); the up sweep (0.01 Hz
    grid) drops between the two grid frequencies around the upper fold and the down sweep
    jumps between those around the lower one. The orbits between the folds are unstable (a
    multiplier outside the unit circle), all others stable. At 0.1 g there is no fold. Run
    through ``jaxseat.run`` with one grid point per chunk and an output file (chunk store).
    """
    cfg = {
        "model": "foam_block",
        "foam_block": {"mass": 2.5, "damping": 10.0},
        "excitation": {"accel_g": [0.1, 0.2]},
        "sweep": {"freq_hz": [2.0, 4.5], "direction": "continuation", "harmonics": 2},
        "steady_state": STEADY,
        "run": {"progress": False, "chunk_size": 1},
    }
    ds = jaxseat.run(cfg, out=tmp_path / "branch.nc")
    assert bool(ds["reached_end"].all()) and int(ds["status"].max()) == 0
    low = ds.sel(accel_g=0.1)
    assert np.isnan(low["fold_freq_hz"]).all() and bool(low["stable"].where(low["valid"], True).all())
    br = ds.sel(accel_g=0.2)
    folds = np.sort(br["fold_freq_hz"].values)
    assert folds.shape == (2,) and np.all(np.isfinite(folds))
    assert float(br["hysteresis_low_hz"]) == pytest.approx(folds[0])
    assert json.loads(ds.attrs["folds"])[1]["folds_hz"] == pytest.approx(
        sorted(folds, reverse=True), abs=1e-6
    )

    # Stability flips at the folds: unstable exactly between them along the branch.
    n = int(br["n_points"])
    test = br["fold_test"].values[:n]
    between = np.cumsum(np.r_[0, (np.sign(test[1:]) != np.sign(test[:-1])).astype(int)]) == 1
    stable = br["stable"].values[:n].astype(bool)
    inside = np.flatnonzero(between)
    assert inside.size >= 3 and not stable[inside[1:-1]].any()  # the endpoints straddle the folds
    assert stable[~between].all()

    freqs = np.round(np.arange(2.9, 3.451, 0.01), 10)
    sweep_cfg = {**cfg, "excitation": {"accel_g": 0.2}, "run": {"progress": False}}
    sweep_cfg["sweep"] = {"freq_hz": freqs.tolist(), "direction": "both", "harmonics": 2}
    sweep_cfg["steady_state"] = {**STEADY, "tol": 1e-6, "max_windows": 40}
    sw = jaxseat.run(sweep_cfg)["amplitude"].sel(harmonic=1)
    up, down = sw.sel(direction="up").values, sw.sel(direction="down").values
    # In frequency order both jumps are drops: the upper branch ends at the upper fold (up sweep)
    # and the lower branch at the lower fold (the down sweep then jumps onto the upper branch).
    j_up = int(np.argmin(np.diff(up)))
    j_down = int(np.argmin(np.diff(down)))
    assert freqs[j_up] <= folds[1] < freqs[j_up + 1]
    assert freqs[j_down] < folds[0] <= freqs[j_down + 1]
    # Outside the hysteresis range the two sweeps agree: one stable orbit.
    outside = (freqs < folds[0]) | (freqs > folds[1])
    assert np.max(np.abs(up - down)[outside] / up[outside]) < 1e-4


@pytest.mark.slow  # ~15 s; default: test_third_model's continuation against the linear FRF
def test_small_amplitude_branch_is_the_linear_frf():
    """At 1e-4 g the elastic block is linear: along the branch |X_1| = m a / |k − m ω² + i c ω|
    with k = A σ_e'(ε₀)/H (measured within 2.4e-6; asserted 1e-3), f rises monotonically (no
    fold) and the branch reaches 5 Hz."""
    m, c, a = 2.5, 10.0, 1e-4 * G
    model = jaxseat.FoamBlock(m, c)
    st = jaxseat.SteadyStateSettings(harmonics=2, **STEADY)
    br = jax.jit(lambda: continuation(model, jnp.asarray(a), 2.0, 5.0, st))()
    n = int(br.n_points)
    assert bool(br.reached_end) and n > 10
    f = np.asarray(br.freq_hz)[:n]
    assert np.all(np.diff(f) > 0) and np.all(np.asarray(br.dfds)[:n] > 0)
    fn = float(model.natural_frequency_elastic())
    k = m * (2 * np.pi * fn) ** 2
    w = 2 * np.pi * f
    expected = m * a / np.abs(k - m * w**2 + 1j * c * w)
    got = np.abs(np.asarray(br.points.coeffs)[:n, 0, 1])
    assert np.max(np.abs(got / expected - 1)) < 1e-3
    assert not branch_events(br.freq_hz, br.arclength, br.dfds, br.pd_sign)["folds"]


def test_branch_events_on_known_curves():
    """Folds: the Hermite extremum is exact for a cubic f(s); period doubling: a sign flip of
    det(M + I); two folds make the hysteresis range."""
    s = np.linspace(0.0, 1.0, 11)
    f = 3.0 + 2.0 * s - 3.0 * s**2 + 0.5 * s**3  # extrema where 2 − 6 s + 1.5 s² = 0
    d = 2.0 - 6.0 * s + 1.5 * s**2
    pd = np.where(s < 0.55, 1.0, -1.0)
    ev = branch_events(f, s, d, pd, amplitude=s)
    s_star = (6.0 - np.sqrt(36.0 - 12.0)) / 3.0
    assert len(ev["folds"]) == 1
    assert ev["folds"][0]["freq_hz"] == pytest.approx(
        3.0 + 2 * s_star - 3 * s_star**2 + 0.5 * s_star**3, rel=1e-12
    )
    assert ev["folds"][0]["amplitude"] == pytest.approx(s_star, rel=1e-12)
    assert len(ev["period_doublings"]) == 1 and 3.0 < ev["period_doublings"][0]["freq_hz"]
    assert ev["hysteresis_hz"] is None
    f2 = np.concatenate([f, f[-1] + (s[1:] - 0.0) ** 2])  # turns back up: a second fold
    s2 = np.concatenate([s, 1.0 + s[1:]])
    d2 = np.concatenate([d, 2 * s[1:]])
    d2[len(s)] = 2 * s[1]
    ev2 = branch_events(f2, s2, d2, np.ones_like(s2))
    assert len(ev2["folds"]) == 2 and ev2["hysteresis_hz"][0] < ev2["hysteresis_hz"][1]


@pytest.mark.slow  # ~70 s CPU
def test_seat_branch_orbits_are_periodic_in_real_time():
    """Seat (Prony terms on) at 0.02 g from 3.0 to 3.4 Hz: every traced orbit is stable, and one
    period of the real-time integrator from its phase-0 state returns to it within 1e-7 of each
    state's largest |y| on the branch (continuation integrates in phase time τ = f t, so the check
    is a different solve; the harmonics of a separate shooting solve agreed to 1.4e-12)."""
    from jaxseat import SeatOccupant

    rep = jaxseat.seat_equilibrium(SeatOccupant())
    model = SeatOccupant(q_guess=rep.q)
    st = jaxseat.SteadyStateSettings(harmonics=2, rtol=1e-8, atol=1e-10)
    cs = ContinuationSettings(max_points=6, ds0=0.05, ds_max=0.2)
    accel = jnp.asarray(0.02 * G)
    br = jax.jit(lambda: continuation(model, accel, 3.0, 3.4, st, cs))()
    n = int(br.n_points)
    assert n >= 4 and int(br.status) == 0 and bool(np.asarray(br.points.stats["stable"])[:n].all())
    f = np.asarray(br.freq_hz)[:n]
    assert np.all(np.diff(f) > 0) and f[-1] > 3.1
    y0 = np.asarray(br.points.y0)[:n]
    aux = model.prepare()

    def period(fr, y):
        return jaxseat.integrate(model, jaxseat.Harmonic(fr, accel), y, 1.0 / fr, st, aux)[1]

    y_t = np.asarray(jax.jit(jax.vmap(period))(jnp.asarray(f), jnp.asarray(y0)))
    scale = np.max(np.abs(y0), axis=0) + 1e-12
    assert np.max(np.abs(y_t - y0) / scale) < 1e-7


@pytest.mark.parametrize(
    "change, match",
    [
        (
            {"sweep": {"freq_hz": [2.0, 4.0], "direction": "continuation", "method": "transient"}},
            "sweep.method",
        ),
        ({"sweep": {"freq_hz": [3.0], "direction": "continuation"}}, "two different frequencies"),
        ({"continuation": {"ds0": 0.01}}, "applies only with sweep.direction"),
        ({"continuation": {"step": 0.01}}, "unknown config key 'continuation.step'"),
        ({"continuation": {"ds0": 0.5, "ds_max": 0.1}}, "continuation.ds0"),
        ({"continuation": {"max_turn": 4.0}}, "continuation.max_turn"),
    ],
)
def test_continuation_config_errors(change, match):
    base = {"model": "foam_block", "sweep": {"freq_hz": [2.0, 4.0], "direction": "continuation"}}
    cfg = {**base, **change}
    if "sweep" not in change and "continuation" in change and "applies only" in match:
        cfg["sweep"] = {"freq_hz": [2.0, 4.0], "direction": "up"}
    with pytest.raises(ConfigError, match=match):
        jaxseat.load_config(cfg)


def test_continuation_config_resolves_to_shooting():
    spec = jaxseat.load_config(
        {"model": "foam_block", "sweep": {"freq_hz": [4.0, 2.0], "direction": "continuation"}}
    )
    assert spec.method == "shooting" and spec.continuation["max_points"] == 400
    assert "continuation" in jaxseat.load_config(spec.raw).raw


@pytest.mark.slow  # ~18 s CPU on one core; run by .ci/run with the slow tests
def test_branch_that_stops_early_is_flagged_and_warns():
    """Full buffers end a branch before the last frequency: reached_end is False, the points
    found are kept, and a warning names the keys to raise."""
    cfg = {
        "model": "foam_block",
        "foam_block": {"mass": 2.5, "damping": 10.0},
        "excitation": {"accel_g": 0.05},
        "sweep": {"freq_hz": [2.0, 4.0], "direction": "continuation", "harmonics": 1},
        "continuation": {"max_points": 5},
        "run": {"progress": False},
    }
    with pytest.warns(UserWarning, match="continuation.max_points"):
        ds = jaxseat.run(cfg)
    assert int(ds["n_points"]) == 5 and not bool(ds["reached_end"])
    assert np.all(np.isfinite(ds["freq_hz"].values)) and float(ds["freq_hz"].max()) < 4.0
