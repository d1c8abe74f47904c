"""A body on a seat, through the seat's dynamic stiffness: calibrate with one occupant, predict another.

Linear, about the seat's static equilibrium under its own occupant. The seat and its supports pass to
the body a force ``F = K_s(f) (z₀ − z₁)`` through the interface point (``z₀`` the base, ``z₁`` the
interface, e.g. the H-point), and a body of apparent mass ``M(f)`` at that point moves with the
transmissibility ``T = K_s / (K_s − ω² M)``. With the occupant the seat was linearized with,
``G = (z₁ − z₀)/z̈₀`` and the base apparent mass ``M₀ = F/z̈₀`` give ``K_s = −M₀ / G``; with
``M = M₀ / T₀`` the formula returns that occupant's own ``T₀ = 1 + (iω)² G``. Replacing ``M`` by a
person's apparent mass measured on a rigid seat (ISO 5982 conditions) predicts the seat's
transmissibility with the person: the method of Wei & Griffin (1998, J. Sound Vib. 214, 121–137), in
which a seat calibrated with an indenter or manikin is combined with a human model (Zhang, Qiu &
Griffin 2015, Ergonomics 58, 1220–1231).

What it leaves out: ``K_s`` lumps the cushion, back and floor into one vertical support at the point,
as the occupant it was measured with loaded them; the person takes that occupant's place at the same
preload (give it the same supported mass), and rotations of the body do not couple back.
"""

from __future__ import annotations

import time
from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr
from jaxtyping import Array, ArrayLike, Complex, Float

from ..comfort import INPUT_CLASSES, input_spectrum, road_floor_psd, spectral_seat_value
from ..engine import SteadyStateModel
from ..io import ConfigError, RunSpec, coords_for, parse_freqs, unflatten, variable
from ..models.human import PRESET, REFERENCE_BODY_MASS, SeatedHuman, scaled_human
from ..setups import Setup, model_parameters, point_values
from ._ride_linear import compiled_at_equilibrium, feedthrough, response_rows


class SeatLoad(NamedTuple):
    """The seat as its own occupant loads it, per frequency (complex, re the base acceleration).

    Attributes:
        stiffness: dynamic stiffness ``K_s = F / (z₀ − z₁)`` at the point (N/m).
        transmissibility: the occupant's absolute acceleration at the point over the base's (1).
        apparent_mass: the supports' vertical force on the occupant over the base acceleration (kg).
    """

    stiffness: Complex[Array, " F"]
    transmissibility: Complex[Array, " F"]
    apparent_mass: Complex[Array, " F"]


class HumanOnSeat(NamedTuple):
    """A person on the seat (complex, re the base acceleration, per frequency).

    Attributes:
        transmissibility: the seat surface at the point, floor to seat (1).
        sth: floor-to-head transmissibility (1): the person's own seat-to-head one times ``transmissibility``.
        apparent_mass: the seat's force on the person over the base acceleration (kg).
        static_mass: the mass the seat carries (kg), the apparent mass at 0 Hz.
    """

    transmissibility: Complex[Array, " F"]
    sth: Complex[Array, " F"]
    apparent_mass: Complex[Array, " F"]
    static_mass: Float[Array, ""]


@compiled_at_equilibrium
def seat_load(
    model: SteadyStateModel, f_hz: Float[ArrayLike, " F"], point: str = "hip_z", aux=None
) -> SeatLoad:
    """The seat's dynamic stiffness at ``point`` (a vertical position output measured relative to
    the base, e.g. the seat model's ``hip_z``) as ``model``'s occupant loads it, with that occupant's
    transmissibility and apparent mass (``force_z``), at ``f_hz`` (Hz, > 0), about the static
    equilibrium (``aux``: the model's ``prepare()``; computed when left out)."""
    s, (g, m0) = _rows(model, f_hz, (point, "force_z"), aux)
    return _load(s, g, m0)


def _rows(model: SteadyStateModel, f_hz, names: tuple[str, ...], aux):
    """(s, rows): the outputs ``names`` per unit base acceleration, ``C (sI − A)⁻¹ B + D`` at
    ``s = 2πi f``, one linearization for all (relative displacements in m, forces in N)."""
    for name in names:
        if name not in model.output_names:
            raise ValueError(
                f"seat_load: {type(model).__name__} has no output {name!r} (outputs {model.output_names})"
            )
    picks = tuple(model.output_names.index(n) for n in names)
    s = 2j * jnp.pi * jnp.asarray(f_hz, dtype=float)
    return s, response_rows(model, s, picks, aux) + feedthrough(model, picks, aux)[:, None]


def _load(s, g, m0) -> SeatLoad:
    """The ``SeatLoad`` of the point's relative displacement ``g`` and the supports' force ``m0``
    per unit base acceleration at ``s``."""
    return SeatLoad(stiffness=-m0 / g, transmissibility=1.0 + s**2 * g, apparent_mass=m0)


def on_seat(stiffness: Complex[ArrayLike, " F"], apparent_mass: Complex[ArrayLike, " F"], f_hz) -> Array:
    """Transmissibility (1) of a body of apparent mass ``M(f)`` (kg, at its interface) on a support
    of dynamic stiffness ``K_s(f)`` (N/m): ``K_s / (K_s − ω² M)``."""
    w2 = (2 * jnp.pi * jnp.asarray(f_hz, dtype=float)) ** 2
    k = jnp.asarray(stiffness)
    return k / (k - w2 * jnp.asarray(apparent_mass))


@eqx.filter_jit
def human_on_seat(
    seat: SteadyStateModel | SeatLoad, human: SeatedHuman, f_hz: Float[ArrayLike, " F"], point: str = "hip_z"
) -> HumanOnSeat:
    """``human`` on the seat of ``seat`` (a seat model, whose occupant defines the dynamic
    stiffness, or its ``seat_load`` on the same ``f_hz``), at ``f_hz`` (Hz, > 0).

    Give the person the supported mass of the occupant the seat was linearized with (e.g.
    ``SeatedHuman.preset(body_mass)`` with ``human.total_mass`` equal to that occupant's apparent
    mass at 0 Hz): the foam's stiffness depends on its preload."""
    load = seat if isinstance(seat, SeatLoad) else seat_load(seat, f_hz, point)
    r = human.responses(f_hz)
    t = on_seat(load.stiffness, r["apparent_mass"], f_hz)
    return HumanOnSeat(
        transmissibility=t,
        sth=r["sth"] * t,
        apparent_mass=r["apparent_mass"] * t,
        static_mass=human.total_mass,
    )


DEFAULT_FREQ_HZ = np.round(np.arange(0.05, 60.0001, 0.05), 10)  # uniform: SEAT and the 1-60 Hz mean
OCCUPANTS = ("mannequin", "person")
STATIC_HZ = 1e-3  # Hz: where the apparent mass is the supported mass


def person_for(supported_mass: ArrayLike, values: dict, head: bool = True) -> tuple[SeatedHuman, Array]:
    """(person, body mass in kg) of ``values`` (named as in ``PRESET``,
    for 75 kg, and ``body_mass``, kg, or None): where ``body_mass`` is None, the mass that puts
    ``supported_mass`` (kg) on the seat, the mass of the occupant the seat was linearized with."""
    at_reference = scaled_human({**values, "body_mass": REFERENCE_BODY_MASS}, head).total_mass
    body = values.get("body_mass")
    body = (
        REFERENCE_BODY_MASS * jnp.asarray(supported_mass) / at_reference
        if body is None
        else jnp.asarray(body)
    )
    return scaled_human({**values, "body_mass": body}, head), body


def uniform_positive(f: np.ndarray) -> bool:
    """Whether ``f`` (Hz) is a uniform grid of at least two frequencies > 0 (the SEAT sums stand
    for integrals over it)."""
    return f.size >= 2 and bool(np.all(f > 0)) and bool(np.allclose(np.diff(f), f[1] - f[0], rtol=1e-6))


def seat_inputs(f_hz: np.ndarray, road: tuple[str, float] | None = ("C", 80.0)) -> dict[str, np.ndarray]:
    """Floor PSDs ((m/s²)²/Hz) on ``f_hz`` of the seat-test input classes and, with ``road``
    (ISO 8608 class, km/h), of the quarter car's floor on that road."""
    out = {c: np.asarray(input_spectrum(c, f_hz)) for c in INPUT_CLASSES}
    if road is not None:
        out[f"ISO 8608 {road[0]}, {road[1]:g} km/h"] = np.asarray(road_floor_psd(road[0], f_hz, road[1]))
    return out


@eqx.filter_jit
def _both(seat: SteadyStateModel, values: dict, head: bool, f_hz, point: str, top: str):
    # one linearization for the point, the force and the top; the supported mass from the
    # apparent mass at 1 mHz (dynamic part ~(f/f_n)² ~ 1e-8), in the same solve as the grid's
    aux = seat.prepare()
    s, (g, m, top_rel) = _rows(
        seat, jnp.concatenate([jnp.full((1,), STATIC_HZ), f_hz]), (point, "force_z", top), aux
    )
    m0 = jnp.real(m[0])
    load = _load(s[1:], g[1:], m[1:])
    human, body = person_for(m0, values, head)
    person = human_on_seat(load, human, f_hz, point)
    t_top = 1.0 + s[1:] ** 2 * top_rel[1:]  # the top is measured relative to the base
    return {
        "hpoint": jnp.stack([load.transmissibility, person.transmissibility]),
        "head": jnp.stack([t_top, person.sth]),
        "apparent_mass": jnp.stack([load.apparent_mass, person.apparent_mass]),
        "static_mass": jnp.stack([m0, person.static_mass]),
        "body_mass": body,
    }


def seated_person_dataset(
    seats: SteadyStateModel,
    values: dict,
    head: bool = True,
    f_hz=DEFAULT_FREQ_HZ,
    road: tuple[str, float] | None = ("C", 80.0),
    point: str = "hip_z",
    top: str = "neck_z",
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Per seat of the batch ``seats`` (leading axis = point), the seat's own occupant and the
    person of ``values`` (``person_for``) side by side: complex ``hpoint`` (floor to ``point``)
    and ``head`` (floor to the occupant's ``top``, the person's head) transmissibilities and the
    supports' ``apparent_mass`` (kg), each (point, occupant, F), ``static_mass`` (point, occupant),
    and SEAT (Wk) per input (``seat_inputs``) as the second dict of (point, occupant) arrays."""
    f = np.asarray(f_hz, dtype=float)
    if not uniform_positive(f):
        raise ValueError("seated_person: freq_hz must be a uniform grid of frequencies > 0 Hz (for SEAT)")
    r = jax.vmap(lambda s: _both(s, values, head, jnp.asarray(f), point, top))(seats)
    r = {k: np.asarray(v) for k, v in r.items()}
    seat = {k: np.asarray(spectral_seat_value(r["hpoint"], f, p)) for k, p in seat_inputs(f, road).items()}
    return r, seat


def seated_person(setup: Setup, spec: RunSpec) -> xr.Dataset:
    """``analysis.kind = "seated_person"``: every seat of the grid with its own occupant and with the
    person of the ``[seated_person]`` keys (linear, about each seat's static equilibrium)."""
    t0 = time.perf_counter()
    sec = spec.sections["seated_person"]
    f = np.asarray(
        parse_freqs(sec["freq_hz"], "seated_person.freq_hz") if "freq_hz" in sec else DEFAULT_FREQ_HZ
    )
    if not uniform_positive(f):
        raise ConfigError(
            "config key 'seated_person.freq_hz' must be a uniform grid of frequencies > 0 Hz "
            "(e.g. {start = 0.05, stop = 60, step = 0.05}): the SEAT values integrate over it"
        )
    grid, values = point_values(spec, model_parameters(spec))
    seats = setup.build(spec, values)
    person = {k: float(sec[k]) for k in PRESET} | {"body_mass": sec.get("body_mass")}
    r, seat = seated_person_dataset(seats, person, sec["head"], f, (sec["road_class"], sec["speed_kmh"]))
    g = (*grid, "occupant", "freq_hz")
    m0 = r["static_mass"][..., None]
    data = {}
    for name, key, unit, doc in (
        ("hpoint_transmissibility", "hpoint", "1", "floor to H-point vertical acceleration"),
        (
            "head_transmissibility",
            "head",
            "1",
            "floor to head (the mannequin's neck point) vertical acceleration",
        ),
        ("apparent_mass", "apparent_mass", "kg", "supports' vertical force / floor acceleration"),
    ):
        data[name] = variable(g, unflatten(np.abs(r[key]), grid), unit, f"|{doc}|")
        data[f"{name}_phase"] = variable(
            g, unflatten(np.rad2deg(np.angle(r[key])), grid), "deg", f"phase of {doc}"
        )
    data["normalized_apparent_mass"] = variable(
        g, unflatten(np.abs(r["apparent_mass"]) / m0, grid), "1", "|apparent mass| / supported mass"
    )
    ok = np.all(np.isfinite(r["hpoint"]) & np.isfinite(r["apparent_mass"]), axis=(-2, -1))
    data["point_ok"] = variable(
        tuple(grid),
        unflatten(ok, grid),
        "1",
        "the seat has a static equilibrium and every response is finite (false: NaN results there)",
    )
    g2 = (*grid, "occupant")
    data["supported_mass"] = variable(g2, unflatten(r["static_mass"], grid), "kg", "mass the supports carry")
    data["person_body_mass"] = variable(
        tuple(grid), unflatten(r["body_mass"], grid), "kg", "the person's mass"
    )
    data["SEAT"] = variable(
        (*g2, "input"),
        unflatten(np.stack(list(seat.values()), -1), grid),
        "1",
        "SEAT (Wk), floor PSD per input",
    )
    coords = coords_for(grid, spec.units)
    coords.update(
        occupant=xr.Variable("occupant", list(OCCUPANTS)),
        freq_hz=xr.Variable("freq_hz", f, {"units": "Hz"}),
        input=xr.Variable("input", list(seat)),
    )
    ds = xr.Dataset(data, coords=coords, attrs={"method": "seat dynamic stiffness from its occupant, linear"})
    ds.attrs["wall_time_s"] = time.perf_counter() - t0
    return ds
