"""The one result type of the steady-state solvers, in the style of ``optimistix.Solution``."""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Bool, Complex, Float, Int


class Solution(eqx.Module):
    """A periodic steady state (a periodic orbit) found by any solver: ``Transient``, ``Shooting``
    or ``HarmonicBalance``. Sweeps and grids return one batched along leading axes ((direction,
    freq), or (batch, direction, freq)).

    Attributes:
        coeffs: complex harmonic coefficients X_h of the model outputs, shape (n_out, H+1); h = 0
            is the mean, and x(t) ≈ X_0 + Σ_h |X_h| cos(h ω t + arg X_h), t = 0 at excitation
            phase 0 (an upward zero crossing of z̈).
        y0: the state on the orbit at excitation phase 0. For the transient method this is the
            state at the end of its last window (whole periods from phase 0): a phase-continuous
            start for the next frequency of a sweep.
        status: ``Status`` code (an integer array, so it works under ``jit`` and ``vmap``).
        converged: the method's convergence test passed (transient: two successive windows
            agreed within ``tol``; shooting and harmonic balance: the Newton test).
        iterations: analysis windows integrated (transient), or Newton iterations of all attempts
            (shooting, harmonic balance).
        steps: integrator steps (accepted + rejected) of every solve.
        diagnostics: the model's diagnostics over the last window or the sampled period
            (``model.diagnostics``, in the order of ``model.diagnostic_names``).
        stats: the method's own numbers, keyed by the names in its solver's ``stats`` (e.g.
            ``floquet_max`` for shooting and harmonic balance, ``hb_residual`` for harmonic
            balance; the transient method has none).

    From a solver's ``point``/``chain``/``sweep``/``grid`` (and ``steady_state``, ``sweep``,
    ``sweep_grid``) ``coeffs``, ``y0``, ``diagnostics`` and the Floquet stats are NaN (``stable``
    False) where ``status`` is not ``Status.OK``; ``shooting`` and ``harmonic_balance`` return
    them as found.
    """

    coeffs: Complex[Array, "n_out H1"]
    y0: Float[Array, " n"]
    status: Int[Array, ""]
    converged: Bool[Array, ""]
    iterations: Int[Array, ""]
    steps: Int[Array, ""]
    diagnostics: Float[Array, " n_diag"]
    stats: dict[str, Array] = eqx.field(default_factory=dict)


def failed_as_nan(sol: Solution, ok, status=None) -> Solution:
    """``sol`` with ``coeffs``, ``y0``, ``diagnostics``, ``floquet_max`` and ``multipliers`` NaN
    and ``stable``, ``converged`` False where ``ok`` is False (``status``: a replacement code)."""

    def nan(x):
        return jnp.where(ok, x, jnp.nan)

    stats = dict(sol.stats)
    for k in ("floquet_max", "multipliers"):
        if k in stats:
            stats[k] = nan(stats[k])
    if "stable" in stats:
        stats["stable"] = stats["stable"] & ok
    return Solution(
        coeffs=nan(sol.coeffs),
        y0=nan(sol.y0),
        status=sol.status if status is None else status,
        converged=sol.converged & ok,
        iterations=sol.iterations,
        steps=sol.steps,
        diagnostics=nan(sol.diagnostics),
        stats=stats,
    )
