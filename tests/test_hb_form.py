"""The balance's variables z = y − d(y): Prony rates without a jump at lift-off."""

from __future__ import annotations

from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat
from jaxseat.engine import (
    BalanceForm,
    HarmonicBalance,
    SteadyStateModel,
    balance_problem,
    harmonic_balance,
    steady_state,
)

G = 9.81


def _block_states(model, eps, v, s):
    """Foam-block states (u, u̇, s) with strain ε and velocity v (m/s)."""
    eps0 = float(model.equilibrium_strain())
    u = (eps0 - eps) * float(model.height)
    return jnp.concatenate([jnp.asarray([u, v]), jnp.asarray(s)])


class _Oscillator(SteadyStateModel):
    """A linear oscillator with no rate offset (the interface's default)."""

    output_names: ClassVar[tuple[str, ...]] = ("x",)
    output_units: ClassVar[tuple[str, ...]] = ("m",)

    def prepare(self):
        return None

    def initial_state(self, aux):
        return jnp.zeros(2)

    def vector_field(self, t, y, drive, aux):
        return jnp.stack([y[1], -y[0] - 0.1 * y[1] - drive.acceleration(t)])

    def outputs(self, t, y, drive, aux):
        return y[:1]


def test_rate_offset_removes_the_prony_jump_at_lift_off():
    """Viscoelastic block crossing ε = 0 at ε̇ = 0.5/s: the Prony rates jump by a_i·ε̇ (on ±1e-9
    strain either side), the balance's rates are continuous to 1e-6 of that jump; z ↔ y round-trips
    exactly; the offset is zero in the coordinate and velocity rows; an elastic block and the
    third-party default (no override) are left as they are."""
    model = jaxseat.FoamBlock(2.0, 10.0, viscoelastic=True)
    form, aux_b = balance_problem(model)
    assert isinstance(form, BalanceForm) and balance_problem(form, aux_b)[0] is form
    aux = aux_b[0]
    drive = jaxseat.Harmonic(3.0, 0.2 * G)
    v = -0.5 * float(model.height)  # ε̇ = −v/height = 0.5 /s
    s = np.array([120.0, -40.0])
    above, below = (_block_states(model, e, v, s) for e in (1e-9, -1e-9))
    jump = np.asarray(model.vector_field(0.1, above, drive, aux) - model.vector_field(0.1, below, drive, aux))
    a = np.asarray(model.foam.a)
    np.testing.assert_allclose(jump[2:], a * 0.5, rtol=1e-6)
    z_above, z_below = form.from_state(above, aux_b), form.from_state(below, aux_b)
    dz = np.asarray(
        form.vector_field(0.1, z_above, drive, aux_b) - form.vector_field(0.1, z_below, drive, aux_b)
    )
    assert np.max(np.abs(dz[2:])) < 1e-6 * np.max(a * 0.5)
    np.testing.assert_allclose(
        np.asarray(form.to_state(z_above, aux_b)), np.asarray(above), rtol=0, atol=1e-12
    )
    d = np.asarray(model.rate_offset(above, aux, None))
    assert np.all(d[:2] == 0)
    np.testing.assert_allclose(d[2:], a * 1e-9, rtol=1e-6)
    # ż is the chain rule along the flow: d/dt (y − d(y)) by a forward difference of one step.
    h = 1e-7
    y_next = above + h * model.vector_field(0.1, above, drive, aux)
    fd = (np.asarray(form.from_state(y_next, aux_b)) - np.asarray(z_above)) / h
    np.testing.assert_allclose(
        fd, np.asarray(form.vector_field(0.1, z_above, drive, aux_b)), rtol=1e-5, atol=1e-3
    )
    elastic = jaxseat.FoamBlock(2.0, 10.0, viscoelastic=False)
    assert np.all(np.asarray(elastic.rate_offset(above, aux, None)) == 0)
    plain = _Oscillator()
    assert balance_problem(plain) == (plain, None)


@pytest.mark.slow  # ~2.5 min: compiles the seat's balance at H = 8 and 16 and a tight transient run
def test_seat_lift_off_orbits_converge_and_match_the_transient_method():
    """Seat (Prony terms on) at 0.1 g, 7 and 8 Hz, where the front cushion and the lower back lift
    off for part of each period (diagnostic liftoff_fraction > 0.05): Newton from the equilibrium
    converges in ≤ 10 iterations without retries or homotopies at H = 8 and 16 (before the change
    of variables it stalled at a residual of 0.05–0.8 after 30). Reference: the transient method
    (rtol 1e-10) started on the H = 16 orbit, run until two windows agree within 1e-6 (secant
    shooting does not converge there: residual 9e-3). Harmonic-1 amplitudes of the kinematic
    outputs within 1e-3 (H = 8; measured 3.9e-4) and 5e-4 (H = 16; measured 1.5e-4) of their
    own size, and smaller at H = 16; the period defect of H = 16 below defect_tol."""
    rep = jaxseat.seat_equilibrium(jaxseat.SeatOccupant())
    model = jaxseat.SeatOccupant(q_guess=rep.q)
    st = jaxseat.SteadyStateSettings(harmonics=1, rtol=1e-10, atol=1e-12)
    accel = jnp.asarray(0.1 * G)
    fs = jnp.asarray([7.0, 8.0])
    out = {}
    for h in (8, 16):
        hb = HarmonicBalance(harmonics=h, samples=8 * h, retry=False, homotopy=0, floquet="none")
        o = jax.jit(jax.vmap(lambda f, hb=hb: harmonic_balance(model, jaxseat.Harmonic(f, accel), st, hb)))(
            fs
        )
        assert bool(np.all(np.asarray(o.converged))), h
        assert int(np.max(np.asarray(o.iterations))) <= 10, h
        assert float(np.min(np.asarray(o.diagnostics[:, 1]))) > 0.05, h  # lift-off on the orbit
        out[h] = o
    assert float(np.max(np.asarray(out[16].stats["period_defect"]))) < 1e-3
    st_ref = jaxseat.SteadyStateSettings(harmonics=1, rtol=1e-10, atol=1e-12, tol=1e-6, max_windows=64)
    ref = jax.jit(
        jax.vmap(lambda f, y0: steady_state(model, jaxseat.Harmonic(f, accel), y0, st_ref, continuing=True))
    )(fs, out[16].y0)
    assert bool(np.all(np.asarray(ref.converged)))
    kinematic = np.array([not n.startswith("force") for n in model.output_names])
    a_ref = np.abs(np.asarray(ref.coeffs[:, kinematic, 1]))
    errs = {}
    for h, bound in ((8, 1e-3), (16, 5e-4)):
        err = np.abs(np.abs(np.asarray(out[h].coeffs[:, kinematic, 1])) - a_ref) / a_ref
        print(f"H = {h}: max |X_1| error of the kinematic outputs {err.max():.2e}")
        assert err.max() < bound, h
        errs[h] = err.max()
    assert errs[16] < errs[8]
