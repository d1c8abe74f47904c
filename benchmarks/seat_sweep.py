#!/usr/bin/env python
"""Benchmark: one seat-occupant sweep of the paper's Fig. 10, jaxseat vs scipy.

Workload (MODEL.md §5, §4): the default ``jaxseat.SeatOccupant`` (Prony terms on, c = 40 N s/m,
friction "none") at its settled static equilibrium, peak base acceleration 0.02 g (g = 9.81 m/s²),
frequencies 2.0, 2.25, ..., 16.0 Hz (57 points), one upward continuation sweep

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

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
from test_seat_scipy import NumpySeat  # noqa: E402

G = 9.81  # m/s², MODEL.md §1
LEVEL_G = 0.02  # Fig. 10
FREQS_FULL = np.round(np.arange(8, 65) * 0.25, 10)  # 2.0 ... 16.0 Hz, step 0.25 Hz
FREQS_QUICK = np.array([2.0, 6.25, 10.75, 16.0])
SCIPY_METHOD = {"tsit5": "RK45", "dopri5": "RK45", "dopri8": "DOP853"}
STAGES = {"RK45": 6, "DOP853": 12}
HIP = (0, 1)  # output indices of hip_x, hip_z
ACCURACY_LIMIT = 1e-3  # failure threshold on the harmonic-1 hip amplitude difference


def harmonics_np(x: np.ndarray, n: int, harmonics: int) -> np.ndarray:
    """(n_out, H+1): X_h = (2/M) Σ_k x_k e^{−i h 2π k/n}, h ≥ 1, and the mean for h = 0 (MODEL.md §1)."""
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


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter
    )
    p.add_argument("--quick", action="store_true", help="smoke run: 4 frequencies, 2 scipy points, 1 repeat")
    p.add_argument(
        "--scipy-points",
        type=int,
        default=None,
        help="frequencies solved by scipy, spread evenly (default 6; 2 with --quick; 0 skips scipy)",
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
    p.add_argument("--repeats", type=int, default=None, help="timed runs of the compiled sweep (default 2)")
    p.add_argument("--json", metavar="PATH", help="also write the numbers to PATH as JSON")
    args = p.parse_args(argv)
    quick = args.quick
    n_scipy = args.scipy_points if args.scipy_points is not None else (2 if quick else 6)
    repeats = args.repeats if args.repeats is not None else (1 if quick else 2)
    freqs_np = FREQS_QUICK if quick else FREQS_FULL
    n_freq = len(freqs_np)
    accel_np = LEVEL_G * G
    st = jaxseat.SteadyStateSettings(harmonics=3, rtol=1e-7, atol=1e-9, solver=args.solver)

    print("== seat-occupant sweep benchmark (paper Fig. 10) ==")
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
    print(
        f"q* = ({q[0]:.4f} m, {q[1]:.4f} m, {np.rad2deg(q[2]):.2f}, {np.rad2deg(q[3]):.2f}, "
        f"{np.rad2deg(q[4]):.2f} deg), lambda {float(aux.lam):.2f} N, relaxation time tau {tau:.3f} s"
    )
    print(
        f"sweep: {n_freq} frequencies ({freqs_np[0]}..{freqs_np[-1]} Hz), "
        f"{LEVEL_G} g = {accel_np:.4f} m/s^2, direction up{' [--quick]' if quick else ''}"
    )
    print(
        "settings: SteadyStateSettings("
        + ", ".join(f"{f.name}={getattr(st, f.name)!r}" for f in dataclasses.fields(st))
        + ")"
    )

    # ---- jaxseat ---------------------------------------------------------------------------------
    freqs = jnp.asarray(freqs_np)
    accel = jnp.asarray(accel_np)
    fn = jax.jit(lambda m, a, f: jaxseat.sweep(m, a, f, st, "up"))
    t0 = time.perf_counter()
    lowered = fn.lower(model, accel, freqs)
    t1 = time.perf_counter()
    compiled = lowered.compile()
    t2 = time.perf_counter()
    compile_s = t2 - t0
    times, cpus = [], []
    for _ in range(max(1, repeats)):
        w0, c0 = time.perf_counter(), time.process_time()
        out = jax.block_until_ready(compiled(model, accel, freqs))
        times.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    t_best = min(times)
    jax_rate = n_freq / t_best
    status = np.asarray(out.status)[0]
    conv = np.asarray(out.converged)[0]
    windows = np.asarray(out.windows)[0]
    steps = np.asarray(out.steps)[0]
    coeffs_jx = np.asarray(out.coeffs)[0]  # (freq, out, H+1)
    y_end_jx = np.asarray(out.y_end)[0]
    amp_jx = np.abs(coeffs_jx[:, :, 1])
    print(f"\n-- jaxseat: jax.jit(sweep(..., 'up')) on {n_freq} frequencies --")
    print(f"compile (AOT lower {t1 - t0:.2f} s + compile {t2 - t1:.2f} s): {compile_s:.2f} s")
    print(
        f"runs: {', '.join(f'{t:.2f}' for t in times)} s wall (CPU {', '.join(f'{c:.2f}' for c in cpus)} s) "
        f"-> {jax_rate:.2f} steady states/s (best)"
    )
    print(
        f"status ok {int((status == 0).sum())}/{n_freq}, converged {int(conv.sum())}/{n_freq}, windows mean "
        f"{windows.mean():.2f} max {int(windows.max())}, solver steps {int(steps.sum())} "
        f"({1e6 * t_best / steps.sum():.1f} us per step)"
    )
    if not conv.all():
        print(f"  not converged in {st.max_windows} windows at {freqs_np[~conv].tolist()} Hz")
    for k, name in zip(HIP, ("hip_x (fore-aft)", "hip_z (vertical)"), strict=True):
        a = amp_jx[:, k]
        print(f"  peak |X_1| of {name}: {np.nanmax(a) * 1e3:.4f} mm at {freqs_np[np.nanargmax(a)]:.2f} Hz")
    result = dict(
        quick=quick,
        n_freq=n_freq,
        settings={f.name: getattr(st, f.name) for f in dataclasses.fields(st)},
        tau_s=tau,
        compile_s=compile_s,
        jax_times_s=times,
        jax_cpu_s=cpus,
        jax_rate=jax_rate,
        jax_steps=int(steps.sum()),
        jax_converged=int(conv.sum()),
        jax_windows=windows.tolist(),
        freqs=freqs_np.tolist(),
    )
    rc = 0 if np.all(status == 0) else 1

    # ---- scipy -----------------------------------------------------------------------------------
    if n_scipy > 0:
        ns = NumpySeat(model, q)
        rhs_err = check_rhs(model, aux, ns, np.random.default_rng(0))
        idx = spread(n_freq, n_scipy)
        print(
            f"\n-- scipy solve_ivp({SCIPY_METHOD[st.solver]}) loop on {len(idx)}/{n_freq} frequencies "
            f"(start: {args.scipy_start}) --"
        )
        print(f"numpy RHS vs SeatOccupant.vector_field: max block-relative diff {rhs_err:.1e}")
        y_prev = np.zeros(ns.n_state)
        rows = []
        t_all, c_all = time.perf_counter(), time.process_time()
        for pos, i in enumerate(idx):
            if pos > 0 and args.scipy_start == "jaxseat":
                y_prev = y_end_jx[i - 1] if status[i - 1] == 0 else np.zeros(ns.n_state)
            w0 = time.perf_counter()
            r = scipy_steady_state(ns, float(freqs_np[i]), accel_np, y_prev, st, tau, continuing=i > 0)
            r["time"] = time.perf_counter() - w0
            r["i"] = i
            rows.append(r)
            y_prev = r["y_end"] if r["ok"] else np.zeros(ns.n_state)
            print(
                f"  {freqs_np[i]:6.2f} Hz: {r['time']:6.2f} s, transient {r['transient_periods']} periods, "
                f"windows {r['windows']} (jaxseat {windows[i]}), steps {r['steps']} (jaxseat {steps[i]}), "
                f"{'converged' if r['converged'] else 'NOT converged'}"
            )
        t_sp, c_sp = time.perf_counter() - t_all, time.process_time() - c_all

        # Simulated seconds of each point: transient plus windows, in periods of 1/f.
        def sim_seconds(i, windows_i):
            f_i = float(freqs_np[i])
            return (transient_periods(f_i, st, tau, i > 0) + windows_i * st.window_cycles) / f_i

        sim_sp = sum(sim_seconds(r["i"], r["windows"]) for r in rows)
        sim_jx = sum(sim_seconds(i, int(windows[i])) for i in range(n_freq))
        t_full_sim = t_sp / sim_sp * sim_jx
        sp_rate_sim = n_freq / t_full_sim
        t_first = rows[0]["time"] if rows[0]["i"] == 0 else None
        later = [r["time"] for r in rows if r["i"] > 0]
        if t_first is not None and later:
            t_full = t_first + (n_freq - 1) * float(np.mean(later))
            how = f"t(first) {t_first:.2f} s + {n_freq - 1} x mean t(later) {np.mean(later):.2f} s"
        else:
            t_full = n_freq * t_sp / len(rows)
            how = "mean time per point"
        sp_rate = n_freq / t_full
        sp_steps = sum(r["steps"] for r in rows)
        print(
            f"{len(rows)} steady states in {t_sp:.2f} s (CPU {c_sp:.2f} s); "
            f"{1e6 * t_sp / sp_steps:.1f} us per scipy step\nfull sweep EXTRAPOLATED: {how} = "
            f"{t_full:.1f} s -> {sp_rate:.3f} steady states/s"
        )
        print(
            f"  per simulated second instead: scipy {t_sp / sim_sp * 1e3:.1f} ms per simulated s over "
            f"{sim_sp:.1f} s; jaxseat's sweep (its own window counts) simulates {sim_jx:.1f} s "
            f"-> {t_full_sim:.1f} s -> {sp_rate_sim:.3f} steady states/s"
        )

        # ---- accuracy: harmonic-1 amplitudes of the hip --------------------------------------
        rel = []
        print("\n-- accuracy: |X_1| of hip_x, hip_z, scipy vs jaxseat at the common frequencies --")
        for r in rows:
            i = r["i"]
            if not r["ok"]:
                rel.append(np.nan)
                continue
            a_sp = np.abs(r["coeffs"][list(HIP), 1])
            a_jx = amp_jx[i, list(HIP)]
            d = np.abs(a_sp - a_jx) / np.abs(a_jx)
            rel.append(float(np.max(d)))
            print(
                f"  {freqs_np[i]:6.2f} Hz: hip_x {a_sp[0]:.9e} / {a_jx[0]:.9e} m (rel {d[0]:.1e}), "
                f"hip_z {a_sp[1]:.9e} / {a_jx[1]:.9e} m (rel {d[1]:.1e})"
            )
        max_rel = float(np.nanmax(rel)) if np.any(np.isfinite(rel)) else float("nan")
        ratio = jax_rate / sp_rate
        print("\n== summary ==")
        print(f"load average (1 min)          {os.getloadavg()[0]:8.2f}  on {os.cpu_count()} CPUs")
        print(f"compile time (lower+compile)  {compile_s:8.2f} s")
        print(f"jaxseat throughput            {jax_rate:8.3f} steady states/s (best of {len(times)})")
        print(
            f"scipy throughput              {sp_rate:8.3f} steady states/s "
            f"(extrapolated from {len(rows)} points)"
        )
        print(f"ratio jaxseat/scipy           {ratio:8.1f} x  (per-point extrapolation)")
        print(
            f"ratio, per simulated second   {jax_rate / sp_rate_sim:8.1f} x  "
            f"(scipy's time per simulated second x jaxseat's simulated time)"
        )
        print(
            f"max rel diff |X_1| hip        {max_rel:8.1e}  "
            f"({len(rows)} frequencies, start: {args.scipy_start})"
        )
        result.update(
            scipy_points=[float(freqs_np[r["i"]]) for r in rows],
            scipy_start=args.scipy_start,
            scipy_times_s=[r["time"] for r in rows],
            scipy_time_full_s=t_full,
            scipy_time_full_sim_s=t_full_sim,
            ratio_sim=jax_rate / sp_rate_sim,
            scipy_windows=[r["windows"] for r in rows],
            scipy_rate=sp_rate,
            scipy_steps=sp_steps,
            ratio=ratio,
            rhs_max_rel_diff=rhs_err,
            max_rel_diff_h1_hip=max_rel,
            rel_diff_h1_hip=rel,
        )
        if not (max_rel <= ACCURACY_LIMIT) or not all(r["ok"] for r in rows):
            rc = 1
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2)
    return rc


if __name__ == "__main__":
    sys.exit(main())
