"""The seat-occupant model's config: schema, parsing, model construction and fit addresses.

Every seat parameter is named once, in the tables below: the config group and key, its default,
unit and rule, and the model field it sets. ``seat_model`` and ``seat_addresses`` read
them. Grouped scalars are written ``group = {sub = value}``; each becomes the flat parameter
``group_sub``, and a list value makes it a grid dimension of that name. Values marked "assumed"
are not published in the seed paper (see the docs: model/seat).
"""

from __future__ import annotations

import functools
import inspect
import math
from typing import Any

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ..foam import FoamParams
from ..io import (
    ConfigError,
    Group,
    Key,
    ModelSection,
    check_keys,
    group_values,
    nonneg,
    positive,
    validate_value,
)
from ..setups import Address, config_setter, element, leaf
from ._model import Occupant, Seat, SeatOccupant, initial_posture
from ._setup_extensions import (
    OCCUPANT_TABLES,
    SEAT_TABLES,
    extension_addresses,
    model_parts,
    parse_extensions,
    segment_values,
)
from ._support import FLOOR_SHAPE_DIVISOR

SEGMENTS = ("torso", "femur", "shin")
DEG = math.pi / 180.0


def _model_default(field: str):
    """The model's own default of a config parameter's field (``seat.<Seat field>`` or a
    SeatOccupant / Occupant field, from the constructor's signature): each seat number is
    written once, in the model."""
    owner, _, name = field.rpartition(".")
    cls = {"seat": Seat, "occupant": Occupant, "": SeatOccupant}[owner]
    return inspect.signature(cls.__init__).parameters[name].default


def _group(fields: dict, unit: str, check, rule: str, doc: str) -> Group:
    """A seat group whose defaults are the model's (angles in degrees, as the config gives them)."""
    to_unit = (lambda x: round(x / DEG, 10)) if unit == "deg" else float
    return Group({k: to_unit(_model_default(f)) for k, f in fields.items()}, unit, check, rule, doc, fields)


def _segments(name: str, unit: str, check, rule: str, doc: str) -> Group:
    """An occupant group: one value per segment, the defaults the Occupant's own."""
    return Group(dict(zip(SEGMENTS, _model_default(f"occupant.{name}"), strict=True)), unit, check, rule, doc)


# Occupant groups: one value per segment; the field is the Occupant array of the group's name.
OCCUPANT_GROUPS = {
    "mass": _segments("mass", "kg", positive, "> 0", "segment masses"),
    "inertia": _segments("inertia", "kg m^2", positive, "> 0", "moments of inertia"),
    "length": _segments("length", "m", positive, "> 0", "segment lengths"),
    "com_fraction": _segments(
        "com_fraction",
        "1",
        lambda x: 0 < x < 1,
        "in (0, 1)",
        "assumed: centre of mass from the proximal joint, fraction of the length (anthropometric)",
    ),
}
# The occupant section: the per-segment groups, or ``body``; optionally ``head``.
OCCUPANT_KEYS = {**OCCUPANT_GROUPS, **OCCUPANT_TABLES}
# Seat groups; their fields: the model field each sub key sets (``seat.<Seat field>`` or a
# SeatOccupant field), whose default is the group's.
SEAT_GROUPS = {
    "foam_thickness": _group(
        dict(bottom="seat.foam_thickness_bottom", back="seat.foam_thickness_back"),
        "m",
        positive,
        "> 0",
        "assumed: free foam thickness of the cushions",
    ),
    "area": _group(
        dict(bottom="seat.area_bottom", back="seat.area_back"), "m^2", positive, "> 0", "loaded cushion areas"
    ),
    "angles": _group(
        dict(seat_pan="seat.seat_pan_angle", seat_back="seat.seat_back_angle", floor_pan="seat.floor_angle"),
        "deg",
        lambda x: -90 < x < 180,
        "in (-90, 180)",
        "seat-pan, seat-back and floor-pan angles",
    ),
    "mu": _group(
        dict(bottom="seat.mu_bottom", back="seat.mu_back", floor="seat.mu_floor"),
        "1",
        nonneg,
        ">= 0",
        "friction coefficients",
    ),
    "floor": _group(
        dict(corner_x="seat.floor_corner_x", depth="seat.floor_depth"),
        "m",
        positive,
        "> 0",
        "floor-pan corner position and depth",
    ),
    "baumgarte": _group(
        dict(a="baumgarte_a", b="baumgarte_b"),
        "1/s",
        positive,
        "> 0",
        "assumed: Baumgarte rates of the floor-pan constraint",
    ),
}
SCALAR_FIELDS = {
    "damping": "seat.damping",
    "viscoelastic": "viscoelastic",
    "slip_velocity": "seat.slip_velocity",
}
SEAT_SCALARS = {
    "damping": Key(
        "grid_float", _model_default("seat.damping"), "N s/m", nonneg, ">= 0", "damper per foam element"
    ),
    "viscoelastic": Key("grid_bool", _model_default("viscoelastic"), "1", doc="keep the Prony terms"),
    "slip_velocity": Key(
        "grid_float",
        _model_default("seat.slip_velocity"),
        "m/s",
        positive,
        "> 0",
        "friction regularization speed",
    ),
    "friction": Key(
        "str",
        "none",
        "",
        lambda f: f in ("none", "coulomb", "paper"),
        "one of none|coulomb|paper",
        "friction law at the cushions",
    ),
    "floor_friction": Key("bool", False, "", doc="Coulomb friction at the foot"),
}
FITTED_SCALARS = ("damping", "slip_velocity")
# Non-scalar seat keys: assumed profile depth polynomials h(s) (ascending powers of s, m) and element
# stations [first, last] along the segment from the hip (m), per cushion; element counts.
SEAT_PROFILES = {"bottom": [0.09], "back": [0.10]}
SEAT_STATIONS = {"bottom": [-0.05, 0.40], "back": [0.05, 0.50]}
SEAT_ELEMENTS = {"bottom": 7, "back": 7}
SEAT_KEYS = {
    **SEAT_GROUPS,
    **SEAT_TABLES,
    **SEAT_SCALARS,
    "profile_depth": "{bottom, back}: depth polynomial h(s) in ascending powers of s (m); assumed",
    "stations": "{bottom, back}: [first, last] element station along the segment from the hip (m); assumed",
    "elements": "{bottom, back}: number of foam elements per cushion",
}


def _seat_parsed(seat: dict, params: dict, units: dict, raw_seat: dict) -> dict:
    """Scalars and the non-grid seat keys; returns the non-grid settings."""
    extra = {}
    for k, spec in SEAT_SCALARS.items():
        v = validate_value(seat[k], spec, f"seat.{k}") if k in seat else spec.default
        raw_seat[k] = v
        if spec.kind.startswith("grid"):
            params[k] = v
            units[k] = spec.unit
        else:
            extra[k] = v
    prof = seat.get("profile_depth", {})
    check_keys(prof, SEAT_PROFILES, "seat.profile_depth")
    fl = Key("floats", None, "m")
    extra["profile_depth"] = {
        k: validate_value(prof[k], fl, f"seat.profile_depth.{k}") if k in prof else list(d)
        for k, d in SEAT_PROFILES.items()
    }
    sta = seat.get("stations", {})
    check_keys(sta, SEAT_STATIONS, "seat.stations")
    stations = {}
    for k, d in SEAT_STATIONS.items():
        v = validate_value(sta[k], fl, f"seat.stations.{k}") if k in sta else list(d)
        if len(v) != 2 or not v[1] > v[0]:
            raise ConfigError(
                f"config key 'seat.stations.{k}' must be [first, last] in m with last > first, got {v!r}"
            )
        stations[k] = v
    extra["stations"] = stations
    els = seat.get("elements", {})
    check_keys(els, SEAT_ELEMENTS, "seat.elements")
    ik = Key("int", None, "", lambda n: n >= 1, ">= 1")
    extra["elements"] = {
        k: validate_value(els[k], ik, f"seat.elements.{k}") if k in els else d
        for k, d in SEAT_ELEMENTS.items()
    }
    raw_seat.update(
        profile_depth=extra["profile_depth"], stations=extra["stations"], elements=extra["elements"]
    )
    return extra


def parse_seat(cfg: dict) -> ModelSection:
    """Flat seat-occupant parameters, their units, the non-grid settings and the resolved sections."""
    occ = cfg.get("occupant", {})
    check_keys(occ, OCCUPANT_KEYS, "occupant")
    seat = cfg.get("seat", {})
    check_keys(seat, SEAT_KEYS, "seat")
    params: dict[str, Any] = {}
    units: dict[str, str] = {}
    raw_occ, raw_seat = {}, {}
    own: dict[str, dict] = {"params": {}, "units": {}, "raw_occupant": {}, "raw_seat": {}}
    parts = parse_extensions(occ, seat, tuple(OCCUPANT_GROUPS), own)
    per_segment = () if parts["body"] is not None else (("occupant", OCCUPANT_GROUPS, occ, raw_occ),)
    for where, groups, table, raw in (
        *per_segment,
        ("seat", SEAT_GROUPS, seat, raw_seat),
    ):
        for name, spec in groups.items():
            vals = group_values(table, name, where, spec)
            raw[name] = vals
            for k, v in vals.items():
                params[f"{name}_{k}"] = v
                units[f"{name}_{k}"] = spec.unit
    extra = _seat_parsed(seat, params, units, raw_seat) | parts
    params.update(own["params"])
    units.update(own["units"])
    raw_occ.update(own["raw_occupant"])
    raw_seat.update(own["raw_seat"])
    return ModelSection(params, units, extra, {"occupant": raw_occ, "seat": raw_seat})


def _scale(unit: str) -> float:
    """Model value per config value (angles are configured in degrees)."""
    return DEG if unit == "deg" else 1.0


def _seat_fields() -> dict[str, tuple[str, float]]:
    """Flat parameter -> (model field, scale) of the seat groups' and scalars' grid parameters."""
    out = {}
    for name, spec in SEAT_GROUPS.items():
        out.update({f"{name}_{sub}": (fld, _scale(spec.unit)) for sub, fld in spec.fields.items()})
    return out | {k: (fld, 1.0) for k, fld in SCALAR_FIELDS.items()}


def excitation_axis(spec) -> str:
    """``excitation.axis`` of a run: "z" (vertical, the default) or "x" (fore-aft)."""
    return spec.excitation.get("axis", "z")


def seat_model(p: dict, extra: dict, foam: FoamParams, q_guess=None, axis: str = "z") -> SeatOccupant:
    """One SeatOccupant from flat parameter values (config names and units: angles in degrees);
    ``axis`` is the base axis a harmonic drive shakes (``excitation.axis``)."""
    seg = segment_values(p, extra, tuple(OCCUPANT_GROUPS), SEGMENTS)
    head, back_pivot = model_parts(p, extra, seg)
    occ = Occupant(**{g: [seg[f"{g}_{s}"] for s in SEGMENTS] for g in OCCUPANT_GROUPS}, head=head)
    seat_kw, model_kw = {}, {}
    for name, (fld, scale) in _seat_fields().items():
        v = p[name] * scale if scale != 1.0 else p[name]
        if fld.startswith("seat."):
            seat_kw[fld[5:]] = v
        else:
            model_kw[fld] = v
    seat = Seat(
        **seat_kw,
        profile_bottom=extra["profile_depth"]["bottom"],
        profile_back=extra["profile_depth"]["back"],
        stations_bottom=extra["stations"]["bottom"],
        stations_back=extra["stations"]["back"],
        n_bottom=extra["elements"]["bottom"],
        n_back=extra["elements"]["back"],
        back_pivot=back_pivot,
    )
    model_kw["viscoelastic"] = float(model_kw["viscoelastic"])
    if q_guess is None:  # the caller settles (warm starts along a grid)
        q_guess = initial_posture(occ, seat)
    return SeatOccupant(
        occ,
        seat,
        foam,
        **model_kw,
        q_guess=q_guess,
        friction=extra["friction"],
        floor_friction=extra["floor_friction"],
        excitation_axis=axis,
    )


def _getter(dotted: str):
    return lambda m: functools.reduce(getattr, dotted.split("."), m)


def _floor_corner() -> Address:
    # The floor corner also sets the hyperbola's rounding a = l_o / FLOOR_SHAPE_DIVISOR (paper eq. 12f).
    def set_corner(m, v):
        m = eqx.tree_at(lambda m: m.seat.floor_corner_x, m, jnp.asarray(v))
        return eqx.tree_at(lambda m: m.seat.floor_shape, m, jnp.asarray(v) / FLOOR_SHAPE_DIVISOR)

    return Address(
        "seat.floor_corner_x",
        "m",
        set_corner,
        lambda m: float(m.seat.floor_corner_x),
        config_setter("seat", "floor", "corner_x"),
    )


def seat_addresses() -> dict[str, Address]:
    """Fit addresses of the seat-occupant model (names ``seat.<group>_<sub>``, ``seat.damping``,
    ``seat.slip_velocity``, ``seat.profile_depth_<side>`` (constant term h₀),
    ``seat.stations_<side>_<first|last>``, ``occupant.<group>_<segment>``, and the head's and the
    back pivot's ``occupant.head_mass`` ... ``occupant.neck_angle``, ``seat.back_pivot_stiffness`` ...)."""
    out = {}
    for group, spec in SEAT_GROUPS.items():
        scale = _scale(spec.unit)
        for sub, fld in spec.fields.items():
            name = f"seat.{group}_{sub}"
            if name == "seat.floor_corner_x":
                out[name] = _floor_corner()
                continue
            sm, gm = leaf(_getter(fld), scale)
            out[name] = Address(name, spec.unit, sm, gm, config_setter("seat", group, sub))
    for key in FITTED_SCALARS:
        sm, gm = leaf(_getter(SCALAR_FIELDS[key]))
        out[f"seat.{key}"] = Address(
            f"seat.{key}", SEAT_SCALARS[key].unit, sm, gm, config_setter("seat", key)
        )
    for side in ("bottom", "back"):
        sm, gm = element(lambda m, side=side: getattr(m.seat, f"profile_{side}"), 0)
        name = f"seat.profile_depth_{side}"
        out[name] = Address(name, "m", sm, gm, config_setter("seat", "profile_depth", side, 0))
        for j, end in enumerate(("first", "last")):
            sm, gm = element(lambda m, side=side: getattr(m.seat, f"stations_{side}"), j)
            name = f"seat.stations_{side}_{end}"
            out[name] = Address(name, "m", sm, gm, config_setter("seat", "stations", side, j))
    for group, spec in OCCUPANT_GROUPS.items():
        for i, segment in enumerate(SEGMENTS):
            sm, gm = element(lambda m, group=group: getattr(m.occupant, group), i)
            name = f"occupant.{group}_{segment}"
            out[name] = Address(name, spec.unit, sm, gm, config_setter("occupant", group, segment))
    return out | extension_addresses()


def point_dicts(values: dict[str, np.ndarray]) -> list[dict[str, float]]:
    """Per-point parameter dicts from per-point value arrays."""
    n = len(next(iter(values.values())))
    return [{k: v[i] for k, v in values.items()} for i in range(n)]
