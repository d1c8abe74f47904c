"""``model = "seated_human"``: a person on a rigid flat seat without a backrest, feet on a footrest
moving with the seat, vertical input (the conditions of ISO 5982), and its biodynamic responses."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from ..comfort import ROAD_CLASSES
from ..io import ConfigError, Key, RunSpec, coords_for, nonneg, parse_freqs, positive, unflatten, variable
from ..models.human import (
    BODIES,
    JOINTS,
    PRESET,
    REFERENCE_BODY_MASS,
    SOFTENING_PRESET,
    SeatedHuman,
    scaled_human,
)
from ._address import Address
from ._base import Setup, point_values
from ._registry import register_setup

MASS_KEYS = ("pelvis_mass", "viscera_mass", "upper_body_mass", "head_mass")
STIFFNESS_KEYS = tuple(f"{j}_stiffness" for j in JOINTS)
DAMPING_KEYS = tuple(f"{j}_damping" for j in JOINTS)
_BODY_DOC = {
    "pelvis": "pelvis and lower trunk",
    "viscera": "abdominal viscera",
    "upper_body": "spine, chest, arms",
}
_BODY_DOC["head"] = "head (and neck)"
_JOINT_DOC = {
    "tissue": "buttock and thigh tissue under the pelvis",
    "viscera": "viscera on the pelvis",
    "spine": "spine between the pelvis and the upper body",
    "neck": "neck under the head",
}

HUMAN_KEYS = {
    "body_mass": Key(
        "grid_float",
        REFERENCE_BODY_MASS,
        "kg",
        positive,
        "> 0",
        "the person's mass: every mass, stiffness and damping below (given for 75 kg) scales with "
        "it, which keeps the normalized responses",
    ),
    "head": Key(
        "bool", True, "1", doc="the head as its own body on the neck (false: part of the upper body)"
    ),
    "seat_mass": Key(
        "grid_float", PRESET["seat_mass"], "kg", nonneg, ">= 0", "thigh mass moving with the seat"
    ),
    **{
        f"{b}_mass": Key("grid_float", PRESET[f"{b}_mass"], "kg", positive, "> 0", _BODY_DOC[b] + " mass")
        for b in BODIES
    },
    **{
        f"{j}_stiffness": Key("grid_float", PRESET[f"{j}_stiffness"], "N/m", positive, "> 0", _JOINT_DOC[j])
        for j in JOINTS
    },
    **{
        f"{j}_damping": Key("grid_float", PRESET[f"{j}_damping"], "N s/m", nonneg, ">= 0", _JOINT_DOC[j])
        for j in JOINTS
    },
    # the level dependence (docs: model/human, "Level dependence")
    "softening": Key(
        "bool",
        False,
        "1",
        doc="the tissue and viscera soften with the vibration level (their stiffness and damping "
        "fall with their r.m.s. deflection; false: the linear model)",
    ),
    "softening_gain": Key(
        "grid_float",
        SOFTENING_PRESET["softening_gain"],
        "1",
        positive,
        "> 0",
        "softening: the tissue's and viscera's small-amplitude stiffness and damping over the values above",
    ),
    "softening_length": Key(
        "grid_float",
        SOFTENING_PRESET["softening_length"],
        "m",
        positive,
        "> 0",
        "softening: the r.m.s. joint deflection where softening sets in",
    ),
    "softening_exponent": Key(
        "grid_float",
        SOFTENING_PRESET["softening_exponent"],
        "1",
        lambda x: 0 <= x < 1,
        "in [0, 1)",
        "softening: stiffness and damping fall as (r.m.s. deflection)^-exponent above the length",
    ),
    "softening_time": Key(
        "grid_float",
        SOFTENING_PRESET["softening_time"],
        "s",
        positive,
        "> 0",
        "softening: averaging time of the joints' mean-square deflection",
    ),
}
STATIC_KEYS = ("head", "softening")
FIELDS = tuple(k for k in HUMAN_KEYS if k not in STATIC_KEYS)
BIODYNAMICS_KEYS = {
    "freq_hz": Key(
        "freqs", None, "Hz", doc="frequencies (default 0.5-20 Hz in 0.1 Hz steps, ISO 5982's range)"
    ),
}


# The person seated on a seat model (analysis.kind = "seated_person" of model = "seat_occupant").
SEATED_PERSON_KEYS = {
    "freq_hz": Key(
        "freqs",
        None,
        "Hz",
        doc="uniform frequencies > 0 (default 0.05-60 Hz in 0.05 Hz steps; SEAT integrates over them)",
    ),
    "body_mass": Key(
        "float",
        None,
        "kg",
        positive,
        "> 0",
        "the person's mass (default: the mass that puts the seat's own occupant's supported mass on "
        "the seat, so the foam keeps its preload); the values below are given for 75 kg and scale with it",
    ),
    "head": HUMAN_KEYS["head"],
    **{k: dataclasses.replace(HUMAN_KEYS[k], kind="float") for k in PRESET},
    "road_class": Key(
        "str",
        "C",
        "",
        lambda c: c in ROAD_CLASSES,
        f"one of {', '.join(ROAD_CLASSES)}",
        "ISO 8608 road class of the road SEAT, through the quarter car",
    ),
    "speed_kmh": Key("float", 80.0, "km/h", positive, "> 0", "vehicle speed on that road"),
}


def humans(values: dict[str, np.ndarray], head: bool, softening: bool = False) -> SeatedHuman:
    """A batch of ``SeatedHuman`` (leading axis = point) from per-point config values."""
    v = {k: jnp.asarray(np.asarray(values[k], dtype=float)) for k in FIELDS}
    return jax.vmap(lambda row: scaled_human(row, head, softening))(v)


def _static(spec: RunSpec) -> tuple[bool, bool]:
    return bool(spec.params.get("head", True)), bool(spec.params.get("softening", False))


_responses = jax.jit(jax.vmap(lambda h, f: h.responses(f), in_axes=(0, None)))


class HumanSetup(Setup):
    """The seated person of ``jaxseat.models.human`` under ISO 5982 conditions: its apparent
    mass, driving-point impedance and seat-to-head transmissibility (``biodynamics``), or any
    engine analysis of the linear model."""

    model: ClassVar[str] = "seated_human"
    analyses: ClassVar[tuple[str, ...]] = ("biodynamics", "frequency_response")
    sections: ClassVar[dict[str, dict]] = {"human": HUMAN_KEYS}
    model_class: ClassVar[type] = SeatedHuman
    analysis_sections: ClassVar[dict[str, dict]] = {"biodynamics": BIODYNAMICS_KEYS}
    output_description: ClassVar[tuple[str, str]] = (
        "the seat force (N) and each body's displacement relative to the seat (m)",
        "each output",
    )
    biodynamic_outputs: ClassVar[dict[str, str]] = {"sth": "head_z"}

    def build(self, spec: RunSpec, values: dict[str, np.ndarray]) -> SeatedHuman:
        return humans(values, *_static(spec))

    def analyse(self, spec: RunSpec) -> xr.Dataset:
        grid, values = point_values(spec, FIELDS)
        models = humans(values, *_static(spec))  # softening: at vanishing amplitude
        raw = spec.sections["biodynamics"].get("freq_hz")
        f = np.asarray(parse_freqs(raw) if raw is not None else np.round(np.arange(0.5, 20.0001, 0.1), 10))
        if f.size == 0 or np.any(f <= 0):
            raise ConfigError("config key 'biodynamics.freq_hz' must list frequencies > 0 Hz")
        r = {k: np.asarray(x) for k, x in _responses(models, jnp.asarray(f)).items()}
        g = (*grid, "freq_hz")
        data = {}
        for name, unit, doc in (
            ("apparent_mass", "kg", "seat force / seat acceleration"),
            ("normalized_apparent_mass", "1", "apparent mass / its static value (the mass on the seat)"),
            ("impedance", "N s/m", "driving-point impedance: seat force / seat velocity"),
            ("sth", "1", "seat-to-head transmissibility: head / seat vertical acceleration"),
        ):
            data[name] = variable(g, unflatten(np.abs(r[name]), grid), unit, f"|{doc}|")
            data[f"{name}_phase"] = variable(
                g, unflatten(np.rad2deg(np.angle(r[name])), grid), "deg", f"phase of {doc} (re the input)"
            )
        data["static_mass"] = variable(
            tuple(grid), unflatten(np.asarray(jax.vmap(lambda h: h.total_mass)(models)), grid), "kg",
            "mass carried by the seat",
        )  # fmt: skip
        coords = coords_for(grid, spec.units)
        coords["freq_hz"] = xr.Variable("freq_hz", f, {"units": "Hz"})
        return xr.Dataset(
            data,
            coords=coords,
            attrs={"conditions": "ISO 5982: rigid flat seat, no backrest, feet moving with the seat"},
        )

    def addresses(self, n_k: int, n_prony: int) -> dict[str, Address]:
        out = {}
        for i, key in enumerate((*MASS_KEYS, *STIFFNESS_KEYS, *DAMPING_KEYS)):
            leaf, j = ("masses", "stiffness", "damping")[i // 4], i % 4
            unit = HUMAN_KEYS[key].unit
            out[f"human.{key}"] = Address(f"human.{key}", unit, *_entry(leaf, j), _config_entry(key))
        out["human.seat_mass"] = Address(
            "human.seat_mass",
            "kg",
            lambda m, v: _replace(m, "seat_mass", jnp.asarray(v)),
            lambda m: float(m.seat_mass),
            _config_entry("seat_mass"),
        )
        for key in SOFTENING_PRESET:
            out[f"human.{key}"] = Address(
                f"human.{key}", HUMAN_KEYS[key].unit, *_softening_entry(key), _config_entry(key, scaled=False)
            )
        return out


def _replace(m, name, value):
    return eqx.tree_at(lambda x: getattr(x, name), m, value)


def _entry(leaf: str, j: int):
    def set_model(m, v):
        arr = getattr(m, leaf)
        if j >= arr.shape[-1]:
            raise ConfigError(
                f"human.{leaf}: the model has no head; set human.head = true to fit the neck or head"
            )
        return _replace(m, leaf, arr.at[j].set(jnp.asarray(v)))

    def get_model(m):
        return float(getattr(m, leaf)[j])

    return set_model, get_model


def _softening_entry(key: str):
    def set_model(m, v):
        if not m.soft_joints:
            raise ConfigError(f"human.{key}: the model does not soften; set human.softening = true to fit it")
        return _replace(m, key, jnp.asarray(v))

    return set_model, lambda m: float(getattr(m, key))


def _config_entry(key: str, scaled: bool = True):
    """Write a fitted model value back as the config value for the configured body mass."""

    def set_config(cfg, v):
        scale = float(cfg["human"].get("body_mass", REFERENCE_BODY_MASS)) / REFERENCE_BODY_MASS
        cfg["human"][key] = float(v) / scale if scaled else float(v)

    return set_config


register_setup(HumanSetup)
