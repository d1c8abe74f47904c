"""A person on a seat through the seat's dynamic stiffness: closed forms, a direct assembly, the identity
with the seat's own occupant, and the comfort numbers' building blocks."""

from __future__ import annotations

from typing import ClassVar

import jax.numpy as jnp
import numpy as np
import pytest

from jaxseat import run
from jaxseat.analyses import SeatLoad, human_on_seat, linear_seat_value, on_seat, seat_load
from jaxseat.comfort import (
    QuarterCar,
    input_spectrum,
    road_floor_acceleration,
    road_floor_psd,
    spectral_seat_value,
)
from jaxseat.engine import SteadyStateModel
from jaxseat.io import ConfigError
from jaxseat.models.human import SeatedHuman
from jaxseat.seat import SeatOccupant

F = np.arange(0.25, 30.0, 0.25)


@pytest.fixture(scope="module")
def seat_model():
    return SeatOccupant()  # the default seat, settled to its equilibrium


class MassOnSpring(SteadyStateModel):
    """A rigid mass on a spring and damper to the moving base (state: displacement re the base)."""

    m: float
    k: float
    c: float
    output_names: ClassVar[tuple[str, ...]] = ("x_z", "force_z")
    output_units: ClassVar[tuple[str, ...]] = ("m", "N")

    def prepare(self):
        return jnp.zeros(1)

    def initial_state(self, aux):
        return jnp.zeros(2)

    def vector_field(self, t, y, drive, aux):
        force = -(self.k * y[0] + self.c * y[1])
        return jnp.stack([y[1], force / self.m - drive.acceleration(t)])

    def outputs(self, t, y, drive, aux):
        return jnp.stack([y[0], -(self.k * y[0] + self.c * y[1])])


def test_seat_load_of_a_mass_on_a_spring_is_its_spring_and_damper():
    seat = MassOnSpring(60.0, 8.0e4, 600.0)
    load = seat_load(seat, F, point="x_z")
    w = 2 * np.pi * F
    np.testing.assert_allclose(load.stiffness, 8.0e4 + 1j * w * 600.0, rtol=1e-10)
    t0 = (8.0e4 + 1j * w * 600.0) / (8.0e4 + 1j * w * 600.0 - w**2 * 60.0)
    np.testing.assert_allclose(load.transmissibility, t0, rtol=1e-10)
    np.testing.assert_allclose(load.apparent_mass, 60.0 * t0, rtol=1e-10)


def _direct(k_s, c_s, human: SeatedHuman, f):
    """Floor-to-interface and floor-to-head transmissibility of the seat spring, an interface node
    carrying ``human.seat_mass`` and the person's tree on it, assembled as one system."""
    n = human.n_bodies
    m_h, c_h, k_h = (np.asarray(x) for x in human.matrices())
    e0 = np.zeros(n)
    e0[0] = 1.0  # the tissue spring ties the pelvis to the interface node
    m = np.zeros((n + 1, n + 1))
    m[0, 0], m[1:, 1:] = float(human.seat_mass), m_h
    c = np.zeros_like(m)
    k = np.zeros_like(m)
    for mat, seat, body, j in ((c, c_s, c_h, human.damping), (k, k_s, k_h, human.stiffness)):
        j0 = float(np.asarray(j)[0])
        mat[0, 0] = seat + j0
        mat[1:, 1:] = body
        mat[0, 1:] = mat[1:, 0] = -j0 * e0
    out = []
    for fk in f:
        w = 2 * np.pi * fk
        u = np.linalg.solve(k + 1j * w * c - w**2 * m, -np.diag(m))  # absolute coordinates re the base
        out.append((1 - w**2 * u[0], 1 - w**2 * u[1 + human.sth_body]))
    return np.asarray(out).T


def test_human_on_a_spring_seat_equals_the_assembled_system():
    human = SeatedHuman.preset(75.0, seat_mass=4.0)
    load = SeatLoad(8.0e4 + 1j * 2 * np.pi * F * 600.0, jnp.ones(F.size), jnp.ones(F.size))
    r = human_on_seat(load, human, F)
    t_interface, t_head = _direct(8.0e4, 600.0, human, F)
    np.testing.assert_allclose(r.transmissibility, t_interface, rtol=1e-9)
    np.testing.assert_allclose(r.sth, t_head, rtol=1e-9)
    np.testing.assert_allclose(r.apparent_mass, human.responses(F)["apparent_mass"] * t_interface, rtol=1e-9)
    assert float(r.static_mass) == pytest.approx(4.0 * 1.0 + 55.5)


def test_the_seats_own_occupant_comes_back_through_its_stiffness(seat_model):
    load = seat_load(seat_model, F)
    back = on_seat(load.stiffness, load.apparent_mass / load.transmissibility, F)
    np.testing.assert_allclose(back, load.transmissibility, rtol=1e-9)
    assert abs(load.apparent_mass[0] - 59.93) < 0.1  # the supported mass, +0.1 % dynamic at 0.25 Hz
    assert np.all(np.real(load.stiffness[:40]) > 0)


SEATED = {
    "model": "seat_occupant",
    "analysis": {"kind": "seated_person"},
    "seated_person": {"freq_hz": {"start": 0.25, "stop": 30.0, "step": 0.25}},
}


def test_seated_person_config_is_the_functions_and_people_resonate_at_4_to_5_hz(seat_model):
    ds = run(SEATED)
    assert bool(ds["point_ok"])
    f = ds["freq_hz"].values
    load = seat_load(seat_model, f)
    m0 = 34.138 + 17.844 + 7.948  # kg: the mannequin (Table 2), all of it on the supports
    human = SeatedHuman.preset(float(ds["person_body_mass"]))
    assert float(human.total_mass) == pytest.approx(m0, rel=1e-7)  # the seat keeps its preload
    np.testing.assert_allclose(ds["supported_mass"].values, [m0, m0], rtol=1e-7)
    person = human_on_seat(load, human, f)
    t = ds["hpoint_transmissibility"]
    np.testing.assert_allclose(t.sel(occupant="mannequin"), np.abs(load.transmissibility), rtol=1e-8)
    np.testing.assert_allclose(t.sel(occupant="person"), np.abs(person.transmissibility), rtol=1e-8)
    # the rigid mannequin resonates at 8 Hz on this seat; with the tissue's damping the person at 4-5 Hz
    tp = t.sel(occupant="person").values
    assert 4.0 <= f[np.argmax(tp)] <= 5.0 and 1.0 < tp.max() < 2.0
    assert f[np.argmax(t.sel(occupant="mannequin").values)] > 7.5
    # the spectral SEAT of the run is linear_seat_value's
    psd = input_spectrum("EM6", f)
    direct = linear_seat_value(seat_model, f, psd, seat_model.output_names.index("hip_z"))
    got = float(ds["SEAT"].sel(occupant="mannequin", input="EM6"))
    assert got == pytest.approx(float(direct), rel=1e-9)
    assert float(spectral_seat_value(jnp.ones(f.size), f, psd)) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.slow  # ~60 s: two seats' equilibria, one of them failing
def test_a_seat_without_equilibrium_is_flagged_and_the_rest_of_the_grid_returns():
    # at floor.corner_x = 2 m the foot cannot reach the toe board: no equilibrium there
    grid = run({**SEATED, "seat": {"floor": {"corner_x": [0.899, 2.0]}}})
    assert grid["SEAT"].dims == ("floor_corner_x", "occupant", "input")
    assert grid["point_ok"].values.tolist() == [True, False]
    assert np.all(np.isnan(grid["SEAT"].sel(floor_corner_x=2.0).values))
    good = grid["SEAT"].sel(floor_corner_x=0.899, occupant="mannequin", input="EM6")
    assert float(good) == pytest.approx(3.30, rel=5e-3)  # the default seat alone: 3.296 (0.1 Hz grid)


@pytest.mark.parametrize(
    "section, key",
    [
        ({"freq_hz": [1.0, 2.0, 4.0]}, "seated_person.freq_hz"),
        ({"road_class": "Z"}, "seated_person.road_class"),
        ({"tissue_stiffnes": 1.0}, "seated_person.tissue_stiffnes"),
        ({"body_mass": -70.0}, "seated_person.body_mass"),
    ],
)
def test_bad_seated_person_keys_are_named(section, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        run({**SEATED, "seated_person": section})


def test_road_floor_psd_is_the_spectrum_of_the_drawn_records():
    import jax

    duration, fs = 64.0, 128.0
    car = QuarterCar()
    a = np.asarray(road_floor_acceleration("C", 80.0, duration, fs, jax.random.PRNGKey(3), car))
    n = a.size
    f = np.arange(n // 2 + 1) / duration
    psd = np.asarray(road_floor_psd("C", f, 80.0, car))
    # random-phase records carry exactly the PSD in each bin: mean square = Σ G Δf
    assert np.mean(a**2) == pytest.approx(np.sum(psd[1:-1]) / duration, rel=1e-9)


@pytest.mark.slow
def test_reproduce_writes_the_person_on_the_calibrated_seat(tmp_path):
    from jaxseat.reproduce import reproduce_human_seat

    s = reproduce_human_seat(tmp_path, progress=False)
    for name in ("human_on_seat.png", "human_on_seat.nc"):
        assert (tmp_path / name).stat().st_size > 0
    h, m = s["person"], s["mannequin"]
    assert s["supported_mass_kg"] == pytest.approx(59.93, abs=0.01)
    assert 3.5 <= h["hpoint_transmissibility_peak"]["freq_hz"] <= 5.0  # Giacomin & Gallo's typical range
    assert m["hpoint_transmissibility_peak"]["freq_hz"] == pytest.approx(10.75, abs=0.1)  # the calibration
    assert m["SEAT"]["EM6"] > 4.0 > 1.2 > h["SEAT"]["EM6"]
