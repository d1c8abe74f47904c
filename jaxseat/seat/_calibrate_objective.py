"""The seat calibration's objective: a differentiable loss of the geometry θ from the H-point peaks.

Objective (pure JAX, differentiable, of the physical parameter vector θ):

1. the static equilibrium by Newton's method from ``model.q_guess`` (set by the caller to the
   last accepted equilibrium: parameter continuation), differentiated implicitly (one Newton
   step whose Jacobian is held constant, so dq*/dθ = −(∂R/∂x)⁻¹ ∂R/∂θ exactly);
2. the four undamped modes with the instantaneous Prony modulus. Each target names the modes
   whose frequency band (between the mid-points to the neighbouring modes) holds its peak;
3. the closed-form linear FRF (the formula of ``linear_response``: complex Prony modulus,
   dampers; its frequency-independent matrices built once, ``linear_pieces``) of hip_z /
   hip_x on a grid; each target's peak is the largest interior local maximum inside its band,
   refined to the exact maximum of the closed-form |H(f)| by safeguarded Newton steps on
   d log|H|²/df, with an implicit last step (df*/dθ = −∂_θ g / ∂_f g), so the located peak is
   smooth in θ;
4. loss = Σ (log f_peak − log f_target)² + w_mode·Σ (log f_mode − log f_target)² (a weak prior,
   a tie-breaker) + a missing-peak term (a target whose band holds no interior maximum falls back
   to its mode's frequency, which keeps a gradient) + optionally w_r·(log r − log r_target)² on
   the vertical/fore-aft amplitude ratio r and a prominence floor (a peak, not a shoulder) + soft
   penalties (hinge², each scaled so one "scale" of violation costs 1) keeping the equilibrium
   stable and plausible (strains, contact, torso angle, hip position, foot and floor force).

The foam's tangent modulus is finite at zero strain, so the linearization jumps when an element
lifts off at equilibrium, and with it the modes and the peaks. Elements with 0 < ε < 0.01 therefore
enter the objective's linear model with a smooth contact weight (continuous loss), and a small term
pushes every element out of that zone, where the weighted and the hard model differ.
"""

from __future__ import annotations

import dataclasses
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..engine import G, IterationState, iterate, solve_small
from ..foam import tangent_modulus
from ._calibrate_parameters import OUTPUT_INDEX, PeakTarget, apply_parameters
from ._model import Equilibrium, SeatOccupant, reduced_eigen

DEG = math.pi / 180.0


@dataclasses.dataclass(frozen=True)
class ObjectiveSettings:
    """Settings of ``calibration_objective`` (static under jit).

    Attributes:
        f_min, f_max, df: the FRF grid (Hz) on which peaks are bracketed.
        accel_g: peak base acceleration of the linear FRF (g); sets amplitudes only.
        newton_iterations: Newton steps of the equilibrium from ``q_guess``.
        refine_iterations: Newton steps polishing each peak on the closed-form FRF.
        mode_weight: weight of the modal prior Σ (log f_mode − log f_target)².
        missing_weight: cost of a target with no interior peak in its band.
        ratio_weight, ratio_target: optional term ratio_weight·(log r − log ratio_target)² on
            r = max|hip_z| / max|hip_x| over the grid (smooth max); off by default (the paper's
            "vertical ≈ 10× fore-aft" is qualitative).
        penalty_weight: weight of the plausibility penalties.
        strain_limit, strain_scale: penalty on strains above the limit (1).
        contact_strain, contact_scale: the 4th-largest bottom and 3rd-largest back strain must
            exceed ``contact_strain`` (1): at least 4 + 3 elements clearly in contact.
        torso_limit_deg, torso_scale_deg: torso to seat back (deg).
        hip_pan, hip_back: allowed hip distance above the pan / in front of the back (m).
        distance_scale: their penalty scale (m).
        foot_height, force_min: y_f (m) and λ (N) lower limits.
        stability_hz: the lowest elastic (static) natural frequency must exceed this (Hz): the
            margin to a fold of the equilibrium branch.
        contact_fade, fade_weight: elements with 0 < ε < ``contact_fade`` count with a smooth
            contact weight in the linear model (``linear_pieces``), so that the loss is
            continuous where an element lifts off; ``fade_weight``·Σ 4c(1 − c) then pushes every
            element out of that zone (where the weighted and the hard model differ).
        prominence_min, prominence_scale, prominence_weight: each found peak should stand
            ``prominence_min`` × above the higher of its neighbouring minima (searched up to the
            frequencies of the modes next to its band): a peak, not a shoulder; hinge² on the log
            shortfall over ``prominence_scale``. Off by default (weight 0; the prominence is
            still reported): from the default seat the term steered Adam into worse minima.
    """

    f_min: float = 2.0
    f_max: float = 16.0
    df: float = 0.05
    accel_g: float = 0.02
    newton_iterations: int = 12
    refine_iterations: int = 3
    mode_weight: float = 0.002
    missing_weight: float = 0.05
    ratio_weight: float = 0.0
    ratio_target: float = 10.0
    penalty_weight: float = 1.0
    strain_limit: float = 0.65
    strain_scale: float = 0.05
    contact_strain: float = 0.02
    contact_scale: float = 0.02
    torso_limit_deg: float = 8.0
    torso_scale_deg: float = 2.0
    hip_pan: tuple[float, float] = (0.065, 0.175)
    hip_back: tuple[float, float] = (0.085, 0.195)
    distance_scale: float = 0.01
    foot_height: float = 0.01
    force_min: float = 5.0
    stability_hz: float = 0.8
    contact_fade: float = 0.01
    fade_weight: float = 0.01
    prominence_min: float = 1.2
    prominence_scale: float = 0.1
    prominence_weight: float = 0.0

    def grid(self) -> np.ndarray:
        n = int(round((self.f_max - self.f_min) / self.df)) + 1
        return np.linspace(self.f_min, self.f_max, n)


def implicit_equilibrium(model: SeatOccupant, iterations: int = 12) -> Equilibrium:
    """Static equilibrium by Newton from ``model.q_guess``, with exact first derivatives in the
    model's parameters: the Newton result is held constant and one more Newton step with a
    constant Jacobian carries the dependence, x* = x̄ − J̄⁻¹ R(x̄, θ)."""
    eq = jax.lax.stop_gradient(model.solve_equilibrium(iterations=iterations))
    x = jnp.concatenate([eq.q, eq.lam[None]])
    jac = jax.lax.stop_gradient(jax.jacfwd(model.static_residual)(x))
    r = model.static_residual(x)
    x = x - solve_small(jac, r)
    nq = model.n_q
    return Equilibrium(
        q=x[:nq], lam=x[nq], residual=jax.lax.stop_gradient(jnp.linalg.norm(r)), tolerance=eq.tolerance
    )


def _safe_sqrt(x):
    return jnp.sqrt(jnp.where(x > 1e-12, x, 1e-12))


def mode_frequencies(pieces: dict, prony_modulus) -> Float[Array, " n_mode"]:
    """Undamped natural frequencies (Hz, ascending) on the constraint tangent space with a Prony
    modulus (Pa) on the contacting elements, from ``linear_pieces``; a non-positive
    eigenvalue gives ~0 (finite, unlike ``SeatOccupant.modes``)."""
    lam, _ = reduced_eigen(pieces["m"], pieces["k"] + prony_modulus * pieces["k1"])
    return _safe_sqrt(lam) / (2 * jnp.pi)


def contact_weight(eps, fade: float):
    """Smooth contact weight c(ε): 0 for ε ≤ 0, 3x² − 2x³ with x = ε/fade, 1 for ε ≥ fade (C1).
    ``fade`` = 0 gives the hard switch ε > 0 of the model."""
    if fade <= 0:
        return (eps > 0).astype(eps.dtype)
    x = jnp.where(eps > 0, eps / fade, 0.0)
    x = jnp.where(x < 1, x, 1.0)
    return x * x * (3 - 2 * x)


def linear_pieces(model: SeatOccupant, eq: Equilibrium, fade: float = 0.0) -> dict:
    """The frequency-independent parts of ``linear_response``, computed once per model.

    ``m``, ``k``, ``c``: M_r, the elastic K_r and C_r on the tangent space; ``k1``: the
    tangent-space stiffness per pascal of Prony modulus on the contacting elements,
    Nᵀ Jᵀ diag(A t) J N; ``load``: −Nᵀ Σ m ∂y_G/∂q (kg); ``basis``: N. The FRF is
    X = N [K_r + E*(ω) K1 + iω C_r − ω² M_r]⁻¹ load · (−i·accel), the closed form of
    ``linear_response`` (the tests check it), but cheap to differentiate in ω.

    With ``fade`` > 0 the material stiffness (elastic tangent, Prony, damper) of an element
    with strain 0 < ε < fade is weighted by ``contact_weight`` instead of being switched on
    at ε = 0⁺. The foam's tangent modulus is finite at ε = 0⁺, so the hard switch makes the
    linear model jump when an element lifts off at equilibrium; the weighted one is continuous
    there (and equal to the hard one when no strain lies in (0, fade)).
    """
    q = eq.q
    m_r, k_r, c_r, basis = model.reduced_matrices(eq)
    eps = model.element_strains(q)
    jac = jax.jacfwd(model.element_strains)(q) @ basis
    at = model.element_areas() * model.thickness()
    w = contact_weight(eps, fade)
    k1 = jac.T @ ((at * w)[:, None] * jac)
    if fade > 0:
        off = (eps > 0).astype(q.dtype) * (1 - w)
        k_r = k_r - jac.T @ ((at * tangent_modulus(model.foam, eps) * off)[:, None] * jac)
        c_r = c_r - jac.T @ ((model.seat.damping * model.thickness() ** 2 * off)[:, None] * jac)
    load = -basis.T @ model.base_load(q)  # every body in the moving seat frame
    return dict(m=m_r, k=k_r, c=c_r, k1=k1, load=load, basis=basis, weight=w)


def pieces_response(model: SeatOccupant, pieces: dict, freq_hz, accel) -> Array:
    """Complex harmonic-1 amplitudes of q − q* (m, rad) at ``freq_hz`` from ``linear_pieces``
    for a base acceleration amplitude ``accel`` (m/s²)."""
    w = 2 * jnp.pi * jnp.asarray(freq_hz, dtype=float)
    foam = model.foam
    e_star = model.viscoelastic * jnp.sum(foam.a * 1j * w / (1j * w + foam.alpha))
    dyn = pieces["k"] + e_star * pieces["k1"] + 1j * w * pieces["c"] - w**2 * pieces["m"]
    return pieces["basis"] @ solve_small(dyn, pieces["load"] * (-1j * accel))


def _log_power(model, pieces, index: int, accel):
    def ell(f):
        x = pieces_response(model, pieces, f, accel)[index]
        return jnp.log(jnp.real(x) ** 2 + jnp.imag(x) ** 2)

    return ell


def _derivs(ell, f):
    """(ℓ'(f), ℓ''(f)) by forward-mode differentiation of the closed-form FRF."""

    def d1(ff):
        return jax.jvp(ell, (ff,), (jnp.ones_like(ff),))[1]

    g, h = jax.jvp(d1, (f,), (jnp.ones_like(f),))
    return g, h


def locate_peak(
    model: SeatOccupant,
    pieces: dict,
    freqs: Float[Array, " F"],
    log_amp: Float[Array, " F"],
    index: int,
    band: tuple,
    accel,
    refine_iterations: int = 3,
):
    """The largest interior local maximum of log|H| inside ``band`` = (lo, hi) Hz.

    Grid argmax → parabolic vertex of log|H| → safeguarded Newton steps on g = d log|H|²/df (steps
    bounded smoothly by the grid spacing) → one implicit step, so that the returned frequency has
    df*/dθ = −∂_θ g / ∂_f g. ``pieces`` from ``linear_pieces``. Returns (f_peak Hz, found,
    log|H|² at the peak).
    """
    lo, hi = band
    interior = (log_amp[1:-1] > log_amp[:-2]) & (log_amp[1:-1] >= log_amp[2:])
    interior = jnp.concatenate([jnp.zeros(1, bool), interior, jnp.zeros(1, bool)])
    cand = interior & (freqs >= lo) & (freqs <= hi)
    found = jnp.any(cand)
    i = jnp.argmax(jnp.where(cand, log_amp, -jnp.inf))
    i = jnp.clip(i, 1, freqs.shape[0] - 2)  # an index, not a parameter: keeps the stencil inside
    h = freqs[1] - freqs[0]
    a, b, c = log_amp[i - 1], log_amp[i], log_amp[i + 1]
    curv = a - 2 * b + c
    shift = jnp.where(curv < 0, 0.5 * (a - c) / jnp.where(curv < 0, curv, -1.0), 0.0)
    f = jax.lax.stop_gradient(freqs[i] + h * jnp.tanh(shift))
    frozen = jax.lax.stop_gradient(pieces)
    ell = _log_power(model, frozen, index, accel)

    def newton(s: IterationState):
        g, hh = _derivs(ell, s.x)
        raw = jnp.where(hh < 0, -g / jnp.where(hh < 0, hh, -1.0), 0.0)
        return s.x + h * jnp.tanh(raw / h), False, True, s.info

    f = jax.lax.stop_gradient(iterate(newton, f, (), refine_iterations, fixed=True).x)
    ell_live = _log_power(model, pieces, index, accel)
    value, g_live = jax.jvp(ell_live, (f,), (jnp.ones_like(f),))
    _, hh = _derivs(ell, f)
    hh = jax.lax.stop_gradient(jnp.where(hh < 0, hh, -1.0))
    return f - g_live / hh, found, value


def _hinge2(x):
    return jnp.maximum(x, 0.0) ** 2


def plausibility_penalty(model: SeatOccupant, eq: Equilibrium, pieces: dict, s: ObjectiveSettings) -> dict:
    """Soft penalties (hinge², 1 per ``scale`` of violation) keeping the seated posture plausible
    (the ranges of ``ObjectiveSettings``, with margins)."""
    q = eq.q
    eps = model.element_strains(q)
    nb = model.seat.n_bottom
    bot = jnp.sort(eps[:nb])[::-1]
    back = jnp.sort(eps[nb:])[::-1]
    n_p, n_k = model.support_normals(q)
    above, front = q[:2] @ n_p, q[:2] @ n_k
    torso = jnp.abs(q[2] - model.back_angle(q)) / DEG
    yf = model.foot_floor(q)[1]
    w2, _ = reduced_eigen(pieces["m"], pieces["k"])
    w2_min = (2 * jnp.pi * s.stability_hz) ** 2
    d = s.distance_scale
    return {
        "strain": jnp.sum(_hinge2((eps - s.strain_limit) / s.strain_scale)),
        "contact": _hinge2((s.contact_strain - bot[3]) / s.contact_scale)
        + _hinge2((s.contact_strain - back[2]) / s.contact_scale),
        "torso": _hinge2((torso - s.torso_limit_deg) / s.torso_scale_deg),
        "hip": _hinge2((s.hip_pan[0] - above) / d)
        + _hinge2((above - s.hip_pan[1]) / d)
        + _hinge2((s.hip_back[0] - front) / d)
        + _hinge2((front - s.hip_back[1]) / d),
        "floor": _hinge2((s.foot_height - yf) / s.foot_height)
        + _hinge2((s.force_min - eq.lam) / s.force_min),
        "stability": _hinge2(1.0 - w2[0] / w2_min),
        "fade": s.fade_weight / s.penalty_weight * jnp.sum(4 * pieces["weight"] * (1 - pieces["weight"])),
    }


def elastic_lowest_hz(pieces: dict) -> Array:
    """Lowest elastic (static) natural frequency (Hz): → 0 at a fold of the equilibrium branch."""
    return mode_frequencies(pieces, 0.0)[0]


def _prominence(freqs, log_amp, f_peak, log_peak, window):
    """log(peak / higher of the two minima of |H| beside it inside ``window``), grid minima; a side
    without grid points is ignored (log|H| units). The window runs to the neighbouring modes'
    frequencies, between which the valleys to the neighbouring peaks lie."""
    big = 1e3
    lo, hi = window
    left = jnp.min(jnp.where((freqs >= lo) & (freqs < f_peak), log_amp, big))
    right = jnp.min(jnp.where((freqs > f_peak) & (freqs <= hi), log_amp, big))
    left = jnp.where(left < big, left, -big)
    right = jnp.where(right < big, right, -big)
    return log_peak - jnp.maximum(left, right)


def _bands(fm):
    """(lo, hi) frequency band of each mode: between the mid-points to its neighbours (Hz)."""
    mids = 0.5 * (fm[1:] + fm[:-1])
    lo = jnp.concatenate([jnp.zeros(1), mids])
    hi = jnp.concatenate([mids, jnp.full(1, jnp.inf)])
    return lo, hi


def calibration_objective(
    theta: Float[Array, " P"],
    base: SeatOccupant,
    names: tuple[str, ...],
    targets: tuple[PeakTarget, ...],
    settings: ObjectiveSettings = ObjectiveSettings(),
) -> tuple[Array, dict]:
    """Loss (1) of θ (physical units, in the order of ``names``) and diagnostics.

    ``base.q_guess`` must be near the equilibrium at θ (continuation); the diagnostics carry the
    equilibrium found (check it on the host with ``seat_equilibrium(..., settle_first=False)``).
    Diagnostics: ``loss_peaks``, ``loss_modes``, ``loss_missing``, ``loss_ratio``,
    ``loss_prominence``, ``prominence`` (peak / higher neighbouring minimum, per target),
    ``elastic_lowest_hz`` (the stability margin),
    ``vertical_over_fore_aft`` (max |hip_z| / max |hip_x|), ``penalty`` (total) and
    ``penalties`` (per check), ``peak_hz`` and ``found`` per target, ``mode_hz`` (instantaneous
    Prony modulus), ``peak_log_amp`` per target (log |H|², H in m), ``q``, ``lam``, ``residual``.
    """
    s = settings
    model = apply_parameters(base, names, theta)
    eq = implicit_equilibrium(model, s.newton_iterations)
    pieces = linear_pieces(model, eq, s.contact_fade)
    fm = mode_frequencies(pieces, model.instantaneous_prony_modulus())
    freqs = jnp.asarray(s.grid())
    accel = s.accel_g * G
    resp = jax.vmap(lambda f: pieces_response(model, pieces, f, accel))(freqs)
    log_amp = jnp.log(jnp.abs(resp[:, :2]) + 1e-300)
    lo, hi = _bands(fm)
    fm_lo = jnp.concatenate([jnp.zeros(1), fm[:-1]])  # the neighbouring modes: valleys lie between
    fm_hi = jnp.concatenate([fm[1:], jnp.full(1, jnp.inf)])
    peaks, found, peak_amp, mode_hz, prom = [], [], [], [], []
    for t in targets:
        band = (lo[min(t.modes)], hi[max(t.modes)])
        k = OUTPUT_INDEX[t.output]
        f_pk, ok, amp = locate_peak(model, pieces, freqs, log_amp[:, k], k, band, accel, s.refine_iterations)
        f_mode = fm[t.mode]
        peaks.append(jnp.where(ok, f_pk, f_mode))
        found.append(ok)
        peak_amp.append(amp)
        mode_hz.append(f_mode)
        window = (fm_lo[min(t.modes)], fm_hi[max(t.modes)])
        prom.append(jnp.where(ok, _prominence(freqs, log_amp[:, k], f_pk, 0.5 * amp, window), jnp.inf))
    peaks, found, mode_hz = jnp.stack(peaks), jnp.stack(found), jnp.stack(mode_hz)
    prom = jnp.stack(prom)
    tgt = jnp.asarray([t.freq_hz for t in targets])
    loss_peaks = jnp.sum((jnp.log(peaks) - jnp.log(tgt)) ** 2)
    loss_modes = s.mode_weight * jnp.sum((jnp.log(mode_hz) - jnp.log(tgt)) ** 2)
    loss_missing = s.missing_weight * jnp.sum(1.0 - found.astype(float))
    tau = 0.02  # smooth max of log|H| (log units)
    smax = tau * jax.scipy.special.logsumexp(log_amp / tau, axis=0)
    log_ratio = smax[1] - smax[0]
    loss_ratio = s.ratio_weight * (log_ratio - math.log(s.ratio_target)) ** 2
    short = (math.log(s.prominence_min) - jnp.where(jnp.isfinite(prom), prom, 1e3)) / s.prominence_scale
    loss_prominence = s.prominence_weight * jnp.sum(_hinge2(short))
    pens = plausibility_penalty(model, eq, pieces, s)
    penalty = s.penalty_weight * sum(pens.values())
    loss = loss_peaks + loss_modes + loss_missing + loss_ratio + loss_prominence + penalty
    aux = dict(
        loss_peaks=loss_peaks,
        loss_modes=loss_modes,
        loss_missing=loss_missing,
        loss_ratio=loss_ratio,
        loss_prominence=loss_prominence,
        prominence=jnp.exp(prom),
        elastic_lowest_hz=elastic_lowest_hz(pieces),
        vertical_over_fore_aft=jnp.exp(log_ratio),
        penalty=penalty,
        penalties=pens,
        peak_hz=peaks,
        found=found,
        mode_hz=fm,
        peak_log_amp=jnp.stack(peak_amp),
        q=eq.q,
        lam=eq.lam,
        residual=eq.residual,
    )
    return loss, aux


@eqx.filter_jit
def _value_and_grad(theta, base, names, targets, settings):
    return jax.value_and_grad(calibration_objective, has_aux=True)(theta, base, names, targets, settings)


def objective_value_and_grad(
    theta: Float[Array, " P"],
    base: SeatOccupant,
    names: tuple[str, ...],
    targets: tuple[PeakTarget, ...],
    settings: ObjectiveSettings | None = None,
):
    """((loss, diagnostics), ∂loss/∂θ) of ``calibration_objective``, compiled once per
    (names, targets, settings, model structure): the model's values are traced, so a new seat or
    a new ``q_guess`` reuses the compiled program (the arguments are normalized first, so that
    every caller hits the same cache entry)."""
    s = ObjectiveSettings() if settings is None else settings
    return _value_and_grad(jnp.asarray(theta, dtype=float), base, tuple(names), tuple(targets), s)
