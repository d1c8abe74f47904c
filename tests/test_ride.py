"""analysis.kind = "ride": time-domain rides vs the harmonic steady state, the spectral shortcut,
SEAT limits and a measured-signal round trip through the CLI."""

import subprocess
import sys

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr

import jaxseat
from jaxseat.analyses import linear_seat_value, transmissibility
from jaxseat.analyses._ride import RideOptions, ride_one
from jaxseat.comfort import input_spectrum
from jaxseat.engine import Harmonic, SteadyStateSettings, steady_state
from jaxseat.foam import tangent_modulus
from jaxseat.foam_block import FoamBlock
from jaxseat.io import write_signal_csv

RIDE = {"model": "foam_block", "analysis": {"kind": "ride"}, "run": {"progress": False}}


@pytest.mark.slow
def test_small_sinusoid_ride_matches_the_harmonic_steady_state():
    model = FoamBlock(mass=2.5)
    f, a, fs = 4.0, 0.02 * 9.81, 200.0
    t = np.arange(int(8 * fs)) / fs
    floor = a * np.sin(2 * np.pi * f * t)
    opt = RideOptions((0,), (1.0,), fs, 0, SteadyStateSettings(), 100_000)
    acc, _, code, _, _ = eqx.filter_jit(ride_one)(model, jnp.asarray(floor), opt)
    assert int(code) == 0
    tail = slice(int(6 * fs), None)  # last 2 s = 8 periods, after 12 decay times 2m/c
    x = np.asarray(acc)[0, tail]
    a1 = 2 / x.size * np.sum(x * np.exp(-2j * np.pi * f * t[tail]))
    ss = steady_state(model, Harmonic(jnp.asarray(f), jnp.asarray(a)))
    x1 = complex(ss.coeffs[0, 1])
    expected = -((2 * np.pi * f) ** 2) * x1 - 1j * a  # absolute acceleration phasor (cos convention)
    assert abs(a1 - expected) < 5e-3 * abs(expected)


def test_linear_transmissibility_of_the_elastic_block_is_the_closed_form():
    model = FoamBlock(mass=2.5, damping=10.0)
    e0 = model.equilibrium_strain()
    k = float(model.area * tangent_modulus(model.foam, e0) / model.height)
    f = np.array([0.0, 0.5, 3.0, 6.0, 20.0])
    s = 2j * np.pi * f
    closed = (10.0 * s + k) / (2.5 * s**2 + 10.0 * s + k)
    for method in ("solve", "modal"):
        got = np.asarray(transmissibility(model, f, (0,), jnp.asarray([1.0]), method=method))[0]
        np.testing.assert_allclose(got, closed, rtol=1e-9, err_msg=method)


def test_modal_shortcut_equals_the_solve_for_the_viscoelastic_block():
    # the Prony states make A non-symmetric with a cluster of slow real eigenvalues
    model = FoamBlock(mass=2.5, damping=10.0, viscoelastic=1.0)
    f = np.arange(0, 1201) * 0.05
    t_solve, t_modal = (
        np.asarray(transmissibility(model, f, (0,), jnp.asarray([1.0]), method=m))[0]
        for m in ("solve", "modal")
    )
    np.testing.assert_allclose(t_modal, t_solve, rtol=1e-9, atol=1e-12)
    psd = input_spectrum("EM6", f)
    seats = [float(linear_seat_value(model, f, psd, 0, method=m)) for m in ("solve", "modal")]
    assert abs(seats[0] - seats[1]) < 1e-10 * seats[0] and seats[0] > 1.0
    with pytest.raises(ValueError, match="'solve' or 'modal'"):
        transmissibility(model, f, (0,), jnp.asarray([1.0]), method="eig")


@pytest.fixture(scope="module")
def em6_ride():
    cfg = {
        **RIDE,
        "excitation": {
            "kind": "spectrum",
            "spectrum": "EM6",
            "duration": 6.0,
            "sample_rate": 200.0,
            "seed": [0, 1],
            "scale": [0.01, 10.0],  # the second level compresses the foam beyond strain_max
            "lead_in": 2.0,
        },
    }
    return jaxseat.run(cfg)


def test_ride_beyond_the_foam_range_is_flagged_and_the_grid_returns(em6_ride):
    bad = em6_ride.sel(scale=10.0)
    assert (bad.status == 7).all()  # OUT_OF_RANGE: stopped at the first strain past strain_max
    assert "7=left_the_model's_valid_range" in em6_ride.status.attrs["flag_meanings"]
    assert np.isnan(bad.SEAT).all() and np.isnan(bad.seat_accel_z).all()
    assert np.isfinite(bad.SEAT_linear).all()  # the shortcut does not depend on the ride
    # it stopped early instead of spending its step budget
    assert (bad.solver_steps < em6_ride.sel(scale=0.01).solver_steps).all()
    assert (em6_ride.sel(scale=0.01).status == 0).all()


def test_ride_records_when_it_left_the_range(em6_ride):
    t = em6_ride.out_of_range_time
    assert t.attrs["units"] == "s"
    assert np.isnan(t.sel(scale=0.01)).all()  # status 0: it never left
    left = t.sel(scale=10.0)
    assert ((left >= -2.0) & (left < 0.0)).all()  # ten times EM6 leaves within the 2 s lead-in


@pytest.mark.slow  # ~20 s: three compiles of one ride
def test_the_time_a_ride_left_the_range_brackets_the_last_sample_in_it():
    model, fs = FoamBlock(mass=2.5), 200.0
    t = np.arange(int(4 * fs)) / fs
    floor = 8.0 * t * np.sin(2 * np.pi * 4.0 * t)  # growing until the foam passes strain_max
    opt = RideOptions((0,), (1.0,), fs, 0, SteadyStateSettings(), 100_000)
    one = eqx.filter_jit(ride_one)
    *_, code, _, t_out = one(model, jnp.asarray(floor), opt)
    assert int(code) == 7 and 0.5 < float(t_out) < 3.9
    n = int(np.ceil(float(t_out) * fs))  # the first sample at or after it
    *_, before, _, t_before = one(model, jnp.asarray(floor[:n]), opt)  # ends one sample earlier
    *_, after, _, t_after = one(model, jnp.asarray(floor[: n + 1]), opt)
    assert int(before) == 0 and np.isnan(float(t_before))  # up to the sample before: in range
    assert int(after) == 7 and float(t_after) == float(t_out)


def test_ride_dataset_layout_and_units(em6_ride):
    ds = em6_ride.sel(scale=0.01)
    assert ds.sizes["seed"] == 2 and ds.sizes["time"] == 1200
    assert list(ds.signal.values) == ["floor_accel_z", "seat_accel_z"]
    assert ds.time.attrs["units"] == "s" and ds.seat_accel_z.attrs["units"] == "m/s^2"
    assert ds.vdv.attrs["units"] == "m/s^1.75" and ds.SEAT.attrs["units"] == "1"
    assert (ds.status == 0).all()
    # seeds are a grid dimension: different records, different SEAT
    assert not np.allclose(ds.floor_accel_z.isel(seed=0), ds.floor_accel_z.isel(seed=1))
    assert float(abs(ds.SEAT.isel(seed=0) - ds.SEAT.isel(seed=1))) > 1e-5
    # the crest factor of Gaussian-like noise lies well above a sinusoid's sqrt(2)
    assert (ds.crest_factor > 2.0).all()


def test_spectral_shortcut_agrees_with_the_time_domain(em6_ride):
    ds = em6_ride.sel(scale=0.01)
    np.testing.assert_allclose(ds.SEAT, ds.SEAT_linear, rtol=0.02)
    # and with the PSD-only shortcut (no record at all)
    f = np.linspace(0.0, 100.0, 6001)
    seat = float(eqx.filter_jit(linear_seat_value)(FoamBlock(mass=2.5), f, input_spectrum("EM6", f), 0))
    np.testing.assert_allclose(ds.SEAT_linear, seat, rtol=0.01)


@pytest.mark.slow
def test_seat_of_the_block_tends_to_one_at_low_frequency(tmp_path):
    f = np.linspace(0.0, 1.2, 13)
    psd = np.where((f >= 0.1) & (f <= 0.2), 0.1, 0.0)  # far below the block's resonance (~3 Hz)
    np.savetxt(tmp_path / "psd.csv", np.stack([f, psd], -1), delimiter=",", header="f_hz,psd", comments="")
    exc = {
        "kind": "spectrum",
        "spectrum": str(tmp_path / "psd.csv"),
        "duration": 20.0,
        "sample_rate": 50.0,
        "lead_in": 5.0,
    }
    ds = jaxseat.run({**RIDE, "excitation": exc})
    assert abs(float(ds.SEAT) - 1.0) < 0.01
    assert abs(float(ds.SEAT_linear) - 1.0) < 0.01


@pytest.mark.slow  # ~11 s (a CLI subprocess); signal files and signal-driven runs: tests/test_excitation.py
def test_measured_signal_round_trip_through_the_cli(tmp_path):
    fs0 = 250.0  # the file's rate; the run resamples to 100 Hz
    t = np.arange(int(4 * fs0)) / fs0
    rng = np.random.default_rng(1)
    z = 0.3 * np.sin(2 * np.pi * 2.0 * t) + 0.05 * rng.standard_normal(t.size)
    write_signal_csv(tmp_path / "floor.csv", t, z, 0.1 * z)
    (tmp_path / "ride.toml").write_text(
        'model = "foam_block"\n[analysis]\nkind = "ride"\n'
        '[excitation]\nkind = "signal"\nfile = "floor.csv"\nsample_rate = 100.0\n'
    )
    out = tmp_path / "ride.nc"
    res = subprocess.run(
        [sys.executable, "-m", "jaxseat", "run", str(tmp_path / "ride.toml"), "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    with xr.open_dataset(out) as ds:
        np.testing.assert_allclose(ds.time, np.arange(400) / 100.0)
        np.testing.assert_allclose(ds.floor_accel_z, np.interp(ds.time, t, z), atol=1e-12)
        np.testing.assert_allclose(ds.floor_accel_x, 0.1 * ds.floor_accel_z, atol=1e-12)
        assert int(ds.status) == 0 and 0.5 < float(ds.SEAT) < 2.0
        assert "does not drive model = 'foam_block'" in ds.attrs["fore_aft_input"]  # said, not ignored
