"""Figures that show what matters: the seat's standard frequency-response figure adds the H-point's
vertical transmissibility and the vertical apparent mass, and a ride figure and the CLI summary
name each ride that left the foam's valid range (status 7) with the time it left.

Everything here is drawn from synthetic Datasets: a linear mass on a moving base in the seat's
frequency-response layout (its transmissibility and apparent mass are closed forms), and a small
ride grid with one status-7 point.
"""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
import xarray as xr

matplotlib.use("Agg")

from jaxseat import plots  # noqa: E402
from jaxseat.cli._summary import format_summary, summarize  # noqa: E402
from jaxseat.engine import G  # noqa: E402
from jaxseat.engine._results import RIDE_STATUSES, flag_meanings  # noqa: E402
from jaxseat.plots import _response, _ride_result  # noqa: E402
from jaxseat.plots._frf_ratios import hip_transmissibility, ratio_panels, vertical_apparent_mass  # noqa: E402

M, K, C = 60.0, 1.5e5, 600.0  # kg, N/m, N s/m: a 7.9 Hz mass on a moving base
LEVELS = (0.02, 0.1)


def _closed_form(f):
    """H-point transmissibility (k + c s) / (m s² + c s + k) and relative displacement X of the
    mass about the base acceleration a sin ωt (phasor −i a), per unit a."""
    s = 2j * np.pi * f
    t = (K + C * s) / (M * s**2 + C * s + K)
    x = M * 1j / (M * s**2 + C * s + K)
    return t, x


def seat_frf(bad_at=None) -> xr.Dataset:
    """The seat's layout: hip_z / hip_z_phase (m, rad; harmonics 1–3), apparent_mass (kg)."""
    f = np.linspace(0.1, 16.0, 80)
    t, x = _closed_form(f)
    a = np.asarray(LEVELS)[:, None, None] * G
    dims = ("accel_g", "direction", "freq_hz", "harmonic")
    amp = np.stack([np.abs(x)[None, None] * a, 1e-3 * np.abs(x)[None, None] * a, 0 * a + 0 * f], -1)
    ph = np.stack([np.broadcast_to(np.angle(x), amp.shape[:-1])] * 3, -1)
    status = np.zeros((len(LEVELS), 1, f.size), np.int32)
    if bad_at is not None:
        status[1, 0, bad_at] = 1
    g3 = dims[:3]
    return xr.Dataset(
        {
            "hip_z": (dims, amp, {"units": "m"}),
            "hip_z_phase": (dims, ph, {"units": "rad"}),
            "apparent_mass": (g3, np.broadcast_to(M * np.abs(t), status.shape).copy(), {"units": "kg"}),
            "apparent_mass_phase": (g3, np.broadcast_to(np.angle(t), status.shape).copy(), {"units": "rad"}),
            "status": (g3, status),
            "converged": (g3, status == 0),
        },
        coords={"accel_g": list(LEVELS), "direction": ["up"], "freq_hz": f, "harmonic": [1, 2, 3]},
        attrs={"model": "seat_occupant", "analysis": "frequency_response"},
    )


@pytest.fixture
def captured(monkeypatch):
    """The figures plot functions would save, kept open instead."""
    figs = []

    def keep(fig, path, dpi=130):
        figs.append(fig)
        return path

    monkeypatch.setattr(_response, "save_png", keep)
    monkeypatch.setattr(_ride_result, "save_png", keep)
    yield figs
    plots._common.pyplot().close("all")


def test_hip_transmissibility_and_apparent_mass_are_the_closed_forms():
    ds = seat_frf()
    t, _ = _closed_form(ds["freq_hz"].values)
    got = hip_transmissibility(ds)
    assert got.attrs["units"] == "1"
    for g in LEVELS:  # the level scales X and a alike
        np.testing.assert_allclose(got.sel(accel_g=g, direction="up"), np.abs(t), rtol=1e-10)
    assert abs(float(got.isel(accel_g=0, direction=0, freq_hz=0)) - 1.0) < 1e-3  # 0.1 Hz: moves with the base
    assert float(got.max()) > 5.0  # the resonance shows
    am = vertical_apparent_mass(ds)
    assert am.attrs["units"] == "kg"
    assert abs(float(am.isel(accel_g=0, direction=0, freq_hz=0)) - M) < 1e-3 * M  # the supported mass


def test_apparent_mass_of_a_force_output_is_force_over_base_acceleration():
    # the generic layout: amplitude/phase over an output dimension with hip_z and force_z
    ds = seat_frf()
    t, x = _closed_form(ds["freq_hz"].values)
    a = np.asarray(LEVELS)[:, None, None] * G
    force = np.abs(M * t)[None, None] * a  # the supports' force: m × absolute acceleration
    amp = np.stack([ds["hip_z"].values, np.stack([force, 0 * force, 0 * force], -1)], 3)
    ph = np.stack([ds["hip_z_phase"].values, 0 * amp[..., 1, :]], 3)
    dims = ("accel_g", "direction", "freq_hz", "output", "harmonic")
    generic = xr.Dataset(
        {"amplitude": (dims, amp), "phase": (dims, ph)},
        coords={
            **{k: ds[k] for k in ("accel_g", "direction", "freq_hz", "harmonic")},
            "output": ["hip_z", "force_z"],
        },
    )
    np.testing.assert_allclose(vertical_apparent_mass(generic), vertical_apparent_mass(ds), rtol=1e-10)
    np.testing.assert_allclose(hip_transmissibility(generic), hip_transmissibility(ds), rtol=1e-10)


def test_results_without_hip_or_force_or_under_fore_aft_input_get_no_new_panels():
    f = np.linspace(1.0, 8.0, 8)
    block = xr.Dataset(  # the foam block: one output, no hip, no force
        {
            "amplitude": (("freq_hz", "harmonic"), np.ones((8, 1))),
            "phase": (("freq_hz", "harmonic"), np.zeros((8, 1))),
        },
        coords={"freq_hz": f, "harmonic": [1], "accel_g": 0.02},
    )
    assert ratio_panels(block) == []
    fore_aft = seat_frf().assign_attrs(excitation_axis="x: fore-aft base excitation")
    assert ratio_panels(fore_aft) == []


def test_standard_frf_figure_adds_labeled_transmissibility_and_apparent_mass_axes(captured, tmp_path):
    ds = seat_frf(bad_at=30)
    plots.plot_result(ds, tmp_path / "frf.png")
    (fig,) = captured
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == 2 + 2  # the two new panels, then hip_z at each level
    t_ax, m_ax = axes[:2]
    assert "transmissibility" in t_ax.get_title() and t_ax.get_ylabel().endswith("(1)")
    assert "apparent mass" in m_ax.get_title() and m_ax.get_ylabel().endswith("(kg)")
    for ax in axes:
        assert ax.get_xlabel() == "excitation frequency (Hz)"
    t, _ = _closed_form(ds["freq_hz"].values)
    curves = [ln for ln in t_ax.lines if ln.get_label().startswith("accel_g")]
    assert [ln.get_label() for ln in curves] == ["accel_g = 0.02", "accel_g = 0.1"]
    np.testing.assert_allclose(curves[0].get_ydata(), np.abs(t), rtol=1e-10)
    np.testing.assert_allclose(m_ax.lines[0].get_ydata()[0], M, rtol=1e-3)
    circled = [ln for ln in t_ax.lines if ln.get_markeredgecolor() == "red" and len(ln.get_xdata())]
    assert len(circled) == 1 and circled[0].get_xdata()[0] == ds["freq_hz"].values[30]


def ride(status, times=None) -> xr.Dataset:
    """A ride grid (scale × seed) whose status-7 points have NaN metrics."""
    status = np.asarray(status, np.int32)
    t = np.arange(400) / 100.0
    g = ("scale", "seed")
    bad = status == 7
    seat = np.where(bad[..., None], np.nan, np.sin(7 * t))
    data = {
        "floor_accel_z": (
            (*g, "time"),
            np.broadcast_to(np.cos(5 * t), (*status.shape, t.size)),
            {"units": "m/s^2"},
        ),
        "seat_accel_z": ((*g, "time"), seat, {"units": "m/s^2"}),
        "SEAT": (g, np.where(bad, np.nan, 0.8), {"units": "1"}),
        "weighted_rms": ((*g, "signal"), np.where(bad[..., None], np.nan, [0.5, 0.4]), {"units": "m/s^2"}),
        "status": (g, status, {"flag_meanings": flag_meanings(RIDE_STATUSES)}),
    }
    if times is not None:
        data["out_of_range_time"] = (g, np.where(bad, times, np.nan), {"units": "s"})
    return xr.Dataset(
        data,
        coords={"scale": [1.0, 7.0], "seed": [0, 1], "time": t, "signal": ["floor_accel_z", "seat_accel_z"]},
        attrs={"model": "foam_block", "analysis": "ride"},
    )


def test_ride_figure_marks_the_point_that_left_the_range_and_when(captured, tmp_path):
    ds = ride([[0, 0], [0, 7]], times=3.2)
    plots.plot_result(ds, tmp_path / "ride.png")
    (fig,) = captured
    seat_ax = fig.axes[1]
    crosses = [ln for ln in seat_ax.lines if ln.get_marker() == "X" and ln.get_color() == "red"]
    assert len(crosses) == 1 and crosses[0].get_xdata()[0] == 7.0  # at scale 7, where SEAT is NaN
    notes = [a.get_text() for a in seat_ax.texts]
    assert "seed 1: t = 3.2 s" in notes
    assert any("scale = 7, seed = 1 left at t = 3.2 s" in x.get_text() for x in fig.texts)
    assert "left the valid range (metrics NaN)" in seat_ax.get_legend_handles_labels()[1]


def test_single_ride_that_left_the_range_shows_the_time_on_its_signals(captured, tmp_path):
    ds = ride([[0, 0], [0, 7]], times=3.2).isel(scale=1, seed=1)
    plots.plot_result(ds, tmp_path / "one.png")
    (fig,) = captured
    lines = [ln for ln in fig.axes[0].lines if ln.get_label().startswith("left the valid range")]
    assert len(lines) == 1 and lines[0].get_xdata()[0] == pytest.approx(3.2)
    assert any("left at t = 3.2 s" in x.get_text() for x in fig.texts)


def test_ride_without_flagged_points_is_drawn_as_before(captured, tmp_path):
    plots.plot_result(ride([[0, 0], [0, 0]], times=np.nan), tmp_path / "ok.png")
    (fig,) = captured
    assert not any("valid range" in x.get_text() for x in fig.texts)
    assert not any(ln.get_marker() == "X" for ax in fig.axes for ln in ax.lines)


def test_summary_names_each_ride_that_left_the_range_and_when():
    s = summarize(ride([[0, 7], [0, 7]], times=[[np.nan, -0.5], [np.nan, 3.2]]))
    assert s["quality"]["out_of_range"] == [
        {"point": {"scale": 1.0, "seed": 1}, "time_s": -0.5},
        {"point": {"scale": 7.0, "seed": 1}, "time_s": 3.2},
    ]
    text = format_summary(s)
    assert "2 left the model's valid range" in text
    assert "scale = 1, seed = 1 left at t = -0.5 s (in the lead-in): the ride stopped there" in text
    assert "scale = 7, seed = 1 left at t = 3.2 s: the ride stopped there, its metrics are NaN" in text
    assert "out_of_range_time" not in text  # per ride above, not as a min..max row
    # a result written before the time was recorded still names the point
    old = format_summary(summarize(ride([[0, 0], [0, 7]])))
    assert "scale = 7, seed = 1 left (time not recorded)" in old
