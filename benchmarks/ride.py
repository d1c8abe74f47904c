#!/usr/bin/env python
"""Benchmark: ride analysis of the seat-occupant model (prints; not a timed test).

Workloads (default seat, ``analysis.kind = "ride"``, EM6 floor PSD, integrator rtol/atol from
``--rtol``/``--atol``):

1. one 60 s seat ride saved at 1 kHz (``--duration``, ``--fs``), lead-in ``--lead-in`` s: wall time of
   the first call (compile included) and of a second identical call (compiled);
2. 32 seeds in one vmapped call (``--seeds``) at the same record length: wall time, per seed;
3. the spectral shortcut's SEAT (``jaxseat.analyses.linear_seat_value``, 0.05-60 Hz in 0.05 Hz
   bins) once compiled, by a solve per frequency (the baseline) and by the modal form: best of
   ``--repeats`` calls, the compile time, the speed ratio and the SEATs' difference.

Usage: python benchmarks/ride.py [--duration 60] [--fs 1000] [--seeds 32] [--skip-rides]
"""

import jax

jax.config.update("jax_enable_x64", True)  # before any JAX computation

import argparse  # noqa: E402
import time  # noqa: E402

import equinox as eqx  # noqa: E402
import numpy as np  # noqa: E402

import jaxseat  # noqa: E402
from jaxseat.analyses import linear_seat_value  # noqa: E402
from jaxseat.comfort import input_spectrum  # noqa: E402
from jaxseat.seat import base_model_from_config, settle_equilibrium  # noqa: E402


def ride_cfg(args, seeds) -> dict:
    return {
        "model": "seat_occupant",
        "analysis": {"kind": "ride"},
        "steady_state": {"rtol": args.rtol, "atol": args.atol},
        "run": {"progress": False, "chunk_size": max(len(seeds), 1)},
        "excitation": {
            "kind": "spectrum",
            "spectrum": "EM6",
            "duration": args.duration,
            "sample_rate": args.fs,
            "seed": list(seeds),
            "lead_in": args.lead_in,
            "scale": args.scale,
        },
    }


def timed(fn, *a):
    t0 = time.perf_counter()
    out = fn(*a)
    return out, time.perf_counter() - t0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=60.0)
    p.add_argument("--fs", type=float, default=1000.0)
    p.add_argument("--lead-in", type=float, default=3.0)
    p.add_argument("--seeds", type=int, default=32)
    # at the full EM6 level the default seat's foam passes its valid strain range within seconds
    # (the ride stops there, flagged): half the level keeps most 60 s records in range
    p.add_argument("--scale", type=float, default=0.5)
    p.add_argument("--rtol", type=float, default=1e-6)
    p.add_argument("--atol", type=float, default=1e-8)
    p.add_argument("--repeats", type=int, default=20)
    p.add_argument("--skip-rides", action="store_true")
    args = p.parse_args()
    print(f"devices: {jax.devices()}", flush=True)

    base, _ = base_model_from_config()
    base = eqx.tree_at(lambda m: m.q_guess, base, jax.numpy.asarray(settle_equilibrium(base).q))
    f = np.arange(1, 1201) * 0.05
    psd = input_spectrum("EM6", f)
    seats = {}
    for method in ("solve", "modal"):  # the baseline first, in the same process
        fn = eqx.filter_jit(lambda m, ff, pp, meth=method: linear_seat_value(m, ff, pp, 1, method=meth))
        seat, t_c = timed(lambda fn=fn: float(fn(base, f, psd)))
        best = min(
            timed(lambda fn=fn: jax.block_until_ready(fn(base, f, psd)))[1] for _ in range(args.repeats)
        )
        seats[method] = (seat, best)
        print(
            f"spectral shortcut SEAT (EM6, {method}) {seat:.10f}: compile+first {t_c:.2f} s, "
            f"compiled {1e3 * best:.2f} ms",
            flush=True,
        )
    print(
        f"modal vs solve: {seats['solve'][1] / seats['modal'][1]:.1f}x faster, SEAT differs by "
        f"{abs(seats['modal'][0] - seats['solve'][0]) / seats['solve'][0]:.1e} (relative)",
        flush=True,
    )
    if args.skip_rides:
        return
    n = int(round(args.duration * args.fs))
    ds, t1 = timed(jaxseat.run, ride_cfg(args, [0]))
    _, t2 = timed(jaxseat.run, ride_cfg(args, [0]))
    print(
        f"one seat ride {args.duration:g} s at {args.fs:g} Hz ({n} samples): first call {t1:.1f} s, "
        f"compiled {t2:.1f} s; SEAT {float(ds.SEAT):.4f}, steps {int(ds.solver_steps)}, "
        f"status {int(ds.status)}",
        flush=True,
    )
    seeds = range(args.seeds)
    ds, t3 = timed(jaxseat.run, ride_cfg(args, seeds))
    print(
        f"{args.seeds} seeds in one vmapped call: {t3:.1f} s ({t3 / args.seeds:.2f} s per seed, compile "
        f"included); SEAT {float(ds.SEAT.mean()):.4f} +- {float(ds.SEAT.std()):.4f} over the "
        f"{int((ds.status == 0).sum())} rides in range (status 0)",
        flush=True,
    )


if __name__ == "__main__":
    main()
