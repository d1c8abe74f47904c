"""Statics and linearization of the seat-occupant model: the equilibrium equations and their Newton
solve, the constraint tangent space, the reduced mass/stiffness/damping matrices, the undamped
modes, the slowest free decay time and the vector field's Jacobian columns of the Prony states.
Works for any number of coordinates (head, pivoting back).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ..engine import IterationState, iterate, lu_factor, lu_solve, solve_small
from ..foam import prony_rate


def reduced_eigen(m_r, k_r):
    """Eigenvalues ω² (ascending) and M_r-normalized eigenvectors of K_r φ = ω² M_r φ."""
    li = jnp.linalg.inv(jnp.linalg.cholesky(m_r))
    lam, v = jnp.linalg.eigh(li @ k_r @ li.T)
    return lam, li.T @ v


RESIDUAL_RTOL = 1e-10  # converged: residual ≤ RESIDUAL_RTOL × the model's force scale


class Equilibrium(eqx.Module):
    """Static equilibrium: q* (m, rad), the constraint multiplier λ (N, floor force = λ·|∇_D φ|),
    the norm of the residual of the equilibrium equations (N, N m) and the bound it must meet
    (N, N m; ``None``: only finiteness is known)."""

    q: Float[Array, " n_q"]
    lam: Float[Array, ""]
    residual: Float[Array, ""]
    tolerance: Float[Array, ""] | None = None

    @property
    def converged(self) -> Array:
        """Whether the residual is finite and within ``tolerance`` (a bool array; works under jit)."""
        ok = jnp.isfinite(self.residual) & jnp.all(jnp.isfinite(self.q))
        return ok if self.tolerance is None else ok & (self.residual <= self.tolerance)


class SeatLinearization(eqx.Module):
    """Equilibrium, tangent space, reduced matrices and modes of ``SeatOccupant`` (a mixin)."""

    def potential_gradient(self, q, kin=None) -> Float[Array, " n_q"]:
        """∇U (N, N m): gravity, elastic foam and the neck and pin springs, in closed form from
        ``kinematics`` (the tests check it against autodiff of ``potential_energy``)."""
        rest = jnp.zeros_like(q)
        kin = self.kinematics(q, rest) if kin is None else kin
        s0 = jnp.zeros((self.seat.n_elements, self.foam.n_prony), q.dtype)
        _, q_foam = self.foam_forces(kin, s0)
        grad = self.gravity * (self.body_masses() @ kin.JG[:, 1]) - q_foam
        if self.has_head or self.has_back_pivot:
            grad = grad - self.joint_forces(q, rest)
        return grad

    def force_scale(self) -> Array:
        """The scale of the equilibrium equations (N, N m as N): the weight g·Σm plus each joint
        spring's moment at 1 rad, so that a stiff pin's round-off counts as converged."""
        scale = self.gravity * jnp.sum(self.body_masses())
        for _, k, _, _ in self._joint_axes():
            scale = scale + k
        return scale

    def static_residual(self, x: Float[Array, " n_q+1"]) -> Float[Array, " n_q+1"]:
        """Equilibrium equations in x = (q, λ): [∇U − λ∇φ − Q_fric; φ] (N, N m; m); of the
        friction models only "paper" (constant directions) acts at rest."""
        nq = self.n_q
        q, lam = x[:nq], x[nq]
        rest = jnp.zeros_like(q)
        kin = self.kinematics(q, rest)
        r = self.potential_gradient(q, kin) - lam * kin.Jphi
        if self.friction == "paper":
            forces, _ = self.foam_forces(kin, jnp.zeros((self.seat.n_elements, self.foam.n_prony), q.dtype))
            r = r - self.seat_friction(q, rest, kin, forces)
        return jnp.concatenate([r, kin.phi[None]])

    def solve_equilibrium(self, q0=None, lam0=None, iterations: int | None = None) -> Equilibrium:
        """Newton's method on ``static_residual`` from q0 (default ``q_guess``)."""
        nq = self.n_q
        q0 = self.q_guess if q0 is None else q0
        if lam0 is None:  # least-squares multiplier at q0
            kin = self.kinematics(q0, jnp.zeros_like(q0))
            lam0 = kin.Jphi @ self.potential_gradient(q0, kin) / (kin.Jphi @ kin.Jphi)
        x0 = jnp.concatenate([q0, jnp.atleast_1d(lam0)])
        n = self.newton_iterations if iterations is None else iterations

        def step(s: IterationState):
            jac, r = jax.jacfwd(lambda z: (self.static_residual(z),) * 2, has_aux=True)(s.x)
            return s.x - solve_small(jac, r), False, True, s.info

        x = iterate(step, x0, (), n, fixed=True).x  # n steps: reverse-mode differentiable
        r = self.static_residual(x)
        return Equilibrium(
            q=x[:nq],
            lam=x[nq],
            residual=jnp.linalg.norm(r[:nq]) + 0.0 * r[nq],
            tolerance=RESIDUAL_RTOL * self.force_scale(),
        )

    def tangent_basis(self, q) -> Float[Array, "n_q n_q-1"]:
        """Orthonormal basis of the constraint tangent space (null space of ∇φ), differentiable.

        A Householder reflection maps e_ξ onto ±∇φ/|∇φ|; its other columns span the complement.
        ∂φ/∂ξ = −1 always (φ contains −x_f), so the reflection is well conditioned.
        """
        nq = self.n_q
        bvec = jax.grad(self.constraint)(q)
        u = bvec / jnp.linalg.norm(bvec)
        v = u + jnp.sign(u[0]) * jnp.eye(nq)[0]
        house = jnp.eye(nq) - 2.0 * jnp.outer(v, v) / (v @ v)
        return house[:, 1:]

    def damping_matrix(self, q) -> Float[Array, "n_q n_q"]:
        """Viscous matrix of the contacting element dampers and the neck/pin dampers at q."""
        jac = jax.jacfwd(self.element_strains)(q)
        contact = (self.element_strains(q) > 0).astype(q.dtype)
        c = jac.T @ ((self.seat.damping * self.thickness() ** 2 * contact)[:, None] * jac)
        if self.has_head or self.has_back_pivot:
            c = c + self.joint_damping_matrix()
        return c

    def reduced_matrices(self, eq: Equilibrium, prony_modulus=0.0):
        """Undamped linearization on the constraint tangent space: (M_r, K_r, C_r, N).

        K_r = Nᵀ(∇²U − λ∇²φ)N plus, with ``prony_modulus`` E_v (Pa) on contacting elements,
        Nᵀ J_εᵀ diag(A t E_v) J_ε N; C_r holds the element (and joint) dampers; N the tangent basis.
        """
        q = eq.q
        basis = self.tangent_basis(q)
        hess = jax.hessian(self.potential_energy)(q) - eq.lam * jax.hessian(self.constraint)(q)
        jac = jax.jacfwd(self.element_strains)(q)
        eps = self.element_strains(q)
        contact = (eps > 0).astype(q.dtype)
        at = self.element_areas() * self.thickness()
        k_v = jac.T @ ((at * prony_modulus * contact)[:, None] * jac)
        c = self.damping_matrix(q)
        mass = self.mass_matrix(q)
        return basis.T @ mass @ basis, basis.T @ (hess + k_v) @ basis, basis.T @ c @ basis, basis

    def modes(self, eq: Equilibrium, prony_modulus=0.0):
        """Undamped natural frequencies (Hz, ascending) and mode shapes (n_q × n_modes, in q).

        Shapes are mass-normalized on the tangent space and signed so that their largest
        component is positive. Frequencies are NaN for a non-positive stiffness eigenvalue.
        """
        m_r, k_r, _, basis = self.reduced_matrices(eq, prony_modulus)
        lam, phi = reduced_eigen(m_r, k_r)
        shapes = basis @ phi
        big = jnp.take_along_axis(shapes, jnp.argmax(jnp.abs(shapes), axis=0)[None], axis=0)
        shapes = shapes * jnp.sign(big)
        freqs = jnp.where(lam > 0, jnp.sqrt(jnp.abs(lam)), jnp.nan) / (2 * jnp.pi)
        return freqs, shapes

    def instantaneous_prony_modulus(self) -> Array:
        """Σ a_i (Pa): the Prony stiffness of a fast strain step (31.4 kPa for Table 1)."""
        return jnp.sum(self.foam.a)

    def relaxation_time(self, aux: Equilibrium | None = None) -> Array:
        """Slowest free decay time (s) about equilibrium.

        Mechanical part: the slowest modal decay 2·m_k/c_k of the undamped modes with the dampers
        projected on them (and the Prony loss neglected). Viscoelastic part: the slowest rate of
        the quasi-static creep problem, in which the tangent-space stiffness balances the Prony
        stresses: ε = −C·S with C = J N K_r⁻¹ Nᵀ Jᵀ diag(A t), S the per-element Prony sum.
        """
        eq = self.prepare() if aux is None else aux
        m_r, k_r, c_r, basis = self.reduced_matrices(eq)
        _, phi = reduced_eigen(m_r, k_r)  # mass-normalized
        decay = 0.5 * jnp.diag(phi.T @ c_r @ phi)  # ζω per mode (1/s)
        mech = 1.0 / jnp.maximum(jnp.min(decay), 1e-6)

        foam = self.foam
        jac = jax.jacfwd(self.element_strains)(eq.q) @ basis
        contact = (self.element_strains(eq.q) > 0).astype(eq.q.dtype)
        jac = jac * contact[:, None]
        at = self.element_areas() * self.thickness()
        comp = jac @ solve_small(k_r, jac.T) * at[None, :]  # (n_el, n_el): strain per Pa
        ne, npr = comp.shape[0], foam.n_prony
        a, al = foam.a, foam.alpha
        # ṡ_j = a_j ε̇ − α_j s_j with ε̇ = −C Ṡ, Ṡ = Σ_j ṡ_j  ⇒  Ṡ = −(I + ΣaC)⁻¹ Σ_k α_k s_k
        inv = solve_small(jnp.eye(ne) + jnp.sum(a) * comp, jnp.eye(ne))
        blocks = [
            [jnp.eye(ne) * al[j] * (j == k) - a[j] * comp @ inv * al[k] for k in range(npr)]
            for j in range(npr)
        ]
        rate_m = jnp.block(blocks)
        lu = lu_factor(rate_m)

        def power_step(_, vg):
            w = lu_solve(lu, vg[0])
            g = jnp.linalg.norm(w)
            return w / g, g

        v0 = jnp.ones(ne * npr) / jnp.sqrt(ne * npr)
        _, growth = jax.lax.fori_loop(0, 100, power_step, (v0, jnp.ones(())))
        creep = jnp.where(self.viscoelastic > 0, growth, 0.0)
        return jnp.maximum(mech, creep)

    def internal_state_jacobian(self, t, y, drive, aux: Equilibrium) -> Float[Array, "n n_s"]:
        """∂f/∂s of ``vector_field`` (the Prony states' columns), by forward mode through the
        foam forces, the friction and the bordered solve only: the kinematics (mass matrix, strain
        Jacobians) do not depend on s and are evaluated once, without tangents."""
        q, qd, s = self.unpack(y, aux)
        zdd, xdd = self.base_accelerations(drive, t)
        kin = self.kinematics(q, qd)

        def rates(s_flat):
            s_el = s_flat.reshape(s.shape)
            qdd = self.accelerations(q, qd, s_el, zdd, kin, xdd)[0]
            s_dot = self.viscoelastic * prony_rate(self.foam, kin.eps, kin.eps_dot, s_el)
            return jnp.concatenate([jnp.zeros_like(qd), qdd, s_dot.reshape(-1)])

        return jax.jacfwd(rates)(s.reshape(-1))
