"""Seat model with a head on a torsional neck and a seat back pivoting about the seat corner:
closed forms, conservation, limits that give back the paper's model, and bad input."""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from jaxseat import Harmonic, SteadyStateSettings, sweep
from jaxseat.seat import (
    BackPivot,
    EquilibriumError,
    Head,
    Occupant,
    Seat,
    SeatOccupant,
    back_pivot_from_params,
    head_from_params,
    impulse_frequencies,
    linear_modes,
    linear_response,
    seat_equilibrium,
    undamped_variant,
)

DEG = np.pi / 180.0
# Equilibria found by settling (4 decimals); the tests polish them with Newton.
Q_PAPER = (0.1153, 0.1210, 110.41 * DEG, 7.80 * DEG, -31.90 * DEG)  # headless, rigid, 110 deg back
Q_BOTH = (0.1271, 0.1206, 101.14 * DEG, 7.85 * DEG, -29.21 * DEG, 103.15 * DEG, 101.12 * DEG)  # 100 deg


def _solved(occupant, seat, q0):
    rep = seat_equilibrium(SeatOccupant(occupant, seat, q_guess=jnp.asarray(q0)), q0, settle_first=False)
    return SeatOccupant(occupant, seat, q_guess=rep.q), rep.equilibrium, rep


_visco_freqs = eqx.filter_jit(lambda m, eq: linear_modes(m, eq, "viscoelastic")[0])
_outputs = eqx.filter_jit(
    lambda m, y, eq: m.outputs(0.0, y, Harmonic(jnp.asarray(5.0), jnp.asarray(0.0)), eq)
)


@pytest.fixture(scope="module")
def paper():
    return _solved(Occupant(), Seat(), Q_PAPER)


@pytest.fixture(scope="module")
def both():
    """Default head and default pivot on a 100 deg seat back (the 110 deg back tips a headed torso)."""
    return _solved(Occupant(head=True), Seat(seat_back_angle=100 * DEG, back_pivot=True), Q_BOTH)


def _perp(t):
    return np.array([-np.sin(t), np.cos(t)])


def closed_form_mass_matrix(model: SeatOccupant, q) -> np.ndarray:
    """M = Σ m JᵀJ + diag(0, 0, I) with the centre-of-mass Jacobians written out by hand."""
    o, n = model.occupant, len(q)
    m, inertia = list(np.asarray(o.mass)), list(np.asarray(o.inertia))
    big_l, f = np.asarray(o.length), np.asarray(o.com_fraction)
    eye2 = np.eye(2)
    jacs = [np.zeros((2, n)) for _ in range(3)]
    for j in jacs:
        j[:, :2] = eye2
    jacs[0][:, 2] = f[0] * big_l[0] * _perp(q[2])
    jacs[1][:, 3] = f[1] * big_l[1] * _perp(q[3])
    jacs[2][:, 3] = big_l[1] * _perp(q[3])
    jacs[2][:, 4] = f[2] * big_l[2] * _perp(q[4])
    if model.has_head:
        h, i = o.head, model.head_index
        j4 = np.zeros((2, n))
        j4[:, :2] = eye2
        j4[:, 2] = big_l[0] * _perp(q[2])
        j4[:, i] = float(h.com_fraction * h.length) * _perp(q[i])
        jacs.append(j4)
        m.append(float(h.mass))
        inertia.append(float(h.inertia))
    if model.has_back_pivot:
        p, i = model.seat.back_pivot, model.back_index
        jb = np.zeros((2, n))
        jb[:, i] = float(p.com_distance) * _perp(q[i])
        jacs.append(jb)
        m.append(float(p.mass))
        inertia.append(float(p.inertia))
    mass = sum(mk * j.T @ j for mk, j in zip(m, jacs, strict=True))
    return mass + np.diag([0.0, 0.0, *inertia])


MODELS = {
    "head": SeatOccupant(Occupant(head=True), q_guess=jnp.zeros(6)),
    "pivot": SeatOccupant(seat=Seat(back_pivot=True), q_guess=jnp.zeros(6)),
    "both": SeatOccupant(Occupant(head=True), Seat(back_pivot=True), q_guess=jnp.zeros(7)),
}
angles = st.floats(-np.pi, np.pi, allow_nan=False)
_mass_matrix = eqx.filter_jit(lambda m, q: m.mass_matrix(q))
_kin = eqx.filter_jit(lambda m, q, qd: (m.kinematics(q, qd), m.velocity_terms(q, qd)))


@settings(max_examples=20, deadline=None)
@given(st.sampled_from(sorted(MODELS)), st.lists(angles, min_size=5, max_size=5), st.floats(-0.3, 0.3))
def test_mass_matrix_equals_closed_form(name, th, xi):
    model = MODELS[name]
    q = np.array([xi, 0.1, *th])[: model.n_q]
    got = np.asarray(_mass_matrix(model, jnp.asarray(q)))
    np.testing.assert_allclose(got, closed_form_mass_matrix(model, q), rtol=0, atol=1e-12)
    if model.has_head:  # two entries spelled out: torso-head coupling and the head's own inertia
        h, i = model.occupant.head, model.head_index
        lh = float(h.com_fraction * h.length)
        coupling = float(h.mass) * float(model.occupant.length[0]) * lh * np.cos(q[2] - q[i])
        assert got[2, i] == pytest.approx(coupling, abs=1e-12)
        assert got[i, i] == pytest.approx(float(h.mass) * lh**2 + float(h.inertia), abs=1e-12)
    if model.has_back_pivot:  # the pin is fixed in the seat frame: the back is inertially decoupled
        i, p = model.back_index, model.seat.back_pivot
        np.testing.assert_array_equal(np.delete(got[i], i), 0.0)
        assert got[i, i] == pytest.approx(float(p.mass * p.com_distance**2 + p.inertia), abs=1e-12)


@settings(max_examples=10, deadline=None)
@given(st.lists(angles, min_size=5, max_size=5), st.lists(st.floats(-3, 3), min_size=7, max_size=7))
def test_fast_kinematics_equal_lagrangian_terms_7_coordinates(th, qd):
    model = MODELS["both"]
    q = jnp.asarray([0.1, 0.12, *th])
    kin, h = _kin(model, q, jnp.asarray(qd))
    np.testing.assert_allclose(kin.M, _mass_matrix(model, q), atol=1e-12)
    np.testing.assert_allclose(kin.h, h, atol=1e-10)


@pytest.mark.slow  # ~11 s on one core; run by .ci/run with the slow tests
def test_coordinates_and_outputs_extend_the_default(both):
    model, eq, rep = both
    assert SeatOccupant().n_q == 5 and SeatOccupant().coordinates == (
        "xi",
        "zeta",
        "theta1",
        "theta2",
        "theta3",
    )
    # class-level names: the paper's twelve, then force_x (always last, so no index moves)
    assert SeatOccupant.output_names[:12] == model.output_names[:12]
    assert len(SeatOccupant.output_names) == 13 and SeatOccupant.output_names[-1] == "force_x"
    assert model.coordinates[5:] == ("theta_head", "theta_back")
    assert model.output_names[12:] == ("head_x", "head_z", "theta_head", "theta_back", "force_x")
    assert model.head_outputs == ("head_x", "head_z")
    y = model.initial_state(eq).at[:7].set(1e-3 * np.arange(1, 8))
    out = np.asarray(_outputs(model, y, eq))
    assert out.shape == (len(model.output_names),) == (len(model.output_units),)
    g4 = np.asarray(model.points(eq.q + y[:7])[8] - model.points(eq.q)[8])
    np.testing.assert_allclose(out[12:14], g4, atol=1e-15)
    np.testing.assert_allclose(out[14:16], [6e-3, 7e-3], atol=1e-15)  # then force_x


def test_equilibrium_with_head_and_pivot(both):
    model, eq, rep = both
    assert rep.residual < 1e-9 and rep.stable and rep.plausible, rep.summary()
    q = rep.q
    h, p = model.occupant.head, model.seat.back_pivot
    # the head's own balance, in closed form: k (θ_h − θ₁ − α) = −m g l cos θ_h
    lh = float(h.com_fraction * h.length)
    neck = float(h.neck_stiffness) * (q[5] - q[2] - float(h.neck_angle))
    assert neck == pytest.approx(-float(h.mass) * float(model.gravity) * lh * np.cos(q[5]), rel=1e-8)
    # the occupant pushes the back backwards against the pin spring
    assert 0.0 < rep.back_rotation < 3 * DEG and rep.head_clearance > 0.02
    assert q[6] - model.seat.seat_back_angle == pytest.approx(rep.back_rotation)
    assert float(p.stiffness) * rep.back_rotation > 10.0  # N m: the back foam's moment about the pin


def _integrate(model, eq, y0, t1, drive, rtol=1e-10, atol=1e-12, n=1001):
    ts = jnp.linspace(0.0, t1, n)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(lambda t, y, a: model.vector_field(t, y, drive, eq)),
        diffrax.Tsit5(),
        0.0,
        t1,
        1e-3,
        y0,
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
        max_steps=500_000,
    )
    return ts, sol.ys


@pytest.mark.slow  # ~17 s CPU on one core; run by .ci/run with the slow tests
def test_energy_conservation_of_conservative_variant_7_coordinates(both):
    """No dampers (foam, neck, pin), no Prony terms, no friction, no base motion: T + U is constant
    and the floor does no work."""
    model, eq, _ = both
    cons = undamped_variant(model, "elastic")
    assert float(cons.occupant.head.neck_damping) == 0.0 and float(cons.seat.back_pivot.damping) == 0.0
    basis = np.asarray(cons.tangent_basis(eq.q))
    v = basis @ np.array([1.0, -0.5, 0.3, 0.8, -0.6, 0.7])
    y0 = cons.initial_state(eq).at[7:14].set(0.05 * v / np.linalg.norm(v))
    still = Harmonic(jnp.asarray(1.0), jnp.asarray(0.0))
    ts, ys = _integrate(cons, eq, y0, 1.5, still, n=301)

    def terms(y):
        q, qd, s = cons.unpack(y, eq)
        _, lam, _, kin = cons.accelerations(q, qd, s, 0.0)
        energy = cons.kinetic_energy(q, qd) + cons.potential_energy(q)
        return energy, cons.kinetic_energy(q, qd), kin.phi

    energy, kinetic, phi = (np.asarray(x) for x in jax.vmap(terms)(ys))
    scale = kinetic.max()
    assert scale > 1e-4
    assert np.max(np.abs(energy - energy[0])) / scale < 1e-6
    assert np.max(np.abs(phi)) < 1e-9
    assert np.ptp(np.asarray(ys[:, 5])) > 1e-4 and np.ptp(np.asarray(ys[:, 6])) > 1e-5  # head, back move


@pytest.mark.slow
def test_constraint_drift_bounded_7_coordinates(both):
    """All dissipation on (foam, neck and pin dampers, Prony, Coulomb seat and floor friction), 0.1 g
    at 6 Hz, starting 0.1 mm off the floor pan: Baumgarte pulls φ back."""
    model, eq, rep = both
    full = SeatOccupant(model.occupant, model.seat, q_guess=rep.q, friction="coulomb", floor_friction=True)
    eq_full = full.prepare()
    bvec = np.asarray(jax.grad(full.constraint)(eq_full.q))
    y0 = full.initial_state(eq_full).at[:7].set(1e-4 * bvec / (bvec @ bvec))
    drive = Harmonic(jnp.asarray(6.0), jnp.asarray(0.1 * 9.81))
    ts, ys = _integrate(full, eq_full, y0, 1.25, drive, rtol=1e-8, atol=1e-10, n=251)
    phi = np.asarray(jax.vmap(lambda y: full.constraint(eq_full.q + y[:7]))(ys))
    assert abs(phi[0]) == pytest.approx(1e-4, rel=0.05)
    assert np.max(np.abs(phi[np.asarray(ts) > 1.0])) < 1e-7
    assert np.all(np.isfinite(np.asarray(ys)))


@pytest.mark.slow
def test_modes_linearized_and_impulse_agree_7_coordinates(both):
    model, eq, _ = both
    f_lin, shapes = linear_modes(model, eq, "elastic")
    assert shapes.shape == (7, 6)
    f_imp = impulse_frequencies(model, eq, "elastic", n_modes=6)
    np.testing.assert_allclose(f_imp, f_lin, rtol=2e-3)


@pytest.mark.slow
def test_small_amplitude_harmonic_balance_equals_linear_response(both):
    """The engine's harmonic-1 response at 0.0005 g equals the linearization (with the neck and pin
    dampers), hip and head centre of mass."""
    model, eq, _ = both
    accel = 0.0005 * 9.81
    freqs = jnp.array([3.0, 7.0])
    st_ = SteadyStateSettings(harmonics=1, rtol=1e-8, atol=1e-12)
    res = jax.jit(lambda f: sweep(model, accel, f, st_, "independent"))(freqs)
    assert bool(np.all(res.converged))
    names = model.output_names
    for i, f in enumerate(np.asarray(freqs)):
        lin = np.asarray(linear_response(model, eq, f, accel))
        got = np.asarray(res.coeffs[0, i, :, 1])
        np.testing.assert_allclose(got[:2], lin[:2], rtol=2e-4)
        head = np.asarray(jax.jacfwd(lambda qq: model.points(qq)[8])(eq.q)) @ lin
        k = names.index("head_x")
        np.testing.assert_allclose(got[k : k + 2], head, rtol=2e-4)


@pytest.mark.slow  # ~13 s on one core; run by .ci/run with the slow tests
def test_stiff_pivot_gives_back_the_rigid_seat(paper):
    """As the pin stiffness grows the equilibrium and the four lowest modes tend to the rigid seat's,
    the error falling like 1/k."""
    _, eq0, rep0 = paper
    f0 = np.asarray(_visco_freqs(paper[0], eq0))
    q_start = np.r_[rep0.q, 110 * DEG]
    errs = []
    for k in (1e5, 1e6, 1e7):
        model, eq, rep = _solved(Occupant(), Seat(back_pivot=BackPivot(stiffness=k)), q_start)
        f = np.asarray(_visco_freqs(model, eq))
        assert rep.stable and rep.plausible
        errs.append((np.max(np.abs(rep.q[:5] - rep0.q)), np.max(np.abs(f[:4] / f0 - 1))))
        pin = BackPivot()
        i_pin = float(pin.inertia + pin.mass * pin.com_distance**2)
        assert f[4] == pytest.approx(np.sqrt(k / i_pin) / (2 * np.pi), rel=0.1)  # the pin's own mode
    (dq5, df5), (dq6, df6), (dq7, df7) = errs
    assert dq7 < 1e-5 and df7 < 1e-3
    assert dq6 / dq7 == pytest.approx(10.0, rel=0.1) and dq5 / dq6 == pytest.approx(10.0, rel=0.2)
    assert df5 > df6 > df7


@pytest.mark.slow  # ~10 s CPU on one core; run by .ci/run with the slow tests
def test_light_head_on_a_stiff_neck_gives_back_the_headless_model(paper):
    model0, eq0, rep0 = paper
    f0 = np.asarray(_visco_freqs(model0, eq0))
    head = Head(mass=1e-4, inertia=1e-7, neck_stiffness=100.0)
    model, eq, rep = _solved(Occupant(head=head), Seat(), np.r_[rep0.q, rep0.q[2]])
    f = np.asarray(_visco_freqs(model, eq))
    np.testing.assert_allclose(rep.q[:5], rep0.q, atol=1e-6)
    np.testing.assert_allclose(f[:4], f0, rtol=1e-5)
    assert f[4] > 100.0  # the light head's own mode
    assert abs(rep.q[5] - rep.q[2]) < 1e-5  # the stiff neck keeps it in line


def test_bad_head_and_pivot_inputs(paper):
    for k in (0.0, -10.0):
        with pytest.raises(ValueError, match=r"seat\.back_pivot\.stiffness = .* must be > 0"):
            BackPivot(stiffness=k)
    with pytest.raises(ValueError, match=r"seat\.back_pivot\.damping"):
        BackPivot(damping=-1.0)
    with pytest.raises(ValueError, match=r"occupant\.head\.neck_stiffness"):
        Head(neck_stiffness=0.0)
    with pytest.raises(ValueError, match=r"occupant\.head\.com_fraction"):
        Head(com_fraction=1.5)
    with pytest.raises(ValueError, match=r"no inertia about the neck"):
        Head(mass=0.0, inertia=0.0)
    with pytest.raises(ValueError, match=r"seat\.back_pivot must be"):
        Seat(back_pivot="yes")
    with pytest.raises(ValueError, match=r"q_guess has shape"):
        SeatOccupant(Occupant(head=True), q_guess=jnp.asarray(Q_PAPER))
    # a head tilted back through the seat back: named as such
    _, _, rep0 = paper
    tilted = Head(mass=0.5, inertia=0.002, neck_angle=80 * DEG)
    model = SeatOccupant(Occupant(head=tilted), q_guess=jnp.asarray(np.r_[rep0.q, rep0.q[2] + 80 * DEG]))
    with pytest.raises(EquilibriumError, match="head intersects the seat back"):
        seat_equilibrium(model, model.q_guess, settle_first=False)


def test_flat_parameters_build_head_and_pivot():
    h = head_from_params({"head_mass": 4.0, "neck_angle": -20.0})
    assert float(h.mass) == 4.0 and float(h.neck_angle) == pytest.approx(-20 * DEG)
    assert float(h.length) == pytest.approx(float(Head().length))
    p = back_pivot_from_params({"back_pivot_stiffness": 500.0, "back_pivot_preload": 2.0})
    assert float(p.stiffness) == 500.0 and float(p.preload) == pytest.approx(2 * DEG)
    with pytest.raises(ValueError, match=r"seat\.back_pivot\.stiffness"):
        back_pivot_from_params({"back_pivot_stiffness": -1.0})
