"""Force elements of the seat-occupant model: the foam elements (strains, energy, elastic, Prony and
damper forces), interface friction, and the torsional joints of the optional head (neck) and
pivoting seat back (pin).

The foam forces are energy-consistent: the elastic and Prony stresses act through the strain
Jacobian, Q = −Σ A t σ ∂ε/∂q. With a pivoting back the foam and friction forces act on the occupant
and, opposite, on the back; both follow from the same strain and slip kinematics.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from ..foam import energy_density, total_stress
from ._geometry import Kinematics, _e


class SeatElements(eqx.Module):
    """Foam, friction and joint forces of ``SeatOccupant`` (a mixin)."""

    # --- foam elements ---------------------------------------------------------------------------
    def thickness(self) -> Float[Array, " n_el"]:
        s = self.seat
        return jnp.concatenate(
            [jnp.full(s.n_bottom, s.foam_thickness_bottom), jnp.full(s.n_back, s.foam_thickness_back)]
        )

    def element_areas(self) -> Float[Array, " n_el"]:
        s = self.seat
        return jnp.concatenate(
            [jnp.full(s.n_bottom, s.area_bottom / s.n_bottom), jnp.full(s.n_back, s.area_back / s.n_back)]
        )

    def element_strains(self, q) -> Float[Array, " n_el"]:
        """Foam strains ε = (t − L)/t (compression positive), bottom elements first."""
        t = self.thickness()
        return (t - self.element_lengths(q)) / t

    def foam_energy(self, q) -> Array:
        """U_foam = Σ A_i t_i W(ε_i(q)) (J)."""
        w = energy_density(self.foam, self.element_strains(q))
        return jnp.sum(self.element_areas() * self.thickness() * w)

    def foam_forces(self, kin: Kinematics, s):
        """Element normal forces (N) and the generalized foam force (elastic + Prony + damper).

        Elastic and Prony stresses act through the strain Jacobian (energy-consistent:
        Q = −Σ A t σ ∂ε/∂q); the damper force c·t·ε̇ (N) acts only in contact.
        Returns (elastic + Prony contact forces A·σ, Q_foam).
        """
        eps, eps_dot = kin.eps, kin.eps_dot
        t, area = self.thickness(), self.element_areas()
        contact = eps > 0
        sigma = total_stress(self.foam, eps, self.viscoelastic * s)
        damper = jnp.where(contact, self.seat.damping * t * eps_dot, 0.0)
        normal = area * sigma + damper
        return area * sigma, -kin.Jeps.T @ (t * normal)

    # --- friction --------------------------------------------------------------------------------
    def _slip_jacobian(self, kin: Kinematics) -> Float[Array, "n_el 2 n_q"]:
        """∂(slip velocity of each skin point relative to its support surface)/∂q̇.

        On the fixed pan it is the skin point's Jacobian; on a pivoting back the back's surface
        point under P moves with θ̇_back·(−P_y, P_x), which is subtracted.
        """
        s = self.seat
        jac_p = kin.JP
        if not self.has_back_pivot:
            return jac_p
        p_back = kin.P[s.n_bottom :]
        r_perp = jnp.stack([-p_back[:, 1], p_back[:, 0]], axis=1)
        return jac_p.at[s.n_bottom :, :, self.back_index].add(-r_perp)

    def seat_friction(self, q, qd, kin: Kinematics, normal_force):
        """Generalized interface friction force (N, N m) for the chosen friction model."""
        if self.friction == "none":
            return jnp.zeros(self.n_q)
        s = self.seat
        nb = s.n_bottom
        mu = jnp.concatenate([jnp.full(nb, s.mu_bottom), jnp.full(s.n_back, s.mu_back)])
        jac_p = self._slip_jacobian(kin)
        fmag = mu * jnp.abs(normal_force)
        if self.friction == "coulomb":
            tang = self.support_tangents(q)
            v_t = jnp.einsum("ikq,q,ik->i", jac_p, qd, tang)
            f = -(fmag * jnp.tanh(v_t / s.slip_velocity))[:, None] * tang
        else:  # "paper": μ|F| along the body, fixed direction (backward along the femur, up the torso)
            e1, e2 = _e(q[2]), _e(q[3])
            dirs = jnp.concatenate([jnp.tile(-e2[None], (nb, 1)), jnp.tile(e1[None], (s.n_back, 1))])
            f = fmag[:, None] * dirs
        return jnp.einsum("ikq,ik->q", jac_p, f)

    # --- torsional joints (neck, seat-back pin) --------------------------------------------------
    def _joint_axes(self) -> list[tuple[Array, Array, Array, Array]]:
        """Per joint: (∂angle/∂q, stiffness, damping, the angle's offset at the unloaded spring)."""
        eye = jnp.eye(self.n_q)
        out = []
        if self.has_head:
            h = self.occupant.head
            out.append((eye[self.head_index] - eye[2], h.neck_stiffness, h.neck_damping, h.neck_angle))
        if self.has_back_pivot:
            p = self.seat.back_pivot
            out.append((eye[self.back_index], p.stiffness, p.damping, self.seat.seat_back_angle + p.preload))
        return out

    def joint_energy(self, q) -> Array:
        """Energy of the neck and pin springs ½ k (angle − rest)² (J); 0 without them."""
        energy = jnp.zeros(())
        for axis, k, _, rest in self._joint_axes():
            energy = energy + 0.5 * k * (axis @ q - rest) ** 2
        return energy

    def joint_forces(self, q, qd) -> Float[Array, " n_q"]:
        """Generalized force of the neck and pin springs and dampers
        −(k (axis·q − rest) + c (axis·q̇)) axis (N, N m)."""
        force = jnp.zeros(self.n_q)
        for axis, k, c, rest in self._joint_axes():
            force = force - (k * (axis @ q - rest) + c * (axis @ qd)) * axis
        return force

    def joint_damping_matrix(self) -> Float[Array, "n_q n_q"]:
        """Viscous matrix of the neck and pin dampers Σ c axis axisᵀ (N m s/rad)."""
        mat = jnp.zeros((self.n_q, self.n_q))
        for axis, _, c, _ in self._joint_axes():
            mat = mat + c * jnp.outer(axis, axis)
        return mat
