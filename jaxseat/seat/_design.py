"""Seat design: the design map θ = (cushion foam thickness, foam stiffness scale, element damping)
onto the seat-occupant model, and the H-point transmissibility along a cushion-thickness path."""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from ..analyses import transmissibility
from ._calibrate_linear import base_model_from_config, settle_equilibrium
from ._geometry import N_Q
from ._model import Equilibrium, SeatOccupant, output_names

HIP_Z = output_names().index("hip_z")  # output index of the H-point's vertical motion (seat frame)
NEWTON_ITERATIONS = 10  # per substep of the thickness continuation
SUBSTEPS = 4  # Newton continuation steps between two thicknesses of the path


def design_model(base: SeatOccupant, theta, q_guess) -> SeatOccupant:
    """``base`` with the design θ = (cushion foam thickness m, stress-law scale 1, element damping
    N s/m) and the Newton start ``q_guess``."""
    foam = base.foam
    return eqx.tree_at(
        lambda m: (m.seat.foam_thickness_bottom, m.seat.damping, m.foam.k, m.foam.a, m.q_guess),
        base,
        (theta[0], theta[2], foam.k * theta[1], foam.a * theta[1], jnp.asarray(q_guess)),
    )


def default_seat(q_start=None) -> tuple[SeatOccupant, np.ndarray]:
    """The default seat-occupant model with ``q_guess`` at its equilibrium q*, and q*: settled
    from the generic posture, or Newton's from ``q_start`` (m, m, rad, rad, rad; a known q*)."""
    base, _ = base_model_from_config()
    if q_start is None:
        q = np.asarray(settle_equilibrium(base).q)
    else:
        q_start = np.asarray(q_start, dtype=float)
        if q_start.shape != (N_Q,) or not np.all(np.isfinite(q_start)):
            raise ValueError(
                f"default_seat: q_start must be {N_Q} finite values (xi m, zeta m, theta1..3 rad), "
                f"got shape {q_start.shape}; leave it out to settle the seat instead"
            )
        base = eqx.tree_at(lambda m: m.q_guess, base, jnp.asarray(q_start))
        q = np.asarray(base.prepare().q)
    return eqx.tree_at(lambda m: m.q_guess, base, jnp.asarray(q)), q


@eqx.filter_jit
def _thickness_kernel(base, q0, path, restart, f_hz):
    """Equilibria along the thickness path (Newton continuation, ``SUBSTEPS`` steps between grid
    points, back to the default equilibrium where ``restart``) and the H-point transmissibility at
    each, vmapped. One copy of the Newton solve and one of the linearization get compiled."""
    t_default = base.seat.foam_thickness_bottom

    def theta(t):
        return jnp.stack([t, jnp.ones(()), base.seat.damping])

    def newton(t, q):
        return design_model(base, theta(t), q).solve_equilibrium(iterations=NEWTON_ITERATIONS)

    def step(carry, x):
        t, again = x
        q, t_prev = carry
        q = jnp.where(again, jnp.asarray(q0), q)
        t_prev = jnp.where(again, t_default, t_prev)

        def sub(k, c):
            eq = newton(t_prev + (t - t_prev) * k / SUBSTEPS, c[0])
            good = jnp.isfinite(eq.residual) & (eq.residual < 1e-6)
            return jnp.where(good, eq.q, c[0]), eq  # a failed substep keeps the last good q

        start = Equilibrium(q=q, lam=jnp.zeros(()), residual=jnp.full((), jnp.inf), tolerance=jnp.zeros(()))
        q, eq = jax.lax.fori_loop(1, SUBSTEPS + 1, sub, (q, start))
        return (q, t), eq

    q0 = jnp.asarray(q0)
    _, eq = jax.lax.scan(step, (q0, jnp.asarray(t_default)), (path, restart))

    def trans(t, e):
        return transmissibility(design_model(base, theta(t), e.q), f_hz, (HIP_Z,), jnp.ones(1), e)[0]

    return jax.vmap(trans)(path, eq), eq.residual, eq.q[:, 1]


def thickness_response(base: SeatOccupant, q0, thickness_mm, f_hz) -> xr.Dataset:
    """H-point transmissibility (thickness_mm × freq_hz) of the linearized seat at the frequencies
    ``f_hz`` (Hz), each cushion thickness (mm; the default's is always included) at its own static
    equilibrium, found by Newton continuation outward from the default (one ``lax.scan`` each way),
    the transmissibilities vmapped over the path: one compiled call."""
    t0 = float(base.seat.foam_thickness_bottom)
    t = np.unique(np.round(np.append(np.asarray(thickness_mm, float) * 1e-3, t0), 9))  # default always in
    down, up = t[t <= t0][::-1], t[t > t0]  # outward from the default, each way
    thick = np.concatenate([down, up])
    restart = np.zeros(thick.size, bool)
    restart[[0, down.size if up.size else 0]] = True
    f = np.asarray(f_hz, float)
    trans, res, zeta = (
        np.asarray(x) for x in _thickness_kernel(base, q0, jnp.asarray(thick), jnp.asarray(restart), f)
    )
    keep = np.sort(np.unique(thick, return_index=True)[1])
    order = keep[np.argsort(thick[keep])]
    return xr.Dataset(
        {
            "transmissibility": (("thickness_mm", "freq_hz"), trans[order], {"units": "1"}),
            "equilibrium_residual": ("thickness_mm", res[order], {"units": "N"}),
            "h_point_height": ("thickness_mm", zeta[order], {"units": "m"}),
        },
        coords={"thickness_mm": 1e3 * thick[order], "freq_hz": ("freq_hz", f, {"units": "Hz"})},
    )
