"""GPU readiness check: foam-block throughput at 10^4 and 10^5 steady states (transient), 10^5
and 10^6 by harmonic balance, a seat grid (transient) and a 10^4-point seat grid by harmonic
balance, and float32 against float64. Writes a small JSON report. ``--smoke`` runs tiny sizes
(CPU CI check).

    python benchmarks/gpu_check.py --out results/gpu_check.json [--smoke]

Throughput is steady states per second after compile (the compile is timed separately). The
float32 comparison runs this script's foam-block grid again in a child process with x64 off and
reports the largest relative harmonic-1 amplitude error against float64.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np


def _grid(n_mass, n_level, n_freq):
    masses = np.linspace(1.0, 2.5, n_mass)
    levels = np.linspace(0.01, 0.2, n_level)
    freqs = np.linspace(1.0, 6.0, n_freq)
    return masses, levels, freqs


def foam_block_run(n_mass, n_level, n_freq, rtol, atol, method="transient"):
    import jax
    import jax.numpy as jnp

    import jaxseat
    from jaxseat.engine import SOLVERS
    from jaxseat.foam_block import build_foam_blocks

    masses, levels, freqs = _grid(n_mass, n_level, n_freq)
    mm, ll = (a.reshape(-1) for a in np.meshgrid(masses, levels, indexing="ij"))
    n = mm.size
    vals = {
        "mass": mm,
        "damping": np.full(n, 15.0),
        "viscoelastic": np.zeros(n),
        "area": np.full(n, 0.0762**2),
        "height": np.full(n, 0.0762),
    }
    models = build_foam_blocks(vals, jaxseat.table1())
    settings = jaxseat.SteadyStateSettings(harmonics=2, rtol=rtol, atol=atol, transient_cycles=10.0)
    args = (
        models,
        jnp.asarray(ll * 9.81),
        jnp.asarray(freqs),
        settings,
        "independent",
        None,
        SOLVERS[method](),
    )
    t0 = time.perf_counter()
    res = jaxseat.sweep_grid(*args)  # compile + first run
    jax.block_until_ready(res.coeffs)
    t_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = jaxseat.sweep_grid(*args)
    jax.block_until_ready(res.coeffs)
    t_run = time.perf_counter() - t0
    amp = np.abs(np.asarray(res.coeffs[..., 0, 1]))
    status = np.asarray(res.status)
    return {
        "steady_states": int(n * freqs.size),
        "first_call_s": t_first,
        "run_s": t_run,
        "steady_states_per_s": n * freqs.size / t_run,
        "failed": int((status != 0).sum()),
        "converged_fraction": float(np.mean(np.asarray(res.converged))),
    }, amp


def seat_run(n_freq, n_thick=2, method="transient"):
    import jaxseat

    cfg = {
        "model": "seat_occupant",
        "seat": {"foam_thickness": {"bottom": list(np.linspace(0.045, 0.05, n_thick))}},
        "excitation": {"accel_g": 0.02},
        "sweep": {
            "freq_hz": list(np.linspace(4.0, 10.0, n_freq)),
            "direction": "independent",
            "harmonics": 1,
            "method": method,
        },
        "run": {"progress": False},
    }
    t0 = time.perf_counter()
    ds = jaxseat.run(cfg)
    return {
        "steady_states": int(ds["status"].size),
        "wall_s": time.perf_counter() - t0,
        "failed": int((ds["status"] != 0).sum()),
        "peak_hip_z_mm": float(ds["hip_z"].sel(harmonic=1).max() * 1e3),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="results/gpu_check.json")
    ap.add_argument("--smoke", action="store_true", help="tiny sizes (a CPU smoke test)")
    ap.add_argument("--child-float32", help=argparse.SUPPRESS)
    args = ap.parse_args()
    import jax

    sizes = {"1e4": (25, 4, 100), "1e5": (250, 4, 100)}
    hb_sizes = {"1e5": (250, 4, 100), "1e6": (2500, 4, 100)}
    seat_hb = (100, 100)  # thicknesses x frequencies: 10^4 points
    if args.smoke:
        sizes = {"1e4": (2, 2, 4), "1e5": (4, 2, 4)}
        hb_sizes = {"1e5": (2, 2, 4)}
        seat_hb = None  # its compile alone takes about a minute on a CPU: full runs only
    if args.child_float32:  # float32 child: the 1e4 grid only, amplitudes to a file
        jax.config.update("jax_enable_x64", False)
        _, amp = foam_block_run(*sizes["1e4"], rtol=1e-5, atol=1e-8)
        np.save(args.child_float32, amp)
        return
    jax.config.update("jax_enable_x64", True)
    report = {
        "devices": [str(d) for d in jax.devices()],
        "backend": jax.default_backend(),
        "smoke": args.smoke,
    }
    for name, size in sizes.items():
        info, amp = foam_block_run(*size, rtol=1e-8, atol=1e-10)
        report[f"foam_block_{name}"] = info
        if name == "1e4":
            amp64 = amp
        print(name, info, flush=True)
    for name, size in hb_sizes.items():
        info, _ = foam_block_run(*size, rtol=1e-8, atol=1e-10, method="harmonic_balance")
        report[f"foam_block_hb_{name}"] = info
        print("harmonic balance", name, info, flush=True)
    report["seat_grid"] = seat_run(3 if args.smoke else 25)
    print("seat", report["seat_grid"], flush=True)
    if seat_hb:
        report["seat_grid_hb"] = seat_run(seat_hb[1], seat_hb[0], method="harmonic_balance")
        print("seat harmonic balance", report["seat_grid_hb"], flush=True)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    f32 = out.with_suffix(".f32.npy")
    subprocess.run(
        [sys.executable, __file__, "--child-float32", str(f32), *(["--smoke"] if args.smoke else [])],
        check=True,
        env=os.environ.copy(),
    )
    amp32 = np.load(f32)
    ok = np.isfinite(amp64) & np.isfinite(amp32) & (amp64 > 0)
    report["float32_vs_float64"] = {
        "max_rel_error_harmonic1": float(np.max(np.abs(amp32[ok] - amp64[ok]) / amp64[ok])),
        "points_compared": int(ok.sum()),
        "float32_tolerances": {"rtol": 1e-5, "atol": 1e-8},
    }
    f32.unlink()
    out.write_text(json.dumps(report, indent=1))
    print(json.dumps(report["float32_vs_float64"]))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
