"""Uniaxial constitutive law of polyurethane foam (docs/model/foam.md).

Stress is the sum of a polynomial elastic part and a Prony-series hereditary part carried as
internal states ``s_i`` with ``ds_i/dt = a_i * deps/dt - alpha_i * s_i``. All functions are pure and
work under ``jit``, ``vmap`` and ``grad``. Units: Pa, 1/s, strain dimensionless (compression > 0).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool, Float

# Table 1 of the seed paper (Puri's identification on a 76.2 mm cube, 152 s single cycle).
TABLE1_K = (2.43e4, 4.24e5, -8.17e6, 5.90e7, -2.32e8, 5.39e8, -7.39e8, 5.54e8, -1.75e8)
TABLE1_A = (3.26e4, -1.16e3)
TABLE1_ALPHA = (0.419, 0.1026)
DEFAULT_STRAIN_MAX = 0.70


class FoamParams(eqx.Module):
    """Foam parameters: a pytree, so it can be vmapped, differentiated and sharded.

    Attributes:
        k: polynomial coefficients k_1..k_M of the elastic stress (Pa), k_1 first.
        a: Prony moduli a_i (Pa).
        alpha: Prony decay rates alpha_i (1/s).
        strain_max: upper end of the valid polynomial range; beyond it the elastic stress is
            continued linearly with value and slope matched (C1) and results are flagged.
    """

    k: Float[Array, " M"]
    a: Float[Array, " N"]
    alpha: Float[Array, " N"]
    strain_max: Float[Array, ""]

    def __init__(
        self, k: ArrayLike, a: ArrayLike, alpha: ArrayLike, strain_max: ArrayLike = DEFAULT_STRAIN_MAX
    ):
        self.k = jnp.asarray(k, dtype=float)
        self.a = jnp.asarray(a, dtype=float)
        self.alpha = jnp.asarray(alpha, dtype=float)
        self.strain_max = jnp.asarray(strain_max, dtype=float)

    @property
    def n_prony(self) -> int:
        return self.a.shape[-1]


def table1() -> FoamParams:
    """The paper's Table 1 foam with the default valid range ε_max = 0.70."""
    return FoamParams(TABLE1_K, TABLE1_A, TABLE1_ALPHA, DEFAULT_STRAIN_MAX)


def _poly(k: Array, eps: Array) -> Array:
    """Σ_j k_j ε^j by Horner's rule (no constant term)."""
    acc = jnp.zeros_like(eps)
    for kj in k[::-1]:
        acc = (acc + kj) * eps
    return acc


def _poly_prime(k: Array, eps: Array) -> Array:
    """d/dε Σ_j k_j ε^j = Σ_j j k_j ε^(j-1)."""
    acc = jnp.zeros_like(eps)
    n = k.shape[-1]
    for j in range(n, 0, -1):
        acc = acc * eps + j * k[j - 1]
    return acc


def _poly_energy(k: Array, eps: Array) -> Array:
    """∫_0^ε Σ_j k_j e^j de = Σ_j k_j ε^(j+1)/(j+1)."""
    acc = jnp.zeros_like(eps)
    n = k.shape[-1]
    for j in range(n, 0, -1):
        acc = (acc + k[j - 1] / (j + 1)) * eps
    return acc * eps


def elastic_stress(foam: FoamParams, eps: ArrayLike) -> Array:
    """Elastic stress σ_e(ε) in Pa: zero for ε ≤ 0, polynomial up to ε_max, C1-linear beyond."""
    eps = jnp.asarray(eps, dtype=float)
    em = foam.strain_max
    inside = _poly(foam.k, jnp.clip(eps, 0.0, em))
    beyond = _poly(foam.k, em) + _poly_prime(foam.k, em) * (eps - em)
    return jnp.where(eps <= 0.0, 0.0, jnp.where(eps < em, inside, beyond))


def tangent_modulus(foam: FoamParams, eps: ArrayLike) -> Array:
    """dσ_e/dε in Pa: zero out of contact (ε ≤ 0), the slope at ε_max beyond the valid range."""
    eps = jnp.asarray(eps, dtype=float)
    em = foam.strain_max
    inside = _poly_prime(foam.k, jnp.clip(eps, 0.0, em))
    return jnp.where(eps <= 0.0, 0.0, inside)


def energy_density(foam: FoamParams, eps: ArrayLike) -> Array:
    """Strain-energy density W(ε) = ∫_0^ε σ_e in J/m³ (Pa); consistent with the C1 extension."""
    eps = jnp.asarray(eps, dtype=float)
    em = foam.strain_max
    inside = _poly_energy(foam.k, jnp.clip(eps, 0.0, em))
    d = eps - em
    beyond = _poly_energy(foam.k, em) + _poly(foam.k, em) * d + 0.5 * _poly_prime(foam.k, em) * d**2
    return jnp.where(eps <= 0.0, 0.0, jnp.where(eps < em, inside, beyond))


def in_contact(eps: ArrayLike) -> Bool[Array, "..."]:
    """True where the foam is compressed (ε > 0) and can push."""
    return jnp.asarray(eps) > 0.0


def prony_rate(foam: FoamParams, eps: ArrayLike, eps_dot: ArrayLike, s: Float[Array, "... N"]) -> Array:
    """Time derivative of the Prony states, ds_i/dt = a_i·ε̇ − α_i·s_i (Pa/s).

    Out of contact (ε ≤ 0) the foam face is free, so the states are driven by ε̇ = 0 and relax.
    """
    eps = jnp.asarray(eps, dtype=float)
    drive = jnp.where(in_contact(eps), jnp.asarray(eps_dot, dtype=float), 0.0)
    return foam.a * drive[..., None] - foam.alpha * s


def prony_offset(foam: FoamParams, eps: ArrayLike) -> Array:
    """a_i·ε⁺ (Pa), ε⁺ = max(ε, 0): the part of the Prony states that follows the strain in
    contact. Since dε⁺/dt = ε̇·[ε > 0], s_i − a_i·ε⁺ has the rate −α_i·s_i, which does not jump
    at lift-off (the form harmonic balance solves for). Shape (..., N)."""
    eps = jnp.asarray(eps, dtype=float)
    return foam.a * jnp.where(in_contact(eps), eps, 0.0)[..., None]


def total_stress(foam: FoamParams, eps: ArrayLike, s: Float[Array, "... N"]) -> Array:
    """Contact stress σ = max(σ_e(ε) + Σ s_i, 0) for ε > 0, else 0 (Pa). Foam never pulls."""
    eps = jnp.asarray(eps, dtype=float)
    raw = elastic_stress(foam, eps) + jnp.sum(s, axis=-1)
    return jnp.where(in_contact(eps), jnp.maximum(raw, 0.0), 0.0)


def storage_loss_modulus(foam: FoamParams, omega: ArrayLike) -> tuple[Array, Array]:
    """Prony storage and loss moduli (Pa) at angular frequency ω (rad/s)."""
    w = jnp.asarray(omega, dtype=float)[..., None]
    a, al = foam.a, foam.alpha
    return jnp.sum(a * w**2 / (w**2 + al**2), -1), jnp.sum(a * w * al / (w**2 + al**2), -1)


def out_of_range(foam: FoamParams, eps: ArrayLike) -> Bool[Array, "..."]:
    """True where the strain exceeds the polynomial's valid range ε_max."""
    return jnp.asarray(eps) > foam.strain_max


def max_supported_stress(foam: FoamParams) -> Array:
    """Largest elastic stress inside the valid range, σ_e(ε_max) in Pa (σ_e is monotone there)."""
    return _poly(foam.k, foam.strain_max)


def check_monotone(foam: FoamParams, n: int = 2001) -> None:
    """Raise ValueError if σ_e is not increasing on (0, ε_max] (host-side validation)."""
    import numpy as np

    eps = np.linspace(1e-6, float(foam.strain_max), n)
    slope = np.asarray(jax.vmap(lambda e: tangent_modulus(foam, e))(jnp.asarray(eps)))
    if np.any(slope <= 0):
        bad = eps[np.argmax(slope <= 0)]
        raise ValueError(
            f"foam.strain_max = {float(foam.strain_max):.4g}: the elastic polynomial stops rising at "
            f"strain {bad:.4g}; lower strain_max below that value."
        )
