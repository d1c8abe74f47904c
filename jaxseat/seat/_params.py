"""Flat, config-style parameters of the head and the pivoting seat back (for the setup layer).

Names, units and defaults (angles in degrees, like the config's other angles):

head_mass kg, head_inertia kg m², head_length m, head_com_fraction 1, neck_stiffness N m/rad,
neck_damping N m s/rad, neck_angle deg; back_pivot_stiffness N m/rad, back_pivot_damping
N m s/rad, back_pivot_preload deg, back_pivot_mass kg, back_pivot_inertia kg m²,
back_pivot_com_distance m.
"""

from __future__ import annotations

from collections.abc import Mapping

from ._bodies import Head
from ._mannequin import (
    DEG,
    HEAD_COM_FRACTION,
    HEAD_INERTIA,
    HEAD_LENGTH,
    HEAD_MASS,
    NECK_DAMPING,
    NECK_STIFFNESS,
)
from ._support import BackPivot

HEAD_PARAMETERS: dict[str, tuple[float, str]] = {
    "head_mass": (HEAD_MASS, "kg"),
    "head_inertia": (HEAD_INERTIA, "kg m^2"),
    "head_length": (HEAD_LENGTH, "m"),
    "head_com_fraction": (HEAD_COM_FRACTION, "1"),
    "neck_stiffness": (NECK_STIFFNESS, "N m/rad"),
    "neck_damping": (NECK_DAMPING, "N m s/rad"),
    "neck_angle": (0.0, "deg"),
}
BACK_PIVOT_PARAMETERS: dict[str, tuple[float, str]] = {
    "back_pivot_stiffness": (2000.0, "N m/rad"),
    "back_pivot_damping": (20.0, "N m s/rad"),
    "back_pivot_preload": (0.0, "deg"),
    "back_pivot_mass": (8.0, "kg"),
    "back_pivot_inertia": (0.24, "kg m^2"),
    "back_pivot_com_distance": (0.30, "m"),
}


def _get(p: Mapping[str, float], table: dict[str, tuple[float, str]], name: str):
    return p[name] if name in p else table[name][0]


def head_from_params(p: Mapping[str, float]) -> Head:
    """A ``Head`` from flat values (``HEAD_PARAMETERS`` names; missing ones take the
    defaults; ``neck_angle`` in degrees)."""
    g = lambda n: _get(p, HEAD_PARAMETERS, n)  # noqa: E731
    return Head(
        mass=g("head_mass"),
        inertia=g("head_inertia"),
        length=g("head_length"),
        com_fraction=g("head_com_fraction"),
        neck_stiffness=g("neck_stiffness"),
        neck_damping=g("neck_damping"),
        neck_angle=g("neck_angle") * DEG,
    )


def back_pivot_from_params(p: Mapping[str, float]) -> BackPivot:
    """A ``BackPivot`` from flat values (``BACK_PIVOT_PARAMETERS`` names; missing ones take
    the defaults; ``back_pivot_preload`` in degrees)."""
    g = lambda n: _get(p, BACK_PIVOT_PARAMETERS, n)  # noqa: E731
    return BackPivot(
        stiffness=g("back_pivot_stiffness"),
        damping=g("back_pivot_damping"),
        preload=g("back_pivot_preload") * DEG,
        mass=g("back_pivot_mass"),
        inertia=g("back_pivot_inertia"),
        com_distance=g("back_pivot_com_distance"),
    )
