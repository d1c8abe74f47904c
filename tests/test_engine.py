"""Steady-state and sweep engine (docs: model, analyses) against independent solutions.

- A linear foam (σ_e = k₁ε, no Prony modulus) turns the foam block into a base-excited linear SDOF,
  whose transient and steady-state response are known in closed form.
- The nonlinear foam block is compared with scipy's DOP853 integrating a right-hand side written
  here in numpy from docs: model/foam_block, over the same cycle plan.
- vmap vs a Python loop, continuation vs independent sweeps, and failure flagging.

Compiled programs are shared through module-scoped fixtures: one per (settings, shapes, direction).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import jaxseat as js

G = 9.81
SIDE = 0.0762
AREA, HEIGHT = SIDE**2, SIDE
sweep_jit = eqx.filter_jit(js.sweep)


def member(tree, i):
    return jax.tree.map(lambda x: x[i], tree)


# --- harmonic extraction and the drive -----------------------------------------------------------
def test_harmonic_coefficients_recover_synthetic_signal():
    n, n_p, H = 24, 3, 5
    rng = np.random.default_rng(1)
    amp = rng.uniform(0.1, 2.0, H)
    ph = rng.uniform(-np.pi, np.pi, H)
    x0 = 0.37
    t = np.arange(n * n_p) / n  # ω = 2π, whole periods
    x = x0 + sum(amp[h - 1] * np.cos(2 * np.pi * h * t + ph[h - 1]) for h in range(1, H + 1))
    y = 2.0 * x  # a second output channel
    got = np.asarray(js.engine.harmonic_coefficients(jnp.asarray(np.c_[x, y]), n, H))
    assert got.shape == (2, H + 1)
    want = np.r_[x0, amp * np.exp(1j * ph)]
    np.testing.assert_allclose(got[0], want, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(got[1], 2 * want, rtol=1e-12, atol=1e-13)
    # same thing through numpy's FFT (bins h·N_p of the M-point transform)
    fft = np.fft.fft(x) / x.size
    np.testing.assert_allclose(got[0, 1:], 2 * fft[n_p * np.arange(1, H + 1)], rtol=1e-12, atol=1e-13)


def test_harmonic_drive_kinematics():
    drive = js.Harmonic(jnp.asarray(2.3), jnp.asarray(1.7), jnp.asarray(0.4))
    for t in (0.0, 0.11, 0.93):
        np.testing.assert_allclose(
            float(jax.grad(drive.velocity)(t)), float(drive.acceleration(t)), rtol=1e-12
        )
        np.testing.assert_allclose(
            float(jax.grad(drive.displacement)(t)), float(drive.velocity(t)), rtol=1e-12
        )
    w = 2 * np.pi * 2.3
    np.testing.assert_allclose(float(drive.acceleration(0.2)), 1.7 * np.sin(w * 0.2 + 0.4), rtol=1e-14)


def test_settings_validation():
    with pytest.raises(ValueError, match="samples_per_cycle"):
        js.SteadyStateSettings(harmonics=3, samples_per_cycle=6)
    with pytest.raises(ValueError, match="samples_per_cycle"):
        js.SteadyStateSettings(harmonics=8, samples_per_cycle=10)
    with pytest.raises(ValueError, match="max_windows"):
        js.SteadyStateSettings(max_windows=1)
    with pytest.raises(ValueError, match="solver"):
        js.SteadyStateSettings(solver="euler")
    for kw in (
        {"harmonics": 0},
        {"window_cycles": 0},
        {"transient_seconds": -1.0},
        {"tol": 0.0},
        {"rtol": -1},
    ):
        with pytest.raises(ValueError):
            js.SteadyStateSettings(**kw)
    js.SteadyStateSettings(harmonics=3, samples_per_cycle=7)  # smallest valid n
    with pytest.raises(ValueError, match="direction"):
        js.sweep(js.FoamBlock(2.5), 0.1, jnp.asarray([1.0]), js.SteadyStateSettings(), direction="sideways")


# --- linear variant: exact SDOF ------------------------------------------------------------------
LIN_M, LIN_C, LIN_EPS0 = 2.5, 20.0, 0.3
LIN_K1 = LIN_M * G / (AREA * LIN_EPS0)  # Pa; equilibrium strain 0.3
LIN_K = AREA * LIN_K1 / HEIGHT  # N/m
LIN_FN = np.sqrt(LIN_K / LIN_M) / (2 * np.pi)  # ≈ 3.30 Hz
LIN_ACCEL = 0.1 * G  # peak strain excursion ≈ 0.08 at resonance: stays inside (0, 0.9)
LIN_FREQS = np.array([1.0, 2.5, LIN_FN, 4.5, 7.0])
# transient 8 s: free vibration decays as exp(-c t / 2m) = exp(-32) ≈ 1e-14 < 1e-9
LIN_SETTINGS = js.SteadyStateSettings(
    harmonics=3,
    transient_cycles=0,
    transient_seconds=8.0,
    window_cycles=2,
    max_windows=3,
    samples_per_cycle=32,
    tol=1e-9,
    atol_ss=1e-15,
    rtol=1e-11,
    atol=1e-14,
    solver="dopri8",
    max_steps=100_000,
)


def linear_block():
    foam = js.FoamParams([LIN_K1], [0.0], [1.0], strain_max=0.9)
    return js.FoamBlock(LIN_M, damping=LIN_C, foam=foam, viscoelastic=1.0)


def exact_frf(f_hz):
    """m ü + c u̇ + k u = −m·accel·sin(ωt): u = Re(X e^{iωt}) with sin = cos(· − π/2)."""
    w = 2 * np.pi * np.asarray(f_hz)
    return -LIN_M * LIN_ACCEL / (LIN_K - LIN_M * w**2 + 1j * LIN_C * w) * np.exp(-0.5j * np.pi)


@pytest.fixture(scope="module")
def linear_sweep():
    out = sweep_jit(linear_block(), LIN_ACCEL, jnp.asarray(LIN_FREQS), LIN_SETTINGS, "independent")
    return jax.tree.map(lambda x: np.asarray(x)[0], out)  # drop the direction axis


@pytest.mark.parametrize("i", range(len(LIN_FREQS)))
def test_linear_frf_amplitude_and_phase(linear_sweep, i):
    out = linear_sweep
    assert out.status[i] == js.Status.OK and out.converged[i]
    x1 = out.coeffs[i, 0, 1]
    want = exact_frf(LIN_FREQS[i])
    assert abs(x1 - want) <= 1e-6 * abs(want)  # complex: amplitude and phase together
    np.testing.assert_allclose(abs(x1), abs(want), rtol=1e-6)
    assert abs(np.angle(x1 / want)) < 1e-6
    # the strain stayed in the linear, in-contact range and the extremes match the exact amplitude
    assert out.diagnostics[i, 1] == 0.0
    peak = LIN_EPS0 + abs(want) / HEIGHT
    assert LIN_EPS0 + abs(want) / HEIGHT * np.cos(np.pi / 32) - 1e-9 <= out.diagnostics[i, 0] <= peak + 1e-9
    assert out.diagnostics[i, 0] < 0.9


def test_linear_frf_resonance_and_higher_harmonics(linear_sweep):
    c = linear_sweep.coeffs[:, 0, :]
    x1 = np.abs(c[:, 1])
    # harmonics 2..H and the mean offset are zero for a linear system
    assert np.all(np.abs(c[:, 2:]) <= 1e-8 * x1[:, None])
    assert np.all(np.abs(c[:, 0]) <= 1e-8 * x1)
    # phase lag of the relative displacement behind −m z̈ is 90° at the undamped resonance
    i = int(np.argmin(np.abs(LIN_FREQS - LIN_FN)))
    np.testing.assert_allclose(np.angle(c[i, 1]), 0.0, atol=1e-6)  # −π/2 (drive) − π/2 (resonance) + π (−m)


def test_integrate_linear_transient_closed_form():
    """integrate() from rest at equilibrium vs the exact free + forced response of the SDOF."""
    block = linear_block()
    f = 2.1
    drive = js.Harmonic(jnp.asarray(f), jnp.asarray(LIN_ACCEL))
    ts = jnp.linspace(0.0, 1.5, 61)
    ys, y_end, status, _ = js.integrate(block, drive, jnp.zeros(3), 1.5, LIN_SETTINGS, ts=ts)
    w, wn = 2 * np.pi * f, 2 * np.pi * LIN_FN
    zeta = LIN_C / (2 * np.sqrt(LIN_K * LIN_M))
    wd = wn * np.sqrt(1 - zeta**2)
    X = exact_frf(f)
    t = np.asarray(ts)
    up, vp0 = np.real(X * np.exp(1j * w * t)), np.real(1j * w * X)
    c1 = -np.real(X)
    c2 = (-vp0 + zeta * wn * c1) / wd
    u = up + np.exp(-zeta * wn * t) * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t))
    assert int(status) == js.Status.OK
    np.testing.assert_allclose(np.asarray(ys)[:, 0], u, rtol=0, atol=1e-9 * np.max(np.abs(u)))
    np.testing.assert_array_equal(np.asarray(ys)[:, 2], 0.0)  # a = 0: the Prony state never moves
    np.testing.assert_allclose(float(y_end[0]), u[-1], atol=1e-9 * np.max(np.abs(u)))


# --- nonlinear model vs scipy --------------------------------------------------------------------
# (mass kg, level g, viscoelastic, damping N s/m); the last two lift off for part of each period
NL_POINTS = [
    (2.5, 0.1, 0.0, 10.0),
    (1.83, 0.2, 0.0, 15.0),
    (2.5, 0.05, 1.0, 10.0),
    (1.0, 0.1, 1.0, 10.0),
    (1.0, 1.2, 0.0, 10.0),
    (1.5, 1.2, 1.0, 10.0),
]
NL_FREQS = np.array([2.0, 3.5])
NL_SETTINGS = js.SteadyStateSettings(
    harmonics=3,
    transient_cycles=4,
    transient_seconds=3.0,
    window_cycles=2,
    max_windows=3,
    samples_per_cycle=32,
    tol=1e-6,
    rtol=1e-10,
    atol=1e-13,
    solver="tsit5",
)


def nl_models():
    m, _, v, c = (jnp.asarray(x) for x in zip(*NL_POINTS, strict=True))
    return jax.vmap(lambda m, v, c: js.FoamBlock(m, damping=c, viscoelastic=v))(m, v, c)


def nl_levels():
    return jnp.asarray([p[1] * G for p in NL_POINTS])


@pytest.fixture(scope="module")
def nl_grid():
    out = js.sweep_grid(nl_models(), nl_levels(), jnp.asarray(NL_FREQS), NL_SETTINGS, "independent")
    return jax.tree.map(np.asarray, out)


class NumpyBlock:
    """The foam block of docs: model/foam_block in absolute height x, independent of jaxseat."""

    def __init__(self, mass, damping, visco, foam=None):
        foam = js.table1() if foam is None else foam
        self.coef = np.r_[np.asarray(foam.k)[::-1], 0.0]
        self.a, self.alpha, self.em = np.asarray(foam.a), np.asarray(foam.alpha), float(foam.strain_max)
        self.s_em = np.polyval(self.coef, self.em)
        self.d_em = np.polyval(np.polyder(self.coef), self.em)
        self.m, self.c, self.visco = mass, damping, visco
        self.eps0 = brentq(lambda e: AREA * self.sigma_e(e) - mass * G, 1e-9, self.em, xtol=1e-15, rtol=1e-15)
        self.x_eq = HEIGHT * (1 - self.eps0)

    def sigma_e(self, e):
        if e <= 0:
            return 0.0
        return np.polyval(self.coef, e) if e <= self.em else self.s_em + self.d_em * (e - self.em)

    def rhs(self, t, y, accel, f_hz):
        x, xd, s = y[0], y[1], y[2:]
        eps, eps_dot = (HEIGHT - x) / HEIGHT, -xd / HEIGHT
        contact = eps > 0
        sigma = max(self.sigma_e(eps) + s.sum(), 0.0) if contact else 0.0  # foam never pulls
        xdd = (AREA * sigma - self.c * xd) / self.m - G - accel * np.sin(2 * np.pi * f_hz * t)
        s_dot = self.visco * (self.a * (eps_dot if contact else 0.0) - self.alpha * s)
        return np.r_[xd, xdd, s_dot]

    def last_window(self, accel, f_hz, n_periods, window_cycles, n):
        """Integrate n_periods from rest at equilibrium; sample the last window_cycles periods."""
        t1 = n_periods / f_hz
        tk = t1 - window_cycles / f_hz + np.arange(window_cycles * n) / (n * f_hz)
        sol = solve_ivp(
            self.rhs,
            (0.0, t1),
            np.r_[self.x_eq, 0.0, np.zeros_like(self.a)],
            method="DOP853",
            rtol=1e-11,
            atol=1e-13,
            t_eval=tk,
            args=(accel, f_hz),
        )
        assert sol.success
        return sol.y[0] - self.x_eq, (HEIGHT - sol.y[0]) / HEIGHT


def dft(x, n, harmonics):
    """docs: model: X_h = (2/M) Σ x_k exp(−i h 2π k / n), mean for h = 0 (own numpy code)."""
    k = np.arange(x.size)
    X = np.array([2 / x.size * np.sum(x * np.exp(-2j * np.pi * h * k / n)) for h in range(harmonics + 1)])
    X[0] /= 2
    return X


# The viscoelastic lift-off point at the higher frequency is the slowest scipy reference (~10 s);
# it runs with the slow tests, its 2 Hz twin [5-0] covers that physics in the default suite.
NL_CASES = [
    pytest.param(i, j, id=f"{i}-{j}", marks=[pytest.mark.slow] if (i, j) == (5, 1) else [])
    for i in range(len(NL_POINTS))
    for j in range(len(NL_FREQS))
]


@pytest.mark.parametrize("i,j", NL_CASES)
def test_nonlinear_vs_scipy(nl_grid, i, j):
    mass, level, visco, damping = NL_POINTS[i]
    f = NL_FREQS[j]
    st = NL_SETTINGS
    assert nl_grid.status[i, 0, j] == js.Status.OK
    # the engine's cycle plan: whole transient periods, then `iterations` windows
    # (the transient also covers transient_time_constants x the model's slowest relaxation time,
    # checked against the state matrix in test_foam_block.py; the plan is an input here)
    tau = float(js.FoamBlock(mass, damping, viscoelastic=visco).relaxation_time())
    seconds = max(st.transient_seconds, st.transient_time_constants * tau)
    n_tr = max(np.ceil(st.transient_cycles), np.ceil(seconds * f))
    n_periods = n_tr + int(nl_grid.iterations[i, 0, j]) * st.window_cycles
    ref = NumpyBlock(mass, damping, visco)
    u, eps = ref.last_window(level * G, f, n_periods, st.window_cycles, st.samples_per_cycle)
    want = dft(u, st.samples_per_cycle, st.harmonics)
    got = nl_grid.coeffs[i, 0, j, 0]
    a1 = abs(want[1])
    np.testing.assert_allclose(np.abs(got[1:]), np.abs(want[1:]), rtol=1e-4, atol=1e-4 * a1)
    assert np.max(np.abs(got - want)) <= 1e-4 * a1  # complex coefficients incl. phase and mean
    # monitors: largest strain and lift-off fraction over the last window
    np.testing.assert_allclose(nl_grid.diagnostics[i, 0, j, 0], eps.max(), rtol=1e-6)
    assert abs(nl_grid.diagnostics[i, 0, j, 1] - np.mean(eps <= 0)) <= 1.0 / eps.size
    assert (nl_grid.diagnostics[i, 0, j, 1] > 0) == (level > 1.0)


def test_vmap_matches_python_loop(nl_grid):
    """sweep_grid (vmap over models) vs one jitted sweep per model.

    Smooth members agree to ~1e-13 (measured). The lift-off members (level > 1 g) agree to ~1e-8
    only: the kink of the contact force makes the adaptive step sequence sensitive to last-bit
    differences between the batched and unbatched programs (their step counts differ by ~0.5 %),
    so the difference is at the integrator's tolerance level, not at rounding level.
    """
    models, levels = nl_models(), nl_levels()
    for i, (_, level, _, _) in enumerate(NL_POINTS):
        one = sweep_jit(member(models, i), levels[i], jnp.asarray(NL_FREQS), NL_SETTINGS, "independent")
        c_loop, c_vmap = np.asarray(one.coeffs), nl_grid.coeffs[i]
        scale = np.max(np.abs(c_loop))
        rel = 1e-10 if level < 1.0 else 1e-7
        np.testing.assert_allclose(c_vmap, c_loop, rtol=0, atol=rel * scale)
        np.testing.assert_array_equal(nl_grid.status[i], np.asarray(one.status))
        np.testing.assert_array_equal(nl_grid.iterations[i], np.asarray(one.iterations))
        # phase-0 (end) states per component (u in m, u̇ in m/s, s in Pa): relative to each component's scale
        y_loop = np.asarray(one.y0)
        y_scale = np.max(np.abs(y_loop), axis=(0, 1)) + 1e-300
        assert np.all(np.abs(nl_grid.y0[i] - y_loop) <= 100 * rel * y_scale)


# --- continuation ---------------------------------------------------------------------------------
CONT_SETTINGS = js.SteadyStateSettings(harmonics=2, samples_per_cycle=32, tol=1e-5, rtol=1e-9, atol=1e-12)
CONT_FREQS = jnp.asarray([3.0, 3.5, 4.0])


@pytest.fixture(scope="module")
def continuation():
    block = js.FoamBlock(2.5, damping=10.0)  # 0.01 g: weakly nonlinear, one steady state per frequency
    return {
        d: jax.tree.map(np.asarray, sweep_jit(block, 0.01 * G, CONT_FREQS, CONT_SETTINGS, d))
        for d in ("independent", "up", "down", "both")
    }


@pytest.mark.slow  # ~20 s CPU on one core; run by .ci/run with the slow tests
def test_continuation_matches_independent(continuation):
    ref = continuation["independent"]
    assert ref.coeffs.shape[:2] == (1, CONT_FREQS.size)
    assert np.all(ref.status == 0) and np.all(ref.converged)
    scale = np.max(np.abs(ref.coeffs), axis=-1, keepdims=True)
    for d, n_dir in (("up", 1), ("down", 1), ("both", 2)):
        out = continuation[d]
        assert out.coeffs.shape[0] == n_dir
        assert np.all(out.status == 0) and np.all(out.converged)
        for k in range(n_dir):
            # both converged within tol of their own limit: the difference is a few tol
            assert np.all(np.abs(out.coeffs[k] - ref.coeffs[0]) <= 5 * CONT_SETTINGS.tol * scale[0])
    # 'both' is exactly 'up' and 'down' side by side, frequencies in the order given
    np.testing.assert_allclose(continuation["both"].coeffs[0], continuation["up"].coeffs[0], rtol=1e-12)
    np.testing.assert_allclose(continuation["both"].coeffs[1], continuation["down"].coeffs[0], rtol=1e-12)
    # the first point of an up sweep starts from equilibrium, like the independent solve
    np.testing.assert_allclose(continuation["up"].coeffs[0, 0], ref.coeffs[0, 0], rtol=1e-12)
    np.testing.assert_allclose(continuation["down"].coeffs[0, -1], ref.coeffs[0, -1], rtol=1e-12)


# --- failure flagging -----------------------------------------------------------------------------
# 40 transient cycles: 80 s at 0.5 Hz needs ≈ 6900 steps, 5 s at 8 Hz ≈ 1400 (2.5 kg, measured);
# windows need < 500. max_steps = 3500 therefore fails the 0.5 Hz point only.
FAIL_SETTINGS = js.SteadyStateSettings(
    harmonics=2,
    transient_cycles=40,
    transient_seconds=0.0,
    window_cycles=2,
    max_windows=2,
    samples_per_cycle=16,
    max_steps=3500,
)


def test_failure_flagging():
    # member 1 is over capacity (A·σ_e(0.7)/g ≈ 14.3 kg): NaN equilibrium
    models = jax.vmap(lambda m: js.FoamBlock(m))(jnp.asarray([2.5, 20.0]))
    out = js.sweep_grid(models, jnp.full(2, 0.05 * G), jnp.asarray([0.5, 8.0]), FAIL_SETTINGS, "independent")
    out = jax.tree.map(lambda x: np.asarray(x)[:, 0], out)  # (member, freq)
    # healthy member at 8 Hz
    assert out.status[0, 1] == js.Status.OK and out.converged[0, 1]
    assert np.all(np.isfinite(out.coeffs[0, 1])) and np.abs(out.coeffs[0, 1, 0, 1]) > 0
    assert np.isfinite(out.diagnostics[0, 1, 0])
    # the same member at 0.5 Hz runs out of steps during the transient
    assert out.status[0, 0] == js.Status.MAX_STEPS
    # the NaN member fails everywhere
    assert np.all(out.status[1] != js.Status.OK)
    for i, j in ((0, 0), (1, 0), (1, 1)):
        assert np.all(np.isnan(out.coeffs[i, j]))
        assert not out.converged[i, j]
        assert np.all(np.isnan(out.y0[i, j])) and np.isnan(out.diagnostics[i, j, 0])
    assert set(np.unique(out.status)) <= {int(s) for s in js.engine.STEADY_STATE_STATUSES}
