"""Seat-occupant model (docs/model/seat.md): checks against closed forms, conservation laws and targets."""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxseat
from jaxseat import ConfigError, EquilibriumError, Harmonic, Seat, SeatOccupant, SteadyStateSettings
from jaxseat.seat._statics import (
    impulse_frequencies,
    linear_modes,
    linear_response,
    storage_natural_frequencies,
    undamped_variant,
)

# Our prototype's equilibrium and frequencies for the default parameters. (docs/model/seat.md)
TARGET_Q = (0.1153, 0.1210, np.deg2rad(110.41), np.deg2rad(7.80), np.deg2rad(-31.90))
TARGET_ELASTIC = (1.72, 3.79, 4.57, 5.76)
TARGET_VISCO = (2.69, 6.07, 6.80, 8.19)


@pytest.fixture(scope="module")
def seated():
    rep = jaxseat.seat_equilibrium(SeatOccupant())
    model = SeatOccupant(q_guess=rep.q)
    return model, model.prepare(), rep


def closed_form_mass_matrix(model: SeatOccupant, q):
    """The paper's eq. 9–10 with M1..M9 (independent of our kinematics code)."""
    m1, m2, m3 = np.asarray(model.occupant.mass)
    i1, i2, i3 = np.asarray(model.occupant.inertia)
    big_l1, big_l2, big_l3 = np.asarray(model.occupant.length)
    f1, f2, f3 = np.asarray(model.occupant.com_fraction)
    l2, l3, l5 = f1 * big_l1, f2 * big_l2, f3 * big_l3
    mm1 = m1 + m2 + m3
    mm2, mm3, mm4, mm5 = m1 * l2, m2 * l3, m3 * big_l2, m3 * l5
    mm6 = m3 * l5 * big_l2
    mm7 = m1 * l2**2 + i1
    mm8 = m2 * l3**2 + m3 * big_l2**2 + i2
    mm9 = m3 * l5**2 + i3
    _, _, t1, t2, t3 = q
    s, c = np.sin, np.cos
    return np.array(
        [
            [mm1, 0, -mm2 * s(t1), -(mm3 + mm4) * s(t2), -mm5 * s(t3)],
            [0, mm1, mm2 * c(t1), (mm3 + mm4) * c(t2), mm5 * c(t3)],
            [-mm2 * s(t1), mm2 * c(t1), mm7, 0, 0],
            [-(mm3 + mm4) * s(t2), (mm3 + mm4) * c(t2), 0, mm8, mm6 * c(t2 - t3)],
            [-mm5 * s(t3), mm5 * c(t3), 0, mm6 * c(t2 - t3), mm9],
        ]
    )


angles = st.floats(-np.pi, np.pi, allow_nan=False)
_mass_matrix = eqx.filter_jit(lambda m, q: m.mass_matrix(q))
_kin_terms = eqx.filter_jit(
    lambda m, q, qd: (
        m.kinematics(q, qd),
        m.mass_matrix(q),
        m.velocity_terms(q, qd),
        jax.grad(m.constraint)(q),
    )
)


@settings(max_examples=25, deadline=None)
@given(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), angles, angles, angles, st.floats(0.3, 0.6))
def test_autodiff_mass_matrix_equals_paper_closed_form(xi, zeta, t1, t2, t3, frac):
    occ = jaxseat.Occupant(com_fraction=(frac, 0.433, 1.0 - frac))
    model = SeatOccupant(occupant=occ, q_guess=jnp.asarray(TARGET_Q))
    q = np.array([xi, zeta, t1, t2, t3])
    m_auto = np.asarray(_mass_matrix(model, jnp.asarray(q)))
    np.testing.assert_allclose(m_auto, closed_form_mass_matrix(model, q), rtol=0, atol=1e-12)


@settings(max_examples=15, deadline=None)
@given(angles, angles, angles, st.lists(st.floats(-3, 3), min_size=5, max_size=5))
def test_fast_kinematics_equal_lagrangian_terms(t1, t2, t3, qd):
    """The single forward pass used by the vector field gives the same M and h as autodiff of T."""
    model = SeatOccupant(q_guess=jnp.asarray(TARGET_Q))
    q = jnp.array([0.1, 0.12, t1, t2, t3])
    qd = jnp.asarray(qd)
    kin, mass, h, grad_phi = _kin_terms(model, q, qd)
    np.testing.assert_allclose(kin.M, mass, atol=1e-12)
    np.testing.assert_allclose(kin.h, h, atol=1e-10)
    np.testing.assert_allclose(kin.Jphi, grad_phi, atol=1e-12)


def test_equilibrium_matches_model_md_target(seated):
    _, _, rep = seated
    np.testing.assert_allclose(rep.q[:2], TARGET_Q[:2], atol=2e-4)
    np.testing.assert_allclose(rep.q[2:], TARGET_Q[2:], atol=np.deg2rad(0.02))
    assert rep.residual < 1e-9
    assert rep.stable and rep.plausible
    assert rep.lam == pytest.approx(56.0, abs=0.5)
    assert rep.forces[:7].sum() == pytest.approx(487.0, abs=2.0)
    assert rep.forces[7:].sum() == pytest.approx(96.0, abs=1.0)
    assert np.all(rep.strains > 0)  # 7 + 7 in contact
    assert rep.strains[0] == pytest.approx(0.61, abs=0.01) and rep.strains[6] == pytest.approx(
        0.01, abs=0.005
    )
    assert rep.foot_floor[1] == pytest.approx(0.115, abs=0.002)
    assert rep.hip_above_pan == pytest.approx(0.113, abs=0.002)
    assert rep.hip_in_front_of_back == pytest.approx(0.150, abs=0.002)
    # the vertical balance: seat (pan normal), back, floor and weight
    assert np.all(np.linalg.eigvalsh(np.diag(rep.reduced_stiffness_eigenvalues)) > 0)


@pytest.mark.slow  # ~49 s CPU on one core; run by .ci/run with the slow tests
def test_equilibrium_gradient_matches_finite_differences(seated):
    """d f_1 / d(foam thickness) through Newton and the eigen-solve, against central differences."""
    model, _, rep = seated

    def f1(t):
        m = SeatOccupant(seat=Seat(foam_thickness_bottom=t), q_guess=jnp.asarray(rep.q), newton_iterations=5)
        return m.modes(m.prepare(), 0.0)[0][0]

    g = jax.grad(f1)(0.05)
    h = 1e-5
    fd = (f1(0.05 + h) - f1(0.05 - h)) / (2 * h)
    assert float(g) == pytest.approx(float(fd), rel=1e-5)


@pytest.mark.slow  # ~21 s on one core; run by .ci/run with the slow tests
def test_modes_two_methods_agree_and_match_target(seated):
    model, eq, _ = seated
    for variant, target in (("elastic", TARGET_ELASTIC), ("viscoelastic", TARGET_VISCO)):
        f_lin, shapes = linear_modes(model, eq, variant)
        f_imp = impulse_frequencies(model, eq, variant)
        np.testing.assert_allclose(f_lin, target, atol=0.01)
        np.testing.assert_allclose(f_imp, f_lin, rtol=0.02)  # the bound
        assert np.max(np.abs(f_imp - f_lin) / f_lin) < 1e-3  # what we measure (~1e-6)
        assert shapes.shape == (5, 4)


@pytest.mark.slow  # ~45 s; default: test_seat_scipy's driven trajectory and the calibration's FRF pieces
def test_small_amplitude_frf_equals_linear_closed_form(seated):
    """At 0.0005 g the engine's harmonic-1 hip response equals the linearized complex FRF
    (Prony terms as the complex modulus, dampers, constraint tangent space)."""
    model, eq, _ = seated
    accel = 0.0005 * 9.81
    freqs = jnp.array([6.0, 8.2])
    st_ = SteadyStateSettings(harmonics=1, rtol=1e-8, atol=1e-12)
    res = jax.jit(lambda f: jaxseat.sweep(model, accel, f, st_, "independent"))(freqs)
    assert bool(np.all(res.converged))
    for i, f in enumerate(np.asarray(freqs)):
        lin = np.asarray(linear_response(model, eq, f, accel))
        got = np.asarray(res.coeffs[0, i, :2, 1])
        np.testing.assert_allclose(got, lin[:2], rtol=2e-4, atol=0)


@pytest.mark.slow  # ~19 s CPU on one core; run by .ci/run with the slow tests
def test_linear_peak_at_storage_modulus_natural_frequency(seated):
    """With light damping, the small-amplitude vertical H-point FRF peaks at the natural
    frequency whose Prony stiffness is the storage modulus at that same frequency."""
    model, eq, _ = seated
    light = SeatOccupant(seat=Seat(damping=1.0), q_guess=eq.q)
    f_storage = np.asarray(storage_natural_frequencies(light, eq))
    f_inst = np.asarray(linear_modes(light, eq, "viscoelastic")[0])
    grid = np.arange(7.8, 8.6, 0.0005)
    amp = np.abs(np.asarray(jax.vmap(lambda f: linear_response(light, eq, f, 1.0))(grid))[:, 1])
    peak = grid[np.argmax(amp)]
    assert peak == pytest.approx(f_storage[3], abs=0.005)
    assert f_storage[3] < f_inst[3]  # E'(ω) < Σa: the storage modulus is below the instantaneous one


def _integrate(model, eq, y0, t1, drive, n=2001, rtol=1e-10, atol=1e-12):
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
        max_steps=1_000_000,
    )
    return ts, sol.ys


@pytest.mark.slow  # ~16 s on one core; run by .ci/run with the slow tests
def test_energy_conservation_of_conservative_variant(seated):
    """No damping, no Prony terms, no friction, no base motion: kinetic + gravity + foam energy is
    constant to 1e-6 of the kinetic energy exchanged, and the constraint force does no work."""
    model, eq, _ = seated
    cons = undamped_variant(model, "elastic")
    basis = np.asarray(cons.tangent_basis(eq.q))
    v = basis @ np.array([1.0, -0.5, 0.3, 0.8])
    y0 = cons.initial_state(eq).at[5:10].set(0.05 * v / np.linalg.norm(v))
    still = Harmonic(jnp.asarray(1.0), jnp.asarray(0.0))
    ts, ys = _integrate(cons, eq, y0, 10.0, still)

    def terms(y):
        q, qd, s = cons.unpack(y, eq)
        _, lam, _, kin = cons.accelerations(q, qd, s, 0.0)
        energy = cons.kinetic_energy(q, qd) + cons.potential_energy(q)
        return energy, cons.kinetic_energy(q, qd), lam * (kin.Jphi @ qd), kin.phi

    energy, kinetic, power, phi = (np.asarray(x) for x in jax.vmap(terms)(ys))
    scale = kinetic.max()
    assert scale > 1e-4  # the kick really moves the occupant
    assert np.max(np.abs(energy - energy[0])) / scale < 1e-6
    work = np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(np.asarray(ts)))
    assert abs(work) / scale < 1e-6
    assert np.max(np.abs(phi)) < 1e-9


def test_constraint_drift_bounded_under_full_dynamics(seated):
    """All dissipative terms on (dampers, Prony, Coulomb seat and floor friction), 0.1 g at 6.25 Hz,
    starting 0.1 mm off the floor pan: Baumgarte pulls φ back and keeps it bounded."""
    model, eq, rep = seated
    full = SeatOccupant(q_guess=rep.q, friction="coulomb", floor_friction=True)
    eq_full = full.prepare()
    y0 = full.initial_state(eq_full)
    bvec = np.asarray(jax.grad(full.constraint)(eq_full.q))
    y0 = y0.at[:5].set(1e-4 * bvec / (bvec @ bvec))  # φ(q0) ≈ 1e-4 m
    drive = Harmonic(jnp.asarray(6.25), jnp.asarray(0.1 * 9.81))
    ts, ys = _integrate(full, eq_full, y0, 3.0, drive, rtol=1e-8, atol=1e-10)
    phi = np.asarray(jax.vmap(lambda y: full.constraint(eq_full.q + y[:5]))(ys))
    assert abs(phi[0]) == pytest.approx(1e-4, rel=0.05)
    late = np.asarray(ts) > 1.0
    assert np.max(np.abs(phi[late])) < 1e-7  # e^{-20 s^-1 · 1 s} · 1e-4 ≈ 2e-13, plus solver drift
    assert np.max(np.abs(phi)) <= 1.01e-4  # never grows beyond the initial offset
    assert np.all(np.isfinite(np.asarray(ys)))


@pytest.mark.slow  # ~60 s CPU on one core; run by .ci/run with the slow tests
def test_vmap_over_seats_matches_loop(seated):
    _, _, rep = seated
    st_ = SteadyStateSettings(
        harmonics=2, transient_cycles=4, transient_seconds=0.5, transient_time_constants=0.0, max_windows=2
    )
    damping = [30.0, 40.0]
    models = [SeatOccupant(seat=Seat(damping=c), q_guess=rep.q) for c in damping]
    batch = jax.tree.map(lambda *xs: jnp.stack(xs), *models)
    freqs = jnp.array([5.0, 12.0])  # no lift-off at 0.02 g: smooth dynamics
    accels = jnp.full(2, 0.02 * 9.81)
    grid = jaxseat.sweep_grid(batch, accels, freqs, st_, "independent")
    for i, m in enumerate(models):
        one = jax.jit(lambda f, m=m: jaxseat.sweep(m, 0.02 * 9.81, f, st_, "independent"))(freqs)
        a, b = np.asarray(grid.coeffs[i]), np.asarray(one.coeffs)  # (dir, freq, output, harmonic)
        scale = np.max(np.abs(b), axis=(0, 1, 3))
        err = np.max(np.abs(a - b), axis=(0, 1, 3)) / scale
        # Batched and single solves differ only by rounding on smooth dynamics. (With lift-off,
        # e.g. 9 Hz at 0.05 g, the adaptive step sequences part and the two agree only to the
        # solver tolerance, ~2e-6 measured.)
        assert np.all(err < 1e-8), err


@pytest.mark.slow  # ~13 s CPU on one core; run by .ci/run with the slow tests
def test_paper_friction_allows_no_plausible_equilibrium():
    """docs/model/seat.md#friction: with the paper's constant-direction friction the torso tips forward."""
    with pytest.raises(EquilibriumError):
        jaxseat.seat_equilibrium(SeatOccupant(friction="paper"))


def test_foot_below_floor_is_an_error(seated):
    model, _, rep = seated
    low = np.array(rep.q)
    low[4] = np.deg2rad(-80.0)  # shin hanging down: the foot goes through the floor
    with pytest.raises(EquilibriumError, match="below the floor"):
        jaxseat.seat_equilibrium(model, low)


BASE = {"model": "seat_occupant", "analysis": {"kind": "equilibrium"}}


@pytest.mark.parametrize(
    "section,value,match",
    [
        (
            {"seat": {"foam_thicknes": {"bottom": 0.05}}},
            None,
            r"seat\.foam_thicknes.*Did you mean 'foam_thickness'",
        ),
        ({"occupant": {"mass": {"torso": -3.0}}}, None, r"occupant\.mass\.torso' must be > 0 kg"),
        ({"occupant": {"mass": {"head": 3.0}}}, None, r"unknown config key 'occupant\.mass\.head'"),
        ({"seat": {"stations": {"bottom": [0.4, -0.05]}}}, None, r"seat\.stations\.bottom.*last > first"),
        ({"seat": {"friction": "sticky"}}, None, r"seat\.friction"),
        ({"seat": {"damping": -1.0}}, None, r"seat\.damping' must be >= 0"),
        ({"foam_block": {"mass": 2.0}}, None, r"foam_block.*belongs to model = 'foam_block'"),
        ({"analysis": {"kind": "natural_frequency"}}, None, r"does not apply to model = 'seat_occupant'"),
    ],
)
def test_bad_seat_inputs(section, value, match):
    cfg = {**BASE, **section}
    with pytest.raises(ConfigError, match=match):
        jaxseat.run(cfg)


def test_implausible_seat_names_the_problem():
    # 2 cm of foam cannot hold the occupant: the front strain runs past strain_max.
    cfg = {**BASE, "seat": {"foam_thickness": {"bottom": 0.02}}}
    with pytest.raises(ConfigError, match="seat equilibrium|equilibrium"):
        jaxseat.run(cfg)


def test_equilibrium_analysis_dataset_and_grid():
    cfg = {**BASE, "seat": {"foam_thickness": {"bottom": [0.049, 0.05]}}}
    ds = jaxseat.run(cfg)
    assert ds["q"].dims == ("foam_thickness_bottom", "coordinate")
    assert list(ds["coordinate"].values) == ["xi", "zeta", "theta1", "theta2", "theta3"]
    assert ds["foam_thickness_bottom"].attrs["units"] == "m"
    assert ds["floor_force"].attrs["units"] == "N"
    assert bool(ds["stable"].all()) and bool(ds["plausible"].all())
    np.testing.assert_allclose(ds["q"].sel(foam_thickness_bottom=0.05).values[:2], TARGET_Q[:2], atol=2e-4)
    # thinner foam: the occupant sits lower
    assert float(ds["q"].sel(coordinate="zeta")[0]) < float(ds["q"].sel(coordinate="zeta")[1])
