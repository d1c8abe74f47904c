#!/usr/bin/env python
"""Benchmark: harmonic balance against shooting and the scipy loop (foam-block grid) and against
the transient method (seat three-level sweep).

Foam block: ``jaxseat.FoamBlock`` (c = 10 N s/m, elastic, or ``--viscoelastic``) on a
mass × level × frequency grid (default 10 × 10 × 100 = 10⁴ points, 1.0–2.5 kg, 0.01–0.2 g,
0.5–8 Hz). Timed in one process, after compile, one run each:

- shooting, every point independent (``jit(vmap)`` over the grid, default settings);
- harmonic balance, every point independent from the equilibrium: ``jaxseat.sweep_grid(...,
  "independent", solver=HarmonicBalance())``, multi-pass (first pass ≤ 12 Newton iterations,
  then the failed points in compacted chunks: from their nearest converged neighbour at H, then
  the untrusted ones at 2H, each stage quick first and with retries only where that failed);
- harmonic balance as up sweeps along the frequency axis (``sweep_grid(..., "up")``, one lane per
  mass × level, each point warm-started from the previous one);
- the plain-Python scipy ``solve_ivp`` loop of ``foam_block_sweep.py`` (transient plan) on a
  strided subset of ``--scipy-points`` points, its rate EXTRAPOLATED to the grid.

HB settings: H = 8, N = 64, Floquet multipliers by one monodromy per point, ``period_defect``.
Accuracy: on a strided subset, tight shooting (rtol 1e-12) started from each method's own
phase-0 state (so it stays on that method's branch) is the reference for |X_1|; printed as
median / p95 / max relative error. Memory: XLA's ``memory_analysis()`` of the compiled batch of
a 1000-point chunk (10 models × 100 frequencies), and the process peak RSS.

Seat (``--seat``): the three-level Fig. 10/12 sweep (0.02, 0.05, 0.1 g, the reproduction's
frequencies 2–16 Hz in 0.25 Hz steps, 57 per level; ``--seat-freqs`` fewer), up sweep, by HB
(block elimination through ``SeatOccupant.state_structure``), as one independent HB grid, and by
the transient method, in the same process (``--floquet`` applies to the seat too); converged
counts with reasons; harmonic-1 amplitudes of HB against shooting
(started from the HB orbit, rtol 1e-10) at ``--seat-spots`` frequencies per level (default: every
frequency; secant shooting does not converge where foam elements lift off, and those spots are
counted and left out).

Machine: the project's 2-core CPU, shared with other jobs; figures are ratios measured in one
process, not absolute rates. Run ``python benchmarks/harmonic_balance.py [--quick] [--seat]``.
"""

from __future__ import annotations

import jax

jax.config.update("jax_enable_x64", True)

import argparse  # noqa: E402
import pathlib  # noqa: E402
import resource  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import equinox as eqx  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxseat  # noqa: E402
from jaxseat.engine import HarmonicBalance, Status, shooting  # noqa: E402

G = 9.81


def timed(fn, *args):
    """(result, seconds of the second call, seconds of the first call incl. compile)."""
    t0 = time.perf_counter()
    out = jax.block_until_ready(fn(*args))
    t1 = time.perf_counter()
    out = jax.block_until_ready(fn(*args))
    return out, time.perf_counter() - t1, t1 - t0


def summary(err):
    if err.size == 0:
        return "n/a"
    med, p95, mx = np.median(err), np.percentile(err, 95), np.max(err)
    return f"median {med:.1e} / p95 {p95:.1e} / max {mx:.1e} ({err.size} pts)"


def reasons(out) -> str:
    """Status counts in words, and the harmonics used."""
    s = np.asarray(out.status).ravel()
    parts = [f"{Status(int(c)).message}: {int((s == c).sum())}" for c in np.unique(s)]
    h = np.asarray(out.stats["harmonics_used"]).ravel()
    hs = ", ".join(f"H={int(v)}: {int((h == v).sum())}" for v in np.unique(h) if v > 0)
    return "; ".join(parts) + (f" [{hs}]" if hs else "")


def memory(fn, *args) -> str:
    m = jax.jit(fn).lower(*args).compile().memory_analysis()
    if m is None:
        return "n/a"
    mb = 1e-6
    return (
        f"temp {m.temp_size_in_bytes * mb:.1f} MB, args {m.argument_size_in_bytes * mb:.2f} MB, "
        f"out {m.output_size_in_bytes * mb:.2f} MB"
    )


def shooting_errors(model_fn, masses, accels, freqs, y0s, amps, st_ref):
    """|X_1| error against tight shooting started from each point's own y0."""

    def ref(m, a, f, y0):
        return shooting(model_fn(m), jaxseat.Harmonic(f, a), y0, st_ref, warmup_cycles=0)

    r = jax.jit(jax.vmap(ref))(masses, accels, freqs, y0s)
    a_ref = np.abs(np.asarray(r.coeffs[:, 0, 1]))
    ok = np.asarray(r.converged) & np.isfinite(amps)
    return np.abs(amps[ok] - a_ref[ok]) / a_ref[ok]


def scipy_rate(model_fn, mm, aa, ff, n_points, st):
    """Steady states/s of the scipy loop on a strided subset (benchmarks/foam_block_sweep.py)."""
    sys.path.insert(0, str(pathlib.Path(__file__).parent))
    from foam_block_sweep import NumpyFoamBlock, scipy_steady_state

    idx = np.linspace(0, mm.shape[0] - 1, n_points).astype(int)
    t0 = time.perf_counter()
    for i in idx:
        model = model_fn(mm[i])
        block = NumpyFoamBlock(model)
        y0 = np.zeros(int(model.initial_state(model.prepare()).shape[0]))
        scipy_steady_state(block, float(ff[i]), float(aa[i]), y0, st, False)
    return len(idx) / (time.perf_counter() - t0)


def foam_block(args):
    if args.quick:
        masses, levels, freqs = np.array([1.0, 2.5]), np.array([0.05, 0.2]), np.linspace(0.5, 8.0, 10)
    else:
        masses, levels, freqs = (
            np.linspace(1.0, 2.5, 10),
            np.linspace(0.01, 0.2, 10),
            np.linspace(0.5, 8.0, 100),
        )
    visco = args.viscoelastic

    def model_fn(m):
        return jaxseat.FoamBlock(m, 10.0, viscoelastic=visco)

    st = jaxseat.SteadyStateSettings(harmonics=3)
    hb = HarmonicBalance(harmonics=8, samples=64, floquet=args.floquet)
    mm, aa, ff = (jnp.asarray(x.ravel()) for x in np.meshgrid(masses, levels * G, freqs, indexing="ij"))
    ml, al = (jnp.asarray(x.ravel()) for x in np.meshgrid(masses, levels * G, indexing="ij"))
    fs = jnp.asarray(freqs)
    n = mm.shape[0]
    print(
        f"foam block ({'viscoelastic' if visco else 'elastic'}), {n} points, "
        f"HB H=8 N=64 floquet={args.floquet}"
    )

    def sh_point(m, a, f):
        return jaxseat.sweep(model_fn(m), a, f[None], st, "independent", solver=jaxseat.Shooting())

    def hb_grid(direction):
        def run(m, a):
            out = jaxseat.sweep_grid(jax.vmap(model_fn)(m), a, fs, st, direction, solver=hb)
            return jax.tree.map(lambda x: x.reshape((-1,) + x.shape[3:]), out)  # one row per point

        return run

    res = {}
    for name, fn, xs in (
        ("shooting independent", jax.jit(jax.vmap(sh_point)), (mm, aa, ff)),
        ("HB independent", hb_grid("independent"), (ml, al)),
        ("HB up sweeps", hb_grid("up"), (ml, al)),
    ):
        out, t, t_first = timed(fn, *xs)
        res[name] = (out, t)
        print(f"  {name}: {t:.2f} s = {n / t:.0f} steady states/s (first call incl. compile {t_first:.1f} s)")
        print(f"    {reasons(out)}")
    t_sh = res["shooting independent"][1]
    for name in ("HB independent", "HB up sweeps"):
        print(f"  ratio {name} / shooting throughput: {t_sh / res[name][1]:.1f}x")
    if args.scipy_points:
        rate = scipy_rate(model_fn, np.asarray(mm), np.asarray(aa), np.asarray(ff), args.scipy_points, st)
        print(f"  scipy loop: {rate:.2f} steady states/s on {args.scipy_points} points, EXTRAPOLATED")
        for name, (_, t) in res.items():
            print(f"  ratio {name} / scipy loop: {n / t / rate:.0f}x")
    idx = np.arange(0, n, max(1, n // args.ref_points))
    st_ref = jaxseat.SteadyStateSettings(harmonics=3, rtol=1e-12, atol=1e-14)
    for name, (out, _) in res.items():
        c = np.asarray(out.coeffs).reshape(n, 1, 4)
        y0 = np.asarray(out.y0).reshape(n, -1)
        amps = np.abs(c[:, 0, 1])
        sel = idx[np.isfinite(amps[idx]) & np.all(np.isfinite(y0[idx]), axis=1)]
        err = shooting_errors(model_fn, mm[sel], aa[sel], ff[sel], jnp.asarray(y0[sel]), amps[sel], st_ref)
        print(f"  |X_1| error vs tight shooting, {name}: {summary(err)}")
        if "HB" in name:
            d, ok = np.asarray(out.stats["period_defect"]).ravel(), np.asarray(out.converged).ravel()
            print(
                f"    period_defect on converged points: median {np.nanmedian(d[ok]):.1e}, "
                f"max {np.nanmax(d[ok]):.1e}"
            )
    if not args.quick and not args.no_memory:
        k = 10  # 10 models x 100 frequencies = 1000 points
        print(
            "  memory, 1000-point chunk: shooting "
            f"{memory(jax.vmap(sh_point), mm[:1000], aa[:1000], ff[:1000])}"
        )
        print(f"  memory, 1000-point chunk: HB independent {memory(hb_grid('independent'), ml[:k], al[:k])}")
        print(f"  memory, 1000-point chunk: HB up {memory(hb_grid('up'), ml[:k], al[:k])}")
    print(f"  peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


def seat(args):
    rep = jaxseat.seat_equilibrium(jaxseat.SeatOccupant())
    levels = jnp.asarray([0.02, 0.05, 0.1]) * G
    freqs = np.arange(2.0, 16.0 + 1e-9, 0.25)
    if args.seat_freqs:
        freqs = np.linspace(2.0, 16.0, args.seat_freqs)
    fs = jnp.asarray(freqs)
    st = jaxseat.SteadyStateSettings(harmonics=3)
    hb = HarmonicBalance(harmonics=8, samples=args.seat_samples, floquet=args.floquet)
    mdl = jaxseat.SeatOccupant(q_guess=rep.q)
    n = 3 * fs.shape[0]
    print(
        f"seat three-level up sweep, {n} points ({fs.shape[0]} frequencies 2-16 Hz per level); "
        f"HB H = 8, N = {args.seat_samples}, floquet = {args.floquet}"
    )
    out = {}
    models = jax.tree.map(lambda x: jnp.stack([x] * 3) if eqx.is_array(x) else x, mdl)

    def grid(a):  # the three levels as one independent grid (multi-pass, compacted)
        out = jaxseat.sweep_grid(models, a, fs, st, "independent", solver=hb)
        return jax.tree.map(lambda x: x[:, 0], out)

    for name, solver in (("HB", hb), ("HB independent", None), ("transient", jaxseat.Transient())):

        def fn(a, solver=solver):
            out = jaxseat.sweep(mdl, a, fs, st, "up", solver=solver)
            return jax.tree.map(lambda x: x[0], out)  # drop the direction axis

        o, t, t_first = timed(jax.jit(grid if solver is None else jax.vmap(fn)), levels)
        out[name] = (o, t)
        print(f"  {name}: {t:.1f} s = {n / t:.2f} steady states/s (first call {t_first:.1f} s)")
        print(f"    {reasons(o)}")
    (o_hb, t_hb), (o_tr, t_tr) = out["HB"], out["transient"]
    print(f"  ratio HB up / transient throughput: {t_tr / t_hb:.2f}x")
    print(f"  ratio HB independent / transient throughput: {t_tr / out['HB independent'][1]:.2f}x")
    a_hb, a_tr = np.abs(np.asarray(o_hb.coeffs[..., 1])), np.abs(np.asarray(o_tr.coeffs[..., 1]))
    scale = np.nanmax(a_tr, axis=1, keepdims=True)
    both = np.asarray(o_hb.converged) & np.asarray(o_tr.converged)
    dev = np.abs(a_hb - a_tr) / scale
    print(
        f"  HB vs transient |X_1| / each output's largest, both converged ({int(both.sum())}): "
        f"max {np.nanmax(dev[both]):.1e}"
    )
    d = np.asarray(o_hb.stats["period_defect"])[np.asarray(o_hb.converged)]
    print(f"  HB period_defect on converged points: median {np.nanmedian(d):.1e}, max {np.nanmax(d):.1e}")
    if args.seat_spots == 0:
        return
    # Spot check against shooting started from the HB orbit (stays on the HB branch). Secant
    # shooting may not converge where foam elements lift off; such spots are left out.
    spots = np.unique(np.linspace(0, fs.shape[0] - 1, args.seat_spots).astype(int))
    st_ref = jaxseat.SteadyStateSettings(harmonics=3, rtol=1e-10, atol=1e-12)

    def ref(a, f, y0):
        return shooting(mdl, jaxseat.Harmonic(f, a), y0, st_ref, warmup_cycles=0)

    lv = np.repeat(np.arange(3), spots.size)
    fi = np.tile(spots, 3)
    y0 = np.asarray(o_hb.y0)[lv, fi]
    good = np.all(np.isfinite(y0), axis=1)
    r = jax.jit(jax.vmap(ref))(levels[lv[good]], fs[fi[good]], jnp.asarray(y0[good]))
    a_ref = np.abs(np.asarray(r.coeffs[..., 1]))
    e = np.abs(a_hb[lv[good], fi[good]] - a_ref) / np.max(a_ref, axis=0, keepdims=True)
    ok = np.asarray(r.converged)
    print(
        f"  HB vs shooting |X_1| at {spots.size} spots x 3 levels ({int(ok.sum())}/{lv.size} spots with "
        f"a converged HB start and shooting), relative to each output's largest: "
        f"median {np.median(e[ok]):.1e}, max {np.max(e[ok]):.1e}"
    )
    for j in range(3):
        m = ok & (lv[good] == j)
        if m.any():
            print(f"    level {float(levels[j]) / G:g} g: max {np.max(e[m]):.1e} over {int(m.sum())} spots")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--viscoelastic", action="store_true")
    p.add_argument("--floquet", default="monodromy", choices=("monodromy", "hill", "none"))
    p.add_argument("--ref-points", type=int, default=40)
    p.add_argument("--scipy-points", type=int, default=20, help="scipy loop subset (0: skip)")
    p.add_argument("--seat", action="store_true", help="also the seat three-level sweep")
    p.add_argument("--seat-freqs", type=int, default=0, help="frequencies per level (0: the 57 of 2-16 Hz)")
    p.add_argument(
        "--seat-spots", type=int, default=57, help="spot checks per level (57: every frequency; 0: none)"
    )
    p.add_argument("--seat-samples", type=int, default=64, help="HB samples N for the seat (H = 8)")
    p.add_argument("--no-block", action="store_true")
    p.add_argument("--no-memory", action="store_true", help="skip the memory analysis (3 more compiles)")
    args = p.parse_args()
    if not args.no_block:
        foam_block(args)
    if args.seat:
        seat(args)


if __name__ == "__main__":
    main()
