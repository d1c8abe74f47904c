"""The occupant's rigid segments: the three-segment mannequin body (Table 2 of the paper) and the
optional head on a torsional neck joint (defaults and their sources: ``_mannequin``)."""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ._anthropometry import body_segments, preset_body
from ._mannequin import (
    COM_FRACTION,
    HEAD_COM_FRACTION,
    HEAD_INERTIA,
    HEAD_LENGTH,
    HEAD_MASS,
    NECK_DAMPING,
    NECK_STIFFNESS,
    TABLE2_INERTIA,
    TABLE2_LENGTH,
    TABLE2_MASS,
)

SEGMENTS = ("torso", "femur", "shin")


def _f(x) -> Array:
    return jnp.asarray(x, dtype=float)


def concrete(x) -> np.ndarray | None:
    """Host value of x, or None while x is traced (checks then wait for concrete values)."""
    leaves = jax.tree.leaves(x)
    if any(isinstance(v, jax.core.Tracer) for v in leaves):
        return None
    return np.asarray(x, dtype=float)


def check_value(name: str, value, unit: str, *, gt=None, ge=None, le=None, lt=None, fix: str = "") -> None:
    """Raise ValueError naming ``name`` unless every element of ``value`` is in the range."""
    v = concrete(value)
    if v is None:
        return
    bounds = [(gt, "> {}", lambda a, b: a > b), (ge, ">= {}", lambda a, b: a >= b)]
    bounds += [(le, "<= {}", lambda a, b: a <= b), (lt, "< {}", lambda a, b: a < b)]
    for bound, text, ok in bounds:
        if bound is not None and not np.all(ok(v, bound) & np.isfinite(v)):
            shown = np.round(v, 6).tolist()
            hint = f"; {fix}" if fix else ""
            raise ValueError(f"{name} = {shown} {unit} must be {text.format(bound)} {unit}{hint}".rstrip())


class Head(eqx.Module):
    """Head on top of the torso, pivoting at the neck point A with a torsional spring and damper.

    Its angle θ_head (rad, from +x like the segment angles) is appended to the coordinates. The
    neck moment is −k (θ_head − θ₁ − neck_angle) − c (θ̇_head − θ̇₁).

    Attributes:
        mass: head (and neck) mass (kg), default 5.28.
        inertia: moment of inertia about the head's centre of mass (kg m²), default 0.0183.
        length: neck joint A to the top of the head (m), default 0.238.
        com_fraction: centre of mass from A as a fraction of ``length``, default 0.5.
        neck_stiffness: torsional neck stiffness k (N m/rad), default 40.
        neck_damping: torsional neck damping c (N m s/rad), default 1.
        neck_angle: head-to-torso angle at which the neck spring is unloaded (rad); 0 puts the
            head in line with the torso, as on the mannequin; positive tilts it backwards.
    """

    mass: Float[Array, ""]
    inertia: Float[Array, ""]
    length: Float[Array, ""]
    com_fraction: Float[Array, ""]
    neck_stiffness: Float[Array, ""]
    neck_damping: Float[Array, ""]
    neck_angle: Float[Array, ""]

    def __init__(
        self,
        mass: ArrayLike = HEAD_MASS,
        inertia: ArrayLike = HEAD_INERTIA,
        length: ArrayLike = HEAD_LENGTH,
        com_fraction: ArrayLike = HEAD_COM_FRACTION,
        neck_stiffness: ArrayLike = NECK_STIFFNESS,
        neck_damping: ArrayLike = NECK_DAMPING,
        neck_angle: ArrayLike = 0.0,
    ):
        check_value("occupant.head.mass", mass, "kg", ge=0.0)
        check_value("occupant.head.inertia", inertia, "kg m^2", ge=0.0)
        check_value("occupant.head.length", length, "m", gt=0.0)
        check_value("occupant.head.com_fraction", com_fraction, "", ge=0.0, le=1.0)
        check_value(
            "occupant.head.neck_stiffness",
            neck_stiffness,
            "N m/rad",
            gt=0.0,
            fix="a head needs a neck spring to stay up (leave occupant.head out for no head)",
        )
        check_value("occupant.head.neck_damping", neck_damping, "N m s/rad", ge=0.0)
        check_value("occupant.head.neck_angle", neck_angle, "rad", gt=-math.pi / 2, lt=math.pi / 2)
        self.mass = _f(mass)
        self.inertia = _f(inertia)
        self.length = _f(length)
        self.com_fraction = _f(com_fraction)
        self.neck_stiffness = _f(neck_stiffness)
        self.neck_damping = _f(neck_damping)
        self.neck_angle = _f(neck_angle)
        pivot_inertia = concrete(self.inertia + self.mass * (self.com_fraction * self.length) ** 2)
        if pivot_inertia is not None and not np.all(pivot_inertia > 0):
            raise ValueError(
                "occupant.head: the head has no inertia about the neck (mass, inertia or com_fraction "
                "is zero); give it a mass with com_fraction > 0 or an inertia > 0"
            )


class Occupant(eqx.Module):
    """Rigid three-segment occupant (Table 2). Index 0 torso (incl. neck, pelvis, arms), 1 femur, 2 shin.

    Attributes:
        mass: segment masses (kg).
        inertia: moments of inertia about each centre of mass (kg m²).
        length: segment lengths L₁, L₂, L₃ (m): hip→neck, hip→knee, knee→foot.
        com_fraction: centre-of-mass distance from the proximal joint as a fraction of the length
            (assumed, not published: 0.45, 0.433, 0.433).
        head: optional ``Head`` on the neck point (None: the paper's headless mannequin);
            ``head=True`` gives the default head.
    """

    mass: Float[Array, " 3"]
    inertia: Float[Array, " 3"]
    length: Float[Array, " 3"]
    com_fraction: Float[Array, " 3"]
    head: Head | None

    def __init__(
        self,
        mass: ArrayLike = TABLE2_MASS,
        inertia: ArrayLike = TABLE2_INERTIA,
        length: ArrayLike = TABLE2_LENGTH,
        com_fraction: ArrayLike = COM_FRACTION,
        head: Head | bool | None = None,
    ):
        self.mass = _f(mass)
        self.inertia = _f(inertia)
        self.length = _f(length)
        self.com_fraction = _f(com_fraction)
        if head is True:
            head = Head()
        elif head is False:
            head = None
        if head is not None and not isinstance(head, Head):
            raise ValueError(f"occupant.head must be a Head, True or None, not {type(head).__name__}")
        self.head = head

    @classmethod
    def from_body(
        cls, mass: float, stature: float, head: Head | bool | None = None, proportions: str = "winter"
    ) -> Occupant:
        """An occupant of total body mass ``mass`` (kg) and stature ``stature`` (m).

        Segment masses, lengths, centres of mass and inertias follow the anthropometric ratios of
        ``jaxseat.seat.body_segments`` (which also returns every derived value).
        ``head=True`` adds the head of those ratios; a ``Head`` is used as given.
        """
        return cls.from_segments(body_segments(mass, stature, proportions), head)

    @classmethod
    def from_preset(cls, name: str, head: Head | bool | None = None) -> Occupant:
        """An occupant of a preset size: ``female_5th``, ``male_50th`` or ``male_95th``."""
        mass, stature = preset_body(name)
        return cls.from_body(mass, stature, head)

    @classmethod
    def from_segments(cls, seg: dict[str, float], head: Head | bool | None = None) -> Occupant:
        """The occupant of flat segment values (``mass_torso`` …, as ``body_segments`` gives);
        ``head=True`` adds a head of their ``head_*`` values."""
        if head is True:
            head = Head(
                mass=seg["head_mass"],
                inertia=seg["head_inertia"],
                length=seg["head_length"],
                com_fraction=seg["head_com_fraction"],
            )
        return cls(
            mass=[seg[f"mass_{s}"] for s in SEGMENTS],
            inertia=[seg[f"inertia_{s}"] for s in SEGMENTS],
            length=[seg[f"length_{s}"] for s in SEGMENTS],
            com_fraction=[seg[f"com_fraction_{s}"] for s in SEGMENTS],
            head=head or None,
        )
