#!/usr/bin/env python
"""Benchmark: the foam-block frequency sweeps of the paper's Fig. 8 and Fig. 9, jaxseat vs scipy.

Workload (see the docs: model/foam-block, periodic orbits): jaxseat.FoamBlock with damping
c = 10 N s/m (elastic + damper model by default, ``--viscoelastic`` keeps the Prony terms), six cases

    Fig. 8: 2.5 kg at 0.01, 0.1 and 0.2 g;   Fig. 9: 1.0, 1.5 and 1.83 kg at 0.2 g   (g = 9.81 m/s²),

frequencies 0.5, 0.6, ..., 8.0 Hz, continuation sweeps up AND down (``direction="both"``), all in one
``jaxseat.sweep_grid`` call with the default ``jaxseat.SteadyStateSettings``.

Baseline: a plain-Python loop over ``scipy.integrate.solve_ivp`` on the same equations (state
[u, v, s1, s2] as in ``FoamBlock.vector_field``), the same integrator family and tolerances (RK45,
Dormand–Prince 5(4), vs jaxseat's Tsit5 5(4); same rtol/atol and first step T/32) and the same cycle
plan: a transient (the first point of a sweep: max(transient_cycles, f·max(transient_seconds,
transient_time_constants·τ)) periods; later continuation points: continuation_cycles), then windows of
``window_cycles`` periods sampled at ``samples_per_cycle`` points per period, DFT harmonics 0..H, until
two successive windows agree (the engine's rule) or ``max_windows`` is reached.

The whole scipy workload takes many minutes, so by default scipy solves a strided subset of the
(case, direction, frequency) points, and its throughput (steady states per second) is extrapolated
to the full grid. A subset point starts where its continuation sweep would start it: from the final
state of the previous frequency in sweep order — scipy's own if scipy solved that frequency too,
otherwise jaxseat's (the first frequency of a sweep starts from equilibrium). Each subset point
therefore does exactly the work it would do inside a full scipy sweep, and both codes solve the
same initial-value problem there, which makes the accuracy comparison point-by-point.
``--scipy-fraction 1`` runs the full scipy sweeps (pure scipy continuation, no jaxseat states).

Unless ``--no-hb``, the same grid is solved again by harmonic balance (``solver=HarmonicBalance()``)
in the same process, and its throughput and ratio against scipy are printed beside the main method's,
with its harmonic-1 amplitudes against the main method's.

Run ``python benchmarks/foam_block_sweep.py`` (``--quick`` for a smoke run, ``--help`` for options).
"""

from __future__ import annotations

import jax

jax.config.update("jax_enable_x64", True)

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import os  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import scipy  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402
from scipy.optimize import brentq  # noqa: E402
from shooting_counts import STAGES as TSIT5_STAGES  # noqa: E402
from shooting_counts import rhs_evaluations, sweep_counts  # noqa: E402

import jaxseat  # noqa: E402
from jaxseat.engine import SOLVERS  # noqa: E402

G = 9.81  # m/s², standard gravity
DAMPING = 10.0  # N s/m, the c used for the SDOF runs (not published; see the docs: model/foam-block)
# (mass kg, peak base acceleration in g): Fig. 8 (a)–(c), then Fig. 9.
CASES = ((2.5, 0.01), (2.5, 0.1), (2.5, 0.2), (1.0, 0.2), (1.5, 0.2), (1.83, 0.2))
FREQS_FULL = np.round(np.arange(5, 81) * 0.1, 10)  # 0.5 ... 8.0 Hz, step 0.1 Hz
FREQS_QUICK = np.array([0.5, 3.0, 5.5, 8.0])
DIRECTIONS = ("up", "down")  # jaxseat's order for direction="both"
# The same integrator family on both sides: Dormand–Prince 5(4) / Tsit5 5(4) and 8(5,3).
SCIPY_METHOD = {"tsit5": "RK45", "dopri5": "RK45", "dopri8": "DOP853"}
STAGES = {"RK45": 6, "DOP853": 12}
TARGET_RATIO = 100.0  # jaxseat / scipy throughput after compile (issue 5)
ACCURACY_LIMIT = 1e-3  # smoke-test failure threshold on the harmonic-1 amplitude difference


# ----------------------------------------------------------------------------------------------
# scipy baseline
# ----------------------------------------------------------------------------------------------
class NumpyFoamBlock:
    """Plain-Python twin of ``jaxseat.FoamBlock`` (scalar ``math``; faster than numpy for 4 states)."""

    def __init__(self, model: jaxseat.FoamBlock):
        def f(x):
            return float(np.asarray(x))

        self.mass = f(model.mass)
        self.damping = f(model.damping)
        self.area = f(model.area)
        self.height = f(model.height)
        self.visco = f(model.viscoelastic)
        self.gravity = f(model.gravity)
        self.k = tuple(float(x) for x in np.asarray(model.foam.k))
        self.a = tuple(float(x) for x in np.asarray(model.foam.a))
        self.alpha = tuple(float(x) for x in np.asarray(model.foam.alpha))
        if len(self.k) != 9 or len(self.a) != 2:
            raise ValueError("the scipy baseline is written for 9 polynomial and 2 Prony terms (Table 1)")
        self.em = f(model.foam.strain_max)
        # Relaxation time of the cycle plan (an input of the plan, taken from the model itself).
        self.tau = f(model.relaxation_time())
        self.sig_em = self.poly(self.em)
        self.dsig_em = sum(j * kj * self.em ** (j - 1) for j, kj in enumerate(self.k, start=1))
        # Static equilibrium A·σ_e(ε₀) = m·g, solved independently of jaxseat.
        target = self.mass * self.gravity / self.area
        self.eps0 = brentq(lambda e: self.poly(e) - target, 0.0, self.em, xtol=1e-15, rtol=1e-15)

    def poly(self, e: float) -> float:
        acc = 0.0
        for kj in reversed(self.k):
            acc = (acc + kj) * e
        return acc

    def rhs(self, accel: float, omega: float):
        """dy/dt for base acceleration accel·sin(ω t), as a closure over plain floats."""
        m, c, A, H, g = self.mass, self.damping, self.area, self.height, self.gravity
        k1, k2, k3, k4, k5, k6, k7, k8, k9 = self.k
        em, sig_em, dsig_em, eps0, visco = self.em, self.sig_em, self.dsig_em, self.eps0, self.visco
        a1, a2 = self.a
        al1, al2 = self.alpha
        sin = math.sin

        def rhs(t, y):
            u, v, s1, s2 = y.tolist()
            eps = eps0 - u / H
            if eps > 0.0:
                if eps <= em:
                    e = eps
                    sig = (((((k9 * e + k8) * e + k7) * e + k6) * e + k5) * e + k4) * e + k3
                    sig = ((sig * e + k2) * e + k1) * e
                else:  # C1-linear continuation beyond the valid range
                    sig = sig_em + dsig_em * (eps - em)
                raw = sig + s1 + s2
                force = A * raw if raw > 0.0 else 0.0  # foam never pulls
                drive = -v / H  # ε̇
            else:  # out of contact: no force, Prony states relax (ε̇ := 0)
                force = 0.0
                drive = 0.0
            acc = (force - c * v) / m - g - accel * sin(omega * t)
            return [v, acc, visco * (a1 * drive - al1 * s1), visco * (a2 * drive - al2 * s2)]

        return rhs


def harmonics_np(x: np.ndarray, n: int, harmonics: int) -> np.ndarray:
    """X_h = (2/M) Σ_k x_k e^{−i h 2π k/n}, h = 1..H, and the mean for h = 0."""
    m = x.shape[0]
    k = np.arange(m)
    h = np.arange(harmonics + 1)
    basis = np.exp(-2j * np.pi * h[:, None] * k[None, :] / n)
    weight = np.where(h == 0, 1.0 / m, 2.0 / m)[:, None]
    return (weight * basis) @ x


def scipy_steady_state(block: NumpyFoamBlock, freq: float, accel: float, y0, st, continuing: bool):
    """One steady state with the engine's cycle plan; returns (X_h of u, y_end, windows, steps, ok, conv).

    Transient: a continuation step (not the first of a sweep) uses max(continuation_cycles,
    f·max(continuation_seconds, continuation_time_constants·τ)) periods; otherwise
    max(transient_cycles, f·max(transient_seconds, transient_time_constants·τ)), with τ the
    model's relaxation time, as in the engine.
    """
    period = 1.0 / freq
    rhs = block.rhs(accel, 2.0 * math.pi * freq)
    method = SCIPY_METHOD[st.solver]
    kw = dict(method=method, rtol=st.rtol, atol=st.atol, first_step=period / 32.0)
    steps = 0
    y = np.asarray(y0, dtype=float)
    tau = block.tau
    if continuing:
        seconds = max(st.continuation_seconds, st.continuation_time_constants * tau)
        n_tr = max(math.ceil(st.continuation_cycles), math.ceil(seconds * freq))
    else:
        seconds = max(st.transient_seconds, st.transient_time_constants * tau)
        n_tr = max(math.ceil(st.transient_cycles), math.ceil(seconds * freq))
    if n_tr > 0:
        sol = solve_ivp(rhs, (0.0, n_tr * period), y, **kw)
        steps += (sol.nfev - 1) // STAGES[method]  # evaluations per attempted step, +1 at the start
        if sol.status != 0:
            return None, y, 0, steps, False, False
        y = sol.y[:, -1]
    n = st.samples_per_cycle
    t_window = st.window_cycles * period
    t_eval = np.append(np.arange(st.window_cycles * n) * (period / n), t_window)
    cur = np.full(st.harmonics + 1, np.nan + 0j)
    for j in range(st.max_windows):
        sol = solve_ivp(rhs, (0.0, t_window), y, t_eval=t_eval, **kw)
        steps += (sol.nfev - 1) // STAGES[method]
        if sol.status != 0:
            return None, y, j + 1, steps, False, False
        coeffs = harmonics_np(sol.y[0, :-1], n, st.harmonics)
        y = sol.y[:, -1]
        conv = j > 0 and np.max(np.abs(coeffs - cur)) <= st.tol * np.max(np.abs(coeffs)) + st.atol_ss
        cur = coeffs
        if conv:
            return cur, y, j + 1, steps, True, True
    return cur, y, st.max_windows, steps, True, False


def check_rhs(models, blocks, rng) -> float:
    """Max relative difference between the numpy RHS and FoamBlock.vector_field on random states."""
    worst = 0.0
    for i, block in enumerate(blocks):
        model = jax.tree.map(lambda x, i=i: x[i], models)
        aux = model.prepare()
        for _ in range(20):
            # u spans compression beyond ε_max and lift-off; s spans negative total stress.
            u = rng.uniform(-0.05, 0.06)
            y = np.array([u, rng.normal(0, 0.3), rng.normal(0, 3e3), rng.normal(0, 3e2)])
            t, f, a = rng.uniform(0, 2), rng.uniform(0.5, 8), rng.uniform(0, 2)
            ref = np.asarray(model.vector_field(t, jnp.asarray(y), jaxseat.Harmonic(f, a), aux))
            got = np.asarray(block.rhs(a, 2 * math.pi * f)(t, y))
            worst = max(worst, float(np.max(np.abs(got - ref) / (np.abs(ref) + 1e-12))))
    return worst


# ----------------------------------------------------------------------------------------------
# driver
# ----------------------------------------------------------------------------------------------
def sweep_order(direction: str, n_freq: int) -> list[int]:
    return list(range(n_freq)) if direction == "up" else list(range(n_freq - 1, -1, -1))


def scipy_subset(n_cases: int, n_freq: int, fraction: float) -> set[tuple[int, int, int]]:
    """(case, direction, frequency index) points for scipy: every stride-th position of each sweep.

    The offset changes from sweep to sweep so the subset covers the frequency axis evenly.
    """
    if fraction >= 1.0:
        return {(b, d, i) for b in range(n_cases) for d in range(2) for i in range(n_freq)}
    stride = max(1, round(1.0 / fraction))
    pts = set()
    for b in range(n_cases):
        for d, name in enumerate(DIRECTIONS):
            offset = (2 * b + d) * max(1, stride // 5) % stride
            for pos, i in enumerate(sweep_order(name, n_freq)):
                if pos % stride == offset:
                    pts.add((b, d, i))
    return pts


def settings_table(st) -> str:
    return ", ".join(f"{f.name}={getattr(st, f.name)!r}" for f in dataclasses.fields(st))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter
    )
    p.add_argument("--quick", action="store_true", help="smoke run: 4 frequencies, 1 timed repeat")
    p.add_argument("--viscoelastic", action="store_true", help="keep the Prony terms (full foam model)")
    p.add_argument(
        "--solver",
        default="tsit5",
        choices=sorted(SCIPY_METHOD),
        help="jaxseat solver; scipy uses the same family (tsit5/dopri5 -> RK45, dopri8 -> DOP853)",
    )
    p.add_argument(
        "--scipy-fraction",
        type=float,
        default=None,
        help="fraction of the grid points solved by scipy (default 0.2; 0.25 with --quick; 0 skips scipy)",
    )
    p.add_argument(
        "--method",
        default="transient",
        choices=("transient", "shooting"),
        help="jaxseat's steady-state method (scipy keeps the transient plan)",
    )
    p.add_argument(
        "--no-hb",
        action="store_true",
        help="skip the second jaxseat run by harmonic balance (printed beside the main method)",
    )
    p.add_argument("--repeats", type=int, default=None, help="timed jaxseat runs after the first (default 3)")
    p.add_argument("--json", metavar="PATH", help="also write the numbers to PATH as JSON")
    args = p.parse_args(argv)
    quick = args.quick
    fraction = args.scipy_fraction if args.scipy_fraction is not None else (0.25 if quick else 0.2)
    repeats = args.repeats if args.repeats is not None else (1 if quick else 3)

    freqs_np = FREQS_QUICK if quick else FREQS_FULL
    masses = jnp.asarray([m for m, _ in CASES])
    accels_np = np.asarray([a for _, a in CASES]) * G
    accels = jnp.asarray(accels_np)
    freqs = jnp.asarray(freqs_np)
    visco = bool(args.viscoelastic)
    models = jax.vmap(lambda m: jaxseat.FoamBlock(m, DAMPING, viscoelastic=visco))(masses)
    st = jaxseat.SteadyStateSettings(solver=args.solver)
    n_cases, n_freq = len(CASES), len(freqs_np)
    n_points = n_cases * 2 * n_freq

    print("== foam-block sweep benchmark (paper Fig. 8 + Fig. 9) ==")
    print(
        f"python {platform.python_version()}, jax {jax.__version__} ({jax.default_backend()}, "
        f"{jax.device_count()} device(s): {jax.devices()[0].device_kind}), scipy {scipy.__version__}, "
        f"jaxseat {jaxseat.__version__}, x64={jax.config.jax_enable_x64}; "
        f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}"
    )
    variant = "viscoelastic (Prony terms)" if visco else "elastic + damper"
    print(f"model: FoamBlock, damping {DAMPING} N s/m, {variant}")
    print("cases: " + ", ".join(f"{m} kg @ {a} g" for m, a in CASES))
    print(
        f"frequencies: {n_freq} ({freqs_np[0]}..{freqs_np[-1]} Hz), directions up+down "
        f"-> {n_points} steady states{' [--quick]' if quick else ''}"
    )
    print(f"settings: SteadyStateSettings({settings_table(st)}); jaxseat method {args.method!r}")

    # ---- jaxseat --------------------------------------------------------------------------------
    def run_jax(method):
        t0, c0 = time.perf_counter(), time.process_time()
        out = jaxseat.sweep_grid(models, accels, freqs, st, "both", solver=SOLVERS[method]())
        jax.block_until_ready(out)
        return out, time.perf_counter() - t0, time.process_time() - c0

    def timed(method):
        """(result, first call s, timed runs s, their CPU s) of the grid by ``method``."""
        out, t_first, _ = run_jax(method)
        times, cpus = [], []
        for _ in range(max(1, repeats)):
            out, t, c = run_jax(method)
            times.append(t)
            cpus.append(c)
        return out, t_first, times, cpus

    out, t_first, times, cpus = timed(args.method)
    t_best = min(times)
    compile_s = t_first - times[0]
    jax_rate = n_points / t_best
    jax_rate_cpu = n_points / min(cpus)
    steps = np.asarray(out.steps)  # (case, direction, freq)
    status = np.asarray(out.status)
    conv = np.asarray(out.converged)
    windows = np.asarray(out.iterations)
    amp_jax = np.abs(np.asarray(out.coeffs)[:, :, :, 0, 1])
    y_end_jax = np.asarray(out.y0)
    # vmap runs every while-loop until its slowest lane finishes: per sweep position,
    # the batch costs at least the largest lane's step count.
    in_order = np.stack([steps[:, 0, :], steps[:, 1, ::-1]], axis=1).reshape(-1, n_freq)
    lane_use = steps.sum() / (in_order.shape[0] * in_order.max(axis=0).sum())
    print("\n-- jaxseat sweep_grid --")
    print(f"first call {t_first:.2f} s, timed runs {', '.join(f'{t:.3f}' for t in times)} s")
    print(f"compile time (first call - second call): {compile_s:.2f} s")
    print(f"throughput after compile (best of {len(times)}): {jax_rate:.1f} steady states/s ({t_best:.3f} s)")
    print(f"  per process CPU second (best of {len(times)}): {jax_rate_cpu:.1f} steady states/s")
    print(
        f"solver steps: {int(steps.sum())} total, {steps.mean():.0f} per steady state, "
        f"{steps.sum() / t_best / 1e6:.2f} M lane-steps/s; vmap lane utilization <= {lane_use:.2f}"
    )
    print(
        f"status ok: {int((status == 0).sum())}/{n_points}, converged: {int(conv.sum())}/{n_points}, "
        f"windows: mean {windows.mean():.2f}, max {int(windows.max())}"
    )
    n_state = y_end_jax.shape[-1]
    if args.method == "shooting":
        # Untimed counting pass: the same sweeps, returning stats["tangent_steps"] too.
        count = jax.jit(jax.vmap(lambda m, a: sweep_counts(m, a, freqs, st, "both")))
        counts = jax.block_until_ready(count(models, accels))
        tangent = np.asarray(counts["tangent_steps"])
        same_steps = int(np.sum(np.asarray(counts["steps"]) == steps))
    else:
        tangent, same_steps = np.zeros_like(steps), steps.size
    rhs_primal, rhs_tangents = rhs_evaluations(steps, tangent, n_state)
    if args.solver in ("tsit5", "dopri5"):
        print(
            f"RHS evaluations per steady state ({TSIT5_STAGES} per attempted step, a tangent direction "
            f"= one per stage): primal {rhs_primal.mean():.0f}, incl. {n_state} tangent directions "
            f"{rhs_tangents.mean():.0f} (tangent-carrying steps {tangent.mean():.0f} per steady state; "
            f"counting pass: steps equal at {same_steps}/{steps.size} points)"
        )
    for b, d, i in np.argwhere(~conv)[:5]:
        print(
            f"  not converged in {windows[b, d, i]} windows: {CASES[b][0]} kg @ {CASES[b][1]} g, "
            f"{DIRECTIONS[d]}, {freqs_np[i]:.1f} Hz (|X_1| = {amp_jax[b, d, i]:.4e} m, "
            f"status {status[b, d, i]})"
        )
    for b, (m, a) in enumerate(CASES):
        pk = [freqs_np[np.nanargmax(amp_jax[b, d])] for d in range(2)]
        print(
            f"  {m:4} kg @ {a:4} g: peak |X_1| {np.nanmax(amp_jax[b]) * 1e3:7.3f} mm at "
            f"{pk[0]:.1f} Hz (up) / {pk[1]:.1f} Hz (down)"
        )

    result = dict(
        quick=quick,
        viscoelastic=visco,
        n_points=n_points,
        settings={f.name: getattr(st, f.name) for f in dataclasses.fields(st)},
        jax_first_call_s=t_first,
        jax_times_s=times,
        jax_compile_s=compile_s,
        jax_rate=jax_rate,
        jax_rate_cpu=jax_rate_cpu,
        jax_steps=int(steps.sum()),
        jax_status_ok=int((status == 0).sum()),
        jax_converged=int(conv.sum()),
        method=args.method,
        jax_tangent_steps=int(tangent.sum()),
        rhs_primal_per_point=float(rhs_primal.mean()),
        rhs_with_tangents_per_point=float(rhs_tangents.mean()),
    )
    rc = 0 if np.all(status == 0) else 1

    hb_rate = None
    if args.method != "harmonic_balance" and not args.no_hb:
        out_hb, hb_first, hb_times, hb_cpus = timed("harmonic_balance")
        hb_rate, hb_rate_cpu = n_points / min(hb_times), n_points / min(hb_cpus)
        hb_status = np.asarray(out_hb.status)
        amp_hb = np.abs(np.asarray(out_hb.coeffs)[:, :, :, 0, 1])
        diff_hb = np.abs(amp_hb - amp_jax) / np.nanmax(amp_jax, axis=(1, 2), keepdims=True)
        print("\n-- jaxseat sweep_grid, method 'harmonic_balance' --")
        print(
            f"first call {hb_first:.2f} s, timed runs {', '.join(f'{t:.3f}' for t in hb_times)} s; "
            f"throughput {hb_rate:.1f} steady states/s ({hb_rate / jax_rate:.2f} x {args.method!r}); "
            f"per CPU second {hb_rate_cpu:.1f} /s"
        )
        print(
            f"status ok {int((hb_status == 0).sum())}/{n_points}; |X_1| against {args.method!r}: "
            f"max {np.nanmax(diff_hb):.1e} of each case's peak (median {np.nanmedian(diff_hb):.1e})"
        )
        result.update(
            hb_first_call_s=hb_first,
            hb_times_s=hb_times,
            hb_rate=hb_rate,
            hb_rate_cpu=hb_rate_cpu,
            hb_status_ok=int((hb_status == 0).sum()),
            hb_max_diff_of_peak=float(np.nanmax(diff_hb)),
        )

    # ---- scipy ----------------------------------------------------------------------------------
    if fraction > 0:
        blocks = [NumpyFoamBlock(jax.tree.map(lambda x, b=b: x[b], models)) for b in range(n_cases)]
        rhs_err = check_rhs(models, blocks, np.random.default_rng(0))
        eps0_jax = np.asarray(jax.vmap(lambda m: m.equilibrium_strain())(models))
        eps0_err = max(abs(blk.eps0 - float(e)) for blk, e in zip(blocks, eps0_jax, strict=True))
        subset = scipy_subset(n_cases, n_freq, fraction)
        print(f"\n-- scipy solve_ivp({SCIPY_METHOD[st.solver]}) loop on {len(subset)}/{n_points} points --")
        print(
            f"numpy RHS vs FoamBlock.vector_field: max rel diff {rhs_err:.1e}; "
            f"equilibrium strain diff {eps0_err:.1e}"
        )
        y_eq = np.zeros(y_end_jax.shape[-1])
        amp_sp, steps_sp, win_sp, ok_sp, conv_sp = {}, {}, {}, {}, {}
        seeded = 0
        t0, c0 = time.perf_counter(), time.process_time()
        for b in range(n_cases):
            for d, name in enumerate(DIRECTIONS):
                prev, y_prev = None, y_eq
                for i in sweep_order(name, n_freq):
                    if (b, d, i) in subset:
                        if prev is None:
                            y0 = y_eq
                        elif (b, d, prev) in amp_sp:  # scipy's own continuation state
                            y0 = y_prev
                        else:  # jaxseat's state at the previous frequency (equilibrium after a failure)
                            y0 = y_end_jax[b, d, prev] if status[b, d, prev] == 0 else y_eq
                            seeded += 1
                        f = float(freqs_np[i])
                        c, y_end, w, s, ok, cv = scipy_steady_state(
                            blocks[b], f, accels_np[b], y0, st, prev is not None
                        )
                        amp_sp[b, d, i] = abs(c[1]) if ok else np.nan
                        steps_sp[b, d, i], win_sp[b, d, i], ok_sp[b, d, i], conv_sp[b, d, i] = s, w, ok, cv
                        y_prev = y_end if ok else y_eq
                    prev = i
        t_sp, c_sp = time.perf_counter() - t0, time.process_time() - c0
        sp_rate_cpu = len(amp_sp) / c_sp
        n_sp = len(amp_sp)
        sp_rate = n_sp / t_sp
        keys = sorted(amp_sp)
        sp_steps = np.array([steps_sp[k] for k in keys])
        jx_steps = np.array([steps[k] for k in keys])
        print(
            f"{n_sp} steady states in {t_sp:.2f} s -> {sp_rate:.2f} steady states/s "
            f"({'measured on the full grid' if n_sp == n_points else f'EXTRAPOLATED from {n_sp} points'}; "
            f"{seeded} started from jaxseat's state of the previous frequency)"
        )
        print(f"  per process CPU second: {sp_rate_cpu:.2f} steady states/s")
        extrap = " (extrapolated)" if n_sp < n_points else ""
        print(f"full-grid scipy time: {n_points / sp_rate:.1f} s{extrap}")
        print(
            f"solver steps on these points: scipy {int(sp_steps.sum())}, jaxseat {int(jx_steps.sum())} "
            f"(ratio {sp_steps.sum() / jx_steps.sum():.3f}); "
            f"{1e6 * t_sp / sp_steps.sum():.1f} us per scipy step"
        )
        print(
            f"status ok {sum(ok_sp.values())}/{n_sp}, converged {sum(conv_sp.values())}/{n_sp}; "
            f"window count differs from jaxseat at {sum(win_sp[k] != windows[k] for k in keys)} points"
        )

        # ---- accuracy: harmonic-1 amplitude, points computed by both -----------------------------
        a_sp = np.array([amp_sp[k] for k in keys])
        a_jx = np.array([amp_jax[k] for k in keys])
        rel = np.abs(a_sp - a_jx) / np.abs(a_jx)
        order = np.argsort(-np.nan_to_num(rel, nan=np.inf))
        print("\n-- accuracy: |X_1| of u, scipy vs jaxseat on the common points --")
        print(
            f"max rel diff {np.nanmax(rel):.2e}, median {np.nanmedian(rel):.2e} "
            f"over {np.isfinite(rel).sum()} points"
        )
        for j in order[:3]:
            b, d, i = keys[j]
            print(
                f"  worst: {CASES[b][0]} kg @ {CASES[b][1]} g, {DIRECTIONS[d]}, {freqs_np[i]:.1f} Hz: "
                f"scipy {a_sp[j]:.9e} m, jaxseat {a_jx[j]:.9e} m, rel {rel[j]:.2e} "
                f"(windows {win_sp[keys[j]]}/{windows[keys[j]]})"
            )
        ratio = jax_rate / sp_rate
        ratio_cpu = jax_rate_cpu / sp_rate_cpu
        print("\n== summary ==")
        print(f"load average (1 min)         {os.getloadavg()[0]:8.2f}  on {os.cpu_count()} CPUs")
        print(f"compile time                 {compile_s:8.2f} s")
        print(
            f"jaxseat throughput           {jax_rate:8.1f} steady states/s "
            f"(after compile, best of {len(times)})"
        )
        print(
            f"scipy throughput             {sp_rate:8.2f} steady states/s"
            f"{f' (extrapolated from {n_sp} points)' if n_sp < n_points else ''}"
        )
        print(
            f"ratio jaxseat/scipy          {ratio:8.1f} x  (target >= {TARGET_RATIO:.0f} x: "
            f"{'met' if ratio >= TARGET_RATIO else 'NOT met'})"
        )
        print(f"ratio per process CPU second {ratio_cpu:8.1f} x  (less sensitive to other load)")
        if hb_rate is not None:
            print(f"harmonic balance throughput  {hb_rate:8.1f} steady states/s")
            print(f"ratio harmonic balance/scipy {hb_rate / sp_rate:8.1f} x  (beside {ratio:.1f} x)")
            result.update(hb_ratio=hb_rate / sp_rate)
        print(f"total solver steps (jaxseat) {int(steps.sum()):8d}")
        print(f"max rel diff |X_1|           {np.nanmax(rel):8.1e}")
        result.update(
            scipy_points=n_sp,
            scipy_seeded=seeded,
            scipy_time_s=t_sp,
            scipy_rate=sp_rate,
            scipy_rate_cpu=sp_rate_cpu,
            ratio_cpu=ratio_cpu,
            scipy_steps=int(sp_steps.sum()),
            ratio=ratio,
            max_rel_diff_h1=float(np.nanmax(rel)),
            median_rel_diff_h1=float(np.nanmedian(rel)),
            rhs_max_rel_diff=rhs_err,
        )
        if not (np.nanmax(rel) <= ACCURACY_LIMIT) or not all(ok_sp.values()):
            rc = 1
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2)
    return rc


if __name__ == "__main__":
    sys.exit(main())
