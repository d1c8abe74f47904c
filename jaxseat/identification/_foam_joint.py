"""Joint refinement of a two-stage foam fit on the stress residual of the whole record.

All of (k, a, α) are refined on mean((σ_model − σ)²)/rms(σ)², with the Prony states integrated by
diffrax as the controlled differential equation ds = −α·s dt + a dε₊ (ε₊ = max(ε, 0), the linear
interpolation of the samples) and forward-mode sensitivities, on the one optimizer driver
(``_driver.drive``: Adam with step-size control, then L-BFGS). It lowers the in-sample
residual slightly; on synthetic records it does not make the recovered parameters or the curve
more accurate.

Float64 is assumed (enable it before calling).
"""

from __future__ import annotations

import math
from dataclasses import replace

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..foam import FoamParams, total_stress
from ._driver import OptimizerSettings, drive
from ._foam_id import FoamFit, _vandermonde
from ._foam_record import _rms, prony_states, stress_prediction
from ._transforms import Bounded, to_physical


def prony_states_diffrax(
    a: Float[ArrayLike, " N"],
    alpha: Float[ArrayLike, " N"],
    time: Float[ArrayLike, " T"],
    strain: Float[ArrayLike, " T"],
    rtol: float = 1e-8,
    atol: float = 1e-6,
    adjoint: diffrax.AbstractAdjoint | None = None,
) -> Float[Array, "T N"]:
    """Prony states (Pa) at the sample times, integrated by diffrax.

    Solves the controlled ODE ds = −α·s dt + a dε₊, ε₊ = max(ε, 0) linearly interpolated between
    samples (``diffrax.LinearInterpolation`` as the control), so the strain enters through its
    increments and no derivative of the interpolant is taken. Tsit5 with an adaptive step
    (``rtol``, ``atol`` in Pa) clipped to land on every sample time, so no step straddles a kink
    of the strain history. States are NaN if the solver fails (e.g. a very stiff trial α), which
    an optimizer's line search then rejects. ``adjoint``: diffrax's default (reverse mode) unless
    given; ``joint_refine`` uses ``diffrax.ForwardMode()``.
    """
    t = jnp.asarray(time, dtype=float)
    a = jnp.asarray(a, dtype=float)
    alpha = jnp.asarray(alpha, dtype=float)
    control = diffrax.LinearInterpolation(
        ts=t, ys=jnp.maximum(jnp.asarray(strain, dtype=float), 0.0)[:, None]
    )
    terms = diffrax.MultiTerm(
        diffrax.ODETerm(lambda _t, s, args: -args[1] * s),
        diffrax.ControlTerm(lambda _t, s, args: args[0][:, None], control),
    )
    sol = diffrax.diffeqsolve(
        terms,
        diffrax.Tsit5(),
        t0=t[0],
        t1=t[-1],
        dt0=None,
        y0=jnp.zeros_like(a),
        args=(a, alpha),
        saveat=diffrax.SaveAt(ts=t),
        stepsize_controller=diffrax.ClipStepSizeController(
            diffrax.PIDController(rtol=rtol, atol=atol), step_ts=t
        ),
        max_steps=16 * int(t.shape[0]) + 256,
        throw=False,
        adjoint=diffrax.RecursiveCheckpointAdjoint() if adjoint is None else adjoint,
    )
    return jnp.where(sol.result == diffrax.RESULTS.successful, sol.ys, jnp.nan)


_LOG = Bounded("foam.alpha", 1.0, 0.0, math.inf, "log")  # α = exp(u) > 0


def _joint_foam(x, c) -> FoamParams:
    """Foam law of the scaled unknowns x = (z, δ, u) around the start c (see ``joint_refine``)."""
    n_poly, n = c["k0"].shape[0], c["a0"].shape[0]
    z, da, u = x[:n_poly], x[n_poly : n_poly + n], x[n_poly + n :]
    alpha = to_physical(_LOG, c["log_alpha0"] + u)
    return FoamParams(c["k0"] + c["tmat"] @ z, c["a0"] + da * c["a_ref"], alpha, c["strain_max"])


def _joint_loss(x, c):
    foam = _joint_foam(x, c)
    states = prony_states_diffrax(foam.a, foam.alpha, c["time"], c["strain"], adjoint=diffrax.ForwardMode())
    pred = total_stress(foam, c["strain"], states)
    return jnp.mean((c["weight"] * (pred - c["stress"])) ** 2) / c["sigma"] ** 2


@jax.jit
def _joint_value_and_grad(x, c):
    """Loss and gradient of a batch of x (S, P) by forward-mode differentiation (13 unknowns:
    cheaper than reverse mode)."""

    def one(xi):
        def f(v):
            value = _joint_loss(v, c)
            return value, value

        grad, value = jax.jacfwd(f, has_aux=True)(xi)
        return value, grad

    return jax.vmap(one)(x)


def _constants(t, e, s, f0: FoamParams, stress_floor, weights, noise_floor) -> dict:
    """The record and the scaling of the unknowns (see ``joint_refine``), as JAX arrays."""
    n_poly = f0.k.shape[0]
    use = (e > 0) & (s > stress_floor)
    scale = float(e[use].max())
    sigma = float(np.sqrt(np.mean(s**2)))
    _, r = np.linalg.qr(_vandermonde(e[use], n_poly, scale))
    tmat = np.linalg.solve(r, np.eye(n_poly)) * (sigma * math.sqrt(use.sum()))
    tmat = tmat / scale ** np.arange(1, n_poly + 1)[:, None]
    a0 = np.asarray(f0.a)
    if weights == "uniform":
        weight = np.ones_like(s)
    elif weights == "relative":
        weight = 1.0 / np.sqrt(s**2 + (noise_floor * np.abs(s).max()) ** 2)
        weight = weight / np.sqrt(np.mean(weight**2))
    else:
        raise ValueError(f"weights = {weights!r}; choose 'uniform' or 'relative'")
    consts = {
        "weight": weight,
        "time": t,
        "strain": e,
        "stress": s,
        "sigma": sigma,
        "k0": np.asarray(f0.k),
        "tmat": tmat,
        "a0": a0,
        "a_ref": np.maximum(np.abs(a0), 1e-3 * np.abs(a0).max()),
        "log_alpha0": np.log(np.asarray(f0.alpha)),
        "strain_max": float(f0.strain_max),
    }
    return jax.tree.map(jnp.asarray, consts)


def joint_refine(
    time: Float[ArrayLike, " T"],
    strain: Float[ArrayLike, " T"],
    stress: Float[ArrayLike, " T"],
    fit: FoamFit,
    adam_steps: int = 100,
    lbfgs_steps: int = 50,
    learning_rate: float = 1e-3,
    stress_floor: float = 0.0,
    rtol: float = 1e-10,
    weights: str = "uniform",
    noise_floor: float = 0.02,
) -> FoamFit:
    """Refine (k, a, α) jointly on the mean-squared stress residual of the whole record.

    The loss is mean((σ_model − σ)²)/rms(σ)², with the Prony states from
    ``prony_states_diffrax`` (diffrax, adaptive Tsit5 landing on every sample) and the no-tension
    clip; its gradient comes from forward-mode sensitivities (``diffrax.ForwardMode``).
    Unknowns are scaled so that each moves the stress by a comparable amount:

    - k = k₀ + T·z, where T maps z onto the polynomial basis orthonormalized (QR) over the stage-2
      samples, scaled so that a unit of z changes the stress by one record rms. (Plain relative
      multipliers k_j(1 + z_j) leave the monomials' near-collinearity in place: for Table 1 on
      0–66.7 % the Hessian's condition number is 4·10¹².)
    - a_i = a₀_i + δ_i·max(|a₀_i|, 10⁻³·max|a₀|) (relative multipliers);
    - α_i = exp(log α₀_i + u_i) (log transform: α > 0 without clipping).

    The driver (``jaxseat.identification.drive``) runs Adam (``adam_steps`` at
    ``learning_rate``, with its step-size control), then L-BFGS from the best Adam iterate for at
    most ``lbfgs_steps`` steps (line searches of up to 30 halvings), stopping when the relative
    decrease falls below ``rtol``. The loss never ends above its start.

    ``weights="relative"`` weights each residual by 1/√(σ² + (noise_floor·max σ)²) (normalized to
    unit mean square), the maximum-likelihood choice for noise proportional to the stress; the
    default ``"uniform"`` is the plain mean-squared residual.

    Returns:
        ``fit`` with the refined foam, ``method = "two_stage+joint"``, ``joint_rms_before`` and
        ``joint_rms_after`` (Pa, the square root of the diffrax loss times rms(σ); a weighted rms
        for ``weights="relative"``), ``joint_steps`` (loss-and-gradient evaluations)
        and ``rms``/``delta_model`` recomputed for the new parameters.
    """
    t = np.asarray(time, float)
    e = np.asarray(strain, float)
    s = np.asarray(stress, float)
    consts = _constants(t, e, s, fit.foam, stress_floor, weights, noise_floor)
    n_unknowns = fit.foam.k.shape[0] + 2 * fit.foam.a.shape[0]

    def evaluate(x, rows, aux):
        value, grad = _joint_value_and_grad(jnp.asarray(x), consts)
        return np.asarray(value), np.asarray(grad), None

    settings = OptimizerSettings(
        adam_steps=adam_steps,
        learning_rate=learning_rate,
        lbfgs_steps=lbfgs_steps,
        linesearch_steps=30,
        ftol=rtol,
        gtol=0.0,
    )
    opt = drive(evaluate, np.zeros((1, n_unknowns)), settings)
    loss_start, loss_end = float(opt.loss_history[0]), float(opt.loss)
    if not loss_end <= loss_start:  # nothing accepted (e.g. a non-finite start): keep the fit
        loss_end = loss_start
        x_best = np.zeros(n_unknowns)
    else:
        x_best = opt.x
    foam = _joint_foam(jnp.asarray(x_best), consts)
    sigma = float(consts["sigma"])
    return replace(
        fit,
        foam=foam,
        rms=_rms(np.asarray(stress_prediction(foam, t, e)) - s),
        delta_model=fit.delta_model
        if fit.delta_operator is None
        else np.asarray(fit.delta_operator(prony_states(foam, t, e).sum(axis=-1))),
        method="two_stage+joint",
        joint_rms_before=math.sqrt(loss_start) * sigma,
        joint_rms_after=math.sqrt(loss_end) * sigma,
        joint_steps=opt.evaluations,
    )
