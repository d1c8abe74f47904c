#!/usr/bin/env python
"""Benchmark: a 10⁴-point foam-block grid (mass × level × frequency), shooting and transient vs scipy.

Workload: ``jaxseat.FoamBlock`` (c = 10 N s/m; elastic + damper, or ``--viscoelastic`` with the Prony
creep mode), 10 masses (1.0–2.5 kg) × 10 levels (0.01–0.2 g) × 100 frequencies (0.5–8.0 Hz): 10⁴
independent steady states, each started from static equilibrium. jaxseat solves them as one batch,
``jax.jit(jax.vmap(point))`` with ``point = jaxseat.sweep(model, accel, [f], settings,
"independent", method=...)``, default ``SteadyStateSettings``.

Baseline: the plain-Python ``scipy.integrate.solve_ivp(RK45)`` loop of ``foam_block_sweep.py`` (same
equations, tolerances, first step and transient + window plan as jaxseat's transient method), on a
strided subset of the grid; its rate is extrapolated to the grid.

Equal accuracy: on the scipy subset, a reference orbit is computed by jaxseat shooting with
rtol = 1e-12, atol = 1e-14, started from scipy's final state (so it lies on scipy's branch where
several orbits coexist), and checked on a few points against an independent scipy DOP853 solve
(rtol = 1e-13) over one period from the reference's start. The harmonic-1 amplitude errors of
scipy and of each jaxseat method against that reference are printed (median, 95th percentile,
max, and the points on a different orbit, error > 1e-2).

Also printed: right-hand-side evaluations per steady state (Tsit5 and RK45 make 6 new stage
evaluations per attempted step, FSAL; shooting additionally pushes n tangent directions through the
solves counted by ``Solution.stats["tangent_steps"]``, each direction counted as one RHS evaluation per
stage, see ``shooting_counts.py``; the tangent steps come from a separate, untimed pass), compile time
(ahead-of-time lower + compile), XLA's memory analysis of the compiled batch and the process
peak RSS, and the cost for 1, 10, 100, 1000 and 10⁴ points (strided subsets of the grid), plotted
to ``results/benchmarks/scaling[_viscoelastic].png``.

Run ``python benchmarks/foam_block_grid.py`` (``--quick`` for a smoke run, ``--help`` for options).
"""

from __future__ import annotations

import jax

jax.config.update("jax_enable_x64", True)

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import os  # noqa: E402
import pathlib  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import scipy  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import jaxseat  # noqa: E402
from jaxseat.engine import SOLVERS, integrate, shooting  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from foam_block_sweep import NumpyFoamBlock, check_rhs, harmonics_np, scipy_steady_state  # noqa: E402
from shooting_counts import STAGES, point_counts, rhs_evaluations  # noqa: E402

G = 9.81
DAMPING = 10.0
TARGET_RATIO = 100.0
TARGET_RHS = 10.0
ROOT = pathlib.Path(__file__).resolve().parents[1]


def grid(quick: bool):
    if quick:
        masses, levels, freqs = np.array([1.0, 2.5]), np.array([0.05, 0.2]), np.linspace(0.5, 8.0, 5)
    else:
        masses = np.linspace(1.0, 2.5, 10)
        levels = np.linspace(0.01, 0.2, 10)
        freqs = np.linspace(0.5, 8.0, 100)
    m, a, f = (x.ravel() for x in np.meshgrid(masses, levels, freqs, indexing="ij"))
    return m, a * G, f


def strided(n_total: int, n: int) -> np.ndarray:
    """n indices spread evenly over the flat grid (first included)."""
    return np.unique(np.floor(np.arange(n) * (n_total / n)).astype(int))


def make_point(settings, method):
    def point(m, a, f):
        return jaxseat.sweep(m, a, f[None], settings, "independent", solver=SOLVERS[method]())

    return jax.jit(jax.vmap(point))


def count_point(settings):
    """:func:`make_point` of the shooting method for the counting pass: step counts
    {"steps", "tangent_steps"} per point, in the same (point, direction, freq) layout."""

    def point(m, a, f):
        return jax.tree.map(lambda x: x[None, None], point_counts(m, a, f, settings))

    return jax.jit(jax.vmap(point))


def blocks(masses, visco):
    return jax.vmap(lambda m: jaxseat.FoamBlock(m, DAMPING, viscoelastic=visco))(jnp.asarray(masses))


def run_chunked(fn, args_of, idx: np.ndarray, chunk: int, order: str, f_all: np.ndarray, repeats: int):
    """Solve the points ``idx`` in chunks of ``chunk`` lanes; (compile s, best s, results, memory).

    ``order = "cost"`` sorts the points by frequency before chunking (straggler control: the steps
    per period, and hence a lane's cost, fall with the frequency), "grid" keeps the grid order.
    Results come back in the order of ``idx``. Every chunk has one compiled shape (the last is
    padded with its last point).
    """
    perm = np.argsort(-f_all[idx], kind="stable") if order == "cost" else np.arange(len(idx))
    chunk = min(chunk, len(idx))
    n_chunks = -(-len(idx) // chunk)
    pos = [np.minimum(np.arange(i * chunk, (i + 1) * chunk), len(idx) - 1) for i in range(n_chunks)]
    t0 = time.perf_counter()
    compiled = fn.lower(*args_of(idx[perm[pos[0]]])).compile()
    t_compile = time.perf_counter() - t0
    mem = compiled.memory_analysis()
    best, parts = np.inf, None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        res = [jax.block_until_ready(compiled(*args_of(idx[perm[p]]))) for p in pos]
        best = min(best, time.perf_counter() - t0)
        parts = res
    flat = jax.tree.map(lambda *xs: np.concatenate([np.asarray(x)[:, 0, 0] for x in xs])[: len(idx)], *parts)
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    out = jax.tree.map(lambda x: x[inv], flat)
    mem_b = (
        None if mem is None else dict(temp=int(mem.temp_size_in_bytes), args=int(mem.argument_size_in_bytes))
    )
    return t_compile, best, out, mem_b


def steps_per_period(models, accels, freqs, y0, settings):
    """Solver steps of one period started on each orbit (to express step counts in periods)."""

    def one(m, a, f, y):
        _, _, _, steps = integrate(m, jaxseat.Harmonic(f, a), y, 1.0 / f, settings)
        return steps

    return np.asarray(jax.jit(jax.vmap(one))(models, accels, freqs, y0))


def reference(models, accels, freqs, y_start):
    """Tight shooting orbits (harmonic-1 amplitude of u, start state) from given starts."""
    tight = jaxseat.SteadyStateSettings(rtol=1e-12, atol=1e-14)

    def one(m, a, f, y):
        orb = shooting(m, jaxseat.Harmonic(f, a), y, tight, warmup_cycles=2, max_iterations=20, tol=1e-12)
        return jnp.abs(orb.coeffs[0, 1]), orb.y0, orb.converged

    amp, y0, conv = jax.jit(jax.vmap(one))(models, accels, freqs, y_start)
    return np.asarray(amp), np.asarray(y0), np.asarray(conv)


def scipy_check_reference(block, f, a, y0, st) -> float:
    """Independent check of one reference orbit: |X_1| of one DOP853 period from its start."""
    n = st.samples_per_cycle
    period = 1.0 / f
    sol = solve_ivp(
        block.rhs(a, 2 * math.pi * f),
        (0.0, period),
        np.asarray(y0),
        method="DOP853",
        rtol=1e-13,
        atol=1e-15,
        t_eval=np.arange(n) * (period / n),
    )
    return float(abs(harmonics_np(sol.y[0], n, 1)[1]))


def rel_stats(err: np.ndarray) -> dict:
    e = err[np.isfinite(err)]
    same = e[e <= 1e-2]
    return dict(
        median=float(np.median(same)) if same.size else float("nan"),
        p95=float(np.percentile(same, 95)) if same.size else float("nan"),
        max_same_orbit=float(same.max()) if same.size else float("nan"),
        other_orbit=int((e > 1e-2).sum()),
        nonfinite=int((~np.isfinite(err)).sum()),
        n=int(err.size),
    )


def fmt_stats(s: dict) -> str:
    return (
        f"median {s['median']:.1e}, p95 {s['p95']:.1e}, max {s['max_same_orbit']:.1e} "
        f"(+{s['other_orbit']} on another orbit, {s['nonfinite']} failed, of {s['n']})"
    )


def plot_scaling(path: pathlib.Path, rows: list[dict], scipy_rate: float | None, title: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for method in sorted({r["method"] for r in rows}):
        rr = [r for r in rows if r["method"] == method]
        n = np.array([r["n"] for r in rr])
        ax1.loglog(n, [r["run_s"] for r in rr], "o-", label=f"jaxseat {method}, after compile")
        ax1.loglog(n, [r["compile_s"] for r in rr], "x--", label=f"jaxseat {method}, compile")
        ax2.loglog(n, [r["run_s"] / r["n"] * 1e3 for r in rr], "o-", label=f"jaxseat {method}")
    if scipy_rate:
        n = np.array([1, max(r["n"] for r in rows)])
        ax1.loglog(n, n / scipy_rate, "k:", label="scipy RK45 loop (measured rate)")
        ax2.axhline(1e3 / scipy_rate, color="k", ls=":", label="scipy RK45 loop")
    ax1.set(xlabel="grid points", ylabel="wall time (s)", title=title)
    ax2.set(xlabel="grid points", ylabel="ms per steady state")
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="smoke run: 20 points")
    p.add_argument("--viscoelastic", action="store_true", help="keep the Prony terms (creep mode)")
    p.add_argument("--scipy-points", type=int, default=None, help="scipy subset (default 40; 4 quick)")
    p.add_argument(
        "--transient-points",
        type=int,
        default=None,
        help="grid points solved by jaxseat's transient method (default: all elastic, 1000 viscoelastic)",
    )
    p.add_argument("--sizes", default=None, help="comma-separated scaling sizes (default 1,10,100,1000,N)")
    p.add_argument("--chunk", type=int, default=None, help="lanes per compiled batch (default 1000; 8 quick)")
    p.add_argument(
        "--order",
        choices=("cost", "grid"),
        default="cost",
        help="chunk order: by frequency (cost) or grid order",
    )
    p.add_argument("--compare-order", action="store_true", help="also time shooting in the other chunk order")
    p.add_argument("--no-scaling", action="store_true", help="skip the scaling runs")
    p.add_argument("--repeats", type=int, default=None, help="timed runs per batch (default 2; 1 quick)")
    p.add_argument("--json", metavar="PATH")
    args = p.parse_args(argv)
    quick, visco = args.quick, args.viscoelastic
    repeats = args.repeats or (1 if quick else 2)
    args.chunk = args.chunk or (8 if quick else 1000)
    n_scipy = args.scipy_points or (4 if quick else 40)
    st = jaxseat.SteadyStateSettings()
    m_all, a_all, f_all = grid(quick)
    n = len(m_all)
    n_tr = args.transient_points or (n if (quick or not visco) else 1000)
    models_all = blocks(m_all, visco)
    n_state = int(models_all.initial_state(jax.tree.map(lambda x: x[0], models_all).prepare()).shape[-1])
    variant = "viscoelastic (Prony creep mode)" if visco else "elastic + damper"
    print("== foam-block grid benchmark: mass x level x frequency, independent steady states ==")
    print(
        f"python {platform.python_version()}, jax {jax.__version__} ({jax.default_backend()}), "
        f"scipy {scipy.__version__}; {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}"
    )
    print(f"model: FoamBlock c = {DAMPING} N s/m, {variant}; {n} points; default SteadyStateSettings")

    def subset_args(idx):
        return (
            jax.tree.map(lambda x: x[idx], models_all),
            jnp.asarray(a_all[idx]),
            jnp.asarray(f_all[idx]),
        )

    result: dict = dict(quick=quick, viscoelastic=visco, n_points=n)
    outs = {}
    # ---- jaxseat on the whole grid (transient maybe on a strided subset) -------------------------
    runs = [("shooting", args.order), ("transient", args.order)]
    if args.compare_order:
        runs.append(("shooting", "grid" if args.order == "cost" else "cost"))
    for method, order in runs:
        idx = np.arange(n) if method == "shooting" else strided(n, n_tr)
        fn = make_point(st, method)
        t_c, t_run, out, mem = run_chunked(fn, subset_args, idx, args.chunk, order, f_all, repeats)
        if (method, order) != runs[0] and method == "shooting":
            rate = len(idx) / t_run
            print(
                f"\n-- straggler control: jaxseat shooting with chunks in {order!r} order: {t_run:.2f} s "
                f"({rate:.0f} steady states/s) against {result['shooting']['run_s']:.2f} s in "
                f"{args.order!r} order --"
            )
            result[f"shooting_{order}_order"] = dict(run_s=t_run, rate=rate)
            continue
        outs[method] = (idx, out)
        rate = len(idx) / t_run
        conv = int(np.sum(out.converged))
        print(
            f"\n-- jaxseat {method}, {len(idx)} points in chunks of {min(args.chunk, len(idx))} "
            f"({order!r} order) --\n"
            f"compile (lower + compile) {t_c:.1f} s; run {t_run:.2f} s (best of {repeats}) -> "
            f"{rate:.0f} steady states/s; converged {conv}/{len(idx)}, status ok "
            f"{int(np.sum(out.status == 0))}; steps per steady state {np.mean(out.steps):.0f}; "
            f"XLA memory {mem}"
        )
        result[method] = dict(
            points=len(idx), compile_s=t_c, run_s=t_run, rate=rate, converged=conv, memory=mem, order=order
        )
    result["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    # ---- RHS evaluations per steady state ---------------------------------------------------------
    idx_s, sh = outs["shooting"]
    idx_t, tr = outs["transient"]
    ok = sh.status == 0
    # Untimed counting pass: the same shooting solves, returning stats["tangent_steps"] too.
    _, _, counts, _ = run_chunked(count_point(st), subset_args, idx_s, args.chunk, args.order, f_all, 1)
    tangent_steps = counts["tangent_steps"]
    same_steps = int(np.sum(counts["steps"] == sh.steps))
    per = steps_per_period(*subset_args(idx_s), jnp.asarray(sh.y0), st)
    rhs_sh, rhs_sh_eq = rhs_evaluations(sh.steps, tangent_steps, n_state)
    rhs_tr = STAGES * tr.steps
    common = np.isin(idx_s, idx_t)
    print(
        f"\n-- right-hand-side evaluations per steady state (Tsit5: {STAGES} per attempted step; "
        "a tangent direction counts as one RHS evaluation per stage) --\n"
        f"transient: {np.mean(rhs_tr):.0f} (steps {np.mean(tr.steps):.0f}, "
        f"windows {np.mean(tr.iterations):.2f})\n"
        f"shooting primal: {np.mean(rhs_sh[ok]):.0f} (steps {np.mean(sh.steps[ok]):.0f} = "
        f"{np.mean(sh.steps[ok] / per[ok]):.2f} periods of the orbit, {np.mean(per[ok]):.0f} steps per "
        f"period; iterations {np.mean(sh.iterations[ok]):.2f}, max {int(np.max(sh.iterations))})\n"
        f"shooting tangent-carrying steps: {np.mean(tangent_steps[ok]):.0f} "
        f"({np.mean(tangent_steps[ok] / per[ok]):.2f} periods) x {n_state} directions\n"
        f"shooting incl. {n_state} tangent directions: {np.mean(rhs_sh_eq[ok]):.0f}\n"
        f"(counting pass: steps equal to the timed run's at {same_steps}/{len(idx_s)} points)\n"
        f"ratio transient/shooting on the {int(common.sum())} common points: primal "
        f"{np.mean(rhs_tr) / np.mean(rhs_sh[common]):.1f}x, incl. tangents "
        f"{np.mean(rhs_tr) / np.mean(rhs_sh_eq[common]):.1f}x (target >= {TARGET_RHS:.0f}x)"
    )
    result["rhs"] = dict(
        transient=float(np.mean(rhs_tr)),
        shooting_primal=float(np.mean(rhs_sh[common])),
        shooting_equivalent=float(np.mean(rhs_sh_eq[common])),
        shooting_steps=float(np.mean(sh.steps[common])),
        shooting_tangent_steps=float(np.mean(tangent_steps[common])),
        steps_per_period=float(np.mean(per[common])),
        ratio_primal=float(np.mean(rhs_tr) / np.mean(rhs_sh[common])),
        ratio_equivalent=float(np.mean(rhs_tr) / np.mean(rhs_sh_eq[common])),
        counting_pass_same_steps=same_steps,
    )

    # ---- scipy on a strided subset, and accuracy against a tight reference ------------------------
    sub = strided(n, n_scipy)
    sub = sub[np.isin(sub, idx_t)] if len(idx_t) < n else sub
    bl = {}
    amp_sp, y_sp, steps_sp = [], [], []
    t0 = time.perf_counter()
    for i in sub:
        if m_all[i] not in bl:
            bl[m_all[i]] = NumpyFoamBlock(jax.tree.map(lambda x, i=i: x[i], models_all))
        c, y_end, _, s, okk, _ = scipy_steady_state(
            bl[m_all[i]], f_all[i], a_all[i], np.zeros(n_state), st, False
        )
        amp_sp.append(abs(c[1]) if okk else np.nan)
        y_sp.append(y_end)
        steps_sp.append(s)
    t_sp = time.perf_counter() - t0
    sp_rate = len(sub) / t_sp
    rhs_err = check_rhs(
        jax.tree.map(lambda x: x[sub[:2]], models_all),
        [bl[m_all[i]] for i in sub[:2]],
        np.random.default_rng(0),
    )
    print(
        f"\n-- scipy solve_ivp(RK45) loop, transient plan, {len(sub)} points (EXTRAPOLATED to {n}) --\n"
        f"{t_sp:.1f} s -> {sp_rate:.2f} steady states/s; {np.mean(steps_sp):.0f} steps per steady state; "
        f"numpy RHS vs vector_field {rhs_err:.1e}"
    )
    ref_amp, ref_y0, ref_conv = reference(*subset_args(sub), jnp.asarray(np.array(y_sp)))
    chk = [
        abs(scipy_check_reference(bl[m_all[i]], f_all[i], a_all[i], ref_y0[j], st) / ref_amp[j] - 1)
        for j, i in enumerate(sub[: min(5, len(sub))])
    ]
    print(
        f"reference: tight shooting, {int(ref_conv.sum())}/{len(sub)} converged; "
        f"vs DOP853 rtol 1e-13 on {len(chk)} points: max rel diff {max(chk):.1e}"
    )
    pos_s = np.searchsorted(idx_s, sub)
    pos_t = np.searchsorted(idx_t, sub)
    err = {
        "scipy RK45 transient": np.abs(np.array(amp_sp) / ref_amp - 1),
        "jaxseat transient": np.abs(np.abs(tr.coeffs[pos_t, 0, 1]) / ref_amp - 1),
        "jaxseat shooting": np.abs(np.abs(sh.coeffs[pos_s, 0, 1]) / ref_amp - 1),
    }
    print("harmonic-1 amplitude error against the reference:")
    result["accuracy"] = {}
    for k, e in err.items():
        s = rel_stats(e)
        result["accuracy"][k] = s
        print(f"  {k:22s} {fmt_stats(s)}")
    result["scipy"] = dict(points=len(sub), time_s=t_sp, rate=sp_rate, ref_check=max(chk))

    print("\n== summary ==")
    print(f"load average (1 min) {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    for method in ("shooting", "transient"):
        r = result[method]
        ratio = r["rate"] / sp_rate
        r["ratio"] = ratio
        print(
            f"jaxseat {method:9s} {r['rate']:9.1f} steady states/s ({r['points']} points, compile "
            f"{r['compile_s']:.1f} s) = {ratio:7.1f}x scipy (target >= {TARGET_RATIO:.0f}x: "
            f"{'met' if ratio >= TARGET_RATIO else 'NOT met'})"
        )
    print(f"scipy              {sp_rate:9.2f} steady states/s (extrapolated from {len(sub)} points)")
    r = result["rhs"]
    print(
        f"RHS evaluations transient/shooting: primal {r['ratio_primal']:.1f}x, incl. tangents "
        f"{r['ratio_equivalent']:.1f}x (target >= {TARGET_RHS:.0f}x: primal "
        f"{'met' if r['ratio_primal'] >= TARGET_RHS else 'NOT met'}, incl. tangents "
        f"{'met' if r['ratio_equivalent'] >= TARGET_RHS else 'NOT met'})"
    )
    print(f"peak RSS {result['peak_rss_mb']:.0f} MB")

    # ---- scaling 1 .. 10^4 ------------------------------------------------------------------------
    if not args.no_scaling:
        sizes = [int(s) for s in args.sizes.split(",")] if args.sizes else [1, 10, 100, 1000, n]
        sizes = sorted({min(s, n) for s in sizes})
        rows = []
        for k in sizes:
            idx = strided(n, k)
            if len(idx) == n:  # the whole grid was timed above
                r = result["shooting"]
                t_c, t_run, mem = r["compile_s"], r["run_s"], r["memory"]
            else:  # one batch up to the chunk size, then chunks (as the whole grid)
                t_c, t_run, _, mem = run_chunked(
                    make_point(st, "shooting"), subset_args, idx, args.chunk, args.order, f_all, repeats
                )
            rows.append(dict(method="shooting", n=len(idx), compile_s=t_c, run_s=t_run, memory=mem))
            print(
                f"scaling shooting n = {len(idx):5d}: compile {t_c:5.1f} s, run {t_run:8.3f} s "
                f"({t_run / len(idx) * 1e3:7.3f} ms/point), XLA temp "
                f"{(mem or {}).get('temp', 0) / 2**20:.1f} MiB"
            )
        result["scaling"] = rows
        name = "scaling_viscoelastic" if visco else "scaling"
        path = ROOT / "results" / "benchmarks" / (name + ("_quick" if quick else "") + ".png")
        plot_scaling(path, rows, sp_rate, f"foam block, {variant}")
        print(f"scaling plot: {path}")
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(result, indent=2, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
