"""Geometry and kinematics of the seat-occupant model, as array code.

All in the seat frame: origin O at the seat corner (where the pan and back lines meet), x forward,
y up; angles from +x. The coordinates are q = (ξ, ζ, θ₁, θ₂, θ₃[, θ_head][, θ_back]): the hip
B = (ξ, ζ) (m) and the torso, femur, shin (and head, back) angles (rad). Every rigid body's angle is
one coordinate, in the order of q[2:].

Every point of the model (joints, centres of mass, the skin points of the foam elements) is a row
of one table, P = w·B + Σ_k α_k e(θ_k) + β_k e⊥(θ_k), with e(θ) = (cos θ, sin θ) and
e⊥(θ) = (−sin θ, cos θ), w ∈ {0, 1} (the pivoting back's centre of mass hangs from O, not B) and α,
β (m) built from the body and seat parameters. The angles' sines and cosines are taken once; the
points, their Jacobians ∂P/∂q (∂e/∂θ = e⊥, ∂e⊥/∂θ = −e) and their velocity-squared accelerations
q̇ᵀ∇²P q̇ = −Σ_k θ̇_k² (α_k e_k + β_k e⊥_k) are then two small matrix products each. The element
lengths (skin point to support line, along the segment normal) and the floor constraint φ take
their derivatives in closed form from these; the tests check all of them against autodiff of the
position-level functions below.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

N_Q = 5
COORDINATES = ("xi", "zeta", "theta1", "theta2", "theta3")
COORDINATE_UNITS = ("m", "m", "rad", "rad", "rad")
POINTS = ("A", "B", "C", "D", "G1", "G2", "G3")
HEAD_POINTS = ("E", "G4")  # top of the head, head centre of mass
TORSO, FEMUR, SHIN, HEAD = 0, 1, 2, 3  # columns of the angle table (q[2:])

# Rows of the point table: the centres of mass first, then the joints, then the skin points (static
# contiguous slices for the dynamics). FULL[p, k] · L_k + FRAC[p, k] · f_k L_k per named point.
_NAMED = ("G1", "G2", "G3", "G4", "A", "B", "C", "D", "E")
_FULL = np.array(
    [
        [0, 0, 0, 0],  # G1
        [0, 0, 0, 0],  # G2
        [0, 1, 0, 0],  # G3
        [1, 0, 0, 0],  # G4
        [1, 0, 0, 0],  # A neck
        [0, 0, 0, 0],  # B hip
        [0, 1, 0, 0],  # C knee
        [0, 1, 1, 0],  # D foot
        [1, 0, 0, 1],  # E top of the head
    ],
    float,
)
_FRAC = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]] + [[0, 0, 0, 0]] * 5, float)


def _e(theta):
    return jnp.stack([jnp.cos(theta), jnp.sin(theta)])


class Kinematics(eqx.Module):
    """Position-level quantities at q, their Jacobians ∂/∂q (last axis n_q) and their
    velocity-squared accelerations q̇ᵀ(∂²/∂q²)q̇ (prefix c), for the vector field.

    G: centres of mass (n_body, 2; m); P: skin points of the elements (n_el, 2; m); eps, eps_dot:
    foam strains (1) and their rates (1/s); D: the foot (2; m); phi: the floor constraint (m);
    M: the mass matrix Σ m J_Gᵀ J_G + diag(0, 0, I); h: the velocity terms Σ m J_Gᵀ c_G.
    """

    G: Float[Array, "n_body 2"]
    JG: Float[Array, "n_body 2 n_q"]
    cG: Float[Array, "n_body 2"]
    P: Float[Array, "n_el 2"]
    JP: Float[Array, "n_el 2 n_q"]
    eps: Float[Array, " n_el"]
    eps_dot: Float[Array, " n_el"]
    Jeps: Float[Array, "n_el n_q"]
    D: Float[Array, " 2"]
    JD: Float[Array, "2 n_q"]
    phi: Float[Array, ""]
    Jphi: Float[Array, " n_q"]
    cphi: Float[Array, ""]
    M: Float[Array, "n_q n_q"]
    h: Float[Array, " n_q"]


class SeatGeometry(eqx.Module):
    """Kinematics of ``SeatOccupant`` (a mixin: it reads ``self.occupant`` and ``self.seat``)."""

    # --- coordinates -----------------------------------------------------------------------------
    @property
    def has_head(self) -> bool:
        return self.occupant.head is not None

    @property
    def has_back_pivot(self) -> bool:
        return self.seat.back_pivot is not None

    @property
    def n_q(self) -> int:
        """Number of generalized coordinates: 5, plus 1 with a head, plus 1 with a pivoting back."""
        return N_Q + int(self.has_head) + int(self.has_back_pivot)

    @property
    def head_index(self) -> int | None:
        return N_Q if self.has_head else None

    @property
    def back_index(self) -> int | None:
        return N_Q + int(self.has_head) if self.has_back_pivot else None

    @property
    def coordinates(self) -> tuple[str, ...]:
        return COORDINATES + ("theta_head",) * self.has_head + ("theta_back",) * self.has_back_pivot

    @property
    def coordinate_units(self) -> tuple[str, ...]:
        return COORDINATE_UNITS + ("rad",) * (self.n_q - N_Q)

    @property
    def point_names(self) -> tuple[str, ...]:
        """Rows of ``points``: A neck, B hip, C knee, D foot, G1–G3 centres of mass, and with a
        head E (top of the head) and G4 (its centre of mass)."""
        return POINTS + HEAD_POINTS * self.has_head

    @property
    def n_bodies(self) -> int:
        """Rigid bodies with mass: torso, femur, shin, [head], [seat back]."""
        return 3 + int(self.has_head) + int(self.has_back_pivot)

    @property
    def n_occupant_bodies(self) -> int:
        return 3 + int(self.has_head)

    # --- the point table -------------------------------------------------------------------------
    def _named_rows(self) -> tuple[str, ...]:
        """Named rows of the point table: G1–G3[, G4], A–D[, E] (``_NAMED`` for the model)."""
        head = self.has_head
        return ("G1", "G2", "G3") + ("G4",) * head + ("A", "B", "C", "D") + ("E",) * head

    def _rows(self) -> dict:
        """Static row indices into the point table: the centres of mass (a slice: the occupant's,
        then the back's), the foot, the named points in ``point_names`` order, the skin
        points (a slice)."""
        named = self._named_rows()
        n_occ = self.n_occupant_bodies
        n_body = self.n_bodies
        # the back's centre of mass sits right after the occupant's: shift the joints behind it
        index = {n: i if i < n_occ else i + n_body - n_occ for i, n in enumerate(named)}
        n_pt = len(named) + n_body - n_occ
        return dict(
            com=slice(0, n_body),
            foot=index["D"],
            named=np.asarray([index[n] for n in self.point_names]),
            skin=slice(n_pt, n_pt + self.seat.n_elements),
        )

    def _element_layout(self) -> dict[str, np.ndarray]:
        """Static per-element one-hot selections of the extended angle table (q[2:], the pan angle,
        the nominal back angle): the segment the element rides on (femur under the pan, torso on
        the back) and its support line's angle, and the sign σ of the segment and support normals
        (n_seg = σ e⊥(θ_seg), n_sup = σ e⊥(φ); +1 on the pan, −1 on the back)."""
        s = self.seat
        na = self.n_q - 2
        nb, nk = s.n_bottom, s.n_back
        back_col = self.back_index - 2 if self.has_back_pivot else na + 1
        eye = np.eye(na + 2)
        return dict(
            seg=eye[[FEMUR] * nb + [TORSO] * nk],
            sup=eye[[na] * nb + [back_col] * nk],
            sign=np.array([1.0] * nb + [-1.0] * nk),
        )

    def _point_table(self) -> tuple[np.ndarray, Array, Array]:
        """(w, α, β) of every point: P = w·B + α·e(θ) + β·e⊥(θ), rows in the order of
        ``_rows`` (centres of mass, joints, skin points), columns q[2:]."""
        o, s = self.occupant, self.seat
        na = self.n_q - 2
        lengths, fracs = [o.length], [o.com_fraction]
        if self.has_head:
            lengths.append(o.head.length[None])
            fracs.append(o.head.com_fraction[None])
        lengths = jnp.concatenate(lengths)
        fracs = jnp.concatenate(fracs)
        n_occ = lengths.shape[0]
        pick = [_NAMED.index(n) for n in self._named_rows()]
        full, frac = _FULL[pick, :n_occ], _FRAC[pick, :n_occ]
        named = jnp.pad(full * lengths + frac * (fracs * lengths), ((0, 0), (0, na - n_occ)))
        w = np.ones(named.shape[0] + int(self.has_back_pivot) + s.n_elements)
        if self.has_back_pivot:  # the back's centre of mass hangs from O: after the occupant's
            back = jnp.zeros((1, na)).at[0, na - 1].set(s.back_pivot.com_distance)
            named = jnp.concatenate([named[: self.n_occupant_bodies], back, named[self.n_occupant_bodies :]])
            w[self.n_occupant_bodies] = 0.0
        # skin points: B + s·e(θ_seg) − h(s)·n_seg, n_seg = σ e⊥(θ_seg)
        lay = self._element_layout()
        onehot = lay["seg"][:, :na]
        stations, heights = self.element_stations()
        alpha = jnp.concatenate([named, onehot * stations[:, None]])
        beta = jnp.concatenate([jnp.zeros_like(named), onehot * (-lay["sign"] * heights)[:, None]])
        return w, alpha, beta

    def _trig(self, q) -> tuple[Array, Array]:
        """cos and sin of (q[2:], pan angle, nominal back angle), each taken once."""
        ang = jnp.concatenate([q[2:], jnp.stack([self.seat.seat_pan_angle, self.seat.seat_back_angle])])
        return jnp.cos(ang), jnp.sin(ang)

    def _frame(self, q):
        """(e, e⊥, w, α, β, positions): the unit vectors e(θ), e⊥(θ) of the extended angle table
        ((na + 2, 2) each), the point table and every row of it at q (m)."""
        na = self.n_q - 2
        c, s = self._trig(q)
        e, ep = jnp.stack([c, s], -1), jnp.stack([-s, c], -1)
        w, alpha, beta = self._point_table()
        return e, ep, w, alpha, beta, w[:, None] * q[:2] + alpha @ e[:na] + beta @ ep[:na]

    def _positions(self, q) -> Float[Array, "n_pt 2"]:
        """Every row of the point table at q (m)."""
        return self._frame(q)[-1]

    def _length_terms(self, p, e, ep):
        """Per element u = P·e⊥(φ), v = cos(θ_seg − φ) and e(θ_seg), e⊥(φ), e(φ) (φ: the support
        line's angle): the length is σ u / v."""
        lay = self._element_layout()
        n_sup, t_sup, e_seg = lay["sup"] @ ep, lay["sup"] @ e, lay["seg"] @ e
        return jnp.sum(p * n_sup, -1), jnp.sum(e_seg * t_sup, -1), e_seg, n_sup, t_sup

    # --- bodies ----------------------------------------------------------------------------------
    def points(self, q: Float[Array, " n_q"]) -> Float[Array, "n_pt 2"]:
        """Positions (m) in the order of ``point_names``: A, B, C, D, G₁, G₂, G₃[, E, G₄]."""
        return self._positions(q)[self._rows()["named"]]

    def com_positions(self, q) -> Float[Array, "n_body 2"]:
        """Centres of mass of the bodies (m): torso, femur, shin[, head][, seat back]."""
        return self._positions(q)[self._rows()["com"]]

    def _extra_bodies(self) -> list:
        return [self.occupant.head] * self.has_head + [self.seat.back_pivot] * self.has_back_pivot

    def body_masses(self) -> Float[Array, " n_body"]:
        o = self.occupant
        if not (self.has_head or self.has_back_pivot):
            return o.mass
        return jnp.concatenate([o.mass, jnp.stack([b.mass for b in self._extra_bodies()])])

    def body_inertias(self) -> Float[Array, " n_body"]:
        """Moments of inertia about each centre of mass (kg m²), in the order of q[2:]."""
        o = self.occupant
        if not (self.has_head or self.has_back_pivot):
            return o.inertia
        return jnp.concatenate([o.inertia, jnp.stack([b.inertia for b in self._extra_bodies()])])

    def com_heights(self, q) -> Float[Array, " n_body"]:
        return self.com_positions(q)[:, 1]

    def base_load(self, q) -> Float[Array, " n_q"]:
        """Σ m_k ∂y_Gk/∂q (kg, kg m): the generalized force per unit base acceleration is −this."""
        return self.body_masses() @ jax.jacfwd(self.com_heights)(q)

    def head_point(self, q) -> Float[Array, " 2"]:
        """The point whose motion is the seat-to-head output (m): the head's centre of mass G₄
        with a head, else the neck point A (the paper's choice)."""
        pts = self.points(q)
        return pts[8] if self.has_head else pts[0]

    # --- support lines ---------------------------------------------------------------------------
    def back_angle(self, q=None) -> Array:
        """Angle of the seat-back line from +x (rad): θ_s, or the coordinate θ_back."""
        if not self.has_back_pivot or q is None:
            return self.seat.seat_back_angle
        return q[self.back_index]

    def support_normals(self, q=None) -> Float[Array, "2 2"]:
        """Unit normals of the pan (up) and back (forward) lines through O (back at q if pivoting)."""
        a, ts = self.seat.seat_pan_angle, self.back_angle(q)
        return jnp.stack([jnp.stack([-jnp.sin(a), jnp.cos(a)]), jnp.stack([jnp.sin(ts), -jnp.cos(ts)])])

    def support_tangents(self, q=None) -> Float[Array, "n_el 2"]:
        """Unit tangent of the support line at each element: pan forward, back upward."""
        a, ts = self.seat.seat_pan_angle, self.back_angle(q)
        s = self.seat
        return jnp.concatenate(
            [jnp.tile(_e(a)[None], (s.n_bottom, 1)), jnp.tile(_e(ts)[None], (s.n_back, 1))]
        )

    # --- foam element stations -------------------------------------------------------------------
    def stations(self) -> tuple[Array, Array]:
        """Element stations s along the femur (bottom) and the torso (back) (m)."""
        s = self.seat
        st = self.element_stations()[0]
        return st[: s.n_bottom], st[s.n_bottom :]

    def element_stations(self) -> tuple[Float[Array, " n_el"], Float[Array, " n_el"]]:
        """Station s (m) of every element along its segment, equally spaced between the seat's
        first and last station, and the body profile h(s) (m) there, bottom first."""
        s = self.seat
        nb, nk = s.n_bottom, s.n_back
        t = np.concatenate([np.linspace(0.0, 1.0, nb), np.linspace(0.0, 1.0, nk)])
        first = jnp.concatenate([jnp.full(nb, s.stations_bottom[0]), jnp.full(nk, s.stations_back[0])])
        last = jnp.concatenate([jnp.full(nb, s.stations_bottom[1]), jnp.full(nk, s.stations_back[1])])
        st = first + t * (last - first)
        npb, npk = s.profile_bottom.shape[-1], s.profile_back.shape[-1]
        n_p = max(npb, npk)
        coeffs = jnp.concatenate(
            [
                jnp.broadcast_to(jnp.pad(s.profile_bottom, (0, n_p - npb)), (nb, n_p)),
                jnp.broadcast_to(jnp.pad(s.profile_back, (0, n_p - npk)), (nk, n_p)),
            ]
        )
        heights = jnp.sum(coeffs * st[:, None] ** np.arange(n_p), axis=1)
        return st, heights

    def body_points(self, q) -> Float[Array, "n_el 2"]:
        """Skin points P = B + s·e_seg − h(s)·n_seg of the elements (m), bottom first."""
        return self._positions(q)[self._rows()["skin"]]

    def element_lengths(self, q) -> Float[Array, " n_el"]:
        """Distance from each skin point to its support line along −n_seg (m)."""
        e, ep, *_, pos = self._frame(q)
        u, v, *_ = self._length_terms(pos[self._rows()["skin"]], e, ep)
        return self._element_layout()["sign"] * u / v

    # --- floor pan -------------------------------------------------------------------------------
    def foot_floor(self, q) -> Float[Array, " 2"]:
        """(x_f, y_f): foot relative to the floor/toe-board corner (m), paper eq. 12f."""
        d = self.points(q)[3]
        return jnp.stack([d[0] - self.seat.floor_corner_x, d[1] + self.seat.floor_depth])

    def constraint(self, q) -> Array:
        """φ(q) (m): zero on the floor pan, positive in free space, negative below the floor."""
        return self._phi_of_foot(self.points(q)[3])

    def _phi_of_foot(self, d):
        s = self.seat
        xf, yf = d[0] - s.floor_corner_x, d[1] + s.floor_depth
        return -s.floor_shape * jnp.sin(s.floor_angle) / yf + yf / jnp.tan(s.floor_angle) - xf

    def _floor_gradient(self, d) -> tuple[Array, Array]:
        """∇_D φ (1) and ∂²φ/∂y_D² (1/m) at the foot D; the other second derivatives vanish."""
        s = self.seat
        yf = d[1] + s.floor_depth
        k1 = s.floor_shape * jnp.sin(s.floor_angle)
        grad = jnp.stack([-jnp.ones_like(yf), k1 / yf**2 + 1.0 / jnp.tan(s.floor_angle)])
        return grad, -2.0 * k1 / yf**3

    def floor_normal_factor(self, q) -> Array:
        """|∇_D φ| (1): the floor's normal force is λ·|∇_D φ| (N)."""
        return jnp.linalg.norm(self._floor_gradient(self.points(q)[3])[0])

    # --- kinematics ------------------------------------------------------------------------------
    def kinematics(self, q, qd) -> Kinematics:
        """``Kinematics`` at (q, q̇), in closed form from the point table (module docstring).

        M and h equal ``mass_matrix`` and ``velocity_terms`` (autodiff of the kinetic
        energy), and every Jacobian and curvature the autodiff of its position-level function;
        the tests check both."""
        nq, na = self.n_q, self.n_q - 2
        rows, lay = self._rows(), self._element_layout()
        e, ep, w, alpha, beta, pos = self._frame(q)
        om = qd[2:]
        # ∂P/∂θ_k = α_k e⊥_k − β_k e_k; ∂P/∂B = w·I
        jac_ang = alpha[:, None, :] * ep[:na].T[None] - beta[:, None, :] * e[:na].T[None]  # (n_pt, 2, na)
        jac = jnp.concatenate([w[:, None, None] * np.eye(2)[None], jac_ang], axis=2)
        curv = -((alpha * om**2) @ e[:na] + (beta * om**2) @ ep[:na])

        # element lengths l = σ u / v, u = P·e⊥(φ), v = cos(θ_seg − φ) (φ: support angle)
        p, jp = pos[rows["skin"]], jac[rows["skin"]]
        u, v, e_seg, n_sup, t_sup = self._length_terms(p, e, ep)  # t_sup = e(φ) = −∂e⊥(φ)/∂φ
        # ∂/∂q of θ_seg and φ (a pivoting back's φ is the coordinate θ_back; the pan's is fixed)
        col_seg = np.pad(lay["seg"][:, :na], ((0, 0), (2, 0)))
        col_sup = np.pad(lay["sup"][:, :na], ((0, 0), (2, 0)))
        ju = jnp.einsum("iaq,ia->iq", jp, n_sup) - jnp.sum(p * t_sup, -1)[:, None] * col_sup
        sin_psi = jnp.sum(e_seg * n_sup, -1)  # sin(θ_seg − φ)
        jv = -sin_psi[:, None] * (col_seg - col_sup)
        scale = lay["sign"] / self.thickness()  # ε = 1 − l/t = 1 − (σ/t)·u/v
        jeps = -scale[:, None] * (ju / v[:, None] - (u / v**2)[:, None] * jv)
        eps = 1.0 - scale * u / v
        eps_dot = jeps @ qd

        # the floor constraint φ(D)
        d, jd, cd = pos[rows["foot"]], jac[rows["foot"]], curv[rows["foot"]]
        grad, phi_yy = self._floor_gradient(d)
        jphi = grad @ jd
        cphi = grad @ cd + phi_yy * (jd[1] @ qd) ** 2

        com = rows["com"]
        jg, cg = jac[com], curv[com]
        nb = self.n_bodies
        jflat = jg.reshape(2 * nb, nq)
        mj = jnp.repeat(self.body_masses(), 2)[:, None] * jflat
        inertia = jnp.concatenate([jnp.zeros(2), self.body_inertias()])
        mass = jflat.T @ mj + jnp.diag(inertia)
        h = mj.T @ cg.reshape(2 * nb)
        return Kinematics(
            G=pos[com],
            JG=jg,
            cG=cg,
            P=p,
            JP=jp,
            eps=eps,
            eps_dot=eps_dot,
            Jeps=jeps,
            D=d,
            JD=jd,
            phi=self._phi_of_foot(d),
            Jphi=jphi,
            cphi=cphi,
            M=mass,
            h=h,
        )
