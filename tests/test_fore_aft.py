"""Fore-aft base excitation of the seat: the inertial force −ẍ_b Σ m J_Gx, the output ``force_x``,
the linear fore-aft apparent mass, ``excitation.axis`` and the fore-aft floor record of a ride."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat
from jaxseat.analyses import apparent_mass
from jaxseat.analyses._ride_linear import ConstantDrive
from jaxseat.engine import Harmonic
from jaxseat.engine._signal import SampledSignal
from jaxseat.io import ConfigError
from jaxseat.seat import Occupant, Seat, SeatOccupant
from jaxseat.setups import load_config

G = 9.81
# The default equilibrium of the model description (as in test_seat_scipy): Newton converges from it.
Q_DEFAULT = (0.1153, 0.1210, math.radians(110.41), math.radians(7.80), math.radians(-31.90))


@pytest.fixture(scope="module")
def paper_seat():
    """The paper's seat (Table 1/2 defaults) at its static equilibrium."""
    aux = eqx.filter_jit(lambda m: m.solve_equilibrium(iterations=30))(SeatOccupant(q_guess=Q_DEFAULT))
    assert float(aux.residual) < 1e-8
    return SeatOccupant(q_guess=aux.q), aux


def _physical_horizontal_force(model: SeatOccupant, q, qd, s, lam, forces, kin):
    """Σ of the x components of the forces of the foam, the seat friction and the floor on the
    occupant (N), each from its own geometry (not from the generalized forces).

    A foam element of normal force N (elastic + Prony + damper, N) whose length is measured along
    the body normal n_seg to a support line of normal n_sup pushes a translating body with
    N n_sup / (n_seg · n_sup). Coulomb friction acts at the skin points against the slip; the
    floor pushes the foot with λ ∇_D φ plus the foot's friction |λ| f.
    """
    seat, nb = model.seat, model.seat.n_bottom
    th1, th2 = q[2], q[3]
    n_body = np.array(
        [[-math.sin(th2), math.cos(th2)]] * nb + [[math.sin(th1), -math.cos(th1)]] * seat.n_back
    )
    ts = float(q[model.back_index]) if model.has_back_pivot else float(seat.seat_back_angle)
    a = float(seat.seat_pan_angle)
    n_sup = np.array([[-math.sin(a), math.cos(a)]] * nb + [[math.sin(ts), -math.cos(ts)]] * seat.n_back)
    eps, eps_dot = np.asarray(kin.eps), np.asarray(kin.eps_dot)
    t = np.asarray(model.thickness())
    normal = np.asarray(forces) + np.where(eps > 0, float(seat.damping) * t * eps_dot, 0.0)
    foam_x = np.sum(normal * n_sup[:, 0] / np.sum(n_body * n_sup, axis=1))

    # Coulomb friction: slip of each skin point relative to its support (a pivoting back moves)
    p = np.asarray(model.body_points(q))
    v = np.array(jax.jvp(model.body_points, (q,), (qd,))[1])
    if model.has_back_pivot:
        w = float(qd[model.back_index])
        v[nb:] -= w * np.stack([-p[nb:, 1], p[nb:, 0]], axis=1)
    tang = np.array([[math.cos(a), math.sin(a)]] * nb + [[math.cos(ts), math.sin(ts)]] * seat.n_back)
    mu = np.array([float(seat.mu_bottom)] * nb + [float(seat.mu_back)] * seat.n_back)
    v_t = np.sum(v * tang, axis=1)
    fric_x = np.sum(-mu * np.abs(np.asarray(forces)) * np.tanh(v_t / float(seat.slip_velocity)) * tang[:, 0])

    d = model.points(q)[3]
    g_d = np.asarray(jax.grad(model._phi_of_foot)(d))
    tang_f = np.array([g_d[1], -g_d[0]]) / np.linalg.norm(g_d)
    v_f = float(np.asarray(jax.jvp(lambda qq: model.points(qq)[3], (q,), (qd,))[1]) @ tang_f)
    foot_fric = (
        -float(seat.mu_floor) * np.linalg.norm(g_d) * math.tanh(v_f / float(seat.slip_velocity)) * tang_f
    )
    floor_x = float(lam) * g_d[0] + abs(float(lam)) * foot_fric[0]
    return foam_x + fric_x + floor_x, (foam_x, fric_x, floor_x)


@pytest.mark.parametrize("parts", ["paper", "head_and_back"])
def test_force_x_is_the_sum_of_the_physical_horizontal_forces(parts):
    head = parts == "head_and_back"
    model = SeatOccupant(
        Occupant(head=head or None),
        Seat(back_pivot=head or None),
        friction="coulomb",
        floor_friction=True,
    )
    rng = np.random.default_rng(3)
    q = jnp.asarray(model.q_guess) + jnp.asarray(rng.uniform(-2e-3, 2e-3, model.n_q))
    qd = jnp.asarray(rng.uniform(-0.05, 0.05, model.n_q))
    s = jnp.asarray(rng.uniform(-500.0, 500.0, (model.seat.n_elements, model.foam.n_prony)))
    zdd, xdd = 1.3, -2.1  # m/s²

    @eqx.filter_jit
    def newton(m, q, qd, s):
        qdd, lam, forces, kin = m.accelerations(q, qd, s, zdd, xdd=xdd)
        return m.horizontal_force(qdd, kin, xdd), m.vertical_force(qdd, kin, zdd), lam, forces, kin

    fx, fz, lam, forces, kin = newton(model, q, qd, s)
    phys, (foam_x, fric_x, floor_x) = _physical_horizontal_force(model, q, qd, s, lam, forces, kin)
    assert abs(foam_x) > 10.0 and abs(fric_x) > 1.0 and abs(floor_x) > 1.0  # every force is there
    assert abs(float(fx) - phys) < 1e-9 * (abs(foam_x) + abs(fric_x) + abs(floor_x))
    assert float(fz) > 100.0  # the vertical force of the same solve carries the weight


@pytest.mark.slow  # ~10 s; the vertical path is pinned in the default suite by
# tests/test_seat_scipy.py::test_driven_trajectory_matches_scipy (an independent numpy twin)
def test_known_zero_fore_aft_input_leaves_every_output_unchanged(paper_seat):
    model, aux = paper_seat
    rng = np.random.default_rng(0)
    y = jnp.asarray(1e-3 * rng.standard_normal(model.n_state()))

    @eqx.filter_jit
    def both(m, drive, y):
        return m.vector_field(0.3, y, drive, aux), m.outputs(0.3, y, drive, aux)

    a = jnp.asarray(0.7)
    known = both(model, ConstantDrive(a), y)  # the x term is skipped: the vertical-only program
    traced = both(model, ConstantDrive(a, jnp.zeros(())), y)  # the x term computed with ẍ_b = 0
    harmonic = both(
        model, Harmonic(jnp.asarray(2.0), jnp.asarray(0.7), jnp.asarray(math.pi / 2 - 1.2 * math.pi)), y
    )
    for k, t, h in zip(known, traced, harmonic, strict=True):
        np.testing.assert_array_equal(np.asarray(k), np.asarray(t))
        np.testing.assert_allclose(np.asarray(h), np.asarray(k), rtol=1e-12, atol=1e-9)
    assert model.output_names[:12] == SeatOccupant.output_names[:12] and model.output_names[-1] == "force_x"


@pytest.mark.slow  # ~17 s, for the default suite's 5 minutes; the fore-aft path stays in it through
# test_force_x_is_the_sum_of_the_physical_horizontal_forces and the frequency-response layout
def test_linear_apparent_mass_tends_to_the_supported_mass(paper_seat):
    model, aux = paper_seat
    mass = float(jnp.sum(model.occupant.mass))  # torso + femur + shin: 59.93 kg
    f = jnp.asarray([0.0, 1e-3, 1e-2, 5.0])
    both = eqx.filter_jit(lambda m, a: [apparent_mass(m, f, ax, a) for ax in ("z", "x")])  # one compile
    am = dict(zip(("z", "x"), (np.asarray(v) for v in both(model, aux)), strict=True))
    for ax, val in am.items():
        dev = np.abs(np.abs(val[:3]) - mass) / mass
        assert dev[0] < 1e-12, ax
        assert dev[1] < 1e-6, ax
        # the leading correction is −ω² Σ m δ_G/a (quasi-static compliance), no creep floor: f² law
        assert 80 < dev[2] / dev[1] < 120, ax
        assert abs(val[3] - mass) > 0.05 * mass  # and it is a dynamic quantity (5 Hz)
    with pytest.raises(ValueError, match="no response to a base acceleration along x"):
        apparent_mass(jaxseat.FoamBlock(2.5), f, "x")


def test_excitation_axis_key_is_checked():
    base = {"model": "seat_occupant", "sweep": {"freq_hz": [5.0]}}
    with pytest.raises(ConfigError, match="excitation.axis"):
        load_config({**base, "excitation": {"accel_g": 0.1, "axis": "y"}})
    with pytest.raises(ConfigError, match=r"excitation.axis' = 'x'.*foam_block.*set it to 'z'"):
        load_config({**base, "model": "foam_block", "excitation": {"accel_g": 0.1, "axis": "x"}})
    spec = load_config({**base, "excitation": {"accel_g": 0.1, "axis": "x"}})
    assert spec.excitation["axis"] == "x"
    assert "axis" not in load_config({**base, "excitation": {"accel_g": 0.1}}).excitation


def test_fore_aft_floor_signal_drives_the_seat(paper_seat):
    model, aux = paper_seat
    y0 = model.initial_state(aux)
    n = 20
    sig = SampledSignal(jnp.zeros(n), 0.01, 2.0 * jnp.ones(n))  # only the fore-aft floor moves
    out = eqx.filter_jit(lambda m, d: (m.vector_field(0.05, y0, d, aux), m.outputs(0.05, y0, d, aux)))
    vf, o = out(model, sig)
    qdd = np.asarray(vf[model.n_q : 2 * model.n_q])
    assert qdd[0] < -0.1  # the hip lags behind the seat frame accelerating forward
    vf_c, o_c = out(model, ConstantDrive(jnp.zeros(()), jnp.asarray(2.0)))
    np.testing.assert_allclose(np.asarray(vf), np.asarray(vf_c), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.asarray(o), np.asarray(o_c), rtol=1e-12, atol=1e-9)


def _fake_fore_aft_response(model: SeatOccupant, accel=0.5):
    """SeatSetup's frequency-response layout under ``excitation.axis = "x"`` (no solve)."""
    from test_seat_results import _fake_response  # tests/ is on the path (pytest rootdir import)

    return _fake_response(model, accel, axis="x")


def test_fore_aft_frequency_response_layout():
    # default coverage of the slow harmonic-balance test below (same response_variables path)
    model = SeatOccupant(Occupant(head=True))
    coeffs, (head, _, _) = _fake_fore_aft_response(model)
    idx = {n: i for i, n in enumerate(model.output_names)}
    omega = 2 * np.pi * np.array([4.0, 6.0])
    x1, xdd1 = 1j * 0.5 / omega**2, -1j * 0.5
    am = head["apparent_mass_fore_aft"]
    assert am.attrs["units"] == "kg" and "fore-aft" in am.attrs["long_name"]
    np.testing.assert_allclose(am.values, np.abs(coeffs[..., idx["force_x"], 1] / xdd1), rtol=1e-14)
    sth = coeffs[..., idx["head_x"], 1]
    np.testing.assert_allclose(head["sth_fore_aft"].values, np.abs((sth + x1) / x1), rtol=1e-14)
    np.testing.assert_allclose(head["sth_vertical"].values, np.abs(coeffs[..., idx["head_z"], 1] / x1))
    assert "cross-axis" in head["sth_vertical"].attrs["long_name"]
    assert "apparent_mass" not in head and "sth_vertical_neck" not in head  # vertical-input only
    pm = head["point_motion"].values  # absolute along x, relative = absolute along z
    np.testing.assert_allclose(pm[..., 1, 0], np.abs(coeffs[..., idx["hip_x"], 1] + x1), rtol=1e-14)
    np.testing.assert_allclose(pm[..., 1, 1], np.abs(coeffs[..., idx["hip_z"], 1]), rtol=1e-14)


@pytest.mark.slow  # ~3 min; the default suite covers it by test_fore_aft_frequency_response_layout
def test_harmonic_balance_fore_aft_apparent_mass_matches_the_linear_one():
    from jaxseat.setups import get_setup
    from jaxseat.setups._base import model_parameters, point_values

    cfg = {
        "model": "seat_occupant",
        "excitation": {"accel_g": 0.001, "axis": "x"},
        "sweep": {"freq_hz": [2.0, 5.0], "harmonics": 1, "method": "harmonic_balance"},
        "run": {"progress": False},
    }
    ds = jaxseat.run(cfg)
    spec = load_config(cfg)
    models = get_setup("seat_occupant").build(spec, point_values(spec, model_parameters(spec))[1])
    model = jax.tree.map(lambda x: x[0], models)
    lin = np.asarray(eqx.filter_jit(apparent_mass)(model, np.array([2.0, 5.0]), "x"))
    got = ds.apparent_mass_fore_aft.values.reshape(-1)
    np.testing.assert_allclose(got, np.abs(lin), rtol=1e-4)  # measured 1.8e-5, 2.3e-6 at 0.001 g
    assert "apparent_mass" not in ds and "x: fore-aft" in ds.attrs["excitation_axis"]


@pytest.mark.slow  # a compiled seat ride; test_fore_aft_floor_signal_drives_the_seat is the default
def test_seat_ride_with_only_a_fore_aft_floor_moves_the_hip(tmp_path):
    from jaxseat.io import write_signal_csv

    fs = 100.0
    t = np.arange(int(3 * fs)) / fs
    x = 0.5 * np.sin(2 * np.pi * 2.0 * t)
    write_signal_csv(tmp_path / "floor.csv", t, np.zeros_like(t), x)
    cfg = {
        "model": "seat_occupant",
        "analysis": {"kind": "ride"},
        "excitation": {"kind": "signal", "file": str(tmp_path / "floor.csv"), "sample_rate": fs},
        "run": {"progress": False},
    }
    ds = jaxseat.run(cfg)
    assert int(ds.status) == 0
    back = ds.backrest_accel_x.values
    assert np.max(np.abs(back)) > 0.1  # the fore-aft floor is no longer ignored
    assert np.max(np.abs(ds.seat_accel_z.values)) < np.max(np.abs(back))
    assert "drives the model fore-aft" in ds.attrs["fore_aft_input"]
    assert np.isnan(float(ds.SEAT))  # undefined without vertical floor motion (not inf)
