"""Pseudo-arclength continuation of periodic orbits by shooting (the march: ``_arclength``).

Unknowns u = (y₀, f): the state at excitation phase 0 and the frequency (Hz). The period map is
taken in phase time τ = f·t ∈ [0, 1], dy/dτ = F(τ/f, y; f)/f, so f enters as a parameter and
the Jacobian [∂Φ/∂y₀ ∂Φ/∂f] of the (n + 1) unknowns comes from one ``jax.jacfwd`` through a
``diffrax.ForwardMode`` solve. The corrector is Newton on G(u) = (Φ(y₀; f) − y₀, ⟨W t_k, u − u_p⟩)
= 0 with least-squares steps (so neutral inert states get none); the tangent is the null vector of
[M − I, Φ_f], oriented like the previous one. Arclength uses the scaled metric
W = diag(1/(n σ_y²), 1/σ_f²): σ_y per state, the largest |y| on the first orbit or at a branch
point so far (so metres, m/s and pascals mix sensibly; the states count as their rms); σ_f, the
frequency range.

Per point: the Floquet multipliers (eigenvalues of M at the converged point), the fold test
function df/ds (tangent's frequency component; a sign change is a saddle-node fold) and the
period-doubling test sign det(M + I) (changes sign when a real multiplier crosses −1).
``branch_events`` locates both on the host.
"""

from __future__ import annotations

import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Bool, Float, Int

from ._arclength import Corrector, March, march, valid_mask
from ._fields import at_least, check_settings, positive, setting
from ._iterate import IterationState, iterate
from ._model import Harmonic, SteadyStateModel, field
from ._results import Status
from ._shooting import sample_orbit, shooting
from ._solution import Solution
from ._steady_state import (
    _SOLVERS,
    SteadyStateSettings,
    _status,
    integrate,
)


class ContinuationSettings(eqx.Module):
    """Step control of ``continuation`` (static: changing one recompiles).

    Attributes:
        max_points: size of the point buffers; the branch stops when they are full.
        ds0, ds_min, ds_max: first, smallest and largest arclength step, in the scaled metric
            (a step of 0.01 moves at most 1 % of the frequency range, or of the states' scale).
        newton_iterations: corrector iterations per step before the step is rejected.
        newton_tol: corrector target per state |Φ_i(y₀) − y₀,i| ≤ newton_tol·σ_i + 10·atol, with
            σ_i the state's scale (below) and atol the integrator's.
        max_turn: largest angle (rad) between successive tangents of an accepted step.
        warmup_cycles: periods integrated from equilibrium before shooting the first orbit.
    """

    max_points: int = setting(400, "points per branch (buffer size)", ">= 3", at_least(3))
    ds0: float = setting(0.005, "first arclength step (scaled)", "> 0", positive)
    ds_min: float = setting(1e-6, "smallest arclength step (scaled)", "> 0", positive)
    ds_max: float = setting(0.02, "largest arclength step (scaled)", "> 0", positive)
    newton_iterations: int = setting(6, "corrector iterations per step", ">= 2", at_least(2))
    newton_tol: float = setting(1e-9, "relative corrector residual", "> 0", positive)
    max_turn: float = setting(0.3, "rad", "in (0, pi)", lambda x: 0 < x < math.pi, "largest tangent turn")
    warmup_cycles: int = setting(10, "periods before the first orbit", ">= 0", at_least(0))

    def __check_init__(self):
        check_settings(self, "continuation")
        if not (self.ds_min <= self.ds0 <= self.ds_max):
            raise ValueError("continuation steps need 0 < ds_min <= ds0 <= ds_max")


class Branch(eqx.Module):
    """A traced branch of periodic orbits; buffers of length P = ``max_points``, valid up to
    ``n_points`` (later entries are NaN / False).

    Attributes:
        freq_hz: excitation frequency of each point (Hz).
        arclength: cumulative scaled arclength s (1).
        dfds: fold test function, the frequency component of the unit tangent (Hz per unit s).
        pd_sign: sign of det(M + I): −1 when an odd number of real multipliers is below −1.
        valid: the point exists; n_points: how many do.
        status: Status.OK, or the code of the failure that ended the branch early
            (Status.STEP_COLLAPSE: no step was accepted down to ds_min).
        reached_end: the branch left the frequency range at its far end.
        points: the orbit of each point, a ``Solution`` batched along P: ``coeffs``
            (P, n_out, H+1), ``y0`` (P, n) the state at excitation phase 0, ``diagnostics``
            (P, n_diag), ``iterations`` the corrector's Newton iterations (the first point's:
            its solver's), ``converged`` = ``valid``, ``status`` Status.OK at the valid points
            and Status.NONFINITE past ``n_points`` (NaN entries), ``steps`` 0 (a branch does
            not count solver steps), ``stats``: ``multipliers`` (P, n), ``floquet_max`` (the
            largest modulus), ``stable`` (floquet_max ≤ 1 + 1e-9).
    """

    freq_hz: Float[Array, " P"]
    arclength: Float[Array, " P"]
    dfds: Float[Array, " P"]
    pd_sign: Float[Array, " P"]
    valid: Bool[Array, " P"]
    n_points: Int[Array, ""]
    status: Int[Array, ""]
    reached_end: Bool[Array, ""]
    points: Solution


def branch_points(valid, y0, coeffs, diagnostics, newton, multipliers, fmax) -> Solution:
    """The points of a branch (``Branch.points``) from its buffers, masked to ``valid``."""
    P = valid.shape[0]
    mask = valid_mask(valid)
    return Solution(
        coeffs=mask(coeffs, jnp.nan),
        y0=mask(y0, jnp.nan),
        status=jnp.where(valid, Status.OK, Status.NONFINITE).astype(jnp.int32),
        converged=valid,
        iterations=mask(newton, 0),
        steps=jnp.zeros((P,), jnp.int32),
        diagnostics=mask(diagnostics, jnp.nan),
        stats=dict(
            multipliers=mask(multipliers, jnp.nan),
            floquet_max=mask(fmax, jnp.nan),
            stable=valid & (fmax <= 1.0 + 1e-9),
        ),
    )


def period_map(model: SteadyStateModel, accel, aux, settings: SteadyStateSettings, y, f):
    """Φ(y₀; f): the state after one excitation period from y₀ at phase 0 (phase time, forward
    mode). Returns (Φ, status)."""
    drive = Harmonic(f, accel)

    def rhs(tau, yy, args):
        return field(model, tau / f, yy, drive, aux) / f

    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(rhs),
        _SOLVERS[settings.solver](),
        t0=0.0,
        t1=1.0,
        dt0=1.0 / 32.0,
        y0=y,
        stepsize_controller=diffrax.PIDController(rtol=settings.rtol, atol=settings.atol),
        max_steps=settings.max_steps,
        adjoint=diffrax.ForwardMode(),
        throw=False,
    )
    y_end = sol.ys[-1]
    return y_end, _status(sol.result, y_end)


class ShootingCorrector(Corrector):
    """The shooting corrector: unknowns u = (y₀, f) as one array, residual Φ(y₀; f) − y₀ in phase
    time (``period_map``), least-squares steps on the bordered system in scaled unknowns, pinned
    inert states (rows ``pin``)."""

    model: SteadyStateModel
    accel: Array
    aux: object
    settings: SteadyStateSettings
    cont: ContinuationSettings = eqx.field(static=True)
    sigma_f: float = eqx.field(static=True)
    pin: Array

    def linearize(self, u):
        """(r, [∂r/∂y₀ ∂r/∂f], status) at u from one forward-mode solve (value as jacfwd's aux)."""
        n = u.shape[0] - 1

        def g(uu):
            y_end, status = period_map(self.model, self.accel, self.aux, self.settings, uu[:n], uu[n])
            r = y_end - uu[:n]
            return r, (r, status)

        jm, (r, status) = jax.jacfwd(g, has_aux=True)(u)
        return r, jm, status

    def scale(self, sig):
        """D: u = D v puts the unknowns in the scaled metric. The states enter as their rms over
        all n (÷√n), so a model with many states (the seat's 38) does not crowd out f."""
        n = sig.shape[0]
        return jnp.concatenate([sig * jnp.sqrt(n), jnp.full((1,), self.sigma_f, sig.dtype)])

    def system(self, jm, t, sig):
        """[J̃; t̃ᵀ; pins] in scaled unknowns v and scaled residuals r/σ: all entries O(1)."""
        d = self.scale(sig)
        return jnp.concatenate([jm * d[None, :] / sig[:, None], (t / d)[None, :], self.pin], axis=0), d

    def correct(self, u_pred, t, sig):
        n = sig.shape[0]
        d = self.scale(sig)
        r_tol = self.cont.newton_tol * sig + 10.0 * self.settings.atol

        def step(s: IterationState):
            r, jm, status = self.linearize(s.x)
            arc = jnp.sum((t / d) * (s.x - u_pred) / d)
            done = jnp.all(jnp.abs(r) <= r_tol) & (jnp.abs(arc) <= 1e-6)
            a, _ = self.system(jm, t, sig)
            rhs = jnp.concatenate([r / sig, arc[None], jnp.zeros(n + 1, sig.dtype)])
            du = d * jnp.linalg.lstsq(a, -rhs)[0]
            return jnp.where(done, s.x, s.x + du), done, status == Status.OK, jm

        jm0 = jnp.zeros((n, n + 1), sig.dtype)
        c = iterate(step, u_pred, jm0, self.cont.newton_iterations)
        return c.x, c.info, c.i, c.done & c.ok & jnp.all(jnp.isfinite(c.x))

    def tangent(self, jm, t_prev, sig):
        n = sig.shape[0]
        a, d = self.system(jm, t_prev, sig)
        rhs = jnp.zeros(a.shape[0], sig.dtype).at[n].set(1.0)
        tv = jnp.linalg.lstsq(a, rhs)[0]
        tv = tv / jnp.linalg.norm(tv)
        return d * tv * jnp.sign(jnp.sum(tv * t_prev / d))

    def inner(self, a, b, sig):
        d = self.scale(sig)
        return jnp.sum((a / d) * (b / d))

    def freq(self, u):
        return u[-1]

    def rescale(self, sig, u):
        return jnp.maximum(sig, jnp.abs(u[:-1]))

    def record(self, jm):
        """Floquet multipliers and the period-doubling sign det(M + I) at the point."""
        n = jm.shape[0]
        mono = jm[:, :n] + jnp.eye(n, dtype=jm.dtype)
        mult = jnp.linalg.eigvals(mono)
        sign, _ = jnp.linalg.slogdet(mono + jnp.eye(n, dtype=jm.dtype))
        return dict(mult=mult, pd=sign)


def shooting_continuation(model: SteadyStateModel, accel, f_start, f_end, settings, cont) -> Branch:
    """``continuation`` by shooting (what ``Shooting().branch`` runs): the branch of periodic
    orbits from ``f_start`` toward ``f_end`` (Hz) at peak base acceleration ``accel`` (m/s²).

    The first orbit comes from ``shooting`` at ``f_start`` after
    ``cont.warmup_cycles`` periods from equilibrium; the branch ends when it leaves
    [min(f_start, f_end), max(f_start, f_end)], fills its buffers or Δs collapses.
    """
    aux = model.prepare()
    y_eq = model.initial_state(aux)
    n = y_eq.shape[0]
    dt = y_eq.dtype
    sigma_f = abs(f_end - f_start)
    sense = 1.0 if f_end >= f_start else -1.0
    accel = jnp.asarray(accel, dt)

    first = shooting(
        model,
        Harmonic(jnp.asarray(f_start, dt), accel),
        settings=settings,
        aux=aux,
        warmup_cycles=cont.warmup_cycles,
    )
    y_first = first.y0
    u0 = jnp.concatenate([y_first, jnp.asarray([f_start], dt)])
    probe = ShootingCorrector(model, accel, aux, settings, cont, sigma_f, jnp.zeros((n + 1, n + 1), dt))
    _, jm0, status0 = probe.linearize(u0)
    # Conserved states (e.g. the Prony states of the elastic variant, never driven: Φ_i ≡ y_i, a
    # zero row of the Jacobian) make a family of orbits, one per value, and widen the null space
    # of [M − I, Φ_f] beyond the branch; pin them with rows e_iᵀ (no step in them).
    inert = jnp.all(jnp.abs(jm0) <= 1e-12, axis=1)
    pin = jnp.diag(jnp.concatenate([inert, jnp.zeros(1, bool)]).astype(dt))
    corrector = ShootingCorrector(model, accel, aux, settings, cont, sigma_f, pin)
    # State scale: each state's largest |y| over the first orbit (phase-0 values can be near zero).
    m_s = settings.samples_per_cycle
    period0 = 1.0 / f_start
    ys0, _, _, _ = integrate(
        model,
        Harmonic(jnp.asarray(f_start, dt), accel),
        y_first,
        period0,
        settings,
        aux,
        jnp.arange(m_s) * (period0 / m_s),
    )
    sig0 = jnp.max(jnp.abs(ys0), axis=0)
    sig0 = jnp.maximum(sig0, jnp.maximum(1e-8 * jnp.max(sig0), 1e-300))
    e_f = jnp.zeros(n + 1, dt).at[n].set(sense * sigma_f)
    t0 = corrector.tangent(jm0, e_f, sig0)
    ok0 = (status0 == Status.OK) & first.converged & jnp.all(jnp.isfinite(u0))
    status = jnp.where(ok0, Status.OK, jnp.maximum(status0, first.status))
    c = march(corrector, cont, u0, t0, sig0, jm0, first.iterations, ok0, status, f_start, f_end)

    b = c.points
    freqs = b.u[:, n]
    y0s = b.u[:, :n]

    def sample(y, f):
        """Harmonics and diagnostics of the orbit through y at phase 0 (real time)."""
        f_safe = jnp.where(jnp.isfinite(f), f, f_start)
        y_safe = jnp.where(jnp.all(jnp.isfinite(y)), y, y_eq)
        return sample_orbit(model, Harmonic(f_safe, accel), y_safe, settings, aux)[:2]

    coeffs, diag = jax.vmap(sample)(y0s, freqs)
    return assemble_branch(c, freqs, b.record["pd"], y0s, coeffs, diag, b.record["mult"])


def assemble_branch(c: March, freqs, pd, y0s, coeffs, diag, mult) -> Branch:
    """The ``Branch`` of a finished march from its buffers and each point's orbit (harmonics,
    diagnostics, phase-0 state, Floquet multipliers), masked to the valid points."""
    b = c.points
    valid = jnp.arange(b.s.shape[0]) < c.k
    mask = valid_mask(valid)
    fmax = jnp.max(jnp.abs(mult), axis=1)
    return Branch(
        freq_hz=mask(freqs, jnp.nan),
        arclength=mask(b.s, jnp.nan),
        dfds=mask(b.dfds, jnp.nan),
        pd_sign=mask(pd, jnp.nan),
        valid=valid,
        n_points=c.k,
        status=c.status,
        reached_end=c.reached,
        points=branch_points(valid, y0s, coeffs, diag, b.iterations, mult, fmax),
    )


def _hermite_extremum(s0, s1, f0, f1, d0, d1):
    """Extremum of the cubic Hermite interpolant of f(s) with slopes d0, d1 on [s0, s1]:
    returns (s*, f(s*)); the slope changes sign inside, so a root exists."""
    h = s1 - s0
    # f(x) on x ∈ [0, 1]: f' (per unit x) = a x² + b x + c
    m0, m1 = d0 * h, d1 * h
    a = 6 * f0 + 3 * m0 - 6 * f1 + 3 * m1
    b = -6 * f0 - 4 * m0 + 6 * f1 - 2 * m1
    c = m0
    if abs(a) < 1e-14 * (abs(b) + abs(c)):
        x = -c / b
    else:
        disc = max(b * b - 4 * a * c, 0.0)
        roots = [(-b + sg * np.sqrt(disc)) / (2 * a) for sg in (1.0, -1.0)]
        inside = [r for r in roots if -1e-9 <= r <= 1 + 1e-9]
        x = inside[0] if inside else min(roots, key=lambda r: abs(r - 0.5))
    x = float(np.clip(x, 0.0, 1.0))
    h00, h10, h01, h11 = 2 * x**3 - 3 * x**2 + 1, x**3 - 2 * x**2 + x, -2 * x**3 + 3 * x**2, x**3 - x**2
    return s0 + x * h, h00 * f0 + h10 * m0 + h01 * f1 + h11 * m1


def branch_events(freq_hz, arclength, dfds, pd_sign, amplitude=None) -> dict:
    """Folds and period doublings of one traced branch (host-side numpy).

    Args:
        freq_hz: frequency of each branch point (Hz; NaN past the branch's end).
        arclength: arclength of each point.
        dfds: df/ds of each point (its sign change marks a fold).
        pd_sign: sign of the period-doubling test function at each point.
        amplitude: optional per-point amplitude to interpolate at each event.

    Returns a dict with ``folds`` (list of dicts: freq_hz, amplitude, index of the point before),
    ``period_doublings`` (same layout; frequency interpolated linearly in arclength) and
    ``hysteresis_hz``: (lowest, highest) fold frequency when there are two or more folds, else None.
    """
    f = np.asarray(freq_hz, float)
    ok = np.isfinite(f)
    f, s, d, pd = (np.asarray(x, float)[ok] for x in (freq_hz, arclength, dfds, pd_sign))
    amp = None if amplitude is None else np.asarray(amplitude, float)[ok]
    folds, doublings = [], []
    for i in range(len(f) - 1):
        frac_amp = None
        if d[i] * d[i + 1] < 0:
            s_star, f_star = _hermite_extremum(s[i], s[i + 1], f[i], f[i + 1], d[i], d[i + 1])
            if amp is not None:
                x = (s_star - s[i]) / (s[i + 1] - s[i])
                frac_amp = float(amp[i] + x * (amp[i + 1] - amp[i]))
            folds.append({"freq_hz": float(f_star), "amplitude": frac_amp, "index": i})
        if pd[i] * pd[i + 1] < 0:
            # Only a real multiplier through −1 flips sign det(M + I) (complex pairs add |μ + 1|²).
            x = 0.5
            doublings.append(
                {
                    "freq_hz": float(f[i] + x * (f[i + 1] - f[i])),
                    "amplitude": None if amp is None else float(amp[i] + x * (amp[i + 1] - amp[i])),
                    "index": i,
                }
            )
    hyst = None
    if len(folds) >= 2:
        fs = [e["freq_hz"] for e in folds]
        hyst = (min(fs), max(fs))
    return {"folds": folds, "period_doublings": doublings, "hysteresis_hz": hyst}
