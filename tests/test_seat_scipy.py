"""Seat-occupant model (see the docs: model/seat) against an independent numpy implementation and scipy.

``NumpySeat`` below re-derives the equations of motion by hand; it reads only parameter values from
a ``jaxseat.SeatOccupant`` and calls none of its methods:

- mass matrix: the closed form of the paper's eq. 9–10 (M₁…M₉), with l₂ = f₁L₁, l₃ = f₂L₂, l₅ = f₃L₃,
  L₂ = l₃ + l₄, L₃ = l₅ + l₆ (f = ``com_fraction``);
- velocity terms h(q, q̇) = Σ m_k J_Gkᵀ a_Gk|_(q̈=0), worked out by hand. Only the segment-angle rates
  appear squared (the paper's printed eq. 12e has θ̇₃² where the derivation gives θ̇₂²);
- gravity in the seat frame with g + z̈ (the base acceleration is an inertial force);
- the floor pan φ = −a sinβ / y_f + y_f cotβ − x_f: gradient (the paper's eq. 11 form, signs checked
  against φ) and q̇ᵀ∇²φ q̇ by hand;
- 14 foam elements: skin point P = B + s e − h(s) n, length L = (P·n_sup)/(n·n_sup) measured along
  −n to the support line through O, ε = (t − L)/t and ∂ε/∂q by hand; stress
  σ = max(σ_e(ε) + Σ s_i, 0) in contact, zero out of contact, σ_e with the C1-linear extension beyond
  ε_max; Prony rates a_i ε̇ − α_i s_i in contact, −α_i s_i out of it; damper c t ε̇ in contact only;
  generalized force −Σ t (A σ + damper) ∂ε/∂q;
- Baumgarte-stabilized constraint B q̈ = −q̇ᵀ∇²φ q̇ − 2a B q̇ − b² φ, solved as the bordered system
  [M Bᵀ; B 0][q̈; μ] = [Q − h; …] (the sign of the model description; μ = −λ of jaxseat, which writes −Bᵀ).

The tests check the hand derivatives against central differences of the hand functions, compare the
pieces and the full right-hand side with ``SeatOccupant.vector_field``, and compare a 2 s driven
trajectory from scipy ``solve_ivp(DOP853)`` with ``jaxseat.integrate``.
The benchmark ``benchmarks/seat_sweep.py`` imports ``NumpySeat`` from here.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import jaxseat as js

N_Q = 5


def _floats(x) -> np.ndarray:
    return np.array(np.asarray(x), dtype=float)


class NumpySeat:
    """Numpy right-hand side of the seat-occupant model in the engine's state y = (q − q*, q̇, s).

    ``model`` supplies parameter values only (fields of ``Occupant``, ``Seat``, ``FoamParams`` and
    the model's own scalars); ``q_star`` is the equilibrium the deviation state refers to.
    """

    def __init__(self, model: js.SeatOccupant, q_star):
        if model.friction != "none" or model.floor_friction:
            raise ValueError("NumpySeat implements friction 'none' without floor friction only")
        occ, seat, foam = model.occupant, model.seat, model.foam
        m1, m2, m3 = _floats(occ.mass)
        i1, i2, i3 = _floats(occ.inertia)
        big_l1, big_l2, big_l3 = _floats(occ.length)
        f1, f2, f3 = _floats(occ.com_fraction)
        l2, l3, l5 = f1 * big_l1, f2 * big_l2, f3 * big_l3
        l4, l6 = big_l2 - l3, big_l3 - l5
        self.lengths = (big_l1, l3 + l4, l5 + l6)
        # Paper's mass constants (eq. 9–10, definitions below eq. 13).
        self.M1 = m1 + m2 + m3
        self.M2 = m1 * l2
        self.M3 = m2 * l3
        self.M4 = m3 * (l3 + l4)
        self.M5 = m3 * l5
        self.M6 = m3 * l5 * (l3 + l4)
        self.M7 = m1 * l2**2 + i1
        self.M8 = m2 * l3**2 + m3 * (l3 + l4) ** 2 + i2
        self.M9 = m3 * l5**2 + i3
        self.gravity = float(np.asarray(model.gravity))

        # floor pan
        self.l_o = float(np.asarray(seat.floor_corner_x))
        self.l_q = float(np.asarray(seat.floor_depth))
        self.a_floor = float(np.asarray(seat.floor_shape))
        beta = float(np.asarray(seat.floor_angle))
        self.a_sin_beta = self.a_floor * math.sin(beta)
        self.cot_beta = 1.0 / math.tan(beta)
        self.baum_a = float(np.asarray(model.baumgarte_a))
        self.baum_b = float(np.asarray(model.baumgarte_b))

        # foam elements: bottom (on the femur, θ₂) first, then back (on the torso, θ₁)
        nb, nk = seat.n_bottom, seat.n_back
        self.nb, self.ne = nb, nb + nk
        sb, sk = _floats(seat.stations_bottom), _floats(seat.stations_back)
        self.s_bot = np.linspace(sb[0], sb[1], nb)
        self.s_back = np.linspace(sk[0], sk[1], nk)

        def profile(coeffs, s):  # ascending powers of s
            return sum(c * s**j for j, c in enumerate(_floats(coeffs)))

        self.h_bot = profile(seat.profile_bottom, self.s_bot)
        self.h_back = profile(seat.profile_back, self.s_back)
        alpha, theta_s = float(np.asarray(seat.seat_pan_angle)), float(np.asarray(seat.seat_back_angle))
        self.n_pan = np.array([-math.sin(alpha), math.cos(alpha)])  # up, away from the pan
        self.n_back = np.array([math.sin(theta_s), -math.cos(theta_s)])  # forward, away from the back
        t_b, t_k = float(np.asarray(seat.foam_thickness_bottom)), float(np.asarray(seat.foam_thickness_back))
        self.thick = np.r_[np.full(nb, t_b), np.full(nk, t_k)]
        area_b, area_k = float(np.asarray(seat.area_bottom)), float(np.asarray(seat.area_back))
        self.area = np.r_[np.full(nb, area_b / nb), np.full(nk, area_k / nk)]
        self.damping = float(np.asarray(seat.damping))

        # foam law
        self.k = _floats(foam.k)
        self.prony_a = _floats(foam.a)
        self.prony_alpha = _floats(foam.alpha)
        self.n_prony = self.prony_a.size
        self.eps_max = float(np.asarray(foam.strain_max))
        self.sig_max = float(self._poly(np.array(self.eps_max)))
        self.slope_max = float(sum(j * kj * self.eps_max ** (j - 1) for j, kj in enumerate(self.k, 1)))
        self.visco = float(np.asarray(model.viscoelastic))

        self.q_star = _floats(q_star)
        self.n_state = 2 * N_Q + self.ne * self.n_prony

    # --- rigid bodies ------------------------------------------------------------------------------
    def mass_matrix(self, q) -> np.ndarray:
        """Closed-form M(q) of the paper's eq. 9–10 (rows/columns ξ, ζ, θ₁, θ₂, θ₃)."""
        s1, c1 = math.sin(q[2]), math.cos(q[2])
        s2, c2 = math.sin(q[3]), math.cos(q[3])
        s3, c3 = math.sin(q[4]), math.cos(q[4])
        m34 = self.M3 + self.M4
        d3 = self.M6 * math.cos(q[3] - q[4])
        return np.array(
            [
                [self.M1, 0.0, -self.M2 * s1, -m34 * s2, -self.M5 * s3],
                [0.0, self.M1, self.M2 * c1, m34 * c2, self.M5 * c3],
                [-self.M2 * s1, self.M2 * c1, self.M7, 0.0, 0.0],
                [-m34 * s2, m34 * c2, 0.0, self.M8, d3],
                [-self.M5 * s3, self.M5 * c3, 0.0, d3, self.M9],
            ]
        )

    def velocity_terms(self, q, qd) -> np.ndarray:
        """h(q, q̇): with r_G = B + Σ d e(θ), the q̈-free acceleration of G is −Σ d e(θ) θ̇²."""
        w1, w2, w3 = qd[2] ** 2, qd[3] ** 2, qd[4] ** 2
        m34 = self.M3 + self.M4
        s23 = math.sin(q[3] - q[4])
        return np.array(
            [
                -(self.M2 * math.cos(q[2]) * w1 + m34 * math.cos(q[3]) * w2 + self.M5 * math.cos(q[4]) * w3),
                -(self.M2 * math.sin(q[2]) * w1 + m34 * math.sin(q[3]) * w2 + self.M5 * math.sin(q[4]) * w3),
                0.0,
                self.M6 * s23 * w3,
                -self.M6 * s23 * w2,
            ]
        )

    def gravity_force(self, q, zdd) -> np.ndarray:
        """−(g + z̈) Σ m_k ∂y_Gk/∂q."""
        gz = self.gravity + zdd
        m34 = self.M3 + self.M4
        return -gz * np.array(
            [0.0, self.M1, self.M2 * math.cos(q[2]), m34 * math.cos(q[3]), self.M5 * math.cos(q[4])]
        )

    # --- floor pan -----------------------------------------------------------------------------------
    def foot_floor(self, q):
        _, big_l2, big_l3 = self.lengths
        xf = -self.l_o + q[0] + big_l2 * math.cos(q[3]) + big_l3 * math.cos(q[4])
        yf = self.l_q + q[1] + big_l2 * math.sin(q[3]) + big_l3 * math.sin(q[4])
        return xf, yf

    def constraint(self, q) -> float:
        xf, yf = self.foot_floor(q)
        return -self.a_sin_beta / yf + yf * self.cot_beta - xf

    def constraint_gradient(self, q) -> np.ndarray:
        """∇φ: ∂φ/∂x_f = −1 and ∂φ/∂y_f = a sinβ/y_f² + cotβ, times ∂(x_f, y_f)/∂q (eq. 11)."""
        _, big_l2, big_l3 = self.lengths
        _, yf = self.foot_floor(q)
        p = self.a_sin_beta / yf**2 + self.cot_beta
        return np.array(
            [
                -1.0,
                p,
                0.0,
                big_l2 * (p * math.cos(q[3]) + math.sin(q[3])),
                big_l3 * (p * math.cos(q[4]) + math.sin(q[4])),
            ]
        )

    def constraint_curvature(self, q, qd) -> float:
        """q̇ᵀ∇²φ q̇ = φ_x ẍ_f° + φ_y ÿ_f° + φ_yy ẏ_f² (° = q̈-free part; φ_xx = φ_xy = 0)."""
        _, big_l2, big_l3 = self.lengths
        _, yf = self.foot_floor(q)
        c2, s2, c3, s3 = math.cos(q[3]), math.sin(q[3]), math.cos(q[4]), math.sin(q[4])
        w2, w3 = qd[3] ** 2, qd[4] ** 2
        xdd = -(big_l2 * c2 * w2 + big_l3 * c3 * w3)
        ydd = -(big_l2 * s2 * w2 + big_l3 * s3 * w3)
        yfd = qd[1] + big_l2 * c2 * qd[3] + big_l3 * c3 * qd[4]
        p = self.a_sin_beta / yf**2 + self.cot_beta
        return -xdd + p * ydd - 2.0 * self.a_sin_beta / yf**3 * yfd**2

    # --- foam elements ------------------------------------------------------------------------------
    def _seg_frames(self, q):
        e1 = np.array([math.cos(q[2]), math.sin(q[2])])
        e2 = np.array([math.cos(q[3]), math.sin(q[3])])
        n1 = np.array([math.sin(q[2]), -math.cos(q[2])])  # torso normal, forward
        n2 = np.array([-math.sin(q[3]), math.cos(q[3])])  # femur normal, up
        return e1, n1, e2, n2

    def skin_points(self, q) -> np.ndarray:
        e1, n1, e2, n2 = self._seg_frames(q)
        hip = np.asarray(q[:2], dtype=float)
        p_bot = hip + self.s_bot[:, None] * e2 - self.h_bot[:, None] * n2
        p_back = hip + self.s_back[:, None] * e1 - self.h_back[:, None] * n1
        return np.concatenate([p_bot, p_back])

    def element_lengths(self, q) -> np.ndarray:
        """L with P − L n on the support line: L = (P·n_sup)/(n·n_sup)."""
        e1, n1, e2, n2 = self._seg_frames(q)
        p = self.skin_points(q)
        nb = self.nb
        return np.r_[(p[:nb] @ self.n_pan) / (n2 @ self.n_pan), (p[nb:] @ self.n_back) / (n1 @ self.n_back)]

    def strains(self, q) -> np.ndarray:
        return (self.thick - self.element_lengths(q)) / self.thick

    def strain_jacobian(self, q):
        """(ε, ∂ε/∂q) by hand: ∂ε/∂q = −(∂L/∂q)/t with L = N/D, ∂L = (∂N − L ∂D)/D.

        Femur (θ₂): ∂P/∂θ₂ = s n₂ + h e₂, ∂n₂/∂θ₂ = −e₂. Torso (θ₁): ∂P/∂θ₁ = −s n₁ − h e₁,
        ∂n₁/∂θ₁ = e₁. P depends on (ξ, ζ) through B only.
        """
        e1, n1, e2, n2 = self._seg_frames(q)
        hip = np.asarray(q[:2], dtype=float)
        nb = self.nb
        jac = np.zeros((self.ne, N_Q))
        lengths = np.empty(self.ne)
        for sl, s, h, e, n, nsup, col, sign in (
            (slice(0, nb), self.s_bot, self.h_bot, e2, n2, self.n_pan, 3, 1.0),
            (slice(nb, self.ne), self.s_back, self.h_back, e1, n1, self.n_back, 2, -1.0),
        ):
            d = n @ nsup
            p = hip + s[:, None] * e - h[:, None] * n
            length = (p @ nsup) / d
            dp = sign * (s * (n @ nsup) + h * (e @ nsup))  # ∂P/∂θ · n_sup
            dd = -sign * (e @ nsup)  # ∂D/∂θ
            lengths[sl] = length
            jac[sl, 0] = nsup[0] / d
            jac[sl, 1] = nsup[1] / d
            jac[sl, col] = (dp - length * dd) / d
        t = self.thick
        return (t - lengths) / t, -jac / t[:, None]

    def elastic_stress(self, eps) -> np.ndarray:
        """σ_e: zero for ε ≤ 0, the polynomial up to ε_max, C1-linear beyond."""
        inside = self._poly(np.clip(eps, 0.0, self.eps_max))
        beyond = self.sig_max + self.slope_max * (eps - self.eps_max)
        return np.where(eps <= 0.0, 0.0, np.where(eps < self.eps_max, inside, beyond))

    def _poly(self, e):
        acc = np.zeros_like(e, dtype=float)
        for kj in self.k[::-1]:
            acc = (acc + kj) * e
        return acc

    # --- dynamics -----------------------------------------------------------------------------------
    def physical(self, y):
        y = np.asarray(y, dtype=float)
        q = self.q_star + y[:N_Q]
        return q, y[N_Q : 2 * N_Q], y[2 * N_Q :].reshape(self.ne, self.n_prony)

    def accelerations(self, q, qd, s, zdd):
        """(q̈, μ, ṡ) from the bordered solve."""
        eps, jac = self.strain_jacobian(q)
        eps_dot = jac @ qd
        contact = eps > 0.0
        raw = self.elastic_stress(eps) + self.visco * s.sum(axis=1)
        sigma = np.where(contact, np.maximum(raw, 0.0), 0.0)
        damper = np.where(contact, self.damping * self.thick * eps_dot, 0.0)
        q_foam = -jac.T @ (self.thick * (self.area * sigma + damper))
        applied = self.gravity_force(q, zdd) + q_foam - self.velocity_terms(q, qd)
        bvec = self.constraint_gradient(q)
        rhs_c = (
            -self.constraint_curvature(q, qd)
            - 2.0 * self.baum_a * (bvec @ qd)
            - self.baum_b**2 * self.constraint(q)
        )
        kkt = np.zeros((N_Q + 1, N_Q + 1))
        kkt[:N_Q, :N_Q] = self.mass_matrix(q)
        kkt[:N_Q, N_Q] = bvec
        kkt[N_Q, :N_Q] = bvec
        sol = np.linalg.solve(kkt, np.r_[applied, rhs_c])
        drive = np.where(contact, eps_dot, 0.0)
        s_dot = self.visco * (self.prony_a[None, :] * drive[:, None] - self.prony_alpha[None, :] * s)
        return sol[:N_Q], sol[N_Q], s_dot

    def rhs(self, t, y, accel: float, omega: float) -> np.ndarray:
        """dy/dt under z̈(t) = accel·sin(ωt)."""
        q, qd, s = self.physical(y)
        qdd, _, s_dot = self.accelerations(q, qd, s, accel * math.sin(omega * t))
        return np.concatenate([qd, qdd, s_dot.ravel()])

    def make_rhs(self, accel: float, freq_hz: float):
        omega = 2.0 * math.pi * freq_hz
        return lambda t, y: self.rhs(t, y, accel, omega)

    # --- output signals (the order of ``SeatOccupant.output_names``) ---------------------------------
    def joint_points(self, q) -> np.ndarray:
        """Neck A, hip B, knee C, foot D (rows) in the seat frame (m)."""
        big_l1, big_l2, big_l3 = self.lengths
        e1, _, e2, _ = self._seg_frames(q)
        e3 = np.array([math.cos(q[4]), math.sin(q[4])])
        hip = np.asarray(q[:2], dtype=float)
        knee = hip + big_l2 * e2
        return np.stack([hip + big_l1 * e1, hip, knee, knee + big_l3 * e3])

    def outputs(self, t, y, accel: float, omega: float) -> np.ndarray:
        """Hip, neck, knee, foot deviations (x, z; m), the angle deviations (rad), the dynamic
        vertical force on the occupant Σ m (ÿ_G + z̈ + g) − M₁g (N) and the fore-aft force
        Σ m ẍ_G (N; the harmonic base moves vertically only)."""
        q, qd, s = self.physical(y)
        zdd = accel * math.sin(omega * t)
        qdd, _, _ = self.accelerations(q, qd, s, zdd)
        m34 = self.M3 + self.M4
        sum_m_ydd = self.M1 * qdd[1]  # Σ m_k ÿ_Gk = ∂/∂t of Σ m_k ẏ_Gk
        for mk, th in ((self.M2, 2), (m34, 3), (self.M5, 4)):
            sum_m_ydd += mk * (math.cos(q[th]) * qdd[th] - math.sin(q[th]) * qd[th] ** 2)
        force = sum_m_ydd + self.M1 * zdd
        sum_m_xdd = self.M1 * qdd[0]  # Σ m_k ẍ_Gk = ∂/∂t of Σ m_k ẋ_Gk
        for mk, th in ((self.M2, 2), (m34, 3), (self.M5, 4)):
            sum_m_xdd += mk * (-math.sin(q[th]) * qdd[th] - math.cos(q[th]) * qd[th] ** 2)
        d = self.joint_points(q) - self.joint_points(self.q_star)
        return np.concatenate([d[1], d[0], d[2], d[3], y[2:N_Q], [force, sum_m_xdd]])


# ------------------------------------------------------------------------------------------------
# fixtures
# ------------------------------------------------------------------------------------------------
# The default equilibrium of the model description (see the docs: model/seat), close enough for
# Newton alone (much cheaper than settling)
Q_DEFAULT = (0.1153, 0.1210, math.radians(110.41), math.radians(7.80), math.radians(-31.90))


@pytest.fixture(scope="module")
def seat():
    """(model with q_guess at the equilibrium, its Equilibrium, the numpy twin).

    Newton from that documented posture; if that does not converge (changed defaults), the full
    ``seat_equilibrium`` (settling + Newton + checks) is used instead.
    """
    newton = eqx.filter_jit(lambda m: m.solve_equilibrium(iterations=30))
    aux = newton(js.SeatOccupant(q_guess=Q_DEFAULT))
    if not float(aux.residual) < 1e-8:
        rep = js.seat_equilibrium(js.SeatOccupant())
        assert rep.stable
        aux = newton(js.SeatOccupant(q_guess=rep.q))
    assert float(aux.residual) < 1e-8
    model = js.SeatOccupant(q_guess=aux.q)
    return model, aux, NumpySeat(model, np.asarray(aux.q))


def _random_q(rng, q_star, scale):
    return q_star + rng.uniform(-scale, scale, N_Q)


def _central_diff(f, x, h):
    x = np.asarray(x, dtype=float)
    cols = []
    for i in range(x.size):
        dx = np.zeros_like(x)
        dx[i] = h
        cols.append((np.asarray(f(x + dx)) - np.asarray(f(x - dx))) / (2 * h))
    return np.stack(cols, axis=-1)


# ------------------------------------------------------------------------------------------------
# the hand derivatives are self-consistent (no jaxseat involved)
# ------------------------------------------------------------------------------------------------
def test_hand_derivatives_match_central_differences(seat):
    _, _, ns = seat
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = _random_q(rng, ns.q_star, 2e-2)
        qd = rng.normal(0, 0.5, N_Q)
        eps, jac = ns.strain_jacobian(q)
        np.testing.assert_allclose(eps, ns.strains(q), rtol=0, atol=1e-14)
        np.testing.assert_allclose(jac, _central_diff(ns.strains, q, 1e-6), rtol=0, atol=1e-7)
        grad = ns.constraint_gradient(q)
        np.testing.assert_allclose(grad, _central_diff(ns.constraint, q, 1e-6), rtol=0, atol=1e-8)
        # q̇ᵀ∇²φ q̇ as the directional derivative of ∇φ·q̇ along q̇
        curv_fd = (ns.constraint_gradient(q + 1e-6 * qd) - ns.constraint_gradient(q - 1e-6 * qd)) @ qd / 2e-6
        np.testing.assert_allclose(ns.constraint_curvature(q, qd), curv_fd, rtol=1e-6, atol=1e-8)

        # Lagrange: h = Ṁ q̇ − ∂T/∂q with T = ½ q̇ᵀ M q̇ (from the closed-form M only)
        def kinetic(qq, qd=qd):
            return 0.5 * qd @ ns.mass_matrix(qq) @ qd

        m_dot = (ns.mass_matrix(q + 1e-6 * qd) - ns.mass_matrix(q - 1e-6 * qd)) / 2e-6
        h_fd = m_dot @ qd - _central_diff(kinetic, q, 1e-6)
        np.testing.assert_allclose(ns.velocity_terms(q, qd), h_fd, rtol=0, atol=1e-7)

        # gravity is −∇U_g with U_g = g Σ m y_G = g (M₁ζ + M₂ sinθ₁ + (M₃ + M₄) sinθ₂ + M₅ sinθ₃)
        def u_grav(qq):
            m34 = ns.M3 + ns.M4
            return ns.gravity * (
                ns.M1 * qq[1] + ns.M2 * math.sin(qq[2]) + m34 * math.sin(qq[3]) + ns.M5 * math.sin(qq[4])
            )

        np.testing.assert_allclose(ns.gravity_force(q, 0.0), -_central_diff(u_grav, q, 1e-6), atol=1e-6)


def test_static_equilibrium_in_numpy(seat):
    """jaxseat's q* is an equilibrium of the numpy equations: q̈ = 0 at rest with z̈ = 0."""
    _, aux, ns = seat
    y0 = np.zeros(ns.n_state)
    dy = ns.rhs(0.0, y0, 0.0, 1.0)
    assert abs(ns.constraint(ns.q_star)) < 1e-12
    assert np.max(np.abs(dy[N_Q : 2 * N_Q])) < 1e-8
    q, qd, s = ns.physical(y0)
    _, mu, _ = ns.accelerations(q, qd, s, 0.0)
    np.testing.assert_allclose(-mu, float(aux.lam), rtol=1e-8)  # μ = −λ (sign convention)
    # a real drive moves it
    assert np.max(np.abs(ns.rhs(0.01, y0, 0.5, 2 * math.pi * 6.25)[N_Q : 2 * N_Q])) > 1e-3


# ------------------------------------------------------------------------------------------------
# pieces and full right-hand side against jaxseat
# ------------------------------------------------------------------------------------------------
def test_pieces_match_jaxseat(seat):
    model, _, ns = seat
    rng = np.random.default_rng(2)

    @eqx.filter_jit
    def pieces(m, q, qd):
        kin = m.kinematics(q, qd)
        return (
            m.mass_matrix(q),
            m.velocity_terms(q, qd),
            m.element_strains(q),
            kin.Jeps,
            m.constraint(q),
            jax.grad(m.constraint)(q),
            kin.cphi,
            kin.M,
            kin.h,
        )

    for _ in range(5):
        q = _random_q(rng, ns.q_star, 2e-2)
        qd = rng.normal(0, 1.0, N_Q)
        mm, h, eps, jeps, phi, gphi, cphi, mk, hk = (np.asarray(x) for x in pieces(model, q, qd))
        np.testing.assert_allclose(mm, ns.mass_matrix(q), rtol=0, atol=1e-13)
        np.testing.assert_allclose(mk, ns.mass_matrix(q), rtol=0, atol=1e-13)
        np.testing.assert_allclose(h, ns.velocity_terms(q, qd), rtol=0, atol=1e-12)
        np.testing.assert_allclose(hk, ns.velocity_terms(q, qd), rtol=0, atol=1e-12)
        e_np, j_np = ns.strain_jacobian(q)
        np.testing.assert_allclose(eps, e_np, rtol=0, atol=1e-13)
        np.testing.assert_allclose(jeps, j_np, rtol=0, atol=1e-11)
        np.testing.assert_allclose(phi, ns.constraint(q), rtol=0, atol=1e-14)
        np.testing.assert_allclose(gphi, ns.constraint_gradient(q), rtol=0, atol=1e-13)
        np.testing.assert_allclose(cphi, ns.constraint_curvature(q, qd), rtol=1e-12, atol=1e-12)


def _random_states(rng, ns, n):
    """Engine states near equilibrium, plus deliberately harsh ones (lift-off, ε > ε_max, σ < 0)."""
    states = []
    for i in range(n):
        y = np.zeros(ns.n_state)
        y[:N_Q] = rng.uniform(-1e-3, 1e-3, N_Q)
        y[N_Q : 2 * N_Q] = rng.normal(0, 0.05, N_Q) * np.array([1, 1, 0.5, 0.5, 0.5])
        y[2 * N_Q :] = rng.normal(0, 300.0, ns.ne * ns.n_prony)
        if i == n - 3:  # hip sinks 7 mm: the front-most bottom element beyond ε_max
            y[1] = -7e-3
        if i == n - 2:  # hip rises 5 mm and moves forward: lift-off of several elements
            y[0], y[1] = 4e-3, 5e-3
        if i == n - 1:  # strongly negative Prony stress: total stress clipped at zero somewhere
            y[2 * N_Q :] = -rng.uniform(0, 3e4, ns.ne * ns.n_prony)
        states.append(y)
    return states


def test_vector_field_matches_numpy(seat):
    model, aux, ns = seat
    rng = np.random.default_rng(3)
    vf = eqx.filter_jit(lambda m, t, y, d, a: m.vector_field(t, y, d, a))
    seen_liftoff = seen_over = seen_clip = 0
    for y in _random_states(rng, ns, 10):
        t = rng.uniform(0.05, 2.0)
        freq, accel = rng.uniform(2.0, 16.0), rng.uniform(0.1, 2.0)
        drive = js.Harmonic(jnp.asarray(freq), jnp.asarray(accel))
        ref = np.asarray(vf(model, jnp.asarray(t), jnp.asarray(y), drive, aux))
        got = ns.rhs(t, y, accel, 2 * math.pi * freq)
        assert np.all(np.isfinite(got))
        np.testing.assert_array_equal(got[:N_Q], ref[:N_Q])
        for block in (slice(N_Q, 2 * N_Q), slice(2 * N_Q, None)):
            scale = np.max(np.abs(ref[block]))
            assert scale > 0
            assert np.max(np.abs(got[block] - ref[block])) <= 1e-9 * scale
            np.testing.assert_allclose(got[block], ref[block], rtol=1e-9, atol=1e-12 * scale)
        q, _, s = ns.physical(y)
        eps = ns.strains(q)
        seen_liftoff += int(np.any(eps <= 0))
        seen_over += int(np.any(eps > ns.eps_max))
        raw = ns.elastic_stress(eps) + s.sum(axis=1)
        seen_clip += int(np.any((eps > 0) & (raw < 0)))
    # the harsh states exercised every branch of the foam law
    assert seen_liftoff and seen_over and seen_clip


def test_outputs_match_jaxseat(seat):
    model, aux, ns = seat
    rng = np.random.default_rng(5)
    out = eqx.filter_jit(lambda m, t, y, d, a: m.outputs(t, y, d, a))
    for y in _random_states(rng, ns, 4)[:-3]:
        t, freq, accel = rng.uniform(0.05, 2.0), rng.uniform(2.0, 16.0), rng.uniform(0.1, 2.0)
        drive = js.Harmonic(jnp.asarray(freq), jnp.asarray(accel))
        ref = np.asarray(out(model, jnp.asarray(t), jnp.asarray(y), drive, aux))
        got = ns.outputs(t, y, accel, 2 * math.pi * freq)
        assert ref.shape == got.shape == (len(model.output_names),)
        np.testing.assert_allclose(got[:-2], ref[:-2], rtol=1e-10, atol=1e-15)
        np.testing.assert_allclose(got[-2:], ref[-2:], rtol=1e-9, atol=1e-9)  # force_z, force_x
        assert abs(ref[-2]) > 1.0 and abs(ref[-1]) > 1.0  # the random velocities load the seat


# ------------------------------------------------------------------------------------------------
# driven trajectory: scipy DOP853 against jaxseat.integrate
# ------------------------------------------------------------------------------------------------
def test_driven_trajectory_matches_scipy(seat):
    model, aux, ns = seat
    freq, accel, t1 = 6.25, 0.05 * 9.81, 2.0
    rng = np.random.default_rng(4)
    y0 = np.zeros(ns.n_state)
    y0[:N_Q] = rng.uniform(-5e-4, 5e-4, N_Q)
    y0[N_Q : 2 * N_Q] = rng.normal(0, 0.01, N_Q)
    ts = np.arange(400) * (t1 / 400)

    sol = solve_ivp(
        ns.make_rhs(accel, freq), (0.0, t1), y0, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=ts
    )
    assert sol.success
    ys_sp = sol.y.T

    settings = js.SteadyStateSettings(rtol=1e-10, atol=1e-12)
    drive = js.Harmonic(jnp.asarray(freq), jnp.asarray(accel))
    run = eqx.filter_jit(lambda m, d, y, a, tt: js.integrate(m, d, y, t1, settings, a, tt))
    ys_jx, _, status, _ = run(model, drive, jnp.asarray(y0), aux, jnp.asarray(ts))
    assert int(status) == js.Status.OK
    ys_jx = np.asarray(ys_jx)

    for i in (0, 1):  # hip ξ, ζ (deviations from q*)
        excursion = np.ptp(ys_sp[:, i])
        assert excursion > 1e-4  # the drive and the perturbation move the hip
        err = np.max(np.abs(ys_sp[:, i] - ys_jx[:, i]))
        assert err <= 1e-6 * excursion, (i, err, excursion)
    # the whole state agrees too (angles, velocities, Prony states), each relative to its range
    span = np.ptp(ys_sp, axis=0) + 1e-12
    assert np.max(np.abs(ys_sp - ys_jx) / span) < 1e-5
