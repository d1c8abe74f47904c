"""A smooth softening law for the seated person's soft-tissue joints (the level dependence).

Measured people soften: the apparent-mass resonance falls from about 6 Hz at 0.25 m/s² r.m.s. to
about 4 Hz at 2.0 m/s² (Fairley & Griffin 1989, J. Biomech. 22, 81–94). A softening joint of
``SeatedHuman`` is a spring and damper about its static compression (the
state is the displacement from static equilibrium, so the static equilibrium is the linear
model's) whose stiffness and damping fall with the joint's running mean-square deflection:

    T = (k₀·δ + c₀·δ̇)·e^(−p·q/2),   τ·q̇ = (1 + (δ/δ₀)²)·e^(−q) − 1,

with k₀ = γ·k and c₀ = γ·c the joint's small-amplitude stiffness and damping (γ the softening gain
over the linear preset's k and c), δ₀ the softening length (m), p the exponent (0 ≤ p < 1) and
τ the averaging time (s). q = ln(1 + r), r the mean square of δ/δ₀ over about τ (τ·ṙ = (δ/δ₀)² − r
written for q: smooth and finite for every q, where (1 + r)^(−p/2) is not for r < −1, which Newton
steps from r = 0 to r ~ 10⁴ cross). For a harmonic deflection of amplitude A (r.m.s. A/√2) and
periods ≪ τ, r → A²/(2δ₀²) with a ripple at 2ω of relative size about 1/(2ωτ), so at a given
level the joint is nearly linear, with stiffness and damping
k₀·(1 + δ_rms²/δ₀²)^(−p/2): the stiffness falls as δ_rms^(−p) above δ₀, the loss factor
ωc/k stays the preset's. Everything is smooth (∂T/∂δ = k₀ at δ = r = 0) and jax-traceable.

Why a running mean square and not an instantaneous law F(δ) = k₀·δ·(1 + (δ/δ₀)²)^(−p/2): that
law's tangent changes within |δ| ≲ δ₀ ≪ A, a spike in each half period that harmonic balance
must resolve. In a four-level sweep (56 frequencies, δ₀ = 0.1 mm) at H = 8, 66 of 224 points
failed the period check (defect up to 0.011); only at H = 24 and 128 samples did all pass.
People show little harmonic distortion at a given level, and the r.m.s. form needs no high
harmonics (H = 4 and 16 samples agree with H = 8 and 64 to 1e-10).
With the same parameters (γ = 2.16, p = 0.30, δ₀ = 0.1 mm) the instantaneous law's resonances at
H = 24 are 5.9, 5.3, 4.6, 3.9 Hz and the r.m.s. form's 6.0, 5.5, 4.8, 4.1 Hz: both follow the trend
once fitted.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

# The joints that soften with [human] softening = true: the buttock tissue (under the pelvis) and
# the viscera's suspension: the apparent-mass peak is the viscera's mode, and softening the tissue
# alone cannot move it above 4.75 Hz, however stiff the tissue is at small amplitude.
SOFT_JOINTS = (0, 1)

# Fitted by experiments/fit_human_softening.py (gain and exponent; length and time fixed) to the
# resonance of harmonic-balance sweeps at 0.25, 0.5, 1 and 2 m/s² r.m.s. against Fairley &
# Griffin's log-linear trend, 6 Hz at 0.25 to 4 Hz at 2.0 (docs: model/human, "Level dependence").
SOFTENING_PRESET = {
    "softening_gain": 2.9703,
    "softening_length": 2e-5,
    "softening_exponent": 0.2703,
    "softening_time": 0.5,
}


def softening_factor(q: Float[ArrayLike, "..."], p: Float[ArrayLike, "..."]) -> Array:
    """e^(−p·q/2) = (1 + r)^(−p/2): a soft joint's stiffness and damping over their small-amplitude
    values at its state q = ln(1 + r), r the running mean square of δ/δ₀."""
    return jnp.exp(-0.5 * p * q)


def softening_rate(q, x, tau) -> Array:
    """q̇ = ((1 + x²)·e^(−q) − 1)/τ at x = δ/δ₀ (1/s): q → ln(1 + mean x²) over about τ."""
    return ((1.0 + jnp.square(x)) * jnp.exp(-q) - 1.0) / tau


def quasi_static_force(delta, k0, delta0, p) -> Array:
    """The joint's force held at deflection δ until q settles (N): k₀·δ·(1 + (δ/δ₀)²)^(−p/2)."""
    return k0 * delta * softening_factor(jnp.log1p(jnp.square(delta / delta0)), p)


def level_factor(delta_rms: Float[ArrayLike, "..."], delta0, p) -> np.ndarray:
    """Stiffness (and damping) over the small-amplitude values at r.m.s. deflection ``delta_rms``
    (m) in steady state, ripple neglected: (1 + δ_rms²/δ₀²)^(−p/2) (numpy)."""
    return (1.0 + (np.asarray(delta_rms, dtype=float) / float(delta0)) ** 2) ** (-0.5 * float(p))
