"""Single-degree-of-freedom foam-block system (paper eq. 15, docs: model/foam_block).

A rigid block of mass m rests on a foam cube of height H and area A on a base moving with z(t):
m·ẍ = A·σ(ε, s) − c·ẋ − m·g − m·z̈(t), with ε = (H − x)/H. The state is deviation-based,
y = (u, u̇, s_1..s_N) with u = x − x_eq (m), u̇ (m/s) and the Prony states s_i (Pa), which keeps the
absolute solver tolerance meaningful for small vibration amplitudes.
"""

from __future__ import annotations

from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..engine import G, Harmonic, check_field
from ..foam import FoamParams, elastic_stress, prony_rate, table1, tangent_modulus, total_stress
from ..models import FoamContactModel

BLOCK_SIDE = 0.0762  # m, the paper's 3-inch cube


class FoamBlock(FoamContactModel):
    """Foam-block model parameters (a pytree; every field may carry a batch dimension).

    Attributes:
        mass: block mass m (kg), > 0.
        damping: linear damper c (N s/m), ≥ 0; default 10. The paper does not publish c;
            ``jaxseat reproduce`` sets 15, which reproduces its curves (docs: model/foam_block).
        foam: foam law parameters.
        area: loaded foam area A (m²).
        height: free foam height H (m).
        viscoelastic: 1.0 keeps the Prony terms, 0.0 drops them (elastic + damper model). A float
            rather than a Python bool, so both variants share one compiled program.
        gravity: m/s².
    """

    mass: Float[Array, ""]
    damping: Float[Array, ""]
    foam: FoamParams
    area: Float[Array, ""]
    height: Float[Array, ""]
    viscoelastic: Float[Array, ""]
    gravity: Float[Array, ""]

    output_names: ClassVar[tuple[str, ...]] = ("displacement",)
    output_units: ClassVar[tuple[str, ...]] = ("m",)

    def __init__(
        self,
        mass: ArrayLike,
        damping: ArrayLike = 10.0,
        foam: FoamParams | None = None,
        area: ArrayLike = BLOCK_SIDE**2,
        height: ArrayLike = BLOCK_SIDE,
        viscoelastic: ArrayLike = False,
        gravity: ArrayLike = G,
    ):
        self.mass = jnp.asarray(mass, dtype=float)
        self.damping = jnp.asarray(damping, dtype=float)
        self.foam = table1() if foam is None else foam
        self.area = jnp.asarray(area, dtype=float)
        self.height = jnp.asarray(height, dtype=float)
        self.viscoelastic = jnp.asarray(viscoelastic, dtype=float)
        self.gravity = jnp.asarray(gravity, dtype=float)

    def __check_init__(self):
        pos, fin = (lambda x: np.isfinite(x) & (x > 0)), (lambda x: np.isfinite(x) & (x >= 0))
        for name, ok, rule, unit in (
            ("mass", pos, "> 0", "kg"),
            ("damping", fin, ">= 0", "N s/m"),
            ("area", pos, "> 0", "m^2"),
            ("height", pos, "> 0", "m"),
            ("gravity", fin, ">= 0", "m/s^2"),
            ("viscoelastic", lambda v: (v >= 0) & (v <= 1), "in [0, 1] (1 keeps the Prony terms)", ""),
        ):
            key = f"foam_block.{name}" if name not in ("gravity",) else ""
            check_field("FoamBlock", name, getattr(self, name), ok, rule, unit, key)

    # --- statics -------------------------------------------------------------------------------
    def equilibrium_strain(self) -> Float[Array, ""]:
        """Static compression ε₀ solving A·σ_e(ε₀) = m·g (Prony states at rest are zero).

        Safeguarded Newton: bisection on [0, ε_max] brackets the root, Newton polishes it. Returns
        NaN if m·g exceeds what the valid range can carry (see ``check_equilibrium``).
        """
        target = self.mass * self.gravity / self.area
        foam = self.foam

        def f(e):
            return elastic_stress(foam, e) - target

        def bisect(_, lohi):
            lo, hi = lohi
            mid = 0.5 * (lo + hi)
            pos = f(mid) > 0
            return jnp.where(pos, lo, mid), jnp.where(pos, mid, hi)

        lo, hi = jax.lax.fori_loop(0, 40, bisect, (jnp.zeros_like(target), foam.strain_max + 0 * target))
        e = 0.5 * (lo + hi)
        for _ in range(4):  # Newton polish: quadratic convergence from a 1e-12-wide bracket
            e = e - f(e) / tangent_modulus(foam, e)
        ok = (f(foam.strain_max) >= 0) & (target > 0)
        return jnp.where(ok, e, jnp.nan)

    def natural_frequency_elastic(self) -> Float[Array, ""]:
        """Linearized elastic-only natural frequency (1/2π)·√(A·σ_e′(ε₀)/(H·m)) in Hz (Fig. 7)."""
        e0 = self.equilibrium_strain()
        k = self.area * tangent_modulus(self.foam, e0) / self.height
        return jnp.sqrt(k / self.mass) / (2 * jnp.pi)

    def state_matrix(self) -> Float[Array, "n n"]:
        """Jacobian of the unforced vector field at equilibrium (incl. Prony states)."""
        aux = self.prepare()
        y0 = self.initial_state(aux)
        still = Harmonic(jnp.asarray(1.0), jnp.asarray(0.0))
        return jax.jacfwd(lambda y: self.vector_field(0.0, y, still, aux))(y0)

    # --- engine interface ----------------------------------------------------------------------
    def prepare(self):
        return self.equilibrium_strain()

    def initial_state(self, aux) -> Float[Array, " n"]:
        return jnp.zeros(2 + self.foam.n_prony) + 0.0 * aux

    def strains(self, y, aux) -> Float[Array, " 1"]:
        return (aux - y[0] / self.height)[None]

    def relaxation_time(self, aux=None) -> Float[Array, ""]:
        """Slowest free decay time (s) about equilibrium: max of the oscillation envelope 2m/c and,
        with the Prony terms, the quasi-static creep time. ``aux`` is ``prepare``'s ε₀.

        Creep is slow enough that inertia and the damper drop out: the block then satisfies
        σ_e′(ε₀)·δε + Σ s_i = 0, so ṡ = −M s with M = diag(α) − a αᵀ/(E + Σa), E = σ_e′(ε₀).
        Its slowest rate (closed form for up to two Prony terms, power iteration on M⁻¹ beyond)
        matches the full state matrix to 2 % (e.g. 28 s at 1.83 kg on Table 1, where E is
        smallest, not 1/α₂ = 9.7 s).
        """
        eps0 = self.prepare() if aux is None else aux
        c_pos = jnp.where(self.damping > 0, self.damping, 1.0)
        mech = jnp.where(self.damping > 0, 2 * self.mass / c_pos, 0.0)
        foam = self.foam
        modulus = tangent_modulus(foam, eps0)
        a, al = foam.a, foam.alpha
        m = jnp.diag(al) - jnp.outer(a, al) / (modulus + jnp.sum(a))
        n = al.shape[0]
        if n == 1:
            rate = m[0, 0]
        elif n == 2:  # closed form: smaller root of λ² − tr·λ + det
            tr, det = m[0, 0] + m[1, 1], m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
            disc = jnp.sqrt(jnp.maximum(0.25 * tr**2 - det, 0.0))
            rate = 0.5 * tr - disc
        else:  # power iteration on M⁻¹: its growth factor → 1/(slowest rate)

            def power_step(_, vg):
                w = jnp.linalg.solve(m, vg[0])
                g = jnp.linalg.norm(w)
                return w / g, g

            v0 = jnp.ones_like(al) / jnp.sqrt(n)
            _, growth = jax.lax.fori_loop(0, 200, power_step, (v0, jnp.ones((), al.dtype)))
            rate = 1.0 / growth
        creep = jnp.where(self.viscoelastic > 0, 1.0 / rate, 0.0)
        return jnp.maximum(mech, creep)

    def strain_max(self) -> Float[Array, ""]:
        return self.foam.strain_max

    def state_structure(self) -> tuple[int, int]:
        """y = (u, u̇, s): one coordinate, its velocity, and the Prony states (diagonal rates)."""
        return (1, self.foam.n_prony)

    def vector_field(self, t, y, drive: Harmonic, aux) -> Float[Array, " n"]:
        u, v, s = y[0], y[1], y[2:]
        eps = aux - u / self.height
        eps_dot = -v / self.height
        force = self.area * total_stress(self.foam, eps, s)
        acc = (force - self.damping * v) / self.mass - self.gravity - drive.acceleration(t)
        # With viscoelastic = 0 the Prony states are never driven and stay exactly zero.
        s_dot = self.viscoelastic * prony_rate(self.foam, eps, eps_dot, s)
        return jnp.concatenate([jnp.stack([v, acc]), s_dot])

    def outputs(self, t, y, drive: Harmonic, aux) -> Float[Array, " 1"]:
        return y[:1]
