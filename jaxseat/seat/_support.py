"""The seat: rigid pan and back lines with foam cushions, the floor pan, and the optional pivoting
seat back (a pin at the seat corner O with a torsional spring and damper).

Defaults of the pivot (assumed, see the docs, model/seat_extensions): the back is a uniform panel of
8 kg and 0.6 m (centre of mass 0.30 m up the back, 0.24 kg m² about it); the spring is 2000 N m/rad,
of the order of a car seat's recliner, and the damper 20 N m s/rad.
"""

from __future__ import annotations

import equinox as eqx
from jaxtyping import Array, ArrayLike, Float

from ._bodies import _f, check_value, concrete
from ._mannequin import DEG

FLOOR_SHAPE_DIVISOR = 1285.57  # paper eq. 12f: the floor hyperbola's corner rounding a = l_o / 1285.57 (m²)


class BackPivot(eqx.Module):
    """Seat back rotating about a pin at the seat corner O (the pan/back corner).

    The back angle θ_back (rad, from +x like ``Seat.seat_back_angle``) is a coordinate; the back
    foam elements ride on the rotating back line. The pin moment is
    −k (θ_back − θ_s − preload) − c θ̇_back, θ_s the seat's ``seat_back_angle``.

    Attributes:
        stiffness: torsional stiffness k (N m/rad), > 0; default 2000.
        damping: torsional damping c (N m s/rad), >= 0; default 20.
        preload: the back angle above θ_s at which the spring is unloaded (rad); default 0
            (the occupant's weight then pushes the back a little behind θ_s).
        mass: mass of the back (kg), default 8; its weight acts at ``com_distance``.
        inertia: moment of inertia about the back's centre of mass (kg m²), default 0.24.
        com_distance: pin to the back's centre of mass along the back (m), default 0.30.
    """

    stiffness: Float[Array, ""]
    damping: Float[Array, ""]
    preload: Float[Array, ""]
    mass: Float[Array, ""]
    inertia: Float[Array, ""]
    com_distance: Float[Array, ""]

    def __init__(
        self,
        stiffness: ArrayLike = 2000.0,
        damping: ArrayLike = 20.0,
        preload: ArrayLike = 0.0,
        mass: ArrayLike = 8.0,
        inertia: ArrayLike = 0.24,
        com_distance: ArrayLike = 0.30,
    ):
        check_value(
            "seat.back_pivot.stiffness",
            stiffness,
            "N m/rad",
            gt=0.0,
            fix="for a rigid back leave seat.back_pivot out",
        )
        check_value("seat.back_pivot.damping", damping, "N m s/rad", ge=0.0)
        check_value("seat.back_pivot.preload", preload, "rad", gt=-30 * DEG, lt=30 * DEG)
        check_value("seat.back_pivot.mass", mass, "kg", ge=0.0)
        check_value("seat.back_pivot.inertia", inertia, "kg m^2", ge=0.0)
        check_value("seat.back_pivot.com_distance", com_distance, "m", ge=0.0)
        self.stiffness = _f(stiffness)
        self.damping = _f(damping)
        self.preload = _f(preload)
        self.mass = _f(mass)
        self.inertia = _f(inertia)
        self.com_distance = _f(com_distance)
        about_pin = concrete(self.inertia + self.mass * self.com_distance**2)
        if about_pin is not None and not about_pin > 0:
            raise ValueError(
                "seat.back_pivot: the back has no inertia about its pin; give it a mass with "
                "com_distance > 0 or an inertia > 0"
            )


class Seat(eqx.Module):
    """Seat with foam cushions, and the floor pan (Table 2 plus assumed geometry, see the docs).

    Attributes:
        seat_pan_angle: α, seat pan above horizontal (rad), Table 2: 4°.
        seat_back_angle: θ_s, seat back from +x (rad), Table 2: 110°.
        floor_angle: β, toe-board angle of the floor pan (rad), Table 2: 40°.
        floor_corner_x: l_o, seat corner to the floor/toe-board corner, horizontally (m): 0.899.
        floor_depth: l_q, floor below the seat corner (m): 0.163.
        floor_shape: a = l_o/``FLOOR_SHAPE_DIVISOR`` (m²), the hyperbola's corner rounding (paper eq. 12f).
        area_bottom, area_back: contact areas (m²), split equally over the elements.
        foam_thickness_bottom, foam_thickness_back: free foam thickness t (m); assumed 0.05.
        profile_bottom, profile_back: coefficients (ascending powers of s, m) of the body profile
            depth h(s) from the segment axis to the skin; assumed constant 0.09 / 0.10 m.
        stations_bottom, stations_back: first and last element station s along the femur / torso
            from the hip (m); assumed [−0.05, 0.40] and [0.05, 0.50].
        damping: linear damper per element (N s/m), Table 2: 40; acts only in contact.
        mu_bottom, mu_back, mu_floor: friction coefficients (Table 2: 0.25 each).
        slip_velocity: regularization velocity v₀ of the Coulomb law μ|F|·tanh(v/v₀) (m/s).
        back_pivot: optional ``BackPivot`` (None: the paper's rigid back); ``True`` gives the
            default pivot. The back angle θ_back is then appended to the coordinates.
    """

    seat_pan_angle: Float[Array, ""]
    seat_back_angle: Float[Array, ""]
    floor_angle: Float[Array, ""]
    floor_corner_x: Float[Array, ""]
    floor_depth: Float[Array, ""]
    floor_shape: Float[Array, ""]
    area_bottom: Float[Array, ""]
    area_back: Float[Array, ""]
    foam_thickness_bottom: Float[Array, ""]
    foam_thickness_back: Float[Array, ""]
    profile_bottom: Float[Array, " P"]
    profile_back: Float[Array, " P"]
    stations_bottom: Float[Array, " 2"]
    stations_back: Float[Array, " 2"]
    damping: Float[Array, ""]
    mu_bottom: Float[Array, ""]
    mu_back: Float[Array, ""]
    mu_floor: Float[Array, ""]
    slip_velocity: Float[Array, ""]
    back_pivot: BackPivot | None
    n_bottom: int = eqx.field(static=True, default=7)
    n_back: int = eqx.field(static=True, default=7)

    def __init__(
        self,
        seat_pan_angle: ArrayLike = 4.0 * DEG,
        seat_back_angle: ArrayLike = 110.0 * DEG,
        floor_angle: ArrayLike = 40.0 * DEG,
        floor_corner_x: ArrayLike = 0.899,
        floor_depth: ArrayLike = 0.163,
        floor_shape: ArrayLike | None = None,
        area_bottom: ArrayLike = 0.116129,
        area_back: ArrayLike = 0.069677,
        foam_thickness_bottom: ArrayLike = 0.05,
        foam_thickness_back: ArrayLike = 0.05,
        profile_bottom: ArrayLike = (0.09,),
        profile_back: ArrayLike = (0.10,),
        stations_bottom: ArrayLike = (-0.05, 0.40),
        stations_back: ArrayLike = (0.05, 0.50),
        damping: ArrayLike = 40.0,
        mu_bottom: ArrayLike = 0.25,
        mu_back: ArrayLike = 0.25,
        mu_floor: ArrayLike = 0.25,
        slip_velocity: ArrayLike = 0.01,
        n_bottom: int = 7,
        n_back: int = 7,
        back_pivot: BackPivot | bool | None = None,
    ):
        self.seat_pan_angle = _f(seat_pan_angle)
        self.seat_back_angle = _f(seat_back_angle)
        self.floor_angle = _f(floor_angle)
        self.floor_corner_x = _f(floor_corner_x)
        self.floor_depth = _f(floor_depth)
        self.floor_shape = (
            self.floor_corner_x / FLOOR_SHAPE_DIVISOR if floor_shape is None else _f(floor_shape)
        )
        self.area_bottom = _f(area_bottom)
        self.area_back = _f(area_back)
        self.foam_thickness_bottom = _f(foam_thickness_bottom)
        self.foam_thickness_back = _f(foam_thickness_back)
        self.profile_bottom = _f(profile_bottom)
        self.profile_back = _f(profile_back)
        self.stations_bottom = _f(stations_bottom)
        self.stations_back = _f(stations_back)
        self.damping = _f(damping)
        self.mu_bottom = _f(mu_bottom)
        self.mu_back = _f(mu_back)
        self.mu_floor = _f(mu_floor)
        self.slip_velocity = _f(slip_velocity)
        self.n_bottom = n_bottom
        self.n_back = n_back
        if back_pivot is True:
            back_pivot = BackPivot()
        elif back_pivot is False:
            back_pivot = None
        if back_pivot is not None and not isinstance(back_pivot, BackPivot):
            raise ValueError(
                f"seat.back_pivot must be a BackPivot, True or None, not {type(back_pivot).__name__}"
            )
        self.back_pivot = back_pivot

    @property
    def n_elements(self) -> int:
        return self.n_bottom + self.n_back
