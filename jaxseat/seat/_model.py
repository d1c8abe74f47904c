"""Planar seat-occupant multibody model (paper eq. 2–13, Table 2), optionally with a head on a
torsional neck and a seat back pivoting about the seat corner (see the docs: model/seat and
model/seat_extensions).

Three rigid segments (torso AB, femur BC, shin CD) with generalized coordinates
q = (ξ, ζ, θ₁, θ₂, θ₃): the hip B = (ξ, ζ) in the seat frame (m) and the segment angles from +x
(rad); a head appends θ_head, a pivoting back θ_back. The seat frame (origin O at the seat corner,
x forward, y up) translates with the base: vertically z(t) and fore-aft x_b(t); both base
accelerations act as inertial forces on every body (−m (g + z̈) vertically, −m ẍ_b fore-aft).
The foot D slides on the floor pan φ(q) = 0 (index-1 form, Baumgarte-stabilized, solved as the
bordered system). Fourteen foam elements (7 under the femur, 7 behind the torso) are attached to
the body perpendicular to it; their elastic forces are the gradient of the foam energy, their
Prony states (2 per element) and dampers act through the same strain kinematics.

Everything here is a pure JAX function of (state, time, params). The mass matrix and the velocity
terms come from the kinetic energy by autodiff, the constraint Jacobian and its curvature from φ,
for any number of coordinates.

State of the engine (deviation form, like the foam block): y = (q − q*, q̇, s) with q* the static
equilibrium from ``SeatOccupant.prepare``, n_q + n_q + 14·N_prony entries (38 for Table 1
without head and pivot).
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..engine import G, Harmonic, solve_bordered
from ..foam import FoamParams, prony_rate, table1
from ..models import FoamContactModel
from ._bodies import Occupant as Occupant
from ._bodies import _f
from ._elements import SeatElements
from ._geometry import COORDINATE_UNITS as COORDINATE_UNITS
from ._geometry import COORDINATES as COORDINATES
from ._geometry import N_Q as N_Q
from ._geometry import POINTS as POINTS
from ._geometry import Kinematics as Kinematics
from ._geometry import SeatGeometry
from ._linear import Equilibrium as Equilibrium
from ._linear import SeatLinearization
from ._linear import reduced_eigen as reduced_eigen
from ._mannequin import DEG as DEG
from ._settle import EquilibriumError, explain_no_equilibrium, settled_guess
from ._settle import compiled_equilibrium as compiled_equilibrium
from ._support import Seat as Seat

FRICTION_MODELS = ("none", "coulomb", "paper")
OUTPUT_NAMES = (
    "hip_x",
    "hip_z",
    "neck_x",
    "neck_z",
    "knee_x",
    "knee_z",
    "foot_x",
    "foot_z",
    "theta1",
    "theta2",
    "theta3",
    "force_z",
)
OUTPUT_UNITS = ("m",) * 8 + ("rad",) * 3 + ("N",)
# Appended after every other output (head, back), so no earlier output index moves.
FORE_AFT_OUTPUTS = ("force_x",)  # total horizontal force of seat, back and floor on the occupant
FORE_AFT_UNITS = ("N",)
EXCITATION_AXES = ("z", "x")
HEAD_OUTPUTS = ("head_x", "head_z", "theta_head")  # head centre of mass G4, head angle
BACK_OUTPUTS = ("theta_back",)


def output_names(head: bool = False, back: bool = False) -> tuple[str, ...]:
    """The seat model's outputs: the paper's twelve, the head's, the back's, then ``force_x``."""
    return OUTPUT_NAMES + HEAD_OUTPUTS * head + BACK_OUTPUTS * back + FORE_AFT_OUTPUTS


def output_units(head: bool = False, back: bool = False) -> tuple[str, ...]:
    """Units of ``output_names`` (m, rad, N)."""
    return OUTPUT_UNITS + ("m", "m", "rad") * head + ("rad",) * back + FORE_AFT_UNITS


def _is_zero(x) -> bool:
    """True for a Python number 0 (a base acceleration known to vanish: its term is skipped, so the
    program of a vertical-only drive is the one it always was)."""
    return isinstance(x, int | float) and x == 0


class _PerModel:
    """A class attribute read as the default tuple on the class and as the model's own tuple on an
    instance (the head and the pivoting back add outputs)."""

    def __init__(self, default: tuple[str, ...], method: str):
        self.default, self.method = default, method

    def __get__(self, obj, objtype=None):
        return self.default if obj is None else getattr(obj, self.method)()


class SeatOccupant(SeatGeometry, SeatElements, SeatLinearization, FoamContactModel):
    """Seat-occupant model (a pytree; batch any array field to build a grid of models).

    Attributes:
        occupant, seat, foam: the body (optionally with ``occupant.head``), the seat (optionally
            with ``seat.back_pivot``) and the foam law.
        viscoelastic: 1.0 keeps the Prony terms, 0.0 drops them (float, so both share a program).
        baumgarte_a, baumgarte_b: constraint stabilization rates (1/s), φ̈ + 2a φ̇ + b² φ = 0.
        q_guess: starting point of the Newton solve in ``prepare`` (m, rad). Left out, it is
            the settled static equilibrium (damped settling from ``initial_posture``, then
            Newton; computed once per set of parameter values), or the generic posture where the
            fields are traced or batched or no equilibrium is found (``prepare`` then fails).
        newton_iterations: Newton steps in ``prepare`` (static).
        friction: "none" | "coulomb" | "paper" at the seat interfaces (static).
        floor_friction: foot–floor Coulomb friction on/off (static).
        gravity: m/s².
        excitation_axis: "z" | "x" (static): the base axis a ``Harmonic``
            drive shakes (a harmonic has one channel). Drives with both channels (a ride's
            ``SampledSignal``) give z̈ and ẍ_b themselves.

    ``output_names`` on the class is the default (headless, rigid-back) list; on a model it also
    holds ``head_x, head_z, theta_head`` (head centre of mass, head angle) and ``theta_back``;
    ``force_x`` is always last.
    """

    occupant: Occupant
    seat: Seat
    foam: FoamParams
    viscoelastic: Float[Array, ""]
    baumgarte_a: Float[Array, ""]
    baumgarte_b: Float[Array, ""]
    q_guess: Float[Array, " n_q"]
    gravity: Float[Array, ""]
    friction: str = eqx.field(static=True, default="none")
    floor_friction: bool = eqx.field(static=True, default=False)
    newton_iterations: int = eqx.field(static=True, default=8)
    excitation_axis: str = eqx.field(static=True, default="z")

    base_axes: ClassVar[tuple[str, ...]] = EXCITATION_AXES
    output_names: ClassVar[tuple[str, ...]] = _PerModel(OUTPUT_NAMES + FORE_AFT_OUTPUTS, "_output_names")  # type: ignore[assignment]
    output_units: ClassVar[tuple[str, ...]] = _PerModel(OUTPUT_UNITS + FORE_AFT_UNITS, "_output_units")  # type: ignore[assignment]

    def __init__(
        self,
        occupant: Occupant | None = None,
        seat: Seat | None = None,
        foam: FoamParams | None = None,
        viscoelastic: ArrayLike = True,
        baumgarte_a: ArrayLike = 20.0,
        baumgarte_b: ArrayLike = 20.0,
        q_guess: ArrayLike | None = None,
        gravity: ArrayLike = G,
        friction: str = "none",
        floor_friction: bool = False,
        newton_iterations: int = 8,
        excitation_axis: str = "z",
    ):
        if friction not in FRICTION_MODELS:
            raise ValueError(f"seat.friction = {friction!r}; choose one of {FRICTION_MODELS}")
        if excitation_axis not in EXCITATION_AXES:
            raise ValueError(f"excitation.axis = {excitation_axis!r}; choose one of {EXCITATION_AXES}")
        self.excitation_axis = excitation_axis
        self.occupant = Occupant() if occupant is None else occupant
        self.seat = Seat() if seat is None else seat
        self.foam = table1() if foam is None else foam
        self.viscoelastic = _f(viscoelastic)
        self.baumgarte_a = _f(baumgarte_a)
        self.baumgarte_b = _f(baumgarte_b)
        self.gravity = _f(gravity)
        self.friction = friction
        self.floor_friction = floor_friction
        self.newton_iterations = newton_iterations
        settle = q_guess is None
        if settle:
            q_guess = initial_posture(self.occupant, self.seat)
        self.q_guess = _f(q_guess)
        if self.q_guess.shape[-1:] != (self.n_q,):
            raise ValueError(
                f"q_guess has shape {self.q_guess.shape}; this model has {self.n_q} coordinates "
                f"{self.coordinates}"
            )
        if settle:  # a seated posture: the settled equilibrium, where it can be found here
            self.q_guess = settled_guess(self)

    def _output_names(self) -> tuple[str, ...]:
        return output_names(self.has_head, self.has_back_pivot)

    def _output_units(self) -> tuple[str, ...]:
        return output_units(self.has_head, self.has_back_pivot)

    @property
    def head_outputs(self) -> tuple[str, str]:
        """The (x, z) outputs of the seat-to-head motion: the head's centre of mass with a head,
        else the neck point (the paper's choice)."""
        return ("head_x", "head_z") if self.has_head else ("neck_x", "neck_z")

    # --- energies and Lagrangian terms -----------------------------------------------------------
    def kinetic_energy(self, q, qd) -> Array:
        """T(q, q̇) of the motion relative to the seat frame (J)."""
        v = jax.jvp(self.com_positions, (q,), (qd,))[1]
        return 0.5 * jnp.sum(self.body_masses() * jnp.sum(v**2, axis=1)) + 0.5 * jnp.sum(
            self.body_inertias() * qd[2:] ** 2
        )

    def mass_matrix(self, q) -> Float[Array, "n_q n_q"]:
        """M(q) = ∂²T/∂q̇² (kg, kg m, kg m²), by autodiff of the kinetic energy."""
        return jax.hessian(self.kinetic_energy, argnums=1)(q, jnp.zeros_like(q))

    def velocity_terms(self, q, qd) -> Float[Array, " n_q"]:
        """Coriolis/centripetal terms h(q, q̇) = d/dt(∂T/∂q̇) − ∂T/∂q − M q̈ (autodiff of T)."""
        p = lambda qq: jax.grad(self.kinetic_energy, argnums=1)(qq, qd)  # noqa: E731
        return jax.jvp(p, (q,), (qd,))[1] - jax.grad(self.kinetic_energy, argnums=0)(q, qd)

    def gravity_energy(self, q) -> Array:
        """U_g = g·Σ m_k y_Gk (J), heights in the seat frame."""
        return self.gravity * jnp.sum(self.body_masses() * self.com_heights(q))

    def potential_energy(self, q) -> Array:
        """U = U_g + U_foam (+ the neck and pin springs) (J), for the static frame."""
        u = self.gravity_energy(q) + self.foam_energy(q)
        if self.has_head or self.has_back_pivot:
            u = u + self.joint_energy(q)
        return u

    # --- forces ----------------------------------------------------------------------------------
    def generalized_forces(self, q, qd, s, zdd, kin: Kinematics | None = None, xdd=0.0):
        """Applied generalized forces (all but the constraint) and the element contact forces (N).

        Gravity acts with g + z̈ and the fore-aft base acceleration ẍ_b (m/s²) as −ẍ_b Σ m J_Gx: in
        the seat frame the base accelerations are inertial forces on every body (a pivoting seat
        back included).
        """
        kin = self.kinematics(q, qd) if kin is None else kin
        forces, q_foam = self.foam_forces(kin, s)
        q_grav = -(self.gravity + zdd) * (self.body_masses() @ kin.JG[:, 1])
        if not _is_zero(xdd):
            q_grav = q_grav - xdd * (self.body_masses() @ kin.JG[:, 0])
        q_fric = self.seat_friction(q, qd, kin, forces)
        applied = q_grav + q_foam + q_fric
        if self.has_head or self.has_back_pivot:
            applied = applied + self.joint_forces(q, qd)
        return applied, forces

    def accelerations(self, q, qd, s, zdd, kin: Kinematics | None = None, xdd=0.0):
        """Solve the bordered system ``[M −Bᵀ; B 0][q̈; λ] = [Q − h; −q̇ᵀ∇²φ q̇ − 2a B q̇ − b² φ]``.

        λ (N) is the floor's multiplier with the constraint force +λ∇φ (λ > 0: the floor pushes).
        z̈ and ẍ_b are the vertical and fore-aft base accelerations (m/s²). By the Schur complement
        on the constraint row (M is symmetric positive definite).
        Returns (q̈, λ, element contact forces, kinematics).
        """
        kin = self.kinematics(q, qd) if kin is None else kin
        applied, forces = self.generalized_forces(q, qd, s, zdd, kin, xdd)
        bvec = kin.Jphi
        rhs_c = -kin.cphi - 2 * self.baumgarte_a * (bvec @ qd) - self.baumgarte_b**2 * kin.phi

        def solve(bvec_eff):
            qdd, lam = solve_bordered(kin.M, bvec_eff[:, None], bvec[:, None], applied - kin.h, rhs_c[None])
            return qdd, lam[0]

        qdd, lam = solve(bvec)
        if self.floor_friction:
            # Friction at the foot is μ_f·|λ|·|∇_Dφ| along the floor tangent, against the slip. It is
            # linear in λ for a given sign of λ, so the system stays one linear solve; the sign
            # comes from the frictionless solve.
            g_d = self._floor_gradient(kin.D)[0]
            tang = jnp.stack([g_d[1], -g_d[0]]) / jnp.linalg.norm(g_d)
            v_t = (kin.JD @ qd) @ tang
            fric = -self.seat.mu_floor * jnp.linalg.norm(g_d) * jnp.tanh(v_t / self.seat.slip_velocity) * tang
            qdd, lam = solve(bvec + jnp.sign(lam) * (kin.JD.T @ fric))
        return qdd, lam, forces, kin

    def dynamics(self, q, qd, s, zdd, xdd=0.0):
        """(q̈, ṡ, kinematics) of the physical state (q, q̇, s) under the base accelerations z̈
        (vertical) and ẍ_b (fore-aft), m/s²."""
        qdd, _, _, kin = self.accelerations(q, qd, s, zdd, xdd=xdd)
        s_dot = self.viscoelastic * prony_rate(self.foam, kin.eps, kin.eps_dot, s)
        return qdd, s_dot, kin

    # --- engine interface ------------------------------------------------------------------------
    def prepare(self) -> Equilibrium:
        """The static equilibrium by Newton from ``q_guess``. Unconverged (residual above its
        relative tolerance), q* is NaN, which the solvers flag; called outside jit it raises
        ``EquilibriumError`` saying what keeps the seat from one."""
        eq = compiled_equilibrium(self)
        if not isinstance(eq.residual, jax.core.Tracer) and not bool(np.all(eq.converged)):
            q0 = initial_posture(self.occupant, self.seat)
            raise EquilibriumError(explain_no_equilibrium(self, eq, q0))
        return eqx.tree_at(lambda e: e.q, eq, jnp.where(eq.converged, eq.q, jnp.nan))

    def n_state(self) -> int:
        return 2 * self.n_q + self.seat.n_elements * self.foam.n_prony

    def state_structure(self) -> tuple[int, int]:
        """y = (q − q*, q̇, s): n_q coordinates (5, plus the head and the pivoting back where
        present), their velocities, and the Prony states of every element, whose rates are
        diagonal in s (harmonic balance eliminates them per state)."""
        return (self.n_q, self.seat.n_elements * self.foam.n_prony)

    def rate_offset_data(self, aux: Equilibrium) -> Float[Array, "n_q n_el"]:
        """K = −M_c⁻¹ J_εᵀ diag(c t²) at the static equilibrium (m/s per unit strain), M_c⁻¹ the
        floor-constrained inverse mass (the bordered system of ``accelerations``)."""
        kin = self.kinematics(aux.q, jnp.zeros_like(aux.q))
        force = -kin.Jeps.T * (self.seat.damping * self.thickness() ** 2)  # (n_q, n_el)
        bvec = kin.Jphi[:, None]
        return solve_bordered(kin.M, bvec, bvec, force, jnp.zeros((1, force.shape[1]), force.dtype))[0]

    def rate_offset(self, y, aux: Equilibrium, data) -> Float[Array, " n"]:
        """The balance's offset (``SteadyStateModel.rate_offset``): in the Prony rows
        viscoelastic·a_i·ε⁺ (as every foam model); in the velocity rows K·ε⁺ (K =
        ``rate_offset_data``), the velocity change that the dampers' generalized force with
        ε⁺ in place of their switched rate ε̇·[ε > 0] would give. d/dt K·ε⁺ then carries the jump
        of q̈ when an element with ε̇ ≠ 0 lifts off or lands, up to the change of M_c⁻¹ J_εᵀ over
        the orbit (relative size |q − q*| / body size: K is frozen at q*, so the offset needs no
        kinematics per sample). Floor friction's switch is not covered."""
        nq = self.n_q
        eps = self.element_strains(aux.q + y[:nq])
        dv = data @ jnp.where(eps > 0, eps, 0.0)
        return self.prony_offset_rows(y, eps).at[nq : 2 * nq].set(dv.astype(y.dtype))

    def initial_state(self, aux: Equilibrium) -> Float[Array, " n"]:
        return jnp.zeros(self.n_state()) + 0.0 * aux.q[0]

    def unpack(self, y, aux: Equilibrium):
        """Physical state (q, q̇, s) from the engine state y = (q − q*, q̇, s)."""
        ne, nq = self.seat.n_elements, self.n_q
        return aux.q + y[:nq], y[nq : 2 * nq], y[2 * nq :].reshape(ne, self.foam.n_prony)

    def base_accelerations(self, drive, t):
        """(z̈, ẍ_b) (m/s²) of ``drive`` at t: a ``Harmonic`` shakes ``excitation_axis`` only
        (the other is the Python number 0); any other drive gives ``acceleration`` (vertical) and
        ``acceleration_x`` (fore-aft)."""
        if isinstance(drive, Harmonic):
            a = drive.acceleration(t)
            return (a, 0.0) if self.excitation_axis == "z" else (0.0, a)
        return drive.acceleration(t), drive.acceleration_x(t)

    def vector_field(self, t, y, drive: Harmonic, aux: Equilibrium) -> Float[Array, " n"]:
        q, qd, s = self.unpack(y, aux)
        zdd, xdd = self.base_accelerations(drive, t)
        qdd, s_dot, _ = self.dynamics(q, qd, s, zdd, xdd)
        return jnp.concatenate([qd, qdd, s_dot.reshape(-1)])

    def strains(self, y, aux: Equilibrium) -> Float[Array, " n_el"]:
        return self.element_strains(aux.q + y[: self.n_q])

    def strain_max(self) -> Array:
        return self.foam.strain_max

    def vertical_force(self, qdd, kin: Kinematics, zdd) -> Array:
        """Total vertical force of seat and floor on the occupant (N) = Σ m (ÿ_G + z̈ + g), summed
        over the occupant's bodies (the head included, a pivoting seat back not)."""
        nb, no = self.n_bodies, self.n_occupant_bodies
        acc = kin.JG[:, 1] @ qdd + kin.cG[:, 1]
        masses = self.body_masses()
        if no < nb:
            acc, masses = acc[:no], masses[:no]
        return jnp.sum(masses * (acc + zdd + self.gravity))

    def horizontal_force(self, qdd, kin: Kinematics, xdd=0.0) -> Array:
        """Total fore-aft force of seat, back and floor on the occupant (N) = Σ m (ẍ_G + ẍ_b),
        summed over the occupant's bodies (the head included, a pivoting seat back not)."""
        nb, no = self.n_bodies, self.n_occupant_bodies
        acc = kin.JG[:, 0] @ qdd + kin.cG[:, 0]
        masses = self.body_masses()
        if no < nb:
            acc, masses = acc[:no], masses[:no]
        return jnp.sum(masses * (acc + xdd))

    def outputs(self, t, y, drive: Harmonic, aux: Equilibrium) -> Float[Array, " n_out"]:
        """Deviations from equilibrium, in the seat frame: hip, neck, knee, foot (x, z; m), the
        three angles (rad), the dynamic vertical force on the occupant (N, weight removed); then
        with a head its centre of mass (x, z; m) and angle (rad), with a pivoting back its angle;
        last the fore-aft force on the occupant ``force_x`` (N)."""
        q, qd, s = self.unpack(y, aux)
        pts_q, pts_eq = self.points(q), self.points(aux.q)
        pts = pts_q[:4] - pts_eq[:4]
        zdd, xdd = self.base_accelerations(drive, t)
        qdd, _, kin = self.dynamics(q, qd, s, zdd, xdd)
        masses = self.body_masses()
        if self.n_occupant_bodies < self.n_bodies:
            masses = masses[: self.n_occupant_bodies]
        weight = jnp.sum(masses) * self.gravity
        force = self.vertical_force(qdd, kin, zdd) - weight
        parts = [pts[1], pts[0], pts[2], pts[3], y[2:N_Q], force[None]]
        if self.has_head:
            i = self.head_index
            parts += [pts_q[8] - pts_eq[8], y[i : i + 1]]
        if self.has_back_pivot:
            i = self.back_index
            parts.append(y[i : i + 1])
        parts.append(self.horizontal_force(qdd, kin, xdd)[None])
        return jnp.concatenate(parts)


@eqx.filter_jit
def initial_posture(occupant: Occupant, seat: Seat) -> Float[Array, " n_q"]:
    """A generic seated posture to start the settling from (m, rad).

    Torso parallel to the seat back, femur parallel to the pan, the skin resting on the foam at
    30 % (bottom) and 5 % (back) compression, and θ₃ on the floor pan with the foot above the floor
    (the root of φ = 0 reached from a shin pointing steeply down). A head starts at its neck's rest
    angle, a pivoting back at θ_s.
    """
    a, ts = seat.seat_pan_angle, seat.seat_back_angle
    n_p = jnp.stack([-jnp.sin(a), jnp.cos(a)])
    n_k = jnp.stack([jnp.sin(ts), -jnp.cos(ts)])
    d_pan = seat.profile_bottom[0] + 0.7 * seat.foam_thickness_bottom
    d_back = seat.profile_back[0] + 0.95 * seat.foam_thickness_back
    hip = jnp.linalg.solve(jnp.stack([n_p, n_k]), jnp.stack([d_pan, d_back]))
    rows = [hip[0], hip[1], ts, a, jnp.asarray(-jnp.pi / 2)]
    if occupant.head is not None:
        rows.append(ts + occupant.head.neck_angle)
    if seat.back_pivot is not None:
        rows.append(jnp.asarray(ts))
    q = jnp.stack(rows)
    model = SeatOccupant(occupant, seat, q_guess=q)
    return q.at[4].set(shin_angle_on_floor(model, q))


def shin_angle_on_floor(model: SeatOccupant, q: Float[Array, " n_q"]) -> Array:
    """θ₃ (rad) that puts the foot on the floor pan for given (ξ, ζ, θ₁, θ₂); NaN if none.

    Bisection on θ₃ ∈ [−π/2, 0.3]: with the shin hanging straight down the foot is below the
    floor (y_f ≤ 0, counted as penetrating), and near horizontal it is in free space (φ > 0);
    the root is where the foot, swinging up and forward, leaves the toe board with y_f > 0.
    """

    def phi(t3):
        qq = q.at[4].set(t3)
        yf = model.foot_floor(qq)[1]
        return jnp.where(yf > 0, model.constraint(qq), -jnp.inf)

    lo0, hi0 = jnp.asarray(-jnp.pi / 2), jnp.asarray(0.3)

    def bisect(_, lohi):
        lo, hi = lohi
        mid = 0.5 * (lo + hi)
        free = phi(mid) > 0
        return jnp.where(free, lo, mid), jnp.where(free, mid, hi)

    lo, hi = jax.lax.fori_loop(0, 60, bisect, (lo0, hi0))
    ok = (phi(lo0) <= 0) & (phi(hi0) > 0)
    return jnp.where(ok, 0.5 * (lo + hi), jnp.nan)
