"""Foam law (docs/model/foam.md) and the cyclic compression test, checked against independent numerics.

Every reference here is computed without jaxseat: numpy.polyval for the polynomial, central finite
differences and scipy quadrature for derivatives and integrals, scipy.integrate.solve_ivp for the
Prony ODE, and a hand-written complex modulus for the storage/loss moduli.
"""

import tomllib
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad, solve_ivp

import jaxseat as js

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "foam" / "table1.toml"
FOAM = js.table1()
K = np.asarray(FOAM.k)
EM = float(FOAM.strain_max)


def poly_np(k, eps):
    """Σ_j k_j ε^j with numpy.polyval (highest power first, zero constant term)."""
    return np.polyval(np.r_[np.asarray(k)[::-1], 0.0], eps)


def poly_prime_np(k, eps):
    return np.polyval(np.polyder(np.r_[np.asarray(k)[::-1], 0.0]), eps)


def elastic_np(k, em, eps):
    """Independent σ_e: 0 out of contact, polynomial on (0, em], tangent line beyond (C1)."""
    eps = np.asarray(eps, float)
    beyond = poly_np(k, em) + poly_prime_np(k, em) * (eps - em)
    return np.where(eps <= 0, 0.0, np.where(eps <= em, poly_np(k, eps), beyond))


def fd(f, x, h=1e-6):
    return (f(x + h) - f(x - h)) / (2 * h)


sig = jax.jit(jax.vmap(lambda e: js.elastic_stress(FOAM, e)))
tan = jax.jit(jax.vmap(lambda e: js.tangent_modulus(FOAM, e)))
grad_sig = jax.jit(jax.vmap(jax.grad(lambda e: js.elastic_stress(FOAM, e))))
energy = jax.jit(jax.vmap(lambda e: js.energy_density(FOAM, e)))
grad_energy = jax.jit(jax.vmap(jax.grad(lambda e: js.energy_density(FOAM, e))))


# --- parameters and config ------------------------------------------------------------------------
def test_table1_config_matches_code():
    cfg = tomllib.loads(CONFIG.read_text())["foam"]
    np.testing.assert_array_equal(np.asarray(cfg["k"]), K)
    np.testing.assert_array_equal(np.asarray(cfg["a"]), np.asarray(FOAM.a))
    np.testing.assert_array_equal(np.asarray(cfg["alpha"]), np.asarray(FOAM.alpha))
    assert cfg["strain_max"] == EM
    # The published values themselves (docs/model/foam.md), so a typo in both places is caught too.
    np.testing.assert_array_equal(
        K, [2.43e4, 4.24e5, -8.17e6, 5.90e7, -2.32e8, 5.39e8, -7.39e8, 5.54e8, -1.75e8]
    )
    np.testing.assert_array_equal(np.asarray(FOAM.a), [3.26e4, -1.16e3])
    np.testing.assert_array_equal(np.asarray(FOAM.alpha), [0.419, 0.1026])
    assert EM == 0.70
    assert FOAM.n_prony == 2


# --- elastic polynomial ---------------------------------------------------------------------------
def test_horner_matches_polyval_table1():
    eps = np.linspace(1e-4, EM, 501)
    np.testing.assert_allclose(np.asarray(sig(jnp.asarray(eps))), poly_np(K, eps), rtol=1e-12, atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(
    k=st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=1, max_size=9),
    eps=st.floats(1e-3, 2.0),
)
def test_horner_matches_polyval_random_polynomials(k, eps):
    foam = js.FoamParams(k, [0.0], [1.0], strain_max=5.0)
    got = float(js.elastic_stress(foam, eps))
    want = float(poly_np(k, eps))
    scale = float(np.polyval(np.r_[np.abs(k)[::-1], 0.0], eps))  # bound on rounding
    assert abs(got - want) <= 1e-13 * scale + 1e-300


@pytest.mark.parametrize("eps", [0.01, 0.05, 0.2, 0.35, 0.46, 0.6, 0.69, 0.7, 0.72, 0.8, 1.2])
def test_tangent_modulus_vs_grad_and_fd(eps):
    e = jnp.asarray([eps])
    t = float(tan(e)[0])
    g = float(grad_sig(e)[0])
    f = fd(lambda x: elastic_np(K, EM, x), eps)
    np.testing.assert_allclose(t, g, rtol=1e-12)
    np.testing.assert_allclose(t, f, rtol=1e-7)
    if eps <= EM:
        np.testing.assert_allclose(t, poly_prime_np(K, eps), rtol=1e-11)


def test_elastic_beyond_strain_max_is_tangent_line():
    eps = np.linspace(EM, 1.5, 50)
    np.testing.assert_allclose(np.asarray(sig(jnp.asarray(eps))), elastic_np(K, EM, eps), rtol=1e-12)
    np.testing.assert_allclose(np.asarray(tan(jnp.asarray(eps[1:]))), poly_prime_np(K, EM), rtol=1e-12)
    assert bool(js.foam.out_of_range(FOAM, 0.7001)) and not bool(js.foam.out_of_range(FOAM, 0.7))


@pytest.mark.parametrize("eps", [0.02, 0.3, 0.5, 0.699, 0.7, 0.701, 0.75, 0.9, 1.3])
def test_energy_density_derivative_and_integral(eps):
    e = jnp.asarray([eps])
    # grad W = σ_e, in the valid range and in the C1 extension
    np.testing.assert_allclose(float(grad_energy(e)[0]), elastic_np(K, EM, eps), rtol=1e-11)
    # W = ∫ σ_e by adaptive quadrature of the independent stress
    w_ref, _ = quad(lambda x: float(elastic_np(K, EM, x)), 0.0, eps, epsabs=0, epsrel=1e-13, points=[EM])
    np.testing.assert_allclose(float(energy(e)[0]), w_ref, rtol=1e-10)


def test_c1_continuity_at_strain_max():
    h = 1e-7
    left, mid, right = (jnp.asarray([EM - h]), jnp.asarray([EM]), jnp.asarray([EM + h]))
    s_l, s_m, s_r = float(sig(left)[0]), float(sig(mid)[0]), float(sig(right)[0])
    slope = poly_prime_np(K, EM)
    np.testing.assert_allclose(s_m, poly_np(K, EM), rtol=1e-12)
    # value: both sides tend to σ_e(ε_max)
    assert abs(s_l - s_m) < 2 * h * abs(slope) and abs(s_r - s_m) < 2 * h * abs(slope)
    # slope: one-sided difference quotients from each side agree with the polynomial's slope
    np.testing.assert_allclose((s_m - s_l) / h, slope, rtol=1e-5)
    np.testing.assert_allclose((s_r - s_m) / h, slope, rtol=1e-5)
    # and the analytic derivative (grad and tangent_modulus) has no jump
    for x in (EM - 1e-9, EM + 1e-9):
        np.testing.assert_allclose(float(grad_sig(jnp.asarray([x]))[0]), slope, rtol=1e-6)
        np.testing.assert_allclose(float(tan(jnp.asarray([x]))[0]), slope, rtol=1e-6)
    # energy is C1 as well (value and σ_e)
    w_l, w_r = float(energy(left)[0]), float(energy(right)[0])
    np.testing.assert_allclose((w_r - w_l) / (2 * h), poly_np(K, EM), rtol=1e-6)


def test_no_tension():
    s_any = jnp.asarray([[0.0, 0.0], [5e3, -2e2], [-1e6, 3e4], [1e6, 1e6]])
    for eps in (0.0, -1e-9, -0.1, -2.0):
        assert float(js.elastic_stress(FOAM, eps)) == 0.0
        assert float(js.tangent_modulus(FOAM, eps)) == 0.0
        assert float(js.energy_density(FOAM, eps)) == 0.0
        np.testing.assert_array_equal(np.asarray(js.total_stress(FOAM, jnp.full(4, eps), s_any)), 0.0)
        assert not bool(js.foam.in_contact(eps))
    # In contact a strongly negative Prony stress cannot make the foam pull: clipped at 0.
    eps = jnp.asarray([0.1, 0.3, 0.6, 0.9])
    very_negative = jnp.asarray([[-1e7, 0.0], [-5e6, -5e6], [0.0, -1e9], [-1e8, 1.0]])
    np.testing.assert_array_equal(np.asarray(js.total_stress(FOAM, eps, very_negative)), 0.0)
    # ...while otherwise the stress is σ_e + Σ s_i exactly.
    s = jnp.asarray([[100.0, -20.0], [-300.0, 50.0], [1e3, 1e3], [0.0, 0.0]])
    want = elastic_np(K, EM, np.asarray(eps)) + np.asarray(s).sum(-1)
    np.testing.assert_allclose(np.asarray(js.total_stress(FOAM, eps, s)), want, rtol=1e-13)


def test_prony_rate_and_relaxation_out_of_contact():
    s = jnp.asarray([120.0, -7.0])
    a, al = np.asarray(FOAM.a), np.asarray(FOAM.alpha)
    np.testing.assert_allclose(
        np.asarray(js.foam.prony_rate(FOAM, 0.3, 0.02, s)), a * 0.02 - al * np.asarray(s)
    )
    # out of contact the face is free: ε̇ does not drive the states, they relax
    np.testing.assert_allclose(np.asarray(js.foam.prony_rate(FOAM, -0.01, 5.0, s)), -al * np.asarray(s))


def test_check_monotone():
    js.foam.check_monotone(FOAM)  # Table 1 rises on (0, 0.70]
    with pytest.raises(ValueError, match="strain_max"):
        js.foam.check_monotone(js.FoamParams(FOAM.k, FOAM.a, FOAM.alpha, strain_max=0.8))


# --- hypothesis properties on the valid range ------------------------------------------------------
valid = st.floats(1e-6, EM, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(e1=valid, e2=valid)
def test_elastic_stress_monotone(e1, e2):
    lo, hi = min(e1, e2), max(e1, e2)
    s_lo, s_hi = np.asarray(sig(jnp.asarray([lo, hi])))
    if hi - lo > 1e-9:
        assert s_hi > s_lo
    assert s_lo > 0
    assert float(tan(jnp.asarray([lo]))[0]) > 0


@settings(max_examples=60, deadline=None)
@given(e1=valid, e2=valid, lam=st.floats(0.0, 1.0))
def test_energy_nonnegative_and_convex(e1, e2, lam):
    em = lam * e1 + (1 - lam) * e2
    w1, w2, wm = np.asarray(energy(jnp.asarray([e1, e2, em])))
    assert w1 >= 0 and w2 >= 0 and wm >= 0
    # convexity (σ_e increasing); slack for rounding only
    assert wm <= lam * w1 + (1 - lam) * w2 + 1e-9 * max(w1, w2, 1e-300)


# --- Prony moduli ----------------------------------------------------------------------------------
@pytest.mark.parametrize("f_hz", [0.01, 0.1, 1.0, 3.5, 8.0])
def test_storage_loss_modulus_vs_complex_modulus(f_hz):
    w = 2 * np.pi * f_hz
    a, al = np.asarray(FOAM.a), np.asarray(FOAM.alpha)
    # s_i = a_i ε̇ - α_i s_i  =>  S_i/E = a_i iω / (iω + α_i)
    e_star = np.sum(a * 1j * w / (1j * w + al))
    stor, loss = js.storage_loss_modulus(FOAM, w)
    np.testing.assert_allclose(float(stor), e_star.real, rtol=1e-12)
    np.testing.assert_allclose(float(loss), e_star.imag, rtol=1e-12)
    if f_hz >= 1.0:  # docs/model/foam.md: ≈ a1 + a2 = 31.4 kPa, loss factor < 0.07 from 1 Hz up
        assert abs(float(stor) - 31.44e3) < 0.03 * 31.44e3
        assert float(loss) / float(stor) < 0.07


# --- cyclic test -----------------------------------------------------------------------------------
def _prony_reference(foam, rate, peak, cycles, t_eval):
    """solve_ivp of ds/dt = a ε̇(t) − α s for the triangular strain history, half cycle by half."""
    a, al = np.asarray(foam.a), np.asarray(foam.alpha)
    t_half = peak / rate
    s = np.zeros_like(a)
    out = np.zeros((t_eval.size, a.size))
    out[0] = s
    for i in range(2 * cycles):
        r = rate if i % 2 == 0 else -rate
        t0, t1 = i * t_half, (i + 1) * t_half
        sel = (t_eval > t0) & (t_eval <= t1 * (1 + 1e-14))
        sol = solve_ivp(
            lambda t, y, r=r: a * r - al * y,
            (t0, t1),
            s,
            method="DOP853",
            rtol=1e-12,
            atol=1e-12,
            t_eval=np.clip(t_eval[sel], t0, t1),
        )
        out[sel] = sol.y.T
        s = solve_ivp(lambda t, y, r=r: a * r - al * y, (t0, t1), s, "DOP853", rtol=1e-12, atol=1e-12).y[
            :, -1
        ]
    return out


def _triangle(t, rate, peak):
    t_half = peak / rate
    ph = np.mod(t, 2 * t_half)
    return np.where(ph <= t_half, rate * ph, 2 * peak - rate * ph)


@pytest.mark.parametrize(
    "foam, rate, peak, cycles",
    [
        (FOAM, 0.0043, 0.667, 3),  # Fig. 1 protocol
        (FOAM, 0.667 / 76.0, 0.667, 1),  # the 152 s single cycle behind Table 1
        (js.FoamParams(K, [2e4, 5e3, -1e3], [2.0, 0.3, 0.05]), 0.02, 0.5, 2),  # N = 3 terms
    ],
)
def test_cyclic_test_vs_solve_ivp(foam, rate, peak, cycles):
    res = js.cyclic_test(foam, strain_rate=rate, strain_peak=peak, cycles=cycles, points_per_half=200)
    t = np.asarray(res.time)
    t_half = peak / rate
    assert t.size == 2 * cycles * 200 + 1
    np.testing.assert_allclose(t[-1], 2 * cycles * t_half, rtol=1e-12)
    np.testing.assert_allclose(np.asarray(res.strain), _triangle(t, rate, peak), atol=1e-12)
    s_ref = _prony_reference(foam, rate, peak, cycles, t)
    scale = np.max(np.abs(s_ref))
    assert scale > 0
    np.testing.assert_allclose(np.asarray(res.prony), s_ref, rtol=1e-8, atol=1e-8 * scale)
    eps = np.asarray(res.strain)
    np.testing.assert_allclose(np.asarray(res.elastic), elastic_np(np.asarray(foam.k), 0.7, eps), rtol=1e-12)
    raw = elastic_np(np.asarray(foam.k), 0.7, eps) + s_ref.sum(-1)
    want = np.where(eps > 0, np.maximum(raw, 0.0), 0.0)
    np.testing.assert_allclose(np.asarray(res.stress), want, rtol=1e-7, atol=1e-8 * scale)
    # labels
    cyc, load = np.asarray(res.cycle), np.asarray(res.loading)
    assert cyc.min() == 0 and cyc.max() == cycles - 1
    np.testing.assert_array_equal(load[1:], np.diff(eps) > 0)


def test_cyclic_hysteresis_loop():
    res = js.cyclic_test(FOAM, strain_rate=0.0043, strain_peak=0.667, cycles=3, points_per_half=400)
    eps, sig_, cyc, load = (np.asarray(x) for x in (res.strain, res.stress, res.cycle, res.loading))
    first = cyc == 0
    lo_e, lo_s = eps[first & load], sig_[first & load]
    un = first & ~load
    un_e, un_s = eps[un][::-1], sig_[un][::-1]  # increasing strain for interp
    grid = np.linspace(0.02, 0.65, 64)
    loading = np.interp(grid, lo_e, lo_s)
    unloading = np.interp(grid, un_e, un_s)
    assert np.all(loading > unloading)
    # the loop width is of the order of the Prony modulus times the strain-rate scale
    assert np.max(loading - unloading) > 100.0


def test_cyclic_test_rejects_bad_input():
    for kw in ({"strain_rate": 0.0}, {"strain_peak": -0.1}, {"cycles": 0}):
        with pytest.raises(ValueError):
            js.cyclic_test(FOAM, **kw)
