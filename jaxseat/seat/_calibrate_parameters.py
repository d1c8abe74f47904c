"""What a seat calibration fits and aims at: peak targets and bounded geometry parameters.

A ``PeakTarget`` names one resonance of the H-point frequency response that the calibration
should place (output, frequency, and the modes whose band holds it). ``PARAMETERS`` lists the
calibratable leaves of the seat-occupant model (config addresses of
``jaxseat.identification._address``), each with default bounds and the anthropometric or seat
design reason for them; ``apply_parameters`` sets them on a model (traceable) and
``apply_to_config`` on a config.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping, Sequence

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..identification import Address, Bounded, apply
from ._model import SeatOccupant
from ._setup import SeatSetup

OUTPUT_INDEX = {"hip_x": 0, "hip_z": 1}  # coordinates ξ, ζ of q: the H-point relative to the seat


@dataclasses.dataclass(frozen=True)
class PeakTarget:
    """One target resonance of the H-point FRF.

    Attributes:
        output: "hip_z" (vertical ζ) or "hip_x" (fore-aft ξ).
        freq_hz: target peak frequency (Hz).
        modes: 0-based indices (ascending frequency) of the modes whose band is searched.
        mode: the nominal mode of the peak (modal prior; fallback when no peak is found).
        label: short description.
    """

    output: str
    freq_hz: float
    modes: tuple[int, ...]
    mode: int
    label: str


@dataclasses.dataclass(frozen=True)
class GeometryParameter:
    """A calibratable leaf: its config address and default bounds (set on a SeatOccupant and in
    the config through ``jaxseat.identification._address``).

    Attributes:
        name: config address (``seat.foam_thickness_bottom``, ...).
        lower, upper: default bounds (m or 1).
        reason: why those bounds.
        unit: "m" or "1".
    """

    name: str
    lower: float
    upper: float
    reason: str
    unit: str = "m"


PARAMETERS: dict[str, GeometryParameter] = {
    p.name: p
    for p in (
        GeometryParameter(
            "seat.foam_thickness_bottom",
            0.02,
            0.12,
            "free thickness of car/truck seat-cushion foam pads: about 20 mm (thin shells, bus and "
            "race seats) to 120 mm (deep comfort cushions)",
        ),
        GeometryParameter(
            "seat.foam_thickness_back",
            0.02,
            0.10,
            "back-rest pads are thinner than cushions: about 20-100 mm",
        ),
        GeometryParameter(
            "seat.profile_depth_bottom",
            0.06,
            0.13,
            "femur axis (hip joint-knee line) to the skin under the thigh: half a seated thigh "
            "thickness (about 0.12-0.18 m) to the hip-joint height above the buttock skin (about "
            "0.09-0.13 m under the ischial tuberosities)",
        ),
        GeometryParameter(
            "seat.profile_depth_back",
            0.06,
            0.14,
            "torso axis (hip joint-neck line) to the skin of the back: the hip joint lies about "
            "0.08-0.14 m in front of the buttock/sacral skin, less at the shoulder blades",
        ),
        GeometryParameter(
            "occupant.com_fraction_torso",
            0.40,
            0.55,
            "centre of mass of the pelvis-trunk(-arms-head) segment from the hip, per hip-neck "
            "length: trunk alone about 0.45-0.50 (Dempster), head and arms move it up",
            "1",
        ),
        GeometryParameter(
            "occupant.com_fraction_femur",
            0.36,
            0.47,
            "thigh centre of mass from the hip joint: 0.36 (de Leva, female) to 0.433 (Dempster) and "
            "about 0.46 in other cadaver series",
            "1",
        ),
        GeometryParameter(
            "occupant.com_fraction_shin",
            0.40,
            0.61,
            "shank centre of mass from the knee 0.43-0.45 (Dempster, de Leva); with the foot "
            "lumped in, up to 0.61 (Winter's leg-and-foot)",
            "1",
        ),
        GeometryParameter(
            "seat.stations_bottom_first",
            -0.10,
            0.0,
            "rearmost bottom element: under the ischial tuberosities, up to 0.1 m behind the hip joint",
        ),
        GeometryParameter(
            "seat.stations_bottom_last",
            0.30,
            0.45,
            "foremost bottom element: the cushion front edge, 0.30-0.45 m along a 0.53 m femur",
        ),
        GeometryParameter(
            "seat.stations_back_first",
            0.0,
            0.10,
            "lowest back element: the pelvis/sacrum, 0-0.10 m up the torso from the hip",
        ),
        GeometryParameter(
            "seat.stations_back_last",
            0.40,
            0.55,
            "highest back element: the top of the back-rest contact below the shoulders "
            "(0.40-0.55 m of a 0.62 m hip-neck line)",
        ),
    )
}

DEFAULT_NAMES = (
    "seat.foam_thickness_bottom",
    "seat.foam_thickness_back",
    "seat.profile_depth_bottom",
    "seat.profile_depth_back",
    "occupant.com_fraction_torso",
    "occupant.com_fraction_femur",
    "occupant.com_fraction_shin",
)


_ADDRESSES = SeatSetup().addresses(0, 0)  # built once: every lookup used to rebuild it


def _address(name: str) -> Address:
    """The ``jaxseat.identification._address.Address`` of a calibration parameter."""
    if name not in PARAMETERS:
        raise ValueError(f"unknown calibration parameter {name!r}; choose from {sorted(PARAMETERS)}")
    return _ADDRESSES[name]


def parameter_values(model: SeatOccupant, names: Sequence[str]) -> Float[Array, " P"]:
    """Current values (physical units) of the named parameters of a model (host, not traced)."""
    return jnp.asarray([_address(n).get_model(model) for n in names], dtype=float)


def apply_parameters(
    model: SeatOccupant, names: Sequence[str], theta: Float[ArrayLike, " P"]
) -> SeatOccupant:
    """The model with the named leaves replaced by θ (physical units); traceable (``eqx.tree_at``)."""
    return apply(model, tuple(_address(n) for n in names), jnp.asarray(theta, dtype=float))


def apply_to_config(raw: dict, names: Sequence[str], theta) -> dict:
    """A copy of a grouped (resolved) seat-occupant config with the named values replaced."""
    out = copy.deepcopy(raw)
    for n, v in zip(names, np.asarray(theta, dtype=float), strict=True):
        _address(n).set_config(out, float(v))
    return out


def bounded_parameters(
    names: Sequence[str], init: Sequence[float], bounds: Mapping[str, tuple[float, float]] | None = None
) -> tuple[Bounded, ...]:
    """``Bounded`` (sigmoid transform) per name, bounds from ``bounds`` or ``PARAMETERS``.

    A start value on or outside its bounds is moved 2 % of the range inside (the transform needs
    an interior point); the default geometry lies inside every default range.
    """
    out = []
    for n, x in zip(names, init, strict=True):
        lo, hi = (bounds or {}).get(n, (PARAMETERS[n].lower, PARAMETERS[n].upper))
        pad = 0.02 * (hi - lo)
        x = float(min(max(x, lo + pad), hi - pad))
        out.append(Bounded(n, x, float(lo), float(hi), "sigmoid"))
    return tuple(out)
