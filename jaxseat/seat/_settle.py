"""Damped settling to the seat's static equilibrium, and what to say where there is none.

A generic posture settles under gravity with extra viscous damping (elastic foam, no friction, the
floor constraint Baumgarte-stabilized); Newton then solves the equilibrium equations from where it
came to rest. Where it does not converge, the settling path says why in the config keys a user
writes: a pivoting back that gives way, a torso that tips past the back, a foot that misses the
floor, a hip that bottoms out. The model's constructor and ``prepare`` use this module; it knows the
model only through its methods, so the model module imports it and not the other way round.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..engine import solve_bordered
from ._linear import Equilibrium

SeatOccupant = eqx.Module  # annotation only: any seat-occupant model (the class imports this module)

SETTLE_SECONDS = 4.0  # s of damped settling; the slowest settled mode (≈1.7 Hz) is overdamped
SETTLE_RATE = 15.0  # 1/s, mass-proportional damping added during settling
NEWTON_ITERATIONS = 30


class EquilibriumError(ValueError):
    """No stable, plausible static equilibrium was found; the message says what failed."""


@eqx.filter_jit
def compiled_equilibrium(model: SeatOccupant, q0=None, iterations: int | None = None) -> Equilibrium:
    """``solve_equilibrium`` as one compiled program per model structure and
    ``iterations``: called outside jit op by op, its loop was compiled again at every call."""
    return model.solve_equilibrium(q0, iterations=iterations)


def _frictionless(model: SeatOccupant, viscoelastic: float, seat=None, foam=None) -> eqx.Module:
    """A copy of ``model`` without interface and floor friction (friction is a static field)."""
    return type(model)(
        occupant=model.occupant,
        seat=model.seat if seat is None else seat,
        foam=model.foam if foam is None else foam,
        viscoelastic=viscoelastic,
        baumgarte_a=model.baumgarte_a,
        baumgarte_b=model.baumgarte_b,
        q_guess=model.q_guess,
        gravity=model.gravity,
        friction="none",
        floor_friction=False,
        newton_iterations=model.newton_iterations,
    )


def elastic_variant(model: SeatOccupant) -> SeatOccupant:
    """The model without Prony terms and interface friction (for settling and modes)."""
    return _frictionless(model, 0.0)


def _settle_solution(model: SeatOccupant, q0, seconds, rtol, atol, max_steps, saveat):
    m = elastic_variant(model)
    nq = m.n_q

    def rhs(t, y, args):
        q, qd = y[:nq], y[nq:]
        s = jnp.zeros((m.seat.n_elements, m.foam.n_prony))
        qdd, _, _, kin = m.accelerations(q, qd, s, 0.0)
        bvec = kin.Jphi[:, None]
        # the extra damping enters like an applied force: solve its share on the tangent space
        extra, _ = solve_bordered(kin.M, bvec, bvec, -SETTLE_RATE * kin.M @ qd, jnp.zeros(1))
        return jnp.concatenate([qd, qdd + extra])

    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(rhs),
        diffrax.Tsit5(),
        0.0,
        seconds,
        1e-3,
        jnp.concatenate([q0, jnp.zeros(nq)]),
        saveat=saveat,
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
        max_steps=max_steps,
        throw=False,
    )
    return sol.ys[:, :nq], sol.result == diffrax.RESULTS.successful


@eqx.filter_jit
def settle(
    model: SeatOccupant,
    q0: Float[Array, " n_q"],
    seconds: float = SETTLE_SECONDS,
    *,
    rtol: float = 1e-7,
    atol: float = 1e-9,
    max_steps: int = 100_000,
) -> Array:
    """Damped settling under gravity from rest at q0 (m, rad); returns the final q.

    Elastic foam, no friction, and an extra damping force −κ·M(q)·q̇ (κ = SETTLE_RATE).
    Non-finite where the integration fails (e.g. the foot leaves the floor pan's valid branch).
    ``rtol``/``atol`` (m, rad) and ``max_steps``: the integrator's (a start for Newton needs less).
    """
    qs, ok = _settle_solution(model, q0, seconds, rtol, atol, max_steps, diffrax.SaveAt(t1=True))
    q = qs[-1]
    return jnp.where(ok & jnp.all(jnp.isfinite(q)), q, jnp.nan)


@eqx.filter_jit
def settle_path(model: SeatOccupant, q0: Float[Array, " n_q"], seconds: float = SETTLE_SECONDS):
    """The settling of ``settle`` at 41 times over ``seconds``: (times s, postures (41, n_q)
    m/rad, NaN after a failure). What a seat without an equilibrium does (see
    ``explain_no_equilibrium``)."""
    ts = jnp.linspace(0.0, seconds, 41)
    qs, _ = _settle_solution(model, q0, seconds, 1e-7, 1e-9, 100_000, diffrax.SaveAt(ts=ts))
    return ts, jnp.where(jnp.isfinite(qs), qs, jnp.nan)


_FLOOR_KEYS = (
    "check seat.floor.corner_x, seat.floor.depth and seat.angles.floor_pan against "
    "occupant.length.femur and occupant.length.shin"
)


def _posture_findings(model: SeatOccupant, q: np.ndarray) -> list[str]:
    """What is wrong with a posture reached by settling (host-side), each with the config keys a
    user changes; empty if nothing is."""
    q = jnp.asarray(q)
    n_p, n_k = (np.asarray(v) for v in model.support_normals(q))
    hip = np.asarray(q[:2])
    back = float(model.back_angle(q))
    torso = np.rad2deg(float(q[2]) - back)
    x_f, y_f = (float(v) for v in model.foot_floor(q))
    out = []
    if model.has_back_pivot:
        turn = np.rad2deg(back - float(model.seat.seat_back_angle))
        if abs(turn) > 5.0:
            out.append(
                f"the seat back gave way: it turned {turn:.1f} deg on its pin; "
                f"seat.back_pivot.stiffness = {float(model.seat.back_pivot.stiffness):g} N m/rad is too soft "
                "for the torso leaning on it (the default 2000 holds the default occupant), or tilt the "
                "spring's rest angle forward with a negative seat.back_pivot.preload"
            )
    if torso > 10.0:
        hint = (
            "a more upright seat.angles.seat_back, a smaller seat.angles.seat_pan, or friction at the "
            "cushions (seat.friction = 'coulomb') hold it"
        )
        if model.has_head:
            hint = (
                "the head's weight tips it: the frictionless pan's 110 deg back holds only about 1.3 kg "
                "of head with the default foam; 100-105 deg (seat.angles.seat_back) or a head leaning "
                "forward (negative occupant.head.neck_angle) hold the default head; or " + hint
            )
        out.append(
            f"the torso tipped back {torso:.0f} deg past the seat back and the hip slid forward to "
            f"{hip @ n_k:.2f} m in front of it (nothing holds it on the frictionless pan); {hint}"
        )
    elif torso < -10.0:
        out.append(
            f"the torso fell forward, {-torso:.0f} deg off the seat back; recline seat.angles.seat_back "
            "or move the occupant's centre of mass back (occupant.com_fraction.torso)"
        )
    if y_f <= 0:  # the foot's findings come first: they are the cause of what the torso does
        out.insert(0, f"the foot went below the floor (y_f = {y_f:.3g} m); " + _FLOOR_KEYS)
    elif x_f < 0:
        out.insert(
            0,
            f"the foot rests on the flat floor {-x_f:.2f} m short of the toe board, and only the toe "
            "board holds the body back against the seat back: bring seat.floor.corner_x "
            f"(now {float(model.seat.floor_corner_x):g} m) nearer, or " + _FLOOR_KEYS,
        )
    above = float(hip @ n_p)
    if above < 0.06:
        out.append(
            f"the hip sank to {above:.3f} m above the pan: the foam bottoms out under the load; thicker "
            "seat.foam_thickness.bottom, a larger seat.area.bottom or a stiffer [foam]"
        )
    return out


def _settling_story(model: SeatOccupant, q0) -> str:
    """What settling from q0 does, from the last finite posture of ``settle_path``."""
    ts, qs = (np.asarray(v) for v in settle_path(model, jnp.asarray(q0)))
    finite = np.flatnonzero(np.all(np.isfinite(qs), axis=1))
    if finite.size == 0:
        return "It failed at once; " + _FLOOR_KEYS + "."
    k = finite[-1]
    if k < len(ts) - 1:
        when = f"settling diverged after {ts[k]:.1f} s; by then"
    else:
        when = f"at the end of {ts[k]:.1f} s of settling"
    findings = _posture_findings(model, qs[k])
    if not findings:
        return f"No posture check failed {when}; " + _FLOOR_KEYS + "."
    return f"{when[0].upper()}{when[1:]}: " + "; ".join(findings) + "."


def explain_no_equilibrium(model: SeatOccupant, eq: Equilibrium, q0: Float[Array, " n_q"]) -> str:
    """The message of a ``SeatOccupant.prepare`` that did not converge: its residual against
    its tolerance and what settling from the generic posture q0 does (config keys named)."""
    head = (
        "the seat has no static equilibrium near q_guess: "
        + _newton_outcome(float(eq.residual), float(eq.tolerance), model.newton_iterations)
        + ". "
    )
    if not np.all(np.isfinite(np.asarray(q0))):
        return head + "No generic seated posture exists: the foot cannot reach the floor pan; " + _FLOOR_KEYS
    q = np.asarray(settle(model, q0))
    if np.all(np.isfinite(q)):
        if bool(compiled_equilibrium(model, jnp.asarray(q), NEWTON_ITERATIONS).converged):
            return head + (
                "Settling finds one: build the model with q_guess left out, or set q_guess to "
                "jaxseat.seat_equilibrium(model).q"
            )
    return head + _settling_story(model, q0)


def settled_guess(model: SeatOccupant) -> Array:
    """``model.q_guess`` replaced by the settled, converged equilibrium (memoized on the model's
    values); unchanged where the model is traced or batched or settling finds none."""
    q0 = model.q_guess
    leaves, treedef = jax.tree.flatten(model)
    if any(isinstance(x, jax.core.Tracer) for x in leaves) or q0.ndim != 1:
        return q0
    if not bool(np.all(np.isfinite(np.asarray(q0)))):
        return q0
    key = (treedef, tuple((np.asarray(x).dtype.str, np.shape(x), np.asarray(x).tobytes()) for x in leaves))
    if key not in _SETTLED:
        q = settle(model, q0)
        good = q0
        if bool(np.all(np.isfinite(np.asarray(q)))):
            eq = compiled_equilibrium(model, q, NEWTON_ITERATIONS)
            good = eq.q if bool(eq.converged) else q0
        if len(_SETTLED) >= 64:
            _SETTLED.pop(next(iter(_SETTLED)))
        _SETTLED[key] = good
    return _SETTLED[key]


_SETTLED: dict = {}


def _newton_outcome(residual: float, tolerance: float, steps: int) -> str:
    """How a Newton solve of the equilibrium equations ended, in words."""
    if not np.isfinite(residual):
        return f"Newton diverged within {steps} steps (the posture ran off where the equations hold)"
    return f"Newton ended at a residual of {residual:.3g} N after {steps} steps (tolerance {tolerance:.2g} N)"
