"""Ride figures and biodynamics: weighting curves, the normalized apparent mass of a base-excited
mass against its closed form, resonance against level, and every ride figure from small datasets."""

import numpy as np
import pytest
import xarray as xr

from jaxseat import plots
from jaxseat.analyses import normalized_apparent_mass, resonance_vs_level
from jaxseat.engine import G
from jaxseat.reproduce._ride import weighting_dataset

M, C = 2.5, 8.0  # kg, N s/m


def _sdof_response(levels, stiffness, f):
    """Relative displacement of a linear mass on a moving base, in the frequency-response layout:
    base a sin(wt) (phasor -i a), X = -m (-i a) / (m s^2 + c s + k)."""
    amp, ph = [], []
    for g, k in zip(levels, stiffness, strict=True):
        s = 2j * np.pi * f
        x = M * 1j * g * G / (M * s**2 + C * s + k)
        amp.append(np.stack([np.abs(x), 0 * f], -1))
        ph.append(np.stack([np.angle(x), 0 * f], -1))
    dims = ("accel_g", "direction", "freq_hz", "harmonic")
    return xr.Dataset(
        {"amplitude": (dims, np.asarray(amp)[:, None]), "phase": (dims, np.asarray(ph)[:, None])},
        coords={"accel_g": list(levels), "direction": ["up"], "freq_hz": f, "harmonic": [1, 2]},
    )


def test_weighting_curves_hold_the_published_values(tmp_path):
    w = weighting_dataset(np.array([1.0, 10 ** (6 / 10)]))
    np.testing.assert_allclose(w["magnitude"].sel(weighting="Wk"), [0.4825, 0.9648], atol=6e-5)
    assert set(w["weighting"].values) == {"Wb", "Wc", "Wd", "We", "Wf", "Wj", "Wk"}
    assert plots.plot_weightings(weighting_dataset(), tmp_path / "w.png").stat().st_size > 10_000


def test_normalized_apparent_mass_of_a_base_excited_mass_is_its_transmissibility():
    f = np.linspace(0.2, 12.0, 1181)
    k = np.array([600.0, 450.0])  # N/m: the second level is softer
    ds = _sdof_response([0.01, 0.2], k, f)
    nam = normalized_apparent_mass(ds).sel(direction="up")
    s = 2j * np.pi * f
    for i, kk in enumerate(k):
        closed = np.abs((C * s + kk) / (M * s**2 + C * s + kk))
        np.testing.assert_allclose(nam.isel(accel_g=i), closed, rtol=1e-12)
    # the peak of |(cs+k)/(ms^2+cs+k)|: w_p = w_n sqrt(sqrt(1 + 8 z^2) - 1) / (2 z)
    res = resonance_vs_level(ds).sel(direction="up").values
    wn, z = np.sqrt(k / M), C / (2 * np.sqrt(k * M))
    fp = wn * np.sqrt(np.sqrt(1 + 8 * z**2) - 1) / (2 * z) / (2 * np.pi)
    np.testing.assert_allclose(res, fp, atol=5e-4)  # grid step 0.01 Hz
    assert res[1] < res[0]  # softening with level shows as a falling resonance


def test_apparent_mass_variable_is_normalized_by_its_low_frequency_value():
    f = np.linspace(1.0, 10.0, 91)
    am = 50.0 / np.abs(1 - (f / 5.0) ** 2 + 0.3j * f / 5.0)
    ds = xr.Dataset(
        {"apparent_mass": (("accel_g", "freq_hz"), np.stack([am, 0.9 * am]))},
        coords={"accel_g": [0.02, 0.1], "freq_hz": f},
    )
    nam = normalized_apparent_mass(ds)
    np.testing.assert_allclose(nam.isel(freq_hz=0), 1.0)
    np.testing.assert_allclose(nam.isel(accel_g=1), am / am[0])
    with pytest.raises(ValueError, match="apparent_mass"):
        normalized_apparent_mass(xr.Dataset({"x": ("freq_hz", f)}, coords={"freq_hz": f}))
    with pytest.raises(ValueError, match="no 'level'"):
        resonance_vs_level(ds, level="level")


def test_ride_figures_draw_from_small_datasets(tmp_path):
    t = np.arange(400) / 200.0
    rec = xr.Dataset(
        {
            n: ("time", np.sin(7 * t) * (1 + i))
            for i, n in enumerate(("floor_w", "seat_w", "floor_running_rms", "seat_running_rms"))
        },
        coords={"time": t},
    )
    th = xr.Dataset(
        {
            "SEAT_linear": ("thickness_mm", [3.3, 3.1, 2.9]),
            "SEAT_time": (("thickness_time_mm", "seed"), [[3.9, 4.1]]),
        },
        coords={"thickness_mm": [30.0, 50.0, 70.0], "thickness_time_mm": [50.0], "seed": [0, 1]},
    )
    f = np.linspace(0.5, 40, 80)
    design = xr.Dataset(
        {
            "transmissibility": (("input", "design", "freq_hz"), np.ones((2, 2, f.size))),
            "psd": (("input", "freq_hz"), np.exp(-f)[None].repeat(2, 0)),
            "SEAT_linear": (("input", "design"), [[3.3, 2.0], [1.5, 1.2]]),
        },
        coords={"input": ["EM6", "road_C_60"], "design": ["before", "after"], "freq_hz": f},
    )
    res = xr.Dataset(
        {"resonance_hz": (("model", "level"), [[3.5, 3.0], [6.0, np.nan]])},
        coords={"model": ["a", "b"], "level": [0.01, 0.2]},
    )
    ds = _sdof_response([0.01, 0.2], np.array([600.0, 450.0]), np.linspace(0.5, 10, 96)).sel(direction="up")
    am = [("block", normalized_apparent_mass(ds), resonance_vs_level(ds))]
    for path in (
        plots.plot_ride_record(rec, tmp_path / "r.png"),
        plots.plot_seat_vs_thickness(th, tmp_path / "t.png"),
        plots.plot_seat_design(design, tmp_path / "d.png"),
        plots.plot_resonance_vs_level(res, tmp_path / "l.png"),
        plots.plot_normalized_apparent_mass(am, tmp_path / "a.png"),
    ):
        assert path.stat().st_size > 10_000


@pytest.mark.slow  # ~1-2 min: settles the seat and compiles its linearization; the figure
# functions themselves are covered by test_ride_figures_draw_from_small_datasets
def test_reproduce_ride_runs_on_a_tiny_grid(tmp_path):
    from jaxseat.reproduce._ride import reproduce_ride
    from jaxseat.seat import default_seat

    _, q = default_seat()  # settled
    _, q_newton = default_seat(q + np.array([2e-4, -2e-4, 2e-3, -2e-3, 2e-3]))  # Newton from near it
    assert np.allclose(q_newton, q, rtol=0, atol=1e-9)
    with pytest.raises(ValueError, match="q_start must be 5 finite values"):
        default_seat(q[:3])
    names = ("xi_m", "zeta_m", "theta1_deg", "theta2_deg", "theta3_deg")
    q_seat = dict(zip(names, [*q[:2], *np.rad2deg(q[2:])], strict=True))  # as in summary.json
    out = reproduce_ride(tmp_path, progress=False, q_seat=q_seat, thickness_mm=(47.5, 52.5))
    assert set(out["seat_vs_thickness"]) == {"47.5mm", "50mm", "52.5mm"}  # the default is always in
    assert all(v is not None and 1.0 < v < 10.0 for v in out["seat_vs_thickness"].values())  # all converge
    assert 1.0 < out["em6_seat_linear_SEAT_seed0"] < 10.0
    for name in ("ride_weightings", "ride_em6_seat", "ride_seat_vs_thickness"):
        assert (tmp_path / f"{name}.png").exists() and (tmp_path / f"{name}.nc").exists()
