"""Static equilibrium (H-point), its checks, and natural frequencies of the seat-occupant model.

See the docs: model/seat. The equilibrium is found by damped settling from a generic posture (extra
viscous damping on every coordinate, elastic foam only, the constraint Baumgarte-stabilized),
then Newton's method on the equilibrium equations. It is then checked:

- stable: the stiffness reduced to the constraint tangent space is positive definite;
- plausible: torso within 10° of the seat back, hip 0.06–0.18 m above the pan and 0.08–0.20 m in
  front of the back, ≥ 4 bottom and ≥ 3 back elements in contact, strains ≤ ε_max, foot above the
  floor (y_f > 0) and the floor pushing (λ > 0); with a head, the head clear of the seat back;
  with a pivoting back, the back within 15° of its nominal angle.

Natural frequencies come two ways: the undamped linearization on the tangent space, and the
paper's method, the impulse response of the undamped system with FFT peak picking.
"""

from __future__ import annotations

import dataclasses

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..engine import IterationState, iterate, solve_small
from ..foam import FoamParams, elastic_stress
from ._linear import RESIDUAL_RTOL
from ._model import Equilibrium, SeatOccupant, reduced_eigen
from ._settle import (
    _FLOOR_KEYS,
    NEWTON_ITERATIONS,
    EquilibriumError,
    _frictionless,
    _newton_outcome,
    _posture_findings,
    _settling_story,
    compiled_equilibrium,
    settle,
)
from ._settle import SETTLE_RATE as SETTLE_RATE
from ._settle import SETTLE_SECONDS as SETTLE_SECONDS

HEAD_HALF_DEPTH = 0.4  # back of the head behind its axis, as a fraction of the head's length
BACK_SWING = 15.0  # deg, largest plausible rotation of a pivoting back from its nominal angle


@dataclasses.dataclass(frozen=True)
class EquilibriumReport:
    """A checked static equilibrium (host-side values, SI units; angles in rad)."""

    q: np.ndarray  # (ξ, ζ, θ₁, θ₂, θ₃[, θ_head][, θ_back])
    lam: float  # constraint multiplier (N)
    floor_force: float  # floor normal force λ·|∇_D φ| (N)
    residual: float  # norm of the equilibrium equations (N, N m)
    tolerance: float  # the residual of a converged equilibrium is at most this (N, N m)
    strains: np.ndarray  # per element, bottom first
    forces: np.ndarray  # elastic element forces (N)
    points: np.ndarray  # A, B, C, D, G1, G2, G3[, E, G4] (m)
    foot_floor: np.ndarray  # (x_f, y_f) (m)
    hip_above_pan: float  # m
    hip_in_front_of_back: float  # m
    torso_to_back: float  # θ₁ − θ_back (rad), θ_back = θ_s for a rigid back
    reduced_stiffness_eigenvalues: np.ndarray
    stable: bool
    plausible: bool
    checks: dict[str, bool]
    n_bottom: int
    coordinates: tuple[str, ...] = ("xi", "zeta", "theta1", "theta2", "theta3")
    head_clearance: float | None = None  # back of the head in front of the back line (m)
    back_rotation: float | None = None  # θ_back − θ_s (rad) of a pivoting back

    @property
    def converged(self) -> bool:
        return bool(np.isfinite(self.residual) and self.residual <= self.tolerance)

    @property
    def equilibrium(self) -> Equilibrium:
        return Equilibrium(
            q=jnp.asarray(self.q),
            lam=jnp.asarray(self.lam),
            residual=jnp.asarray(self.residual),
            tolerance=jnp.asarray(self.tolerance),
        )

    def summary(self) -> str:
        q = self.q
        deg = np.rad2deg(q[2:])
        nb = self.n_bottom
        lines = [
            f"q* = (xi {q[0]:.4f} m, zeta {q[1]:.4f} m, theta1 {deg[0]:.2f} deg, theta2 {deg[1]:.2f} deg, "
            f"theta3 {deg[2]:.2f} deg"
            + "".join(f", {n} {d:.2f} deg" for n, d in zip(self.coordinates[5:], deg[3:], strict=True))
            + ")",
            f"hip {self.hip_above_pan:.4f} m above the pan, "
            f"{self.hip_in_front_of_back:.4f} m in front of the back",
            f"floor force {self.floor_force:.2f} N (lambda {self.lam:.2f} N), "
            f"foot y_f {self.foot_floor[1]:.4f} m",
            f"bottom strains {np.round(self.strains[:nb], 3).tolist()}, "
            f"forces sum {self.forces[:nb].sum():.1f} N",
            f"back strains {np.round(self.strains[nb:], 3).tolist()}, "
            f"forces sum {self.forces[nb:].sum():.1f} N",
            f"residual {self.residual:.2e} (converged below {self.tolerance:.1e}); stable {self.stable}; "
            f"plausible {self.plausible}",
        ]
        if self.head_clearance is not None:
            lines.append(f"back of the head {self.head_clearance:.4f} m in front of the seat back")
        if self.back_rotation is not None:
            lines.append(f"seat back rotated {np.rad2deg(self.back_rotation):.2f} deg from its nominal angle")
        failed = [k for k, ok in self.checks.items() if not ok]
        if failed:
            lines.append("failed checks: " + ", ".join(failed))
        return "\n".join(lines)


@eqx.filter_jit
def _report_arrays(model: SeatOccupant, eq: Equilibrium):
    q = eq.q
    eig, _ = reduced_eigen(*model.reduced_matrices(eq)[:2])
    eps = model.element_strains(q)
    forces = model.element_areas() * elastic_stress(model.foam, eps)
    n_p, n_k = model.support_normals(q)
    extra = {}
    if model.has_head:
        head = model.points(q)[7:9]  # top and centre of mass
        extra["head_clearance"] = jnp.min(head @ n_k) - HEAD_HALF_DEPTH * model.occupant.head.length
    if model.has_back_pivot:
        extra["back_rotation"] = model.back_angle(q) - model.seat.seat_back_angle
    return dict(
        **extra,
        strains=eps,
        forces=forces,
        points=model.points(q),
        foot_floor=model.foot_floor(q),
        hip_above_pan=q[:2] @ n_p,
        hip_in_front=q[:2] @ n_k,
        floor_factor=model.floor_normal_factor(q),
        eig=eig,
        residual=jnp.linalg.norm(model.static_residual(jnp.concatenate([q, eq.lam[None]]))),
        tolerance=RESIDUAL_RTOL * model.force_scale(),
    )


def check_equilibrium(model: SeatOccupant, eq: Equilibrium) -> EquilibriumReport:
    """Stability and plausibility of an equilibrium (see the module docstring), as a report."""
    r = {k: np.asarray(v) for k, v in _report_arrays(model, eq).items()}
    q = np.asarray(eq.q)
    lam = float(eq.lam)
    nb = model.seat.n_bottom
    eps = r["strains"]
    back = model.seat.seat_back_angle + (r["back_rotation"] if model.has_back_pivot else 0.0)
    torso = float(q[2] - back)
    checks = {
        "torso within 10 deg of the seat back": abs(torso) <= np.deg2rad(10.0),
        "hip 0.06-0.18 m above the pan": 0.06 <= r["hip_above_pan"] <= 0.18,
        "hip 0.08-0.20 m in front of the back": 0.08 <= r["hip_in_front"] <= 0.20,
        ">= 4 bottom elements in contact": int(np.sum(eps[:nb] > 0)) >= 4,
        ">= 3 back elements in contact": int(np.sum(eps[nb:] > 0)) >= 3,
        f"strains <= strain_max ({float(model.foam.strain_max):g})": bool(
            np.all(eps <= float(model.foam.strain_max))
        ),
        "foot above the floor (y_f > 0)": r["foot_floor"][1] > 0,
        "floor pushing (lambda > 0)": lam > 0,
    }
    if model.has_head:
        checks["head clear of the seat back"] = r["head_clearance"] > 0
    if model.has_back_pivot:
        checks[f"seat back within {BACK_SWING:g} deg of its nominal angle"] = abs(
            r["back_rotation"]
        ) <= np.deg2rad(BACK_SWING)
    checks = {k: bool(v) for k, v in checks.items()}
    stable = bool(np.all(r["eig"] > 0))
    return EquilibriumReport(
        q=q,
        lam=lam,
        floor_force=lam * float(r["floor_factor"]),
        residual=float(r["residual"]),
        tolerance=float(r["tolerance"]),
        strains=eps,
        forces=r["forces"],
        points=r["points"],
        foot_floor=r["foot_floor"],
        hip_above_pan=float(r["hip_above_pan"]),
        hip_in_front_of_back=float(r["hip_in_front"]),
        torso_to_back=torso,
        reduced_stiffness_eigenvalues=r["eig"],
        stable=stable,
        plausible=all(checks.values()),
        checks=checks,
        n_bottom=nb,
        coordinates=model.coordinates,
        head_clearance=float(r["head_clearance"]) if model.has_head else None,
        back_rotation=float(r["back_rotation"]) if model.has_back_pivot else None,
    )


def seat_equilibrium(
    model: SeatOccupant,
    q0: Float[Array, " 5"] | None = None,
    settle_first: bool = True,
    raise_on_failure=True,
) -> EquilibriumReport:
    """Find and check the static equilibrium (host-side; not for use under jit).

    Args:
        model: the seat-occupant model.
        q0: starting posture (m, rad); default ``model.q_guess``. A warm start from a
            neighbouring equilibrium (parameter continuation) should skip settling.
        settle_first: damped settling before Newton (recommended from a generic posture).
        raise_on_failure: raise ``EquilibriumError`` unless the equilibrium converged
            (residual ≤ 1e-10 of the weight plus the joint stiffnesses), is stable and is
            plausible; the message says what keeps the seat from one, in config keys.
    """
    q0 = model.q_guess if q0 is None else jnp.asarray(q0, dtype=float)
    if not np.all(np.isfinite(np.asarray(q0))):
        raise EquilibriumError(
            "no starting posture: with the femur along the pan and the torso against the seat back, "
            "the foot cannot reach the floor pan; " + _FLOOR_KEYS
        )
    yf0 = float(model.foot_floor(q0)[1])
    if yf0 <= 0:
        raise EquilibriumError(
            f"the starting posture puts the foot below the floor (y_f = {yf0:.4g} m); " + _FLOOR_KEYS
        )
    q = settle(model, q0) if settle_first else q0
    if not np.all(np.isfinite(np.asarray(q))):
        raise EquilibriumError(
            "damped settling failed: the occupant found no seated posture. " + _settling_story(model, q0)
        )
    eq = compiled_equilibrium(model, q, NEWTON_ITERATIONS)
    rep = check_equilibrium(model, eq)
    if raise_on_failure:
        _raise_unless_ok(model, rep, q0)
    return rep


def _raise_unless_ok(model: SeatOccupant, rep: EquilibriumReport, q0) -> None:
    """Raise ``EquilibriumError`` saying what failed, unless the equilibrium converged and is
    stable and plausible."""
    if not rep.converged:
        raise EquilibriumError(
            "the static equilibrium did not converge: "
            + _newton_outcome(rep.residual, rep.tolerance, NEWTON_ITERATIONS)
            + ". "
            + _settling_story(model, q0)
        )
    if rep.foot_floor[1] <= 0:
        raise EquilibriumError(
            f"the equilibrium puts the foot below the floor (y_f = {rep.foot_floor[1]:.4g} m); " + _FLOOR_KEYS
        )
    findings = _posture_findings(model, rep.q)
    if not rep.stable:
        raise EquilibriumError(
            "the static equilibrium is unstable (reduced stiffness eigenvalues "
            f"{np.round(rep.reduced_stiffness_eigenvalues, 2).tolist()}); the seat parameters are past "
            "a fold of the equilibrium branch. Change them in smaller steps (continuation)"
            + "".join(f"; {f}" for f in findings)
            + "\n"
            + rep.summary()
        )
    if model.has_head and not rep.checks["head clear of the seat back"]:
        raise EquilibriumError(
            f"the head intersects the seat back at equilibrium (the back of the head is "
            f"{-rep.head_clearance:.4g} m behind the back line); tilt it forward with a smaller "
            "occupant.head.neck_angle, stiffen occupant.head.neck_stiffness or shorten "
            "occupant.head.length\n" + rep.summary()
        )
    if not rep.plausible:
        raise EquilibriumError(
            "the static equilibrium is implausible"
            + "".join(f"; {f}" for f in findings)
            + "\n"
            + rep.summary()
        )


# --- natural frequencies -----------------------------------------------------------------------
def instantaneous_foam(foam: FoamParams) -> FoamParams:
    """The foam with its Prony relaxation switched off (α = 0): the Prony states then act as a
    linear spring of modulus Σa, i.e. the instantaneous modulus, without dissipation."""
    return FoamParams(foam.k, foam.a, jnp.zeros_like(foam.alpha), foam.strain_max)


def linear_modes(model: SeatOccupant, eq: Equilibrium, variant: str = "elastic"):
    """(frequencies Hz, shapes n_q×(n_q−1)) of the undamped linearization; variant elastic|viscoelastic."""
    if variant not in ("elastic", "viscoelastic"):
        raise ValueError(f"linear_modes: variant must be 'elastic' or 'viscoelastic', got {variant!r}")
    return _linear_modes(model, eq, jnp.asarray(1.0 if variant == "viscoelastic" else 0.0))


@eqx.filter_jit
def _linear_modes(model: SeatOccupant, eq: Equilibrium, prony_weight):
    # one program for both variants: op by op, the autodiff of the mass and stiffness matrices
    # costs some 360 small compiles (13 s) on a CPU
    return model.modes(eq, prony_weight * model.instantaneous_prony_modulus())


def undamped_variant(model: SeatOccupant, variant: str) -> SeatOccupant:
    """The conservative model of a mode variant: no dampers, no friction, no Prony loss."""
    seat = eqx.tree_at(lambda s: s.damping, model.seat, jnp.zeros(()))
    if model.has_back_pivot:
        seat = eqx.tree_at(lambda s: s.back_pivot.damping, seat, jnp.zeros(()))
    if model.has_head:
        occupant = eqx.tree_at(lambda o: o.head.neck_damping, model.occupant, jnp.zeros(()))
        model = eqx.tree_at(lambda m: m.occupant, model, occupant)
    if variant == "elastic":
        return _frictionless(model, 0.0, seat=seat)
    return _frictionless(model, 1.0, seat=seat, foam=instantaneous_foam(model.foam))


@eqx.filter_jit
def _tangent_basis(model: SeatOccupant, q):  # one compile instead of some 40 op by op
    return model.tangent_basis(q)


@eqx.filter_jit
def _impulse_record(model: SeatOccupant, eq: Equilibrium, v0, duration: float, dt: float):
    n = int(round(duration / dt))
    ts = jnp.arange(n) * dt
    ns = model.seat.n_elements * model.foam.n_prony
    nq = model.n_q
    y0 = jnp.concatenate([jnp.zeros(nq), v0, jnp.zeros(ns)])
    from ..engine import Harmonic

    still = Harmonic(jnp.asarray(1.0), jnp.asarray(0.0))
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(lambda t, y, a: model.vector_field(t, y, still, eq)),
        diffrax.Tsit5(),
        0.0,
        ts[-1],
        dt,
        y0,
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=1e-9, atol=1e-12),
        max_steps=1_000_000,
        throw=False,
    )
    return sol.ys[:, :nq]


def impulse_frequencies(
    model: SeatOccupant,
    eq: Equilibrium,
    variant: str = "elastic",
    n_modes: int = 4,
    duration: float = 40.0,
    dt: float = 0.005,
    speed: float = 1e-4,
    seed: int = 0,
) -> np.ndarray:
    """Natural frequencies (Hz) by the paper's method: free response of the undamped system.

    An impulse gives the occupant a small random velocity on the constraint tangent space
    (``speed`` m/s or rad/s scale, so the response stays linear); the spectra of all the
    coordinates (Hann window, 8× zero padding) are summed in power and the ``n_modes`` highest
    local maxima are refined by parabolic interpolation of the log power.
    """
    cons = undamped_variant(model, variant)
    basis = np.asarray(_tangent_basis(cons, eq.q))
    rng = np.random.default_rng(seed)
    v0 = basis @ rng.standard_normal(basis.shape[1])
    v0 = jnp.asarray(speed * v0 / np.linalg.norm(v0))
    rec = np.asarray(_impulse_record(cons, eq, v0, duration, dt))
    rec = rec - rec.mean(axis=0)
    rec = rec / (rec.std(axis=0) + 1e-30)
    n = rec.shape[0]
    win = np.hanning(n)[:, None]
    nfft = 8 * n
    spec = np.sum(np.abs(np.fft.rfft(rec * win, n=nfft, axis=0)) ** 2, axis=1)
    freqs = np.fft.rfftfreq(nfft, dt)
    logp = np.log(spec + 1e-300)
    interior = np.flatnonzero((logp[1:-1] > logp[:-2]) & (logp[1:-1] >= logp[2:])) + 1
    interior = interior[freqs[interior] > 0.2]
    top = interior[np.argsort(logp[interior])[::-1][:n_modes]]
    out = []
    for i in sorted(top):
        a, b, c = logp[i - 1], logp[i], logp[i + 1]
        shift = 0.5 * (a - c) / (a - 2 * b + c)
        out.append(freqs[i] + shift * (freqs[1] - freqs[0]))
    return np.asarray(out)


def linear_response(model: SeatOccupant, eq: Equilibrium, freq_hz, accel) -> Array:
    """Closed-form small-amplitude response: complex harmonic-1 amplitudes of q − q* (m, rad).

    The linearization on the constraint tangent space, with the Prony terms as the complex
    modulus E*(ω) = Σ a_i·iω/(iω + α_i) on contacting elements (times ``model.viscoelastic``) and
    the element dampers: [K_r + Nᵀ Jᵀ diag(A t E*) J N + iω C_r − ω² M_r] X_r = −Nᵀ (Σ m ∂y_G/∂q) Z̈,
    with Z̈ = −i·accel the complex amplitude of z̈ = accel·sin(ωt) in the x ~ Re(X e^{iωt})
    convention of the engine. Friction is left out (it is zero at rest for "none"/"coulomb").
    """
    m_r, k_r, c_r, basis = model.reduced_matrices(eq)
    q = eq.q
    w = 2 * jnp.pi * jnp.asarray(freq_hz, dtype=float)
    foam = model.foam
    e_star = model.viscoelastic * jnp.sum(foam.a * 1j * w / (1j * w + foam.alpha))
    jac = jax.jacfwd(model.element_strains)(q) @ basis
    contact = (model.element_strains(q) > 0).astype(q.dtype)
    at = model.element_areas() * model.thickness() * contact
    k_v = jac.T @ ((at * e_star)[:, None] * jac)
    dyn = k_r + k_v + 1j * w * c_r - w**2 * m_r
    load = -basis.T @ model.base_load(q) * (-1j * accel)
    return basis @ solve_small(dyn, load)


def storage_natural_frequencies(model: SeatOccupant, eq: Equilibrium, iterations: int = 30) -> Array:
    """Natural frequencies (Hz) with the Prony storage modulus taken at each mode's own frequency:
    the fixed points f_k = f_k(E'(2π f_k)), by fixed-point iteration from the elastic values."""
    from ..foam import storage_loss_modulus

    f0, _ = model.modes(eq, 0.0)

    def one(k):
        def step(s: IterationState):
            e1, _ = storage_loss_modulus(model.foam, 2 * jnp.pi * s.x)
            return model.modes(eq, model.viscoelastic * e1)[0][k], False, True, s.info

        return iterate(step, f0[k], (), iterations, fixed=True).x

    return jnp.stack([one(k) for k in range(f0.shape[0])])
