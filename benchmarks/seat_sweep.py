#!/usr/bin/env python
"""Benchmark: one seat-occupant sweep of the paper's Fig. 10, jaxseat vs scipy.

Workload (see the docs: model/seat, periodic orbits): the default ``jaxseat.SeatOccupant``
(Prony terms on, c = 40 N s/m, friction "none") at its settled static equilibrium, peak base
acceleration 0.02 g (g = 9.81 m/s²), frequencies 2.0, 2.25, ..., 16.0 Hz (57 points), one upward
continuation sweep

    jax.jit(lambda m, a, f: jaxseat.sweep(m, a, f, settings, "up")),
    settings = jaxseat.SteadyStateSettings(harmonics=3, rtol=1e-7, atol=1e-9).

The compile time is measured separately (ahead-of-time ``lower`` + ``compile``), then the compiled
sweep is run ``--repeats`` times and the best run gives the steady-state throughput.

Baseline: a plain-Python loop over ``scipy.integrate.solve_ivp`` (RK45: Dormand–Prince 5(4), the
family of jaxseat's Tsit5 5(4); same rtol/atol, first step T/32) on the numpy right-hand side
``NumpySeat`` of ``tests/test_seat_scipy.py`` (an independent hand derivation of the same
equations; the tests there check it against ``SeatOccupant.vector_field``), with the engine's plan:

- the first point of the sweep: a transient of max(⌈transient_cycles⌉, ⌈f·max(transient_seconds,
  transient_time_constants·τ)⌉) periods, τ = ``model.relaxation_time(aux)`` (≈ 9.5 s, the foam's
  creep mode); every later point: max(⌈continuation_cycles⌉, ⌈f·max(continuation_seconds,
  continuation_time_constants·τ)⌉) periods;
- then windows of ``window_cycles`` periods sampled at ``samples_per_cycle`` points per period; the
  DFT harmonics 0..H of all 12 outputs (computed in numpy too) of two successive windows must agree
  within the engine's rule, or ``max_windows`` is reached.

scipy is slow, so by default it solves ``--scipy-points`` (6) frequencies spread evenly over the
grid, first and last included, each as a continuation from the previous scipy point (the first from
equilibrium). The full scipy sweep time is **extrapolated** as t(first point) + (N − 1)·mean t(later
points): the first point carries the long 5τ transient once per sweep, every later point a 1τ
transient. A second estimate, also printed, scales scipy's measured time per simulated second by the
simulated time of jaxseat's whole sweep (its transients and window counts); it corrects for subset
points that need more windows after a large frequency jump than a 0.25 Hz step does.
``--scipy-start jaxseat`` instead starts each scipy point from jaxseat's final state at
the previous grid frequency, so it does exactly the work of a point of a full sweep and solves the
same initial-value problem as jaxseat (a point-by-point accuracy check).

Levels and methods: by default the three seat levels (0.02, 0.05, 0.1 g) run as one vmapped batch
of sweeps, with each of ``--methods transient,shooting``. scipy solves ``--scipy-points``
frequencies per level, and the extrapolated times are summed over the levels.

Run ``python benchmarks/seat_sweep.py`` (``--quick`` for a smoke run, ``--help`` for options).
"""

from __future__ import annotations

import jax

jax.config.update("jax_enable_x64", True)

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import os  # noqa: E402
import pathlib  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import scipy  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import jaxseat  # noqa: E402
from jaxseat.engine import SOLVERS  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from shooting_counts import rhs_evaluations, sweep_counts  # noqa: E402
from test_seat_scipy import NumpySeat  # noqa: E402

G = 9.81  # m/s², standard gravity
LEVELS_G = (0.02, 0.05, 0.1)  # the three levels of Fig. 12 (Fig. 10 at 0.02 g; _seat_reproduce.SEAT_LEVELS)
LEVEL_G = LEVELS_G[0]
FREQS_FULL = np.round(np.arange(8, 65) * 0.25, 10)  # 2.0 ... 16.0 Hz, step 0.25 Hz
FREQS_QUICK = np.array([2.0, 6.25, 10.75, 16.0])
SCIPY_METHOD = {"tsit5": "RK45", "dopri5": "RK45", "dopri8": "DOP853"}
STAGES = {"RK45": 6, "DOP853": 12}
HIP = (0, 1)  # output indices of hip_x, hip_z
ACCURACY_LIMIT = 1e-3  # failure threshold on the harmonic-1 hip amplitude difference


def harmonics_np(x: np.ndarray, n: int, harmonics: int) -> np.ndarray:
    """(n_out, H+1): X_h = (2/M) Σ_k x_k e^{−i h 2π k/n}, h ≥ 1, and the mean for h = 0."""
    m = x.shape[0]
    h = np.arange(harmonics + 1)
    basis = np.exp(-2j * np.pi * h[:, None] * np.arange(m)[None, :] / n)
    weight = np.where(h == 0, 1.0 / m, 2.0 / m)[:, None]
    return ((weight * basis) @ x).T


def transient_periods(freq: float, st, tau: float, continuing: bool) -> int:
    if continuing:
        seconds = max(st.continuation_seconds, st.continuation_time_constants * tau)
        return max(math.ceil(st.continuation_cycles), math.ceil(seconds * freq))
    seconds = max(st.transient_seconds, st.transient_time_constants * tau)
    return max(math.ceil(st.transient_cycles), math.ceil(seconds * freq))


def scipy_steady_state(ns: NumpySeat, freq: float, accel: float, y0, st, tau: float, continuing: bool):
    """One steady state with the engine's plan; returns a dict (coeffs (12, H+1), y_end, windows, ...)."""
    period = 1.0 / freq
    omega = 2.0 * math.pi * freq
    rhs = ns.make_rhs(accel, freq)
    method = SCIPY_METHOD[st.solver]
    kw = dict(method=method, rtol=st.rtol, atol=st.atol, first_step=period / 32.0)
    res = dict(coeffs=None, y_end=np.asarray(y0, float), windows=0, steps=0, ok=False, converged=False)
    n_tr = transient_periods(freq, st, tau, continuing)
    res["transient_periods"] = n_tr
    if n_tr > 0:
        sol = solve_ivp(rhs, (0.0, n_tr * period), res["y_end"], **kw)
        res["steps"] += (sol.nfev - 1) // STAGES[method]
        if sol.status != 0:
            return res
        res["y_end"] = sol.y[:, -1]
    n = st.samples_per_cycle
    t_window = st.window_cycles * period
    ts = np.arange(st.window_cycles * n) * (period / n)
    t_eval = np.append(ts, t_window)
    cur = None
    for j in range(st.max_windows):
        sol = solve_ivp(rhs, (0.0, t_window), res["y_end"], t_eval=t_eval, **kw)
        res["steps"] += (sol.nfev - 1) // STAGES[method]
        res["windows"] = j + 1
        if sol.status != 0:
            return res
        outs = np.stack([ns.outputs(t, y, accel, omega) for t, y in zip(ts, sol.y[:, :-1].T, strict=True)])
        coeffs = harmonics_np(outs, n, st.harmonics)
        res["y_end"] = sol.y[:, -1]
        conv = False
        if cur is not None:  # the engine's rule, per output over h = 0..H
            diff = np.max(np.abs(coeffs - cur), axis=1)
            scale = np.max(np.abs(coeffs), axis=1)
            conv = bool(np.all(diff <= st.tol * scale + st.atol_ss))
        cur = coeffs
        res.update(coeffs=cur, ok=True, converged=conv)
        if conv:
            break
    return res


def spread(n_freq: int, k: int) -> list[int]:
    """k grid indices spread evenly over 0..n_freq−1, first and last included."""
    return sorted({int(i) for i in np.round(np.linspace(0, n_freq - 1, max(1, min(k, n_freq))))})


def check_rhs(model, aux, ns: NumpySeat, rng, n: int = 8) -> float:
    """Largest block-relative difference of dy/dt, numpy vs SeatOccupant.vector_field."""
    vf = jax.jit(lambda m, t, y, d, a: m.vector_field(t, y, d, a))
    worst = 0.0
    for _ in range(n):
        y = np.zeros(ns.n_state)
        y[:5] = rng.uniform(-1e-3, 1e-3, 5)
        y[5:10] = rng.normal(0, 0.05, 5)
        y[10:] = rng.normal(0, 300.0, ns.n_state - 10)
        t, f, a = rng.uniform(0, 2), rng.uniform(2, 16), LEVEL_G * G
        ref = np.asarray(vf(model, t, jnp.asarray(y), jaxseat.Harmonic(jnp.asarray(f), jnp.asarray(a)), aux))
        got = ns.rhs(t, y, a, 2 * math.pi * f)
        for b in (slice(5, 10), slice(10, None)):
            worst = max(worst, float(np.max(np.abs(got[b] - ref[b])) / np.max(np.abs(ref[b]))))
    return worst


def level_sweeps(st, method):
    """jit of all levels as one vmapped batch of upward continuation sweeps (traced afresh)."""
    return jax.jit(
        lambda m, a, f: jax.vmap(lambda aa: jaxseat.sweep(m, aa, f, st, "up", solver=SOLVERS[method]()))(a)
    )


def tangent_steps(model, accels, freqs, st):
    """Untimed counting pass of the shooting sweeps: jaxseat.shooting's stats["tangent_steps"],
    (level, freq)."""
    counts = jax.jit(jax.vmap(lambda a: sweep_counts(model, a, freqs, st, "up")))(accels)
    return np.asarray(counts["steps"])[:, 0], np.asarray(counts["tangent_steps"])[:, 0]


def jaxseat_sweeps(model, accels, freqs, st, method, repeats):
    """All levels as one vmapped batch of continuation sweeps: (compile s, times, CPU times, out)."""
    fn = level_sweeps(st, method)
    t0 = time.perf_counter()
    compiled = fn.lower(model, accels, freqs).compile()
    compile_s = time.perf_counter() - t0
    times, cpus = [], []
    for _ in range(max(1, repeats)):
        w0, c0 = time.perf_counter(), time.process_time()
        out = jax.block_until_ready(compiled(model, accels, freqs))
        times.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return compile_s, times, cpus, jax.tree.map(lambda x: np.asarray(x)[:, 0], out)  # (level, freq, ...)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter
    )
    p.add_argument("--quick", action="store_true", help="smoke run: 4 frequencies, 2 scipy points, 1 repeat")
    p.add_argument(
        "--scipy-points",
        type=int,
        default=None,
        help="frequencies per level solved by scipy, spread evenly (default 6; 2 quick; 0: no scipy)",
    )
    p.add_argument(
        "--scipy-start",
        choices=("own", "jaxseat"),
        default="own",
        help="start of a later scipy point: scipy's previous point (own) or jaxseat's state at the "
        "previous grid frequency (jaxseat: same IVP as jaxseat)",
    )
    p.add_argument(
        "--solver",
        default="tsit5",
        choices=sorted(SCIPY_METHOD),
        help="jaxseat solver; scipy uses the same family (tsit5/dopri5 -> RK45, dopri8 -> DOP853)",
    )
    p.add_argument(
        "--levels",
        default=",".join(map(str, LEVELS_G)),
        help="peak base accelerations in g, comma-separated (default: the three seat levels)",
    )
    p.add_argument(
        "--methods", default="transient,shooting", help="jaxseat steady-state methods, comma-separated"
    )
    p.add_argument("--repeats", type=int, default=None, help="timed runs of the compiled sweep (default 2)")
    p.add_argument(
        "--no-tangent-count",
        action="store_true",
        help="skip the untimed counting pass of shooting's tangent-carrying steps (one more compile + run)",
    )
    p.add_argument("--json", metavar="PATH", help="also write the numbers to PATH as JSON")
    args = p.parse_args(argv)
    quick = args.quick
    n_scipy = args.scipy_points if args.scipy_points is not None else (2 if quick else 6)
    repeats = args.repeats if args.repeats is not None else (1 if quick else 2)
    freqs_np = FREQS_QUICK if quick else FREQS_FULL
    n_freq = len(freqs_np)
    levels = [float(x) for x in args.levels.split(",")]
    methods = args.methods.split(",")
    n_lev = len(levels)
    accels_np = np.asarray(levels) * G
    st = jaxseat.SteadyStateSettings(harmonics=3, rtol=1e-7, atol=1e-9, solver=args.solver)

    print("== seat-occupant sweep benchmark (paper Fig. 10, all levels) ==")
    print(
        f"python {platform.python_version()}, jax {jax.__version__} ({jax.default_backend()}, "
        f"{jax.devices()[0].device_kind}), scipy {scipy.__version__}, jaxseat {jaxseat.__version__}, "
        f"x64={jax.config.jax_enable_x64}; {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}"
    )

    t0 = time.perf_counter()
    rep = jaxseat.seat_equilibrium(jaxseat.SeatOccupant())
    model = jaxseat.SeatOccupant(q_guess=rep.q)
    aux = jax.jit(lambda m: m.prepare())(model)
    tau = float(jax.jit(lambda m, a: m.relaxation_time(a))(model, aux))
    print(f"equilibrium and relaxation time: {time.perf_counter() - t0:.1f} s (not timed below)")
    q = np.asarray(aux.q)
    n_state = int(model.initial_state(aux).shape[0])
    print(
        f"q* = ({q[0]:.4f} m, {q[1]:.4f} m, {np.rad2deg(q[2]):.2f}, {np.rad2deg(q[3]):.2f}, "
        f"{np.rad2deg(q[4]):.2f} deg), lambda {float(aux.lam):.2f} N, relaxation time tau {tau:.3f} s, "
        f"{n_state} states"
    )
    print(
        f"sweeps: {n_freq} frequencies ({freqs_np[0]}..{freqs_np[-1]} Hz) x levels {levels} g, "
        f"direction up, all levels in one vmapped batch{' [--quick]' if quick else ''}"
    )
    print(
        "settings: SteadyStateSettings("
        + ", ".join(f"{f.name}={getattr(st, f.name)!r}" for f in dataclasses.fields(st))
        + ")"
    )

    # ---- jaxseat ---------------------------------------------------------------------------------
    freqs = jnp.asarray(freqs_np)
    n_pts = n_lev * n_freq
    result = dict(
        quick=quick,
        n_freq=n_freq,
        levels_g=levels,
        settings={f.name: getattr(st, f.name) for f in dataclasses.fields(st)},
        tau_s=tau,
        freqs=freqs_np.tolist(),
    )
    res = {}
    rc = 0
    for method in methods:
        compile_s, times, cpus, out = jaxseat_sweeps(
            model, jnp.asarray(accels_np), freqs, st, method, repeats
        )
        t_best = min(times)
        rate = n_pts / t_best
        status, conv, windows, steps = out.status, out.converged, out.iterations, out.steps
        res[method] = out
        print(f"\n-- jaxseat {method}: {n_lev} levels x {n_freq} frequencies --")
        print(f"compile (AOT lower + compile): {compile_s:.2f} s")
        print(
            f"runs: {', '.join(f'{t:.2f}' for t in times)} s wall "
            f"(CPU {', '.join(f'{c:.2f}' for c in cpus)} s) "
            f"-> {rate:.2f} steady states/s (best)"
        )
        print(
            f"status ok {int((status == 0).sum())}/{n_pts}, converged {int(conv.sum())}/{n_pts}, "
            f"{'Newton iterations' if method == 'shooting' else 'windows'} mean {windows.mean():.2f} max "
            f"{int(windows.max())}, solver steps {int(steps.sum())} ({steps.mean():.0f} per steady state, "
            f"{STAGES['RK45'] * steps.mean():.0f} primal RHS evaluations; "
            f"{1e6 * t_best / steps.sum():.1f} us per step)"
        )
        tangent = np.zeros_like(steps)
        if method == "shooting" and not args.no_tangent_count:
            steps_c, tangent = tangent_steps(model, jnp.asarray(accels_np), freqs, st)
            same = int((steps_c == steps).sum())
            print(f"counting pass: steps equal to the timed run's at {same}/{n_pts} points")
        rhs_primal, rhs_tangents = rhs_evaluations(steps, tangent, n_state)
        if method == "shooting":
            print(
                f"tangent-carrying steps {int(tangent.sum())} ({tangent.mean():.0f} per steady state) x "
                f"{n_state} directions: {rhs_tangents.mean():.0f} RHS evaluations per steady state incl. "
                f"tangents (a direction = one evaluation per stage)"
                + (" [NOT counted: --no-tangent-count]" if args.no_tangent_count else "")
            )
        for L, g in enumerate(levels):
            if not conv[L].all():
                print(f"  {g} g: not converged at {freqs_np[~conv[L]].tolist()} Hz")
            a = np.abs(out.coeffs[L, :, HIP[1], 1])
            print(
                f"  {g} g: peak |X_1| of hip_z {np.nanmax(a) * 1e3:.4f} mm at "
                f"{freqs_np[np.nanargmax(a)]:.2f} Hz"
            )
        result[method] = dict(
            compile_s=compile_s,
            times_s=times,
            cpu_s=cpus,
            rate=rate,
            steps=int(steps.sum()),
            tangent_steps=int(tangent.sum()),
            rhs_primal_per_point=float(rhs_primal.mean()),
            rhs_with_tangents_per_point=float(rhs_tangents.mean()),
            converged=int(conv.sum()),
            status_ok=int((status == 0).sum()),
        )
        if not np.all(status == 0):
            rc = 1
    if "transient" in res and "shooting" in res:
        a_t = np.abs(res["transient"].coeffs[:, :, list(HIP), 1])
        a_s = np.abs(res["shooting"].coeffs[:, :, list(HIP), 1])
        d = np.nanmax(np.abs(a_s - a_t) / np.abs(a_t), axis=-1)
        ok = res["transient"].converged
        rhs_t = result["transient"]["rhs_primal_per_point"]
        rhs_p = result["shooting"]["rhs_primal_per_point"]
        rhs_w = result["shooting"]["rhs_with_tangents_per_point"]
        print(
            f"\nshooting vs transient |X_1| hip: max rel diff {np.nanmax(d[ok]):.1e} where the transient "
            f"converged ({int(ok.sum())} points), {np.nanmax(d):.1e} over all; RHS ratio transient/shooting: "
            f"primal {rhs_t / rhs_p:.1f}x, incl. tangents {rhs_t / rhs_w:.1f}x"
        )
        result["shooting_vs_transient_max_rel"] = float(np.nanmax(d[ok]))
    ref_method = "transient" if "transient" in res else methods[0]
    ref = res[ref_method]

    # ---- scipy -----------------------------------------------------------------------------------
    if n_scipy > 0:
        ns = NumpySeat(model, q)
        rhs_err = check_rhs(model, aux, ns, np.random.default_rng(0))
        idx = spread(n_freq, n_scipy)
        print(
            f"\n-- scipy solve_ivp({SCIPY_METHOD[st.solver]}) loop on {len(idx)}/{n_freq} frequencies "
            "per level "
            f"(start: {args.scipy_start}, from jaxseat {ref_method}) --"
        )
        print(f"numpy RHS vs SeatOccupant.vector_field: max block-relative diff {rhs_err:.1e}")
        t_full_all = t_sim_all = t_sp_all = 0.0
        rel = {m: [] for m in methods}
        sp_steps = 0
        for L, g in enumerate(levels):
            accel_np = float(accels_np[L])
            y_prev = np.zeros(ns.n_state)
            rows = []
            t_all = time.perf_counter()
            for pos, i in enumerate(idx):
                if pos > 0 and args.scipy_start == "jaxseat":
                    y_prev = ref.y0[L, i - 1] if ref.status[L, i - 1] == 0 else np.zeros(ns.n_state)
                w0 = time.perf_counter()
                r = scipy_steady_state(ns, float(freqs_np[i]), accel_np, y_prev, st, tau, continuing=i > 0)
                r["time"] = time.perf_counter() - w0
                r["i"] = i
                rows.append(r)
                y_prev = r["y_end"] if r["ok"] else np.zeros(ns.n_state)
                print(
                    f"  {g} g {freqs_np[i]:6.2f} Hz: {r['time']:6.2f} s, transient {r['transient_periods']} "
                    f"periods, windows {r['windows']} (jaxseat {ref.iterations[L, i]}), steps {r['steps']} "
                    f"(jaxseat {ref.steps[L, i]}), {'converged' if r['converged'] else 'NOT converged'}"
                )
            t_sp = time.perf_counter() - t_all
            sp_steps += sum(r["steps"] for r in rows)

            def sim_seconds(i, windows_i):
                f_i = float(freqs_np[i])
                return (transient_periods(f_i, st, tau, i > 0) + windows_i * st.window_cycles) / f_i

            sim_sp = sum(sim_seconds(r["i"], r["windows"]) for r in rows)
            sim_jx = sum(sim_seconds(i, int(ref.iterations[L, i])) for i in range(n_freq))
            t_sim_all += t_sp / sim_sp * sim_jx
            t_first = rows[0]["time"] if rows[0]["i"] == 0 else None
            later = [r["time"] for r in rows if r["i"] > 0]
            if t_first is not None and later:
                t_full_all += t_first + (n_freq - 1) * float(np.mean(later))
            else:
                t_full_all += n_freq * t_sp / len(rows)
            t_sp_all += t_sp
            for r in rows:  # accuracy: harmonic-1 amplitudes of the hip
                for m in methods:
                    if not r["ok"]:
                        rel[m].append(np.nan)
                        continue
                    a_sp = np.abs(r["coeffs"][list(HIP), 1])
                    a_jx = np.abs(res[m].coeffs[L, r["i"], list(HIP), 1])
                    rel[m].append(float(np.max(np.abs(a_sp - a_jx) / np.abs(a_jx))))
        sp_rate = n_pts / t_full_all
        sp_rate_sim = n_pts / t_sim_all
        print(
            f"scipy: {len(idx) * n_lev} steady states in {t_sp_all:.1f} s; full sweeps EXTRAPOLATED "
            f"(t(first) + (N-1) mean t(later), per level): {t_full_all:.1f} s -> {sp_rate:.3f} "
            "steady states/s; "
            f"per simulated second: {t_sim_all:.1f} s -> {sp_rate_sim:.3f} /s"
        )
        print("\n== summary ==")
        print(f"load average (1 min)          {os.getloadavg()[0]:8.2f}  on {os.cpu_count()} CPUs")
        print(f"scipy throughput              {sp_rate:8.3f} steady states/s (per-point extrapolation)")
        for m in methods:
            r = result[m]
            ratio, ratio_sim = r["rate"] / sp_rate, r["rate"] / sp_rate_sim
            mx = float(np.nanmax(rel[m])) if np.any(np.isfinite(rel[m])) else float("nan")
            r.update(ratio=ratio, ratio_sim=ratio_sim, max_rel_diff_h1_hip=mx, rel_diff_h1_hip=rel[m])
            print(
                f"jaxseat {m:9s} {r['rate']:8.3f} /s, compile {r['compile_s']:5.1f} s: ratio {ratio:6.1f}x "
                f"(per simulated s {ratio_sim:6.1f}x; target >= 30x: "
                f"{'met' if ratio >= 30 else 'NOT met'}); max rel diff |X_1| hip vs scipy {mx:.1e}"
            )
        result.update(
            scipy_start=args.scipy_start,
            scipy_points_per_level=len(idx),
            scipy_time_s=t_sp_all,
            scipy_time_full_s=t_full_all,
            scipy_time_full_sim_s=t_sim_all,
            scipy_rate=sp_rate,
            scipy_rate_sim=sp_rate_sim,
            scipy_steps=sp_steps,
            rhs_max_rel_diff=rhs_err,
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2, default=float)
    return rc


if __name__ == "__main__":
    sys.exit(main())
