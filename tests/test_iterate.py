"""The engine's one iteration loop and one arclength march, on problems with closed forms: Newton
on x² = 2, and an S-shaped curve f = x³ − x + 2 whose folds sit at f = 2 ± 2/(3√3)."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxseat.engine import ContinuationSettings, Status, branch_events
from jaxseat.engine._arclength import Corrector, march
from jaxseat.engine._iterate import IterationState, iterate


def _sqrt2_step(s: IterationState):
    x = s.x
    r = x * x - 2.0
    done = jnp.abs(r) <= 1e-14
    return jnp.where(done, x, x - r / (2.0 * x)), done, jnp.isfinite(x), s.info + 1


def test_newton_converges_quadratically_and_counts_both_ways():
    c = iterate(_sqrt2_step, jnp.asarray(1.0), jnp.asarray(0), 20)
    assert bool(c.done) and bool(c.ok)
    assert float(c.x) == pytest.approx(math.sqrt(2.0), rel=1e-15)
    # From 1.0: 1.5, 1.4167, 1.41421568, 1.41421356237469, then the test passes.
    assert int(c.i) == 6 and int(c.info) == 6  # every linearization counts, the last included
    steps = iterate(_sqrt2_step, jnp.asarray(1.0), jnp.asarray(0), 20, count_converged=False)
    assert int(steps.i) == int(c.i) - 1 and float(steps.x) == float(c.x)


def test_loop_stops_at_the_budget_a_failed_step_or_a_known_answer():
    short = iterate(_sqrt2_step, jnp.asarray(1.0), jnp.asarray(0), 2)
    assert int(short.i) == 2 and not bool(short.done) and float(short.x) == pytest.approx(17 / 12)
    failed = iterate(_sqrt2_step, jnp.asarray(1.0), jnp.asarray(0), 20, ok0=False)
    assert int(failed.i) == 0 and float(failed.x) == 1.0
    known = iterate(_sqrt2_step, jnp.asarray(1.0), jnp.asarray(0), 20, done0=True)
    assert int(known.i) == 0 and bool(known.done)
    # A non-finite iterate fails the step, which ends the loop with ok False.
    nan = iterate(_sqrt2_step, jnp.asarray(jnp.nan), jnp.asarray(0), 20)
    assert int(nan.i) == 1 and not bool(nan.ok) and not bool(nan.done)


def test_lanes_of_a_vmapped_loop_keep_their_own_counts():
    starts = jnp.asarray([1.0, 1.4142135623730951, 100.0])
    c = jax.vmap(lambda x: iterate(_sqrt2_step, x, jnp.asarray(0), 30))(starts)
    assert np.all(np.asarray(c.done))
    np.testing.assert_allclose(np.asarray(c.x), math.sqrt(2.0), rtol=1e-15)
    i = np.asarray(c.i)
    assert i[1] == 1 and i[0] == 6 and i[2] > i[0]  # the exact start only tests


class SCurve(Corrector):
    """g(x, f) = x³ − x + 2 − f = 0 with unknowns u = (x, f): two folds where 3x² = 1."""

    sigma_f: float

    def scale(self, sig):
        return jnp.concatenate([sig, jnp.asarray([self.sigma_f])])

    def jac(self, u):
        return jnp.asarray([3.0 * u[0] ** 2 - 1.0, -1.0])

    def correct(self, u_pred, t, sig):
        d = self.scale(sig)

        def step(s: IterationState):
            u = s.x
            g = u[0] ** 3 - u[0] + 2.0 - u[1]
            arc = jnp.sum(t * (u - u_pred) / d**2)
            done = (jnp.abs(g) <= 1e-12) & (jnp.abs(arc) <= 1e-12)
            a = jnp.stack([self.jac(u), t / d**2])
            du = jnp.linalg.solve(a, -jnp.stack([g, arc]))
            return jnp.where(done, u, u + du), done, jnp.all(jnp.isfinite(u)), s.info

        c = iterate(step, u_pred, jnp.zeros(()), 8)
        return c.x, c.x, c.i, c.done & c.ok

    def tangent(self, u, t_prev, sig):
        t = jnp.asarray([1.0, 3.0 * u[0] ** 2 - 1.0])
        t = t / jnp.sqrt(self.inner(t, t, sig))
        return t * jnp.sign(self.inner(t, t_prev, sig))

    def inner(self, a, b, sig):
        d = self.scale(sig)
        return jnp.sum(a * b / d**2)

    def freq(self, u):
        return u[1]

    def rescale(self, sig, u):
        return jnp.maximum(sig, jnp.abs(u[:1]))


def test_march_follows_an_s_curve_through_both_folds():
    x0 = -1.6
    f_start, f_end = x0**3 - x0 + 2.0, 4.0
    corr = SCurve(sigma_f=f_end - f_start)
    u0 = jnp.asarray([x0, f_start])
    sig0 = jnp.asarray([abs(x0)])
    t0 = corr.tangent(u0, jnp.asarray([0.0, 1.0]), sig0)
    cont = ContinuationSettings(max_points=200, ds0=0.01, ds_max=0.05)
    ok0, status0 = jnp.asarray(True), jnp.asarray(Status.OK)

    @jax.jit
    def trace(u, t):
        return march(corr, cont, u, t, sig0, u, 0, ok0, status0, f_start, f_end)

    c = trace(u0, t0)
    n = int(c.k)
    assert bool(c.reached) and int(c.status) == Status.OK and 20 < n < 200
    x, f = np.asarray(c.points.u)[:n].T
    np.testing.assert_allclose(f, x**3 - x + 2.0, atol=1e-11)  # every point on the curve
    assert np.all(np.diff(x) > 0) and f[-1] > f_end  # one way along it, past the far end
    ev = branch_events(f, np.asarray(c.points.s)[:n], np.asarray(c.points.dfds)[:n], np.ones(n))
    folds = sorted(e["freq_hz"] for e in ev["folds"])
    fold_f = 2.0 + np.asarray([-1.0, 1.0]) * 2.0 / (3.0 * math.sqrt(3.0))
    np.testing.assert_allclose(folds, fold_f, atol=2e-3)
    assert not np.isfinite(np.asarray(c.points.u)[n:]).any()  # buffers past the end stay NaN


def test_fixed_count_takes_every_step_and_is_reverse_differentiable():
    """``fixed=True``: exactly n steps (no stopping rule), and ``jax.grad`` through them equals
    the closed form d√a/da = 1/(2√a); the stopping loop is forward-mode only."""

    def root(a, fixed):
        def step(s: IterationState):
            return s.x - (s.x * s.x - a) / (2.0 * s.x), jnp.asarray(False), jnp.asarray(True), s.info

        return iterate(step, jnp.asarray(1.0), (), 9, fixed=fixed)

    c = root(2.0, True)
    assert int(c.i) == 9 and float(c.x) == pytest.approx(math.sqrt(2.0), rel=1e-15)
    g = jax.grad(lambda a: root(a, True).x)(3.0)
    assert float(g) == pytest.approx(0.5 / math.sqrt(3.0), rel=1e-12)
    with pytest.raises(ValueError, match="[Rr]everse-mode"):
        jax.grad(lambda a: root(a, False).x)(3.0)
