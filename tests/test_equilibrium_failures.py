"""Statics that never pass silently: the default constructor is seated, an unconverged prepare()
raises outside jit and gives NaN inside it, convergence is relative to the forces' scale, and a
seat without an equilibrium says why in config keys."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat
from jaxseat.analyses import apparent_mass, linear_seat_value, transmissibility
from jaxseat.comfort import input_spectrum
from jaxseat.io import ConfigError
from jaxseat.seat import BackPivot, EquilibriumError, Seat, SeatOccupant, initial_posture, seat_equilibrium

F = jnp.linspace(0.5, 20.0, 40)


@pytest.fixture(scope="module")
def settled():
    generic = SeatOccupant(q_guess=initial_posture(SeatOccupant().occupant, Seat()))
    rep = seat_equilibrium(generic)
    return SeatOccupant(q_guess=jnp.asarray(rep.q)), rep


def test_the_default_constructor_gives_the_settled_equilibrium(settled):
    model, rep = settled
    default = SeatOccupant()
    np.testing.assert_allclose(default.q_guess, rep.q, atol=1e-9)
    eq = default.prepare()
    assert bool(eq.converged) and float(eq.residual) <= float(eq.tolerance)
    assert 0.06 < rep.hip_above_pan < 0.18  # seated, not the hip at -14 m


def test_linear_analyses_of_the_default_seat_equal_the_settled_seats(settled):
    model, _ = settled
    default = SeatOccupant()
    pick = default.output_names.index("hip_z")
    psd = input_spectrum("EM6", F)

    @eqx.filter_jit
    def analyses(m):
        t = transmissibility(m, F, (pick,), jnp.ones(1))[0]
        return apparent_mass(m, F), t, linear_seat_value(m, F, psd, pick)

    (a0, t0, s0), (a1, t1, s1) = analyses(default), analyses(model)
    np.testing.assert_allclose(a0, a1, rtol=1e-7)
    np.testing.assert_allclose(t0, t1, rtol=1e-7)
    np.testing.assert_allclose(s0, s1, rtol=1e-7)
    # a resonant seat, not the flat apparent mass and |T| = 1 of a posture off the foam
    assert np.max(np.abs(a0)) > 4.0 * np.abs(a0[0])
    assert np.max(np.abs(t0)) > 3.0 and float(s0) > 1.5


def test_a_seat_without_equilibrium_raises_outside_jit_and_gives_nan_inside(settled):
    model, rep = settled
    soft = Seat(back_pivot=BackPivot(stiffness=500.0))
    with pytest.raises(EquilibriumError) as err:
        SeatOccupant(seat=soft).prepare()
    msg = str(err.value)
    assert "seat.back_pivot.stiffness" in msg and "nan" not in msg.lower(), msg
    # the compiled linear analyses take the equilibrium outside their program: they raise too
    with pytest.raises(EquilibriumError, match="seat.back_pivot.stiffness"):
        apparent_mass(SeatOccupant(seat=soft), np.array([2.0, 4.0]))
    start = jnp.concatenate([jnp.asarray(rep.q), jnp.asarray([Seat().seat_back_angle])])

    def q_star(k):
        return SeatOccupant(seat=Seat(back_pivot=BackPivot(stiffness=k)), q_guess=start).prepare().q

    q = jax.vmap(q_star)(jnp.asarray([2000.0, 500.0]))
    assert np.all(np.isfinite(q[0])) and np.all(np.isnan(q[1]))
    eq = eqx.filter_jit(lambda m: m.prepare())(SeatOccupant(seat=soft, q_guess=start))
    assert not bool(eq.converged) and np.all(np.isnan(eq.q))


def test_a_stiff_pivot_converges_relative_to_the_force_scale():
    model = SeatOccupant(seat=Seat(back_pivot=BackPivot(stiffness=1e8)))
    eq = model.prepare()
    # the absolute 1e-9 N test failed here at 2.1e-9; relative to 1e8 N m of pin stiffness it holds
    assert bool(eq.converged) and float(eq.tolerance) > 1e-3
    rigid = SeatOccupant().prepare()
    np.testing.assert_allclose(eq.q[:5], rigid.q, atol=1e-5)  # a stiff pin is the rigid back


def _run(extra):
    return jaxseat.run(
        {"model": "seat_occupant", "analysis": {"kind": "equilibrium"}, **extra}, progress=False
    )


@pytest.mark.parametrize(
    ("extra", "keys"),
    [
        pytest.param(
            {"seat": {"floor": {"corner_x": 2.0}}},
            ("seat.floor.corner_x", "flat floor"),
            marks=pytest.mark.slow,
        ),
        ({"seat": {"floor": {"corner_x": 0.3}}}, ("seat.floor.corner_x", "cannot reach")),
        (
            {"seat": {"back_pivot": {"stiffness": 500.0}}},
            ("seat.back_pivot.stiffness", "gave way", "torso tipped back"),
        ),
    ],
)
def test_a_config_without_equilibrium_names_what_to_change(extra, keys):
    with pytest.raises(ConfigError) as err:
        _run(extra)
    msg = str(err.value)
    assert all(k in msg for k in keys), msg
    assert "nan" not in msg.lower().replace("nance", ""), msg


@pytest.mark.slow
def test_a_head_on_the_reclined_back_says_the_head_tips_it():
    with pytest.raises(ConfigError) as err:
        _run({"occupant": {"head": True}, "seat": {"angles": {"seat_back": 110.0}}})
    msg = str(err.value)
    assert "head's weight tips it" in msg and "seat.angles.seat_back" in msg, msg
