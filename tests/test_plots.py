"""The figures read Datasets only: the shared response axes, and the posture's foam elements drawn
from the element end points an equilibrium Dataset carries.

Checks the drawn data against the Dataset (line data, circled points, peak markers), the posture's
profile-depth construction against the seat model's stations, and the element end points the
seat's reproduce step computes against the model's element lengths and strains.
"""

from __future__ import annotations

import math
from pathlib import Path

import jax.numpy as jnp
import matplotlib
import numpy as np
import pytest
import xarray as xr

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

import jaxseat as js  # noqa: E402
from jaxseat import plots, seat  # noqa: E402
from jaxseat.seat._setup_results import element_end_points as _element_ends  # noqa: E402

Q_EQ = (0.1153, 0.1210, math.radians(110.41), math.radians(7.80), math.radians(-31.90))  # seat frame


def response(directions=("up", "down"), bad=((0, 3),)) -> xr.Dataset:
    """A synthetic response: harmonic h is a resonance at 3 Hz and 6 Hz scaled by 10^-h (m)."""
    f = np.linspace(1.0, 8.0, 29)
    curve = 1.0 / np.abs(9.0 - f**2 + 0.5j * f) + 0.5 / np.abs(36.0 - f**2 + 0.8j * f)
    amp = np.stack([curve * 10.0 ** -(h + 2) for h in (1, 2, 3)], axis=-1)
    amp = np.broadcast_to(amp, (len(directions), *amp.shape)).copy()
    status = np.zeros((len(directions), len(f)), np.int32)
    for d, i in bad:
        status[d, i] = 2
    dims = ("direction", "freq_hz", "harmonic")
    return xr.Dataset(
        {"amplitude": (dims, amp), "status": (dims[:2], status), "converged": (dims[:2], status == 0)},
        coords={"direction": list(directions), "freq_hz": f, "harmonic": [1, 2, 3]},
    )


def _curves(ax):
    return [ln for ln in ax.lines if ln.get_label().startswith("harmonic")]


def test_response_axes_draws_every_curve_and_circles_bad_points():
    ds = response(bad=((0, 3), (1, 10), (1, 11)))
    ds["amplitude"][1, 10, 0] = np.nan  # a failed point without a value is circled at 0
    fig, ax = plt.subplots()
    n_bad = plots.plot_response_axes(ax, ds, "amplitude", (1, 2, 3), lines_hz=[3.0, np.nan])
    assert n_bad == 3
    curves = _curves(ax)
    assert len(curves) == 6  # 2 directions x 3 harmonics
    for ln, (d, h) in zip(curves, [(d, h) for d in range(2) for h in range(3)], strict=True):
        np.testing.assert_allclose(ln.get_ydata(), ds["amplitude"].values[d, :, h] * 1e3)
    circles = [ln for ln in ax.lines if ln.get_markeredgecolor() == "red" and len(ln.get_xdata())]
    xs = np.concatenate([c.get_xdata() for c in circles])
    ys = np.concatenate([c.get_ydata() for c in circles])
    np.testing.assert_allclose(np.sort(xs), np.sort(ds["freq_hz"].values[[3, 10, 11]]))
    assert np.isfinite(ys).all() and 0.0 in ys
    vlines = [ln for ln in ax.lines if ln.get_linestyle() == ":" and ln.get_xdata()[0] == ln.get_xdata()[1]]
    assert len(vlines) == 1  # the NaN line is skipped
    assert ax.get_ylim()[0] == 0.0
    assert any("3 point(s) failed" in t.get_text() for t in ax.texts)
    plt.close(fig)


def test_response_axes_log_scale_and_peaks():
    ds = response(directions=("up",), bad=())
    ds["amplitude"][0, 5, 2] = 0.0  # a non-positive amplitude is not drawn on a log axis
    fig, ax = plt.subplots()
    assert plots.plot_response_axes(ax, ds, "amplitude", log=True, n_peaks=2, ylabel=None) == 0
    assert ax.get_yscale() == "log" and ax.get_ylabel() == ""
    assert np.isnan(_curves(ax)[2].get_ydata()[5])
    peaks = [ln for ln in ax.lines if ln.get_marker() == "v"]
    a1 = ds["amplitude"].sel(direction="up", harmonic=1)
    want = js.analyses.find_peaks(a1["freq_hz"].values, a1.values, 2)
    assert [float(p.get_xdata()[0]) for p in peaks] == [p["freq_hz"] for p in want]
    assert [p["freq_hz"] for p in want] == pytest.approx([3.0, 6.0], abs=0.25)
    assert sorted(t.get_text() for t in ax.texts) == sorted(f"{p['freq_hz']:.2f} Hz" for p in want)
    plt.close(fig)


def test_response_panels_writes_png(tmp_path):
    ds = response()
    panels = [("(a)", ds, 3.0), ("(b)", ds, None), ("(c)", ds, 2.9)]
    out = plots.plot_response_panels(panels, tmp_path / "fig.png", "title", ncols=2)
    assert out.stat().st_size > 10_000


def element_end_points(model, q):
    """(body-side, base-side) end points (n_element, 2) of the foam elements at ``q`` (m)."""
    ends = _element_ends(model, q)
    return ends[:, :2], ends[:, 2:]


@pytest.fixture(scope="module")
def seat_and_q():
    return js.SeatOccupant(), jnp.asarray(Q_EQ)


def test_element_end_points_span_the_foam(seat_and_q):
    model, q = seat_and_q
    body, base = (np.asarray(x) for x in element_end_points(model, q))
    np.testing.assert_allclose(body, np.asarray(model.body_points(q)), rtol=0, atol=0)
    n_sup = np.asarray(model.support_normals())
    nb = model.seat.n_bottom
    # base ends lie on the rigid pan and back lines through the seat corner
    np.testing.assert_allclose(base[:nb] @ n_sup[0], 0.0, atol=1e-14)
    np.testing.assert_allclose(base[nb:] @ n_sup[1], 0.0, atol=1e-14)
    length = np.linalg.norm(body - base, axis=1)
    np.testing.assert_allclose(length, np.abs(np.asarray(model.element_lengths(q))), rtol=1e-12)
    t = np.asarray(model.thickness())
    strain = (t - np.asarray(model.element_lengths(q))) / t
    np.testing.assert_allclose(strain, np.asarray(model.element_strains(q)), rtol=1e-12, atol=1e-15)


def equilibrium(model, q, with_elements: bool) -> xr.Dataset:
    """A one-seat equilibrium Dataset with the variables the posture figure reads."""
    pts = np.asarray(model.points(q))
    strains = np.asarray(model.element_strains(q))
    nb = model.seat.n_bottom
    ds = xr.Dataset(
        {
            "q": ("coordinate", np.asarray(q)),
            "points": (("point", "axis"), pts),
            "strain_bottom": ("element_bottom", strains[:nb]),
            "strain_back": ("element_back", strains[nb:]),
            "force_bottom": ("element_bottom", np.ones(nb)),
            "force_back": ("element_back", np.ones(len(strains) - nb)),
            "floor_force": 80.0,
            "stable": True,
            "plausible": True,
        },
        coords={"point": list(js.seat.POINTS), "element_bottom": np.arange(1, nb + 1)},
    )
    if with_elements:
        body, base = (np.asarray(x) for x in element_end_points(model, q))
        labels = [f"bottom{i + 1}" for i in range(nb)] + [f"back{i + 1}" for i in range(len(body) - nb)]
        for name, v in (
            ("body_x", body[:, 0]),
            ("body_z", body[:, 1]),
            ("base_x", base[:, 0]),
            ("base_z", base[:, 1]),
        ):
            ds[f"element_{name}"] = xr.DataArray(v, dims="element", attrs={"units": "m"})
        ds = ds.assign_coords(element=labels)
    return ds


def test_posture_draws_elements_from_the_dataset(seat_and_q, tmp_path):
    model, q = seat_and_q
    ds = equilibrium(model, q, with_elements=True)
    body, base = seat.element_points(ds)
    assert seat.element_points(equilibrium(model, q, with_elements=False)) is None
    fig, ax = plt.subplots()
    seat._plot_geometry._draw_elements(fig, ax, ds, body, base, np.asarray(model.element_strains(q)))
    (lc,) = [c for c in ax.collections if isinstance(c, LineCollection)]
    segs = np.asarray(lc.get_segments())
    np.testing.assert_allclose(segs[:, 0], np.asarray(model.body_points(q)), atol=1e-15)
    np.testing.assert_allclose(segs[:, 1], base, atol=1e-15)
    # the profile-depth lines start on the segment axis at the model's stations
    s_bot, s_back = (np.asarray(s) for s in model.stations())
    e_torso, e_femur = (np.array([np.cos(q[k]), np.sin(q[k])]) for k in (2, 3))
    want = np.concatenate([q[:2] + s_bot[:, None] * e_femur, q[:2] + s_back[:, None] * e_torso])
    depth = [ln for ln in ax.lines if len(ln.get_xdata()) == 2 and ln.get_color() == "0.7"]
    starts = np.array([[ln.get_xdata()[0], ln.get_ydata()[0]] for ln in depth])
    np.testing.assert_allclose(starts, want, atol=1e-12)
    plt.close(fig)
    for flag in (True, False):
        out = seat.plot_posture(equilibrium(model, q, flag), tmp_path / f"posture_{flag}.png")
        assert out.stat().st_size > 10_000


def test_plot_result_asks_the_seat_setup_for_its_posture(seat_and_q, tmp_path, monkeypatch):
    """A seat equilibrium goes to the seat's own figure (``Setup.figure``); another model's result
    with the same variables, or a seat result of another kind, gets the generic figure."""
    model, q = seat_and_q
    drawn = []
    monkeypatch.setattr(
        seat._setup, "plot_posture", lambda ds, path, title: drawn.append(title) or Path(path)
    )
    ds = equilibrium(model, q, with_elements=True).assign_attrs(model="seat_occupant", analysis="equilibrium")
    assert plots.plot_result(ds, tmp_path / "eq.png") == tmp_path / "eq.png"
    assert drawn == ["seat_occupant equilibrium"]
    assert seat.SeatSetup().figure(ds.assign_attrs(analysis="modes"), tmp_path / "m.png", "t") is None
    other = ds.assign_attrs(model="foam_block")
    out = plots.plot_result(other[["floor_force", "q"]], tmp_path / "generic.png")
    assert out.stat().st_size > 5_000 and len(drawn) == 1
