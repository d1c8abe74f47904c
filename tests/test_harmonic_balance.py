"""Harmonic balance against closed forms, shooting, finite differences, and its bad-input handling."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat
from jaxseat.engine import (
    ContinuationSettings,
    HarmonicBalance,
    Status,
    branch_events,
    continuation,
    harmonic_balance,
    shooting,
)
from jaxseat.engine._harmonic_balance import masked_orbit

G = 9.81
TIGHT = dict(harmonics=3, rtol=1e-11, atol=1e-13)
# The default seat's static equilibrium (m, m, rad, rad, rad) as ``seat_equilibrium`` returns it:
# a start for the statics' Newton solve in ``prepare``.
Q_SEAT = (0.1153, 0.1210, np.radians(110.41), np.radians(7.80), np.radians(-31.90))


def _block_batch(visco, hb, st):
    """jit(vmap) over (mass, accel, freq) of the foam block by harmonic balance."""

    def one(m, a, f):
        model = jaxseat.FoamBlock(m, 10.0, viscoelastic=visco)
        return harmonic_balance(model, jaxseat.Harmonic(f, a), st, hb)

    return jax.jit(jax.vmap(one))


def test_small_amplitude_matches_the_closed_form_linear_response():
    """At 1e-4 g the block is linear about its equilibrium: |X_1| = m a / |k*(ω) − m ω² + i c ω|
    with k*(ω) = (A/H)(σ_e'(ε₀) + Σ a_i iω/(α_i + iω)) (Prony terms on) or (A/H) σ_e'(ε₀)
    (elastic). Measured within 3e-7 over 1.5–7 Hz incl. resonance; asserted 1e-5."""
    m, c, a = 2.5, 10.0, 1e-4 * G
    freqs = np.array([1.5, 2.5, 3.3, 4.0, 7.0])
    st = jaxseat.SteadyStateSettings(harmonics=1, rtol=1e-10, atol=1e-13)
    hb = HarmonicBalance(harmonics=4, samples=32, floquet="none", verify=False)
    for visco in (False, True):
        model = jaxseat.FoamBlock(m, c, viscoelastic=visco)
        out = _block_batch(visco, hb, st)(jnp.full(5, m), jnp.full(5, a), jnp.asarray(freqs))
        assert np.all(np.asarray(out.status) == Status.OK)
        eps0 = float(model.equilibrium_strain())
        w = 2 * np.pi * freqs
        e_el = float(jaxseat.tangent_modulus(model.foam, eps0))
        prony = np.sum(
            np.asarray(model.foam.a)[None]
            * 1j
            * w[:, None]
            / (np.asarray(model.foam.alpha) + 1j * w[:, None]),
            1,
        )
        k = float(model.area / model.height) * (e_el + (prony if visco else 0.0))
        expected = m * a / np.abs(k - m * w**2 + 1j * c * w)
        got = np.abs(np.asarray(out.coeffs)[:, 0, 1])
        assert np.max(np.abs(got / expected - 1)) < 1e-5, (visco, got / expected - 1)


@pytest.mark.parametrize(
    "visco, mass, level_g, freqs, h, n",
    [
        pytest.param(False, 2.5, 0.05, [2.0, 3.3, 5.5], 8, 64, marks=pytest.mark.slow),  # ~15 s
        pytest.param(True, 2.5, 0.2, [2.5, 3.2, 4.5], 8, 64, marks=pytest.mark.early),
        # lift-off: 5 % and 40 % of the period; ~20 s (H = 32), with the slow tests for the default
        # suite's time (the viscoelastic case above and the batch tests cover the default path)
        pytest.param(False, 1.0, 0.5, [4.0, 4.5], 32, 256, marks=pytest.mark.slow),
    ],
)
def test_harmonic_one_matches_shooting(visco, mass, level_g, freqs, h, n):
    """|X_1| within 1e-4 of tight shooting (measured ≤ 1.5e-5 with lift-off at H = 32, ≤ 1e-10
    without), period_defect small, Floquet multipliers of the monodromy equal shooting's. The
    lift-off points start from the shooting orbit's projection (several orbits coexist there)."""
    st = jaxseat.SteadyStateSettings(**TIGHT)
    hb = HarmonicBalance(harmonics=h, samples=n)
    model = jaxseat.FoamBlock(mass, 10.0, viscoelastic=visco)
    accel = jnp.asarray(level_g * G)
    fs = jnp.asarray(freqs)
    sh = jax.jit(jax.vmap(lambda f: shooting(model, jaxseat.Harmonic(f, accel), settings=st)))(fs)
    assert bool(sh.converged.all())
    aux = model.prepare()
    b_tau = 2 * np.pi * np.arange(n) / n

    def from_shooting(f, y0):
        drive = jaxseat.Harmonic(f, accel)
        ys = jaxseat.integrate(model, drive, y0, 1.0 / f, st, aux, jnp.asarray(b_tau) / drive.omega)[0]
        start = None
        if h >= 16:  # lift-off: start on shooting's branch
            from jaxseat.engine._hb_linalg import basis

            start = basis(h, n, ys.dtype).P @ ys
        return harmonic_balance(model, drive, st, hb, aux=aux, start=start)

    o = jax.jit(jax.vmap(from_shooting))(fs, sh.y0)
    assert np.all(np.asarray(o.status) == Status.OK)
    a_hb, a_sh = np.abs(np.asarray(o.coeffs[:, 0, 1])), np.abs(np.asarray(sh.coeffs[:, 0, 1]))
    err = np.abs(a_hb - a_sh) / a_sh
    print("relative |X_1| error", err, "defect", np.asarray(o.stats["period_defect"]))
    assert np.max(err) < 1e-4
    assert np.max(np.asarray(o.stats["period_defect"])) < (1e-3 if h >= 16 else 1e-6)
    np.testing.assert_allclose(
        np.asarray(o.stats["floquet_max"]), np.asarray(sh.stats["floquet_max"]), rtol=1e-5
    )
    if h >= 16:
        assert float(np.min(np.asarray(o.diagnostics[:, 1]))) > 0.02


@pytest.mark.slow  # ~10 s CPU on one core; run by .ci/run with the slow tests
def test_hill_multipliers_agree_with_the_monodromy():
    """Viscoelastic block, 0.2 g, 3.2 Hz: the largest Floquet modulus by Hill's method (no
    integration) equals the monodromy's within 1e-6 (measured 2e-10)."""
    model = jaxseat.FoamBlock(2.5, 10.0, viscoelastic=True)
    drive = jaxseat.Harmonic(jnp.asarray(3.2), jnp.asarray(0.2 * G))
    st = jaxseat.SteadyStateSettings(**TIGHT)
    res = {}
    for fl in ("monodromy", "hill"):
        hb = HarmonicBalance(harmonics=10, samples=64, floquet=fl)
        res[fl] = jax.jit(lambda hb=hb: harmonic_balance(model, drive, st, hb))()
    assert abs(float(res["hill"].stats["floquet_max"]) - float(res["monodromy"].stats["floquet_max"])) < 1e-6
    assert bool(res["hill"].stats["stable"]) and float(res["hill"].stats["period_defect"]) < 1e-6


def _amp(c, freq, st, hb):
    model = jaxseat.FoamBlock(2.5, c, viscoelastic=True)
    drive = jaxseat.Harmonic(freq, jnp.asarray(0.1 * G))
    return jnp.abs(harmonic_balance(model, drive, st, hb).coeffs[0, 1])


@pytest.mark.slow  # ~18 s; tests/test_gradients.py::test_harmonic_balance_grad_jacfwd_fd covers both
# modes of the implicit-function derivative of harmonic balance in the default suite
def test_implicit_derivatives_forward_and_reverse_match_finite_differences():
    """d|X_1|/dc and d|X_1|/df of the viscoelastic block (0.1 g, 3.2 Hz): jax.jacfwd and jax.grad
    (through ``lax.while_loop``: only possible because Newton runs on stop-gradient copies) agree
    with central differences within 1e-6 relative (measured ~1e-9)."""
    st = jaxseat.SteadyStateSettings(harmonics=2, rtol=1e-10, atol=1e-13)
    hb = HarmonicBalance(harmonics=8, samples=64, floquet="none", verify=False, tol=1e-12)
    x0 = jnp.asarray([12.0, 3.2])

    def fn(x):
        return _amp(x[0], x[1], st, hb)

    fwd = np.asarray(jax.jit(jax.jacfwd(fn))(x0))
    rev = np.asarray(jax.jit(jax.grad(fn))(x0))
    val = jax.jit(fn)
    for i, h in ((0, 1e-3), (1, 1e-5)):
        e = jnp.zeros(2).at[i].set(h)
        fd = float((val(x0 + e) - val(x0 - e)) / (2 * h))
        assert abs(fwd[i] - fd) < 1e-6 * abs(fd), (i, fwd[i], fd)
        assert abs(rev[i] - fwd[i]) < 1e-9 * abs(fwd[i])


def test_bad_settings_raise_clear_errors():
    with pytest.raises(ValueError, match="harmonic_balance.samples"):
        HarmonicBalance(harmonics=8, samples=16)
    with pytest.raises(ValueError, match="harmonic_balance.harmonics"):
        HarmonicBalance(harmonics=0)
    with pytest.raises(ValueError, match="harmonic_balance.floquet"):
        HarmonicBalance(floquet="bogus")
    with pytest.raises(ValueError, match="harmonic_balance.tol"):
        HarmonicBalance(tol=0.0)
    with pytest.raises(ValueError, match="harmonic_balance.max_iterations"):
        HarmonicBalance(max_iterations=0)
    model = jaxseat.FoamBlock(2.5)
    drive = jaxseat.Harmonic(jnp.asarray(3.0), jnp.asarray(0.1))
    with pytest.raises(ValueError, match="raise harmonic_balance.harmonics"):
        harmonic_balance(model, drive, jaxseat.SteadyStateSettings(harmonics=5), HarmonicBalance(harmonics=3))


def test_non_converging_points_are_flagged_and_the_batch_returns():
    """A batch of three: a plain point, one inside the hysteresis range from the equilibrium with
    the homotopy off and few iterations (flagged Status.HB_NOT_CONVERGED), and a mass the foam
    cannot carry (no equilibrium: Status.NONFINITE); the good point is unaffected."""
    st = jaxseat.SteadyStateSettings(harmonics=2)
    hb = HarmonicBalance(harmonics=8, samples=64, max_iterations=8, homotopy=0, floquet="none")
    out = _block_batch(False, hb, st)(
        jnp.asarray([2.5, 2.5, 500.0]), jnp.asarray([0.05, 0.2, 0.05]) * G, jnp.asarray([5.0, 3.0, 5.0])
    )
    status = np.asarray(out.status)
    assert status.tolist() == [Status.OK, Status.HB_NOT_CONVERGED, Status.NONFINITE]
    assert np.isfinite(np.asarray(out.coeffs[0])).all() and bool(out.converged[0])
    ss = jax.vmap(masked_orbit)(out)
    assert np.isnan(np.asarray(ss.coeffs[1:])).all() and not bool(ss.converged[1:].any())


@pytest.mark.slow  # ~33 s CPU on one core; run by .ci/run with the slow tests
def test_sweeps_in_every_direction_match_shooting_through_the_hysteresis():
    """Elastic block (c = 10 N s/m), 0.2 g over 2.6–3.4 Hz, method "harmonic_balance" in the
    engine's sweep: up and down jump where shooting's sweeps do (amplitudes within 1e-4 of
    shooting's in both directions, measured ~1e-6), every point converged and stable, and the
    independent sweep equals the up sweep outside the hysteresis range."""
    freqs = jnp.round(jnp.arange(2.6, 3.41, 0.05), 10)
    model = jaxseat.FoamBlock(2.5, 10.0)
    st = jaxseat.SteadyStateSettings(harmonics=2, rtol=1e-10, atol=1e-12)
    hb = HarmonicBalance(harmonics=10, samples=64)
    accel = jnp.asarray(0.2 * G)
    run = jax.jit(
        lambda d: jaxseat.sweep(model, accel, freqs, st, d, solver=hb),
        static_argnums=0,
    )
    both = run("both")
    ind = run("independent")
    sh = jax.jit(lambda: jaxseat.sweep(model, accel, freqs, st, "both", solver=jaxseat.Shooting()))()
    a, b = np.abs(np.asarray(both.coeffs[:, :, 0, 1])), np.abs(np.asarray(sh.coeffs[:, :, 0, 1]))
    assert bool(both.converged.all()) and bool((np.asarray(both.stats["floquet_max"]) <= 1 + 1e-9).all())
    assert np.max(np.abs(a - b) / b) < 1e-4
    assert np.max(np.abs(a[0] - a[1]) / a[0]) > 0.1  # the two directions differ: hysteresis
    assert np.max(np.asarray(both.stats["period_defect"])) < 1e-3  # H = 10 truncation at 0.02 m amplitude
    assert (
        int(np.asarray(both.stats["harmonics_used"]).min()) == 10
        and float(np.max(both.stats["hb_residual"])) < 1e-8
    )
    # Outside the hysteresis range the independent sweep finds the up sweep's orbit. Points that
    # failed the fast first pass were re-solved from their nearest converged neighbour at H = 10
    # (then they equal the HB up sweep to Newton's tolerance) or at 2H = 20 (then they match
    # shooting to ~1e-8; H = 10 truncation puts the up sweep itself 4e-6 from shooting here).
    a_ind = np.abs(np.asarray(ind.coeffs[0, :, 0, 1]))
    outside = np.asarray((freqs < 3.09) | (freqs > 3.27))
    ok = np.asarray(ind.status[0]) == Status.OK
    h_used = np.asarray(ind.stats["harmonics_used"][0])
    assert ok[outside].sum() >= outside.sum() - 1
    for h, ref in ((10, a[0]), (20, b[0])):
        sel = outside & ok & (h_used == h)
        assert np.max(np.abs(a_ind - ref)[sel] / ref[sel], initial=0.0) < 1e-7, h
    assert set(h_used[outside & ok]) <= {10, 20}


@pytest.mark.early
def test_continuation_finds_the_folds_of_fig_8c():
    """2.5 kg block, c = 10 N s/m, 0.2 g, 2 → 4.5 Hz by pseudo-arclength continuation on the
    balance (H = 8): folds at 3.09623 and 3.26285 Hz, within 1e-3 Hz of the shooting
    continuation's 3.0962 and 3.2628 Hz (measured 2e-5); unstable exactly between them."""
    model = jaxseat.FoamBlock(2.5, 10.0)
    st = jaxseat.SteadyStateSettings(harmonics=2, rtol=1e-9, atol=1e-11)
    hb = HarmonicBalance(harmonics=8, samples=64)
    br = jax.jit(
        lambda: continuation(model, jnp.asarray(0.2 * G), 2.0, 4.5, st, ContinuationSettings(), solver=hb)
    )()
    assert bool(br.reached_end) and int(br.status) == 0
    folds = sorted(
        e["freq_hz"] for e in branch_events(br.freq_hz, br.arclength, br.dfds, br.pd_sign)["folds"]
    )
    assert len(folds) == 2
    assert abs(folds[0] - 3.0962) < 1e-3 and abs(folds[1] - 3.2628) < 1e-3
    n = int(br.n_points)
    d = np.asarray(br.dfds)[:n]
    between = np.cumsum(np.r_[0, (np.sign(d[1:]) != np.sign(d[:-1])).astype(int)]) == 1
    stable = np.asarray(br.points.stats["stable"])[:n]
    inside = np.flatnonzero(between)
    assert inside.size >= 3 and not stable[inside[1:-1]].any()
    assert stable[~between].all()


F32_SCRIPT = textwrap.dedent(
    """
    import json, jax, jax.numpy as jnp, numpy as np
    import jaxseat
    from jaxseat.engine import HarmonicBalance, harmonic_balance
    st = jaxseat.SteadyStateSettings(harmonics=2, rtol=1e-5, atol=1e-8)
    hb = HarmonicBalance(harmonics=8, samples=64, tol=1e-3, floquet="none", verify=False)
    def one(v, f):
        model = jaxseat.FoamBlock(2.5, 10.0, viscoelastic=v)
        return harmonic_balance(model, jaxseat.Harmonic(f, jnp.asarray(0.1 * 9.81)), st, hb)
    v = jnp.asarray([0.0, 0.0, 1.0, 1.0]); f = jnp.asarray([2.0, 5.0, 3.2, 5.5])
    o = jax.jit(jax.vmap(one))(v, f)
    print(json.dumps(dict(dtype=str(o.coeffs.dtype), status=np.asarray(o.status).tolist(),
                          amp=np.abs(np.asarray(o.coeffs[:, 0, 1])).tolist())))
    """
)


@pytest.mark.slow  # ~20 s; default: tests/test_float32.py covers float32
def test_float32_close_to_float64():
    """float32 harmonic balance vs float64 on the foam block. In float32 the balance's residual
    stalls at 1e-4–5e-4 relative (the degree-9 foam polynomial loses 3–4 digits to cancellation),
    so float32 needs tol ≈ 1e-3; the harmonic-1 amplitudes then agree with float64 (tol 1e-9)
    within 5e-4 relative (measured 8e-5)."""
    env = {k: v for k, v in os.environ.items() if k != "JAX_ENABLE_X64"} | {"JAX_PLATFORMS": "cpu"}
    env["JAX_ENABLE_X64"] = "0"
    res = subprocess.run(
        [sys.executable, "-c", F32_SCRIPT], capture_output=True, text=True, env=env, timeout=300
    )
    assert res.returncode == 0, res.stderr[-3000:]
    r32 = json.loads(res.stdout.strip().splitlines()[-1])
    assert r32["dtype"] == "complex64" and r32["status"] == [0, 0, 0, 0]
    st = jaxseat.SteadyStateSettings(harmonics=2, rtol=1e-10, atol=1e-13)
    hb = HarmonicBalance(harmonics=8, samples=64, floquet="none", verify=False)

    def one(v, f):
        model = jaxseat.FoamBlock(2.5, 10.0, viscoelastic=v)
        return harmonic_balance(model, jaxseat.Harmonic(f, jnp.asarray(0.1 * G)), st, hb)

    o = jax.jit(jax.vmap(one))(jnp.asarray([0.0, 0.0, 1.0, 1.0]), jnp.asarray([2.0, 5.0, 3.2, 5.5]))
    a64 = np.abs(np.asarray(o.coeffs[:, 0, 1]))
    err = np.max(np.abs(np.asarray(r32["amp"]) - a64) / a64)
    print(f"float32 vs float64 harmonic balance: max relative |X_1| error {err:.2e}")
    assert err < 5e-4


class _DenseSeat(jaxseat.SeatOccupant):
    """The seat without the block-elimination hook (dense Newton systems)."""

    def state_structure(self):
        return (0, 0)


def test_seat_state_structure_adds_up_with_head_and_back_pivot():
    """SeatOccupant.state_structure() = (n_q, n_el·n_prony) with 2 n_q + n_s = n_state for the
    plain seat (5 coordinates), with a head (6) and with a head and a pivoting back (7)."""
    from jaxseat.seat import Occupant, Seat

    for mdl, nq in (
        (jaxseat.SeatOccupant(), 5),
        (jaxseat.SeatOccupant(Occupant(head=True), q_guess=jnp.zeros(6)), 6),
        (jaxseat.SeatOccupant(Occupant(head=True), Seat(back_pivot=True), q_guess=jnp.zeros(7)), 7),
    ):
        q, s = mdl.state_structure()
        assert q == nq and 2 * q + s == mdl.n_state()
        assert s == mdl.seat.n_elements * mdl.foam.n_prony


def _lifted_seat_state():
    """The default seat at its equilibrium with the hip raised 4 mm (plus 1e-3 noise): some
    elements in contact, some lifted off. Returns (model, aux, y)."""
    mdl = jaxseat.SeatOccupant(q_guess=jnp.asarray(Q_SEAT))
    aux = mdl.prepare()
    rng = np.random.default_rng(3)
    y = mdl.initial_state(aux) + 1e-3 * jnp.asarray(rng.normal(size=mdl.n_state()))
    y = y.at[1].add(0.004)
    eps = np.asarray(mdl.strains(y, aux))
    assert (eps > 0).any() and (eps <= 0).any(), eps
    return mdl, aux, y


@pytest.mark.slow  # 14 s: it took the default suite to 301 s, past its 5 minutes
def test_seat_prony_columns_match_central_differences():
    """SeatOccupant.internal_state_jacobian against central differences of the vector field in
    each Prony state (h = 1 Pa; the field is affine in them away from the no-tension clamp, so the
    difference quotient is exact but for roundoff): within 1e-9 of the columns' largest entry,
    with elements in and out of contact. The comparison with jax.jacfwd of the whole field is the
    test below (its compile takes 15-35 s)."""
    mdl, aux, y = _lifted_seat_state()
    drive = jaxseat.Harmonic(jnp.asarray(5.0), jnp.asarray(0.1 * G))
    nq, ns = mdl.state_structure()
    eye = jnp.eye(mdl.n_state())[2 * nq :]

    @jax.jit
    def parts(y):
        def vf(v):
            return mdl.vector_field(0.013, v, drive, aux)

        fd = jax.vmap(lambda e: (vf(y + e) - vf(y - e)) / 2.0)(eye).T
        return mdl.internal_state_jacobian(0.013, y, drive, aux), fd

    cols, fd = parts(y)
    assert cols.shape == (mdl.n_state(), ns)
    scale = float(jnp.max(jnp.abs(cols)))
    assert scale > 0 and float(jnp.max(jnp.abs(cols - fd))) < 1e-9 * scale
    assert float(jnp.max(jnp.abs(cols[:nq]))) == 0.0  # dq/dt = q̇ does not depend on s


@pytest.mark.slow  # ~15 s each (35 s on a loaded core): jax.jacfwd of the whole seat field
@pytest.mark.parametrize("form", ["physical", "balance"])
def test_seat_prony_columns_equal_forward_mode_with_lift_off(form):
    """field_jacobian of the seat (2·n_q forward-mode tangents, the Prony states' columns from
    SeatOccupant.internal_state_jacobian, by forward mode through the foam forces only) equals
    jax.jacfwd of the whole vector field, with some elements in contact and some lifted off: the
    Prony columns within 1e-13 of the Jacobian's largest entry, the rest within 1e-10 (entries up
    to 1e9, two compiled programs; measured 7e-12). In the physical variables and in the
    balance's (which take the physical model's columns)."""
    from jaxseat.engine import balance_problem, field_jacobian

    drive = jaxseat.Harmonic(jnp.asarray(5.0), jnp.asarray(0.1 * G))
    mdl, aux, y = _lifted_seat_state()
    nq, _ = mdl.state_structure()
    m, a = (mdl, aux) if form == "physical" else balance_problem(mdl, aux)
    x = y if form == "physical" else m.from_state(y, a)

    @jax.jit
    def parts(x):
        full = jax.jacfwd(lambda v: m.vector_field(0.013, v, drive, a))(x)
        return full, field_jacobian(m, 0.013, x, drive, a), m.vector_field(0.013, x, drive, a)

    full, (f, jac), f_ref = parts(x)
    scale = float(jnp.max(jnp.abs(full)))
    assert float(jnp.max(jnp.abs(jac[:, 2 * nq :] - full[:, 2 * nq :]))) < 1e-13 * scale
    assert float(jnp.max(jnp.abs(jac - full))) < 1e-10 * scale
    np.testing.assert_allclose(f, f_ref, rtol=1e-12, atol=1e-12 * scale)


@pytest.mark.slow
def test_seat_matches_shooting():
    """Seat (Prony terms on, settled equilibrium), 0.02 g at 3, 4 and 5 Hz: harmonic-1 amplitudes
    of all 12 outputs within 1e-4 of each output's shooting amplitude (relative to the largest
    per output), both with the dense Newton system (646 unknowns) and with block elimination
    (85), which must agree with each other to 1e-8; period_defect small."""
    rep = jaxseat.seat_equilibrium(jaxseat.SeatOccupant())
    st = jaxseat.SteadyStateSettings(harmonics=2, rtol=1e-10, atol=1e-12)
    hb = HarmonicBalance(harmonics=8, samples=64)
    accel = jnp.asarray(0.02 * G)
    fs = jnp.asarray([3.0, 4.0, 5.0])
    model = jaxseat.SeatOccupant(q_guess=rep.q)
    sh = jax.jit(jax.vmap(lambda f: shooting(model, jaxseat.Harmonic(f, accel), settings=st)))(fs)
    a_sh = np.abs(np.asarray(sh.coeffs[:, :, 1]))
    amps = {}
    for name, mdl in (("dense", _DenseSeat(q_guess=rep.q)), ("structured", model)):
        o = jax.jit(jax.vmap(lambda f, mdl=mdl: harmonic_balance(mdl, jaxseat.Harmonic(f, accel), st, hb)))(
            fs
        )
        assert np.all(np.asarray(o.status) == Status.OK), name
        amps[name] = np.abs(np.asarray(o.coeffs[:, :, 1]))
        err = np.abs(amps[name] - a_sh) / np.max(a_sh, axis=0, keepdims=True)
        print(
            name,
            "max error",
            err.max(),
            "defect",
            np.asarray(o.stats["period_defect"]),
            "iterations",
            np.asarray(o.iterations),
        )
        assert err.max() < 1e-4
        assert np.max(np.asarray(o.stats["period_defect"])) < 1e-4
        assert bool(np.asarray(o.stats["stable"]).all())
    assert np.max(np.abs(amps["dense"] - amps["structured"]) / np.max(a_sh, axis=0)) < 1e-8
