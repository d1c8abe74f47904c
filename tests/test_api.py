"""run() and the CLI: dataset layout, units, NetCDF round trip, chunked writing and resume."""

import jax
import numpy as np
import pytest
import xarray as xr

import jaxseat
from jaxseat.cli._main import main

CFG = {
    "model": "foam_block",
    "foam_block": {"mass": [1.0, 2.5], "damping": 10.0, "viscoelastic": False},
    "excitation": {"accel_g": 0.05},
    "sweep": {"freq_hz": [2.0, 3.0, 4.0], "direction": "both", "harmonics": 2},
    "steady_state": {"transient_cycles": 10, "transient_seconds": 5.0, "max_windows": 6},
    "run": {"chunk_size": 1, "progress": False},
}


@pytest.fixture(scope="module")
def result():
    return jaxseat.run(CFG)


def test_layout_and_units(result):
    ds = result
    assert ds["amplitude"].dims == ("mass", "direction", "freq_hz", "harmonic")
    assert list(ds["direction"].values) == ["up", "down"]
    assert list(ds["harmonic"].values) == [1, 2]
    for name, unit in [("amplitude", "m"), ("phase", "rad"), ("mean_offset", "m"), ("base_amplitude", "m")]:
        assert ds[name].attrs["units"] == unit
    assert ds["mass"].attrs["units"] == "kg" and ds["freq_hz"].attrs["units"] == "Hz"
    for name in ("phase", "converged", "status", "strain_out_of_range"):
        assert name in ds
    assert bool(ds["converged"].all()) and int(ds["status"].max()) == 0
    assert not bool(ds["strain_out_of_range"].any())
    spec = jaxseat.load_config(CFG)
    assert ds.attrs["config"] == spec.toml()
    # base amplitude = a g / omega^2
    f = ds["freq_hz"].values
    np.testing.assert_allclose(
        ds["base_amplitude"].isel(mass=0, direction=0).values, 0.05 * 9.81 / (2 * np.pi * f) ** 2
    )


def test_grid_points_match_single_runs(result):
    """Each grid point equals a run of that point alone (the grid is only a batch)."""
    one = jaxseat.run({**CFG, "foam_block": {**CFG["foam_block"], "mass": 2.5}})
    np.testing.assert_allclose(
        result["amplitude"].sel(mass=2.5).values, one["amplitude"].values, rtol=1e-12, atol=0
    )


def test_netcdf_round_trip(result, tmp_path):
    path = tmp_path / "r.nc"
    jaxseat.io._results.to_netcdf(result, path)
    back = xr.open_dataset(path)
    xr.testing.assert_allclose(back["amplitude"], result["amplitude"])
    assert back["converged"].dtype == bool
    assert back.attrs["config"] == result.attrs["config"]
    assert back["amplitude"].attrs["units"] == "m"


def test_interrupted_run_keeps_finished_chunks_and_resumes(tmp_path, sweep_calls):
    out = tmp_path / "sweep.nc"
    sweep_calls.interrupt_at(2)
    with pytest.raises(KeyboardInterrupt):
        jaxseat.run(CFG, out=out)
    parts = sorted((tmp_path / "sweep.nc.parts").glob("chunk_*.nc"))
    assert [p.name for p in parts] == ["chunk_00000.nc"]
    assert not out.exists()

    sweep_calls.count()
    ds = jaxseat.run(CFG, out=out)
    assert sweep_calls.n == 1  # only the unfinished chunk was computed
    assert out.exists() and not (tmp_path / "sweep.nc.parts").exists()
    ref = jaxseat.run(CFG)
    np.testing.assert_allclose(ds["amplitude"].values, ref["amplitude"].values, rtol=1e-12)


def test_failed_point_is_flagged_and_rest_returned():
    # The transient is 5 s, i.e. more periods (and steps) at higher frequency: with 1200 steps per
    # solve the 2 Hz points finish (about 1000 steps) and the 4 Hz points do not (about 1400).
    cfg = {
        **CFG,
        "sweep": {**CFG["sweep"], "direction": "independent"},
        "steady_state": {**CFG["steady_state"], "max_steps": 1200},
    }
    ds = jaxseat.run(cfg)
    status = ds["status"].values
    assert (status[..., 0] == 0).all() and (status[..., -1] == jaxseat.Status.MAX_STEPS).any()
    assert (status == jaxseat.Status.MAX_STEPS).any() and (status == 0).any()
    assert np.isnan(ds["amplitude"].values[status != 0]).all()
    assert np.isfinite(ds["amplitude"].values[status == 0]).all()


def test_statics_analyses():
    eq = jaxseat.run({**CFG, "analysis": {"kind": "equilibrium"}})
    np.testing.assert_allclose(eq["compression"].values, [0.0547, 0.4598], atol=5e-4)
    assert eq["equilibrium_height"].attrs["units"] == "m"
    nf = jaxseat.run({**CFG, "analysis": {"kind": "natural_frequency"}})
    assert nf["natural_frequency"].dims == ("mass", "form")
    np.testing.assert_allclose(nf["natural_frequency"].sel(form="elastic").values, [7.22, 3.59], atol=0.01)
    # Elastic + damper model: the dynamic form is the same linear oscillator.
    np.testing.assert_allclose(
        nf["natural_frequency"].sel(form="dynamic").values,
        nf["natural_frequency"].sel(form="elastic").values,
        rtol=1e-9,
    )


def test_cli_run_and_config_error(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text('model = "foam_block"\n[foam_block]\nmass = 2.5\n[analysis]\nkind = "natural_frequency"\n')
    assert main(["--cache-dir", "off", "run", str(cfg), "--out", str(tmp_path / "o.nc"), "--quiet"]) == 0
    assert (tmp_path / "o.nc").exists()
    cfg.write_text('model = "foam_block"\n[foam_block]\nmas = 2.5\n')
    assert main(["--cache-dir", "off", "run", str(cfg), "--quiet"]) == 2
    assert "foam_block.mas" in capsys.readouterr().err


def test_cyclic_test_analysis_matches_library_function():
    ds = jaxseat.run({"model": "foam", "analysis": {"kind": "cyclic_test"}, "cyclic_test": {"cycles": 2}})
    ref = jaxseat.cyclic_test(jaxseat.table1(), 0.0043, 0.667, 2, 400)
    np.testing.assert_allclose(ds["stress"].values, np.asarray(ref.stress), rtol=1e-12)
    assert ds["stress"].attrs["units"] == "Pa" and ds["time"].attrs["units"] == "s"
    assert int(ds["cycle"].max()) == 1
    with pytest.raises(jaxseat.ConfigError, match=r"'analysis\.kind' = 'equilibrium' does not apply"):
        jaxseat.run({"model": "foam", "analysis": {"kind": "equilibrium"}})


def test_strain_beyond_valid_range_is_flagged():
    """A heavy block driven hard exceeds strain_max = 0.7: the points are flagged, not hidden."""
    cfg = {
        "model": "foam_block",
        "foam_block": {"mass": 12.0, "damping": 10.0},
        "excitation": {"accel_g": 0.3},
        "sweep": {"freq_hz": [1.0, 6.0], "direction": "independent", "harmonics": 2},
        "run": {"progress": False},
    }
    ds = jaxseat.run(cfg)
    assert int(ds["status"].max()) == 0
    over = ds["strain_out_of_range"].values
    np.testing.assert_array_equal(over, ds["max_strain"].values > 0.7)
    assert over.any()
    # Time beyond the range is positive exactly where the flag is raised, and below one period.
    frac = ds["out_of_range_fraction"].values
    np.testing.assert_array_equal(frac > 0, over)
    assert (frac < 1).all()


class _Recorder:
    def __init__(self):
        self.seen = []

    def step(self, i):
        self.seen.append(i)


@pytest.mark.slow  # ~11 s on one core; run by .ci/run with the slow tests
def test_continuation_progress_object_sees_every_step_and_changes_nothing():
    """A reporter passed in hears each step once (not per grid point); a second reporter reuses
    the compiled program and hears its own run only."""
    freqs = jax.numpy.asarray([2.0, 3.0, 4.0])
    models = jax.vmap(lambda m: jaxseat.FoamBlock(m, 10.0))(jax.numpy.asarray([1.0, 2.5]))
    accels = jax.numpy.full(2, 0.05 * 9.81)
    st = jaxseat.SteadyStateSettings(harmonics=2)
    first, second = _Recorder(), _Recorder()
    assert isinstance(first, jaxseat.engine.Progress)
    with_hook = jaxseat.sweep_grid(models, accels, freqs, st, "up", first)
    jax.effects_barrier()
    jaxseat.sweep_grid(models, accels, freqs[::-1], st, "up", second)
    jax.effects_barrier()
    without = jaxseat.sweep_grid(models, accels, freqs, st, "up")
    assert first.seen == [0, 1, 2] and second.seen == [0, 1, 2]
    np.testing.assert_array_equal(np.asarray(with_hook.coeffs), np.asarray(without.coeffs))


def test_status_enumeration_carries_its_messages():
    assert [int(s) for s in jaxseat.Status] == [0, 1, 2, 3, 4, 5, 6, 7]
    assert jaxseat.Status(7).message == "left the model's valid range"  # rides only
    assert jaxseat.Status(1).message == "max_steps reached" and jaxseat.Status.STEP_COLLAPSE == 4
    assert {int(s): s.message for s in jaxseat.engine.STEADY_STATE_STATUSES} == {
        0: "ok",
        1: "max_steps reached",
        2: "solver failure",
        3: "non-finite state",
        5: "harmonic balance did not converge",
        6: "harmonic balance failed its period check",
    }
