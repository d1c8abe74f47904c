"""``model = "seated_human"``: a person on a rigid flat seat without a backrest, feet on a footrest
moving with the seat, vertical input (the conditions of ISO 5982), and its biodynamic responses."""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from ..io._config import RunSpec, parse_freqs
from ..io._results import coords_for, unflatten, variable
from ..io._schema import ConfigError, Key, nonneg, positive
from ..models.human import BODIES, JOINTS, SeatedHuman
from ._address import Address
from ._base import Setup, point_values

REFERENCE_BODY_MASS = 75.0  # kg: the person the defaults describe
# The preset for a 75 kg person, 55.5 kg on the seat: the masses fixed (pelvis, head from Winter's
# segment fractions; viscera and upper body so that the seat carries 74 % of the body mass), the
# springs and dampers fitted by `jaxseat fit configs/examples/seated_human_fit.toml` to the
# ISO 5982:2001 STH mean and the Fairley & Griffin normalized apparent mass together
# (docs: model/human).
PRESET = {
    "seat_mass": 0.0,
    "pelvis_mass": 10.7,
    "viscera_mass": 26.7,
    "upper_body_mass": 12.0,
    "head_mass": 6.1,
    "tissue_stiffness": 100129.0,
    "viscera_stiffness": 37628.0,
    "spine_stiffness": 207056.0,
    "neck_stiffness": 229085.0,
    "tissue_damping": 2161.25,
    "viscera_damping": 1193.89,
    "spine_damping": 2289.09,
    "neck_damping": 1960.48,
}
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
}
FIELDS = tuple(k for k in HUMAN_KEYS if k != "head")
BIODYNAMICS_KEYS = {
    "freq_hz": Key(
        "freqs", None, "Hz", doc="frequencies (default 0.5-20 Hz in 0.1 Hz steps, ISO 5982's range)"
    ),
}


def humans(values: dict[str, np.ndarray], head: bool) -> SeatedHuman:
    """A batch of :class:`SeatedHuman` (leading axis = point) from per-point config values."""
    n = 4 if head else 3
    v = {k: jnp.asarray(np.asarray(values[k], dtype=float)) for k in FIELDS}
    scale = v["body_mass"] / REFERENCE_BODY_MASS
    stack = lambda keys: jnp.stack([v[k] for k in keys[:n]], -1) * scale[:, None]  # noqa: E731
    masses, stiff, damp = stack(MASS_KEYS), stack(STIFFNESS_KEYS), stack(DAMPING_KEYS)
    if not head:  # the head rides on the upper body
        masses = masses.at[:, 2].add(v["head_mass"] * scale)
    return jax.vmap(SeatedHuman)(v["seat_mass"] * scale, masses, stiff, damp)


_responses = jax.jit(jax.vmap(lambda h, f: h.responses(f), in_axes=(0, None)))


class HumanSetup(Setup):
    """The seated person of :mod:`jaxseat.models.human` under ISO 5982 conditions: its apparent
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
        return humans(values, spec.params.get("head", True))

    def analyse(self, spec: RunSpec) -> xr.Dataset:
        grid, values = point_values(spec, FIELDS)
        models = humans(values, spec.params.get("head", True))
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


def _config_entry(key: str):
    """Write a fitted model value back as the config value for the configured body mass."""

    def set_config(cfg, v):
        scale = float(cfg["human"].get("body_mass", REFERENCE_BODY_MASS)) / REFERENCE_BODY_MASS
        cfg["human"][key] = float(v) / scale

    return set_config
