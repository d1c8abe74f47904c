"""The seat model's optional parts in the config: ``[occupant] head``, ``[occupant] body`` and
``[seat] back_pivot`` (see the docs: model/seat_extensions).

Each is a ``Table`` of keys with their own units, off unless given;
``head = true`` / ``back_pivot = true`` take the documented defaults and ``body`` is a table
``{mass, stature, proportions}`` or a preset name (``body = "male_95th"``). Their scalars become
flat model parameters named like ``HEAD_PARAMETERS`` and
``BACK_PIVOT_PARAMETERS`` (``head_mass``, ``neck_stiffness``,
``back_pivot_stiffness``, ..., ``body_mass``, ``body_stature``); a list value makes one a grid
dimension of that name, and each is a fit address (``occupant.neck_stiffness``, ...).
"""

from __future__ import annotations

import json
from typing import Any

import equinox as eqx
import jax.numpy as jnp

from ..io import ConfigError, Key, Table, nonneg, positive, table_values
from ..setups import Address, config_setter
from ._anthropometry import MASS_RANGE, PRESETS, STATURE_RANGE, body_segments
from ._params import BACK_PIVOT_PARAMETERS, HEAD_PARAMETERS, back_pivot_from_params, head_from_params

DEG_PER_RAD = 180.0 / 3.141592653589793
HEAD_SOURCE = "the mannequin's head (Winter's ratios); with occupant.body, that body's head"
BODY_KEYS = ("mass", "stature")  # the head values a body sets unless given
BODY_HEAD = ("mass", "inertia", "length", "com_fraction")


def _head_flat(sub: str) -> str:
    """Flat parameter of a head sub key: ``mass`` -> ``head_mass``, ``neck_angle`` stays."""
    return sub if sub.startswith("neck_") else f"head_{sub}"


def _key(flat: str, table: dict, check, rule: str, doc: str) -> Key:
    default, unit = table[flat]
    return Key("grid_float", default, unit, check, rule, doc)


HEAD_TABLE = Table(
    {
        "mass": _key("head_mass", HEAD_PARAMETERS, positive, "> 0", f"head mass; default {HEAD_SOURCE}"),
        "inertia": _key("head_inertia", HEAD_PARAMETERS, nonneg, ">= 0", "about its centre of mass"),
        "length": _key("head_length", HEAD_PARAMETERS, positive, "> 0", "neck joint to the top of the head"),
        "com_fraction": _key(
            "head_com_fraction",
            HEAD_PARAMETERS,
            lambda x: 0 <= x <= 1,
            "in [0, 1]",
            "centre of mass from the neck",
        ),
        "neck_stiffness": _key(
            "neck_stiffness", HEAD_PARAMETERS, positive, "> 0", "torsional neck spring (engineering value)"
        ),
        "neck_damping": _key("neck_damping", HEAD_PARAMETERS, nonneg, ">= 0", "torsional neck damper"),
        "neck_angle": _key(
            "neck_angle", HEAD_PARAMETERS, lambda x: -90 < x < 90, "in (-90, 90)", "head to torso at rest"
        ),
    },
    "head on a torsional neck (adds the coordinate theta_head); true: the documented defaults",
)
BACK_PIVOT_TABLE = Table(
    {
        "stiffness": _key(
            "back_pivot_stiffness",
            BACK_PIVOT_PARAMETERS,
            positive,
            "> 0",
            "pin spring (rigid back: leave out)",
        ),
        "damping": _key("back_pivot_damping", BACK_PIVOT_PARAMETERS, nonneg, ">= 0", "pin damper"),
        "preload": _key(
            "back_pivot_preload",
            BACK_PIVOT_PARAMETERS,
            lambda x: -30 < x < 30,
            "in (-30, 30)",
            "the spring is unloaded at seat_back + preload",
        ),
        "mass": _key("back_pivot_mass", BACK_PIVOT_PARAMETERS, nonneg, ">= 0", "assumed: seat-back panel"),
        "inertia": _key(
            "back_pivot_inertia", BACK_PIVOT_PARAMETERS, nonneg, ">= 0", "about its centre of mass"
        ),
        "com_distance": _key(
            "back_pivot_com_distance",
            BACK_PIVOT_PARAMETERS,
            nonneg,
            ">= 0",
            "pin to the back's centre of mass",
        ),
    },
    "seat back turning about a pin at the seat corner (adds theta_back); true: the defaults",
)
BODY_TABLE = Table(
    {
        "mass": Key(
            "grid_float",
            None,
            "kg",
            lambda x: MASS_RANGE[0] <= x <= MASS_RANGE[1],
            f"in [{MASS_RANGE[0]:g}, {MASS_RANGE[1]:g}]",
            "total body mass (head included)",
        ),
        "stature": Key(
            "grid_float",
            None,
            "m",
            lambda x: STATURE_RANGE[0] <= x <= STATURE_RANGE[1],
            f"in [{STATURE_RANGE[0]:g}, {STATURE_RANGE[1]:g}]",
            "standing height",
        ),
        "proportions": Key(
            "str",
            "winter",
            "",
            lambda x: x in ("winter", "mannequin"),
            "winter | mannequin",
            "anthropometric ratios, or the mannequin scaled",
        ),
    },
    "occupant from a body mass and stature instead of per-segment values",
    switch=False,
    choices=tuple(PRESETS),
)
OCCUPANT_TABLES = {"head": HEAD_TABLE, "body": BODY_TABLE}
SEAT_TABLES = {"back_pivot": BACK_PIVOT_TABLE}
BACK_PIVOT_FLAT = {sub: f"back_pivot_{sub}" for sub in BACK_PIVOT_TABLE.keys}
HEAD_FLAT = {sub: _head_flat(sub) for sub in HEAD_TABLE.keys}


def parse_body(occ: dict, per_segment: tuple[str, ...]) -> dict | None:
    """The validated ``occupant.body`` table (mass, stature, proportions) or None."""
    if "body" not in occ:
        return None
    given = [f"occupant.{g}" for g in per_segment if g in occ]
    if given:
        raise ConfigError(
            f"config keys 'occupant.body' and {', '.join(repr(g) for g in given)} are both given; the "
            "body sets every segment value: give one or the other"
        )
    body = table_values(occ["body"], BODY_TABLE, "occupant.body")
    if "preset" in body:
        mass, stature = PRESETS[body["preset"]]
        body = {"mass": mass, "stature": stature, "proportions": "winter"}
    for k in BODY_KEYS:
        if k not in body:
            raise ConfigError(f"config key 'occupant.body.{k}' is missing: give mass (kg) and stature (m)")
    return body


def parse_extensions(occ: dict, seat: dict, per_segment: tuple[str, ...], out: dict) -> dict:
    """Parse head, body and back pivot into ``out`` (``params``, ``units``, ``raw_occupant``,
    ``raw_seat``); returns the non-grid settings (``head``, ``back_pivot`` on/off, ``body``)."""
    params, units = out["params"], out["units"]
    body = parse_body(occ, per_segment)
    extra: dict[str, Any] = {"body": None, "head": False, "back_pivot": False}
    if body is not None:
        extra["body"] = {"proportions": body["proportions"]}
        out["raw_occupant"]["body"] = body
        for k in BODY_KEYS:
            params[f"body_{k}"] = body[k]
            units[f"body_{k}"] = BODY_TABLE.keys[k].unit
    head = table_values(occ.get("head", False), HEAD_TABLE, "occupant.head")
    if head is not None:
        explicit = set(occ["head"]) if isinstance(occ["head"], dict) else set()
        if body is not None:  # the body's own head unless given
            head = {k: v for k, v in head.items() if k not in BODY_HEAD or k in explicit}
        extra["head"] = True
        out["raw_occupant"]["head"] = head
        for k, v in head.items():
            params[HEAD_FLAT[k]] = v
            units[HEAD_FLAT[k]] = HEAD_TABLE.keys[k].unit
    back = table_values(seat.get("back_pivot", False), BACK_PIVOT_TABLE, "seat.back_pivot")
    if back is not None:
        extra["back_pivot"] = True
        out["raw_seat"]["back_pivot"] = back
        for k, v in back.items():
            params[BACK_PIVOT_FLAT[k]] = v
            units[BACK_PIVOT_FLAT[k]] = BACK_PIVOT_TABLE.keys[k].unit
    return extra


def _value_error(fn, *args):
    try:
        return fn(*args)
    except ValueError as e:
        if isinstance(e, ConfigError):
            raise
        raise ConfigError(f"config: {e}") from None


def segment_values(p: dict, extra: dict, groups: tuple[str, ...], segments: tuple[str, ...]) -> dict:
    """Flat segment values of a point: from ``body_mass``/``body_stature`` (every derived value,
    ``body_segments``) or the per-segment parameters."""
    body = extra.get("body")
    if body is None:
        return {f"{g}_{s}": p[f"{g}_{s}"] for g in groups for s in segments}
    return _value_error(body_segments, p["body_mass"], p["body_stature"], body["proportions"])


def model_parts(p: dict, extra: dict, seg: dict):
    """(Head or None, BackPivot or None) of a point's flat parameters; the head takes the body's
    head values (``seg``) where not given. ConfigError naming the key for a bad value."""
    head = back = None
    if extra.get("head"):
        hp = {
            k: seg[k] for k in ("head_mass", "head_inertia", "head_length", "head_com_fraction") if k in seg
        }
        hp |= {k: p[k] for k in HEAD_PARAMETERS if k in p}
        head = _value_error(head_from_params, hp)
    if extra.get("back_pivot"):
        back = _value_error(back_pivot_from_params, {k: p[k] for k in BACK_PIVOT_PARAMETERS if k in p})
    return head, back


def _segment_unit(name: str) -> str:
    if name in HEAD_PARAMETERS:
        return HEAD_PARAMETERS[name][1]
    units = {"body_mass": "kg", "body_stature": "m", "mass_": "kg", "inertia_": "kg m^2", "length_": "m"}
    return next((u for k, u in units.items() if name.startswith(k)), "1")


def derived_values(p: dict, extra: dict, seg: dict) -> dict[str, tuple[float, str]]:
    """Every value the extensions derive at a point (name -> (value, unit)): the body's segment
    values and the head's and back pivot's parameters (config units: angles in degrees)."""
    out: dict[str, tuple[float, str]] = {}
    if extra.get("body") is not None:
        out |= {k: (float(v), _segment_unit(k)) for k, v in seg.items()}
    head, back = model_parts(p, extra, seg)
    if head is not None:
        for sub, flat in HEAD_FLAT.items():
            scale = DEG_PER_RAD if sub == "neck_angle" else 1.0
            out[flat] = (float(getattr(head, sub)) * scale, HEAD_PARAMETERS[flat][1])
    if back is not None:
        for sub, flat in BACK_PIVOT_FLAT.items():
            scale = DEG_PER_RAD if sub == "preload" else 1.0
            out[flat] = (float(getattr(back, sub)) * scale, BACK_PIVOT_PARAMETERS[flat][1])
    return out


def derived_attrs(points: list[dict], extra: dict, grid: dict, groups, segments) -> dict[str, str]:
    """``{"derived_parameters": JSON}`` with every derived value of the run (see
    ``derived_values``): ``{name: {"unit", "value"}}``, the value a list over the model grid
    (C order of ``grid_dims``) where it varies; empty when no extension is on."""
    if extra.get("body") is None and not extra.get("head") and not extra.get("back_pivot"):
        return {}
    per_point = [derived_values(p, extra, segment_values(p, extra, groups, segments)) for p in points]
    out: dict[str, Any] = {}
    for name, (_, unit) in per_point[0].items():
        vals = [pp[name][0] for pp in per_point]
        out[name] = {"unit": unit, "value": vals[0] if len(set(vals)) == 1 else vals}
    doc = {"grid_dims": list(grid), "values": out}
    return {"derived_parameters": json.dumps(doc)}


def _part_leaf(part: str, sub: str, name: str, scale: float):
    """(set_model, get_model) of a head / back-pivot scalar; a clear error without the part."""
    if part == "head":
        get_part = lambda m: m.occupant.head  # noqa: E731
        where = "occupant.head"
    else:
        get_part = lambda m: m.seat.back_pivot  # noqa: E731
        where = "seat.back_pivot"

    def need(m):
        if get_part(m) is None:
            raise ConfigError(f"fit parameter '{name}' needs {where} in the config (true or a table)")

    def set_model(m, v):
        need(m)
        return eqx.tree_at(lambda mm: getattr(get_part(mm), sub), m, jnp.asarray(v) * scale)

    def get_model(m):
        need(m)
        return float(getattr(get_part(m), sub)) / scale

    return set_model, get_model


def extension_addresses() -> dict[str, Address]:
    """Fit addresses ``occupant.head_mass`` ... ``occupant.neck_angle`` (deg) and
    ``seat.back_pivot_stiffness`` ... (preload in deg); the model needs the part."""
    deg = 1.0 / DEG_PER_RAD
    out = {}
    for sub, flat in HEAD_FLAT.items():
        name = f"occupant.{flat}"
        sm, gm = _part_leaf("head", sub, name, deg if sub == "neck_angle" else 1.0)
        out[name] = Address(name, HEAD_PARAMETERS[flat][1], sm, gm, config_setter("occupant", "head", sub))
    for sub, flat in BACK_PIVOT_FLAT.items():
        name = f"seat.{flat}"
        sm, gm = _part_leaf("back", sub, name, deg if sub == "preload" else 1.0)
        out[name] = Address(
            name, BACK_PIVOT_PARAMETERS[flat][1], sm, gm, config_setter("seat", "back_pivot", sub)
        )
    return out
