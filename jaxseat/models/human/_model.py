"""A linear biodynamic model of a seated person for vertical whole-body vibration.

The body is a tree of point masses moving vertically, each on a spring and damper to its parent
(SI units): the pelvis on the soft tissue of the buttocks and thighs (to the seat surface), the
viscera on the pelvis, the upper body (spine, chest, arms) on the pelvis, and the head on its neck
on the upper body. A further mass, the thighs' share that rests on the seat, moves with the seat.
This is the arrangement of the lumped seated-body models fitted to apparent mass and seat-to-head
transmissibility (ISO 5982; Wei & Griffin 1998; the viscera and upper body in parallel as in
Matsumoto & Griffin's two-branch models): one series tissue layer between the skeleton and the
seat, and inner masses that give the broad 4–6 Hz resonance its damping and phase.

The state is (u, u̇): each body's displacement from its static equilibrium relative to the seat
(m, m/s). Linear, so gravity only sets the static compression (``SeatedHuman.prepare``).
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Complex, Float

from ...engine import G, Harmonic, SteadyStateModel, check_field, solve_small
from ._softening import SOFT_JOINTS, SOFTENING_PRESET, softening_factor, softening_rate

BODIES = ("pelvis", "viscera", "upper_body", "head")
PARENTS = (-1, 0, 0, 2)  # −1: the seat surface
JOINTS = ("tissue", "viscera", "spine", "neck")  # the spring-damper under each body

REFERENCE_BODY_MASS = 75.0  # kg: the person the defaults describe
# The preset for a 75 kg person, 55.5 kg on the seat: the masses fixed (pelvis, head from Winter's
# segment fractions; viscera and upper body so that the seat carries 74 % of the body mass), the
# springs and dampers fitted by ``jaxseat fit configs/examples/seated_human_fit.toml`` to the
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


def _f(x) -> Array:
    return jnp.asarray(x, dtype=float)


class SeatedHuman(SteadyStateModel):
    """Seated person on a rigid seat, vertical input (ISO 5982 conditions: no backrest, feet on a
    footrest moving with the seat, so only the seat force is measured).

    Attributes:
        seat_mass: mass that moves with the seat, the thighs' share resting on it (kg, ≥ 0).
        masses: pelvis, viscera, upper body[, head] (kg, > 0).
        stiffness: the tissue, viscera, spine[, neck] springs under each body (N/m, > 0).
        damping: their dampers (N s/m, ≥ 0).
        has_head: whether the head is its own body (static); without it the upper body carries
            the head and the seat-to-head transmissibility is the upper body's.
        soft_joints: the joints (indices into ``stiffness``) that follow the softening law of
            ``jaxseat.models.human._softening`` (static; default none: the linear model). Each
            adds one state, q = ln(1 + r) of its running mean square r of (δ/δ₀)², after (u, u̇).
        softening_gain: γ, a soft joint's small-amplitude stiffness and damping over its
            ``stiffness`` and ``damping`` (1, > 0).
        softening_length: δ₀, the r.m.s. joint deflection where softening sets in (m, > 0).
        softening_exponent: p, stiffness and damping fall as δ_rms^(−p) above δ₀ (1, 0 ≤ p < 1).
        softening_time: τ, the averaging time of the mean square (s, > 0).
    """

    seat_mass: Float[Array, ""]
    masses: Float[Array, " n"]
    stiffness: Float[Array, " n"]
    damping: Float[Array, " n"]
    softening_gain: Float[Array, ""]
    softening_length: Float[Array, ""]
    softening_exponent: Float[Array, ""]
    softening_time: Float[Array, ""]
    has_head: bool = eqx.field(static=True, default=True)
    soft_joints: tuple[int, ...] = eqx.field(static=True, default=())

    output_names: ClassVar[tuple[str, ...]] = ("force_z", "pelvis_z", "viscera_z", "upper_body_z", "head_z")
    output_units: ClassVar[tuple[str, ...]] = ("N", "m", "m", "m", "m")

    def __init__(
        self,
        seat_mass: ArrayLike,
        masses,
        stiffness,
        damping,
        soft_joints: tuple[int, ...] = (),
        softening_gain: ArrayLike = 1.0,
        softening_length: ArrayLike = 1.0,
        softening_exponent: ArrayLike = 0.0,
        softening_time: ArrayLike = 0.5,
    ):
        n = len(np.shape(masses)) and np.shape(masses)[-1]
        for name, v in (("masses", masses), ("stiffness", stiffness), ("damping", damping)):
            if np.shape(v)[-1:] != (n,) or n not in (3, 4):
                raise ValueError(
                    f"SeatedHuman.{name} has shape {np.shape(v)}; give 3 (pelvis, viscera, upper "
                    "body) or 4 values (and the head), the same number for masses, stiffness, damping"
                )
        check_field("SeatedHuman", "seat_mass", seat_mass, lambda x: x >= 0, ">= 0", "kg")
        check_field("SeatedHuman", "masses", masses, lambda x: x > 0, "> 0", "kg")
        check_field("SeatedHuman", "stiffness", stiffness, lambda x: x > 0, "> 0", "N/m")
        check_field("SeatedHuman", "damping", damping, lambda x: x >= 0, ">= 0", "N s/m")
        check_field("SeatedHuman", "softening_gain", softening_gain, lambda x: x > 0, "> 0", "1")
        check_field("SeatedHuman", "softening_length", softening_length, lambda x: x > 0, "> 0", "m")
        in_range = lambda x: (x >= 0) & (x < 1)  # noqa: E731
        check_field("SeatedHuman", "softening_exponent", softening_exponent, in_range, "in [0, 1)", "1")
        check_field("SeatedHuman", "softening_time", softening_time, lambda x: x > 0, "> 0", "s")
        if any(j not in range(n) for j in soft_joints):
            raise ValueError(f"SeatedHuman.soft_joints {soft_joints}: joints are 0 .. {n - 1}")
        self.seat_mass = _f(seat_mass)
        self.masses = _f(masses)
        self.stiffness = _f(stiffness)
        self.damping = _f(damping)
        self.has_head = n == 4
        self.soft_joints = tuple(sorted(set(int(j) for j in soft_joints)))
        self.softening_gain = _f(softening_gain)
        self.softening_length = _f(softening_length)
        self.softening_exponent = _f(softening_exponent)
        self.softening_time = _f(softening_time)

    @classmethod
    def preset(
        cls, body_mass: float = REFERENCE_BODY_MASS, head: bool = True, softening: bool = False, **values
    ) -> SeatedHuman:
        """The fitted preset (``PRESET``, given for 75 kg) scaled to ``body_mass`` (kg); keyword
        arguments named as in ``PRESET`` (or ``SOFTENING_PRESET``) replace its values (for
        75 kg) before scaling. ``softening``: the tissue and viscera follow the fitted softening law
        (the level dependence; the linear preset otherwise)."""
        unknown = sorted(set(values) - set(PRESET) - set(SOFTENING_PRESET))
        if unknown:
            known = sorted({**PRESET, **SOFTENING_PRESET})
            raise ValueError(f"SeatedHuman.preset: unknown values {unknown}; choose from {known}")
        return scaled_human({**PRESET, **SOFTENING_PRESET, **values, "body_mass": body_mass}, head, softening)

    # --- the softening law ---------------------------------------------------------------------------
    def small_amplitude(self) -> tuple[Array, Array]:
        """(k₀, c₀): every joint's stiffness (N/m) and damping (N s/m) at vanishing amplitude (the
        soft joints' times ``softening_gain``; the linear model's own arrays without soft joints)."""
        if not self.soft_joints:
            return self.stiffness, self.damping
        idx = np.asarray(self.soft_joints)
        return (
            self.stiffness.at[..., idx].multiply(self.softening_gain),
            self.damping.at[..., idx].multiply(self.softening_gain),
        )

    def joint_tension(
        self, stretch: Float[Array, " n"], rate: Float[Array, " n"], r=None
    ) -> Float[Array, " n"]:
        """Tension of each joint (N) at its stretch (m) and stretch rate (m/s): k·δ + c·δ̇, a soft
        joint's (k₀·δ + c₀·δ̇)·e^(−p·q/2) at its mean-square state ``r`` = q (one per soft joint)."""
        if not self.soft_joints:
            return self.stiffness * stretch + self.damping * rate
        k0, c0 = self.small_amplitude()
        idx = np.asarray(self.soft_joints)
        factor = jnp.ones_like(stretch).at[idx].set(softening_factor(r, self.softening_exponent))
        return (k0 * stretch + c0 * rate) * factor

    # --- structure ---------------------------------------------------------------------------------
    @property
    def n_bodies(self) -> int:
        return 4 if self.has_head else 3

    def incidence(self) -> np.ndarray:
        """E (n, n): spring j stretches by (E u)_j = u_j − u_parent(j) (the seat's u is 0)."""
        n = self.n_bodies
        e = np.eye(n)
        for j, p in enumerate(PARENTS[:n]):
            if p >= 0:
                e[j, p] = -1.0
        return e

    def matrices(self) -> tuple[Array, Array, Array]:
        """(M, C, K) of the relative coordinates u (kg, N s/m, N/m): M ü + C u̇ + K u = −M·1·z̈ (a
        softening model's at vanishing amplitude)."""
        e = jnp.asarray(self.incidence())
        k, c = self.small_amplitude()
        return jnp.diag(self.masses), e.T @ (c[:, None] * e), e.T @ (k[:, None] * e)

    @property
    def n_state(self) -> int:
        """Length of the state: (u, u̇) and one mean-square state per soft joint."""
        return 2 * self.n_bodies + len(self.soft_joints)

    def _split(self, y):
        n = self.n_bodies
        return y[:n], y[n : 2 * n], y[2 * n :]

    @property
    def total_mass(self) -> Array:
        """The mass the seat carries, seat_mass + Σ masses (kg): the apparent mass at 0 Hz."""
        return self.seat_mass + jnp.sum(self.masses)

    @property
    def sth_body(self) -> int:
        """Index of the body whose motion is the seat-to-head transmissibility."""
        return 3 if self.has_head else 2

    # --- engine interface --------------------------------------------------------------------------
    def prepare(self) -> Float[Array, " n"]:
        """Static compression of each spring under gravity (m, > 0 when compressed): the weight
        each carries over its stiffness (the linear preset's: a soft joint's law acts about it)."""
        e = self.incidence()
        above = jnp.asarray(np.linalg.inv(e).T) @ self.masses  # mass carried by each spring
        return G * above / self.stiffness

    def initial_state(self, aux) -> Float[Array, " 2n"]:
        return jnp.zeros(self.n_state) + 0.0 * aux[0]

    def vector_field(self, t, y, drive: Harmonic, aux) -> Float[Array, " 2n"]:
        n = self.n_bodies
        if not self.soft_joints:
            u, v = y[:n], y[n:]
            e = jnp.asarray(self.incidence())
            spring = self.stiffness * (e @ u) + self.damping * (e @ v)  # tension of each joint (N)
            acc = -(e.T @ spring) / self.masses - drive.acceleration(t)
            return jnp.concatenate([v, acc])
        u, v, r = self._split(y)
        e = jnp.asarray(self.incidence())
        stretch = e @ u
        spring = self.joint_tension(stretch, e @ v, r)
        acc = -(e.T @ spring) / self.masses - drive.acceleration(t)
        x = stretch[np.asarray(self.soft_joints)] / self.softening_length
        return jnp.concatenate([v, acc, softening_rate(r, x, self.softening_time)])

    def outputs(self, t, y, drive: Harmonic, aux) -> Float[Array, " 5"]:
        """The seat's dynamic force on the body (N, up) and each body's displacement relative to
        the seat (m; a missing head repeats the upper body)."""
        n = self.n_bodies
        u, v = y[:n], y[n : 2 * n]
        if self.soft_joints:
            e = jnp.asarray(self.incidence())
            seat = -self.joint_tension(e @ u, e @ v, y[2 * n :])[0]  # tissue on the seat
        else:
            seat = -(self.stiffness[0] * u[0] + self.damping[0] * v[0])
        force = seat + self.seat_mass * drive.acceleration(t)
        return jnp.concatenate([force[None], u, u[2:3] if n == 3 else u[:0]])

    def relaxation_time(self, aux=None) -> Float[Array, ""]:
        """Slowest decay time (s) of free motion: 1 / min(−Re λ) over the modes."""
        m, c, k = self.matrices()  # at small amplitude: the fastest decay of a softening model
        n = self.n_bodies
        a = jnp.block(
            [[jnp.zeros((n, n)), jnp.eye(n)], [-k / self.masses[:, None], -c / self.masses[:, None]]]
        )
        slowest = 1.0 / jnp.min(-jnp.linalg.eigvals(a).real)
        return jnp.maximum(slowest, self.softening_time) if self.soft_joints else slowest

    # --- closed-form responses ---------------------------------------------------------------------
    def responses(self, f_hz: Float[ArrayLike, " F"]) -> dict[str, Complex[Array, " F"]]:
        """Complex responses to vertical seat acceleration at ``f_hz`` (Hz), from
        (K + iωC − ω²M) U = −M·1 per unit acceleration (a softening model's at vanishing
        amplitude, with its small-amplitude stiffness and damping):

        ``apparent_mass`` F/z̈ (kg), ``impedance`` F/ż (N s/m), ``sth`` head (or upper body)
        acceleration / seat acceleration (1), ``transmissibility`` each body's (n, F; 1).
        """
        m, c, k = self.matrices()
        f = jnp.asarray(f_hz, dtype=float)
        w = 2.0 * jnp.pi * f
        rhs = -(self.masses + 0j)
        k0, c0 = self.small_amplitude()

        def one(wk):
            u = solve_small(k + 1j * wk * c - wk**2 * m + 0j, rhs)
            return u, -(k0[0] + 1j * wk * c0[0]) * u[0]

        u, tissue = jax.vmap(one)(w)
        am = self.seat_mass + tissue
        trans = 1.0 - (w**2)[:, None] * u  # absolute / seat acceleration
        return {
            "apparent_mass": am,
            "normalized_apparent_mass": am / self.total_mass,
            "impedance": 1j * w * am,
            "sth": trans[:, self.sth_body],
            "transmissibility": trans.T,
        }


def scaled_human(values: dict, head: bool = True, softening: bool = False) -> SeatedHuman:
    """A ``SeatedHuman`` from values named as in ``PRESET`` (for 75 kg) and ``body_mass``
    (kg), which scales every mass, stiffness and damping (so the normalized responses stay); without
    the head its mass rides on the upper body. ``softening``: the tissue and viscera soften, with
    the values of ``SOFTENING_PRESET`` (unscaled: lengths and ratios). Array arithmetic only,
    so it vmaps over a grid."""
    scale = _f(values["body_mass"]) / REFERENCE_BODY_MASS
    n = 4 if head else 3

    def stack(kind: str, names) -> Array:
        return jnp.stack([_f(values[f"{b}_{kind}"]) for b in names[:n]], -1) * scale

    masses = stack("mass", BODIES)
    if not head:
        masses = masses.at[2].add(_f(values["head_mass"]) * scale)
    args = (_f(values["seat_mass"]) * scale, masses, stack("stiffness", JOINTS), stack("damping", JOINTS))
    if not softening:
        return SeatedHuman(*args)
    return SeatedHuman(*args, SOFT_JOINTS, *(_f(values[k]) for k in SOFTENING_PRESET))
