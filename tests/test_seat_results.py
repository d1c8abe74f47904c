"""Seat results a user can read (issue 15, item 7): named points with the paper's letters, one
H-point definition, body angles in degrees, modes as point displacements labelled by their
dominant motion, names that say what they are; generic over a head and a pivoting back."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat
from jaxseat.seat import Occupant, Seat, SeatOccupant
from jaxseat.seat._setup import SeatSetup
from jaxseat.seat._setup_results import (
    MODE_SCALE,
    MOTIONS,
    mode_labels,
    mode_motions,
    mode_point_shapes,
    point_coords,
    segments,
)
from jaxseat.setups import load_config

DEG = np.pi / 180.0
Q_PAPER = (0.1153, 0.1210, 110.41 * DEG, 7.80 * DEG, -31.90 * DEG)
Q_BOTH = (0.1271, 0.1206, 101.14 * DEG, 7.85 * DEG, -29.21 * DEG, 103.15 * DEG, 101.12 * DEG)
PAPER = SeatOccupant(q_guess=jnp.asarray(Q_PAPER))
BOTH = SeatOccupant(
    Occupant(head=True), Seat(seat_back_angle=100 * DEG, back_pivot=True), q_guess=jnp.asarray(Q_BOTH)
)


def test_points_are_named_and_keep_the_paper_letters():
    c = point_coords(PAPER)
    assert list(c["point"].values) == ["neck", "hip", "knee", "foot", "torso_com", "femur_com", "shin_com"]
    assert list(c["point_label"].values) == ["A", "B", "C", "D", "G1", "G2", "G3"]
    h = point_coords(BOTH)
    assert list(h["point"].values)[-2:] == ["head_top", "head_com"]
    assert list(h["point_label"].values)[-2:] == ["E", "G4"]
    assert segments(PAPER) == ["torso", "femur", "shin"]
    assert segments(BOTH) == ["torso", "femur", "shin", "head", "seat_back"]


@pytest.mark.parametrize(
    "model,coordinate,label",
    [
        (PAPER, "zeta", "vertical"),  # the whole body moves up: the hip's vertical motion
        (PAPER, "xi", "fore-aft"),
        (PAPER, "theta1", "pitch"),  # torso turns about the hip
        (PAPER, "theta2", "knee/leg"),  # thigh turns about the hip
        (BOTH, "theta_head", "head"),
        (BOTH, "theta_back", "seat back"),
    ],
)
def test_mode_label_names_the_coordinate_that_moves(model, coordinate, label):
    """A shape moving one coordinate gets that motion's label; its point displacements are the
    finite-difference motion of the points, scaled to MODE_SCALE at the point that moves most."""
    q = np.asarray(model.q_guess)
    shape = np.zeros((model.n_q, 1))
    shape[list(model.coordinates).index(coordinate), 0] = 1.0
    disp, qs = mode_point_shapes(model, q, shape)
    scores = mode_motions(model, disp, qs)
    largest = max(np.max(np.linalg.norm(disp[0], axis=-1)), np.nan_to_num(scores[0, -1]))  # back com
    assert largest == pytest.approx(MODE_SCALE, rel=1e-12)
    h = 1e-7
    fd = (
        np.asarray(model.points(jnp.asarray(q + h * qs[:, 0]))) - np.asarray(model.points(jnp.asarray(q)))
    ) / h
    np.testing.assert_allclose(disp[0], fd, atol=1e-8)
    assert mode_labels(scores)[0] == label
    assert scores.shape == (1, len(MOTIONS))


def test_mode_labels_of_nan_modes_are_empty():
    assert list(mode_labels(np.array([[np.nan] * len(MOTIONS), [0.1, 0.2, 0, 0, np.nan, np.nan]]))) == [
        "",
        "fore-aft",
    ]


def _fake_response(model: SeatOccupant, accel=0.5, axis: str = "z"):
    """SeatSetup's frequency-response layout from synthetic harmonic coefficients (no solve), under
    a base excitation along ``axis``."""
    spec = load_config(
        {
            "model": "seat_occupant",
            "excitation": {"accel_g": 0.05, **({"axis": axis} if axis != "z" else {})},
            "sweep": {"freq_hz": [4.0, 6.0], "harmonics": 2},
        }
    )
    rng = np.random.default_rng(0)
    n_out = len(model.output_names)
    coeffs = rng.standard_normal((1, 2, n_out, 3)) + 1j * rng.standard_normal((1, 2, n_out, 3))
    models = jax.tree.map(lambda x: jnp.asarray(x)[None], model)
    return coeffs, SeatSetup().response_variables(spec, {}, coeffs, np.asarray(accel), models)


@pytest.mark.parametrize("model", [PAPER, BOTH], ids=["paper", "head_and_back"])
def test_frequency_response_angles_in_degrees_and_named_points(model):
    coeffs, (head, tail, coords) = _fake_response(model)
    names = model.output_names
    angles = [i for i, o in enumerate(names) if o.startswith("theta")]
    assert head["angle"].attrs["units"] == "deg" and head["angle_phase"].attrs["units"] == "rad"
    np.testing.assert_allclose(head["angle"].values, np.rad2deg(np.abs(coeffs[..., angles, 1])))
    assert list(coords["segment"].values) == segments(model)
    assert list(coords["point"].values) == ["neck", "hip", "knee", "foot"]
    assert list(coords["point_label"].values) == ["A", "B", "C", "D"]
    assert list(coords["all_point"].values) == point_coords(model)["point"].values.tolist()
    assert list(coords["coordinate"].values) == list(model.coordinates)
    assert tail["q_equilibrium"].attrs["units"] == ", ".join(model.coordinate_units)


@pytest.fixture(scope="module")
def equilibrium():
    return jaxseat.run({"model": "seat_occupant", "analysis": {"kind": "equilibrium"}})


def test_equilibrium_has_one_h_point_and_says_what_each_distance_is(equilibrium):
    ds = equilibrium
    q = ds["q"].values
    # the H-point is the hip joint B = (xi, zeta) in the seat frame: one meaning
    assert float(ds["h_point_z"]) == q[1] and float(ds["h_point_x"]) == q[0]
    np.testing.assert_allclose(ds["points"].sel(point="hip").values, q[:2], atol=1e-15)
    assert float(ds["h_point_z"]) == pytest.approx(0.1210, abs=2e-4)
    # the perpendicular distances of the plausibility checks, from the lines' normals (Table 2)
    a, ts = 4 * DEG, 110 * DEG
    assert float(ds["hip_distance_to_pan"]) == pytest.approx(q[:2] @ [-np.sin(a), np.cos(a)], abs=1e-12)
    assert float(ds["hip_distance_to_back"]) == pytest.approx(q[:2] @ [np.sin(ts), -np.cos(ts)], abs=1e-12)
    # the foot's height above the floor level (0.163 m below O): positive on the toe board
    foot = ds["points"].sel(point="foot").values
    assert float(ds["foot_above_floor"]) == pytest.approx(foot[1] + 0.163, abs=1e-12)
    assert float(ds["foot_from_floor_corner"]) == pytest.approx(foot[0] - 0.899, abs=1e-12)
    # the foam elements the posture figure draws: their lengths give back the stored strains
    body = np.stack([ds["element_body_x"].values, ds["element_body_z"].values], -1)
    base = np.stack([ds["element_base_x"].values, ds["element_base_z"].values], -1)
    strains = np.concatenate([ds["strain_bottom"].values, ds["strain_back"].values])
    np.testing.assert_allclose(0.05 - np.linalg.norm(body - base, axis=-1), 0.05 * strains, atol=1e-12)
    for old in ("hip_above_pan", "hip_in_front_of_back", "foot_height"):
        assert old not in ds
    assert list(ds["point_label"].values) == ["A", "B", "C", "D", "G1", "G2", "G3"]


def test_equilibrium_angles_in_degrees_with_units(equilibrium):
    ds = equilibrium
    assert ds["segment_angle"].attrs["units"] == "deg"
    np.testing.assert_allclose(ds["segment_angle"].values, [110.41, 7.80, -31.90], atol=0.02)
    assert list(ds["coordinate_units"].values) == ["m", "m", "rad", "rad", "rad"]
    assert ds["q"].attrs["units"] == "m, m, rad, rad, rad"


@pytest.mark.slow  # ~50 s on one core (impulse responses); the labelling rule: the tests above
def test_modes_dataset_labels_the_default_seat():
    md = jaxseat.run({"model": "seat_occupant", "analysis": {"kind": "modes"}})
    v = md.sel(variant="viscoelastic")
    assert list(v["mode_label"].values) == ["pitch", "knee/leg", "pitch", "vertical"]
    disp = v["mode_displacement"].values
    np.testing.assert_allclose(np.max(np.linalg.norm(disp, axis=-1), axis=(-1)), MODE_SCALE, rtol=1e-12)
    assert md["mode_rotation"].attrs["units"] == "deg"
    # the shape in q and the point displacements are the same motion
    jac = np.asarray(jax.jacfwd(PAPER.points)(jnp.asarray(md["q"].values)))
    for k in range(4):
        np.testing.assert_allclose(
            np.einsum("pan,n->pa", jac, v["mode_shape"].isel(mode=k).values), disp[k], atol=1e-12
        )


def _capture(monkeypatch, module):
    """Replace ``module.save_png`` so the test sees the figure instead of a file."""
    figs = []

    def keep(fig, path, dpi=130):
        figs.append(fig)
        return path

    monkeypatch.setattr(module, "save_png", keep)
    return figs


def _drawn(ax) -> bool:
    return bool(ax.lines or ax.patches or ax.collections)


def test_modes_figure_draws_every_mode_shape(monkeypatch):
    """plot_result on a modes result: the frequency bars carry the labels, and one panel per mode
    draws the shape over the equilibrium (no empty panel)."""
    import xarray as xr

    from jaxseat.plots import _modes, plot_result

    q = np.asarray(PAPER.q_guess)
    shapes = np.random.default_rng(1).standard_normal((PAPER.n_q, 4))
    disp, qs = mode_point_shapes(PAPER, q, shapes)
    labels = mode_labels(mode_motions(PAPER, disp, qs))
    ds = xr.Dataset(
        {
            "natural_frequency": (("variant", "mode"), [[1.0, 2.0, 3.0, 4.0], [1.5, 2.5, 3.5, 4.5]]),
            "mode_label": (("variant", "mode"), [labels, labels]),
            "mode_displacement": (("variant", "mode", "point", "axis"), np.stack([disp, disp])),
            "points": (("point", "axis"), np.asarray(PAPER.points(jnp.asarray(q)))),
        },
        coords={"variant": ["elastic", "viscoelastic"], "mode": [1, 2, 3, 4], **point_coords(PAPER)},
        attrs={"analysis": "modes", "model": "seat_occupant"},
    )
    figs = _capture(monkeypatch, _modes)
    plot_result(ds, "unused.png")
    (fig,) = figs
    axes = fig.get_axes()
    assert len(axes) == 1 + 4 and all(_drawn(ax) for ax in axes)
    bar_text = " ".join(t.get_text() for t in axes[0].texts)
    assert all(lab in bar_text for lab in labels)
    assert "knee" in " ".join(t.get_text() for t in axes[1].texts)  # points named on the panels


def _spot_datasets():
    """A synthetic sweep (2-16 Hz, 3 levels) and spot datasets taken from it at the spot
    frequencies, in the layout of the seat's frequency response."""
    import xarray as xr

    from jaxseat.reproduce._seat import SPOT_FREQ_HZ

    freqs = np.arange(2.0, 16.01, 0.25)
    levels = [0.02, 0.05, 0.1]
    rng = np.random.default_rng(0)
    coords = {"direction": ["up"], "accel_g": levels, "freq_hz": freqs, "harmonic": [0, 1, 2, 3]}
    dims3, dims4 = ("direction", "accel_g", "freq_hz"), ("direction", "accel_g", "freq_hz", "harmonic")
    data = {v: (dims4, rng.uniform(0.5, 1.0, (1, 3, freqs.size, 4))) for v in ("hip_z", "hip_x")}
    data |= {v: (dims3, rng.uniform(0.5, 1.0, (1, 3, freqs.size))) for v in ("sth_vertical", "sth_fore_aft")}
    data |= {
        "status": (dims3, np.zeros((1, 3, freqs.size), np.int32)),
        "converged": (dims3, np.ones((1, 3, freqs.size), bool)),
    }
    fr = xr.Dataset(data, coords=coords)
    spot = fr.sel(freq_hz=list(SPOT_FREQ_HZ)).copy(deep=True)
    spot = spot.assign_coords(direction=["independent"])
    return fr, spot


def test_spot_check_measures_harmonic_one_against_the_level_maximum():
    """measure_spot_check: the difference at harmonic 1 relative to the largest harmonic-1 value
    of the same level's sweep, only where both methods are trusted (status 0 and converged);
    harmonic 0 differences do not count; a spot frequency off the sweep's grid is an error."""
    from jaxseat.reproduce._seat import measure_spot_check

    fr, spot = _spot_datasets()
    scale = float(fr["hip_z"].sel(harmonic=1, accel_g=0.05).max())
    spot["hip_z"].loc[{"accel_g": 0.05, "freq_hz": 8.0, "harmonic": 1}] += 2e-3 * scale
    spot["hip_z"].loc[{"accel_g": 0.02, "harmonic": 0}] += 1.0  # the mean is not compared
    spot["hip_x"].loc[{"accel_g": 0.1, "freq_hz": 3.0, "harmonic": 1}] += 5.0  # an untrusted point
    spot["status"].loc[{"accel_g": 0.1, "freq_hz": 3.0}] = 5
    out = measure_spot_check(fr, spot)
    assert (out["points"], out["compared"], out["transient_converged"]) == (12, 11, 11)
    assert out["hip_z_max_rel_diff"] == pytest.approx(2e-3, rel=1e-3)
    assert out["hip_x_max_rel_diff"] == 0.0 and out["sth_vertical_max_rel_diff"] == 0.0
    with pytest.raises(KeyError):
        measure_spot_check(fr.sel(freq_hz=fr["freq_hz"] != 5.75), spot)
