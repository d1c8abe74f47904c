"""A cyclic compression record: its branches, and the foam's Prony states and stress along it.

A record is three sampled signals: time t (s), compressive strain ε (1) and stress σ (Pa). The
strain history is taken as piecewise linear between samples, and the foam is assumed at rest at the
first sample (all Prony states zero).

- ``find_cycles`` (from ``jaxseat.foam._cycles``) cuts the record at its strain turning
  points (with a hysteresis of ``rel_tol`` of the strain range, so noise in ε does not create
  spurious reversals). A cycle is one loading branch (ε rising) and the unloading branch after it.
- ``prony_states`` integrates the Prony states exactly for piecewise-linear strain,
  s ← s·e^{−αΔt} + (a·ε̇/α)(1 − e^{−αΔt}), driven only while ε > 0.
- The loading-minus-unloading operator (``_DeltaOperator``) interpolates the unloading branch at
  the strains of the loading samples; the two-stage fit uses it on data and model alike.

Float64 is assumed (enable it before calling).
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..foam import FoamParams, find_cycles, tangent_modulus, total_stress, turning_points

__all__ = [
    "find_cycles",
    "monotone_limit",
    "prony_states",
    "stress_prediction",
    "turning_points",
]


@dataclass(frozen=True)
class _DeltaOperator:
    """Δσ = x[il] − (w·x[j0] + (1 − w)·x[j1]) for any sampled signal x (loading minus unloading)."""

    il: np.ndarray
    j0: np.ndarray
    j1: np.ndarray
    w: np.ndarray

    def __call__(self, x):
        w = self.w.reshape((-1,) + (1,) * (x.ndim - 1))
        return x[self.il] - (w * x[self.j0] + (1.0 - w) * x[self.j1])


def _delta_operator(strain, stress, cycles, stress_floor) -> _DeltaOperator:
    e, s = np.asarray(strain, float), np.asarray(stress, float)
    il, j0, j1, w = [], [], [], []
    for load, unload in cycles:
        order = unload[np.argsort(e[unload], kind="stable")]
        eu = e[order]
        lo = max(e[load].min(), eu[0])
        hi = min(e[load].max(), eu[-1])
        keep = load[(e[load] >= lo) & (e[load] <= hi)]
        pos = np.clip(np.searchsorted(eu, e[keep], side="right"), 1, eu.size - 1)
        a, b = order[pos - 1], order[pos]
        span = e[b] - e[a]
        wb = np.where(span > 0, (e[keep] - e[a]) / np.where(span > 0, span, 1.0), 0.5)
        ok = (s[keep] > stress_floor) & (s[a] > stress_floor) & (s[b] > stress_floor)
        il.append(keep[ok])
        j0.append(a[ok])
        j1.append(b[ok])
        w.append(1.0 - wb[ok])
    cat = np.concatenate
    return _DeltaOperator(cat(il), cat(j0), cat(j1), cat(w))


# --- Prony states along a sampled history ---------------------------------------------------------
def _increments(time, strain):
    t = jnp.asarray(time, dtype=float)
    ep = jnp.maximum(jnp.asarray(strain, dtype=float), 0.0)  # out of contact the states are undriven
    dt = jnp.diff(t)
    return dt, jnp.diff(ep) / dt


def _unit_response(alpha: Array, dt: Array, rate: Array) -> Array:
    """Prony states for a = 1 along a piecewise-linear strain history, exact per interval; (T, N)."""

    def step(g, x):
        h, r = x
        one_minus = -jnp.expm1(-alpha * h)
        g = g * (1.0 - one_minus) + r * one_minus / alpha
        return g, g

    g0 = jnp.zeros_like(alpha)
    _, g = jax.lax.scan(step, g0, (dt, rate))
    return jnp.concatenate([g0[None], g])


def prony_states(
    foam: FoamParams, time: Float[ArrayLike, " T"], strain: Float[ArrayLike, " T"]
) -> Float[Array, "T N"]:
    """Prony states s_i (Pa) along a sampled strain history (linear between samples, at rest at t_0).

    Exact for piecewise-linear strain; the states are driven by ε̇ only while ε > 0.
    """
    dt, rate = _increments(time, strain)
    return foam.a * _unit_response(foam.alpha, dt, rate)


def stress_prediction(
    foam: FoamParams, time: Float[ArrayLike, " T"], strain: Float[ArrayLike, " T"]
) -> Float[Array, " T"]:
    """Model stress (Pa) along a sampled strain history: elastic + Prony, no tension."""
    return total_stress(foam, jnp.asarray(strain, dtype=float), prony_states(foam, time, strain))


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(np.asarray(x)))))


# --- checks ---------------------------------------------------------------------------------------
def monotone_limit(foam: FoamParams, n: int = 4001) -> float | None:
    """First strain in (0, ε_max] where σ_e stops rising, or None if it rises throughout."""
    eps = np.linspace(1e-6, float(foam.strain_max), n)
    slope = np.asarray(tangent_modulus(foam, jnp.asarray(eps)))
    bad = np.flatnonzero(slope <= 0)
    return float(eps[bad[0]]) if bad.size else None
