#!/usr/bin/env python
"""First results: the seat's 0.02 g up sweep (2–16 Hz, 57 points, the paper's Fig. 10 grid)
through ``jaxseat.run`` in a fresh process, compile included, by each method.

Each method runs in its own subprocess with its own empty compile cache (``--cache`` keeps the
CLI-style cache on, in a fresh directory per method, so a second run of the same method in
``--repeat`` shows the warm figure). Prints the wall time of each run and the ratio of the
transient method's first call to harmonic balance's. Run ``python benchmarks/first_call.py``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
import jax
jax.config.update("jax_enable_x64", True)
import jaxseat
if sys.argv[2] != "off":
    jaxseat.enable_compile_cache(sys.argv[2])
t1 = time.perf_counter()
ds = jaxseat.run({
    "model": "seat_occupant",
    "excitation": {"accel_g": 0.02},
    "sweep": {"freq_hz": {"start": 2.0, "stop": 16.0, "step": 0.25}, "direction": "up", "harmonics": 3,
              "method": sys.argv[1]},
}, progress=False)
amp = ds["hip_z"].sel(harmonic=1).values.ravel()
t2 = time.perf_counter()
print(json.dumps(dict(import_s=t1 - t0, run_s=t2 - t1, peak_hip_z_m=float(abs(amp).max()),
                      n=int(amp.size))))
"""


def run(method: str, cache: str) -> dict:
    t = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", CHILD, method, cache], capture_output=True, text=True, check=True
    )
    res = json.loads(out.stdout.strip().splitlines()[-1])
    res["process_s"] = time.perf_counter() - t
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--methods", default="harmonic_balance,transient")
    ap.add_argument("--cache", action="store_true", help="compile cache on (fresh directory per method)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per method (later ones warm with --cache)")
    args = ap.parse_args()
    first = {}
    for method in args.methods.split(","):
        cache = tempfile.mkdtemp(prefix="jaxseat-first-") if args.cache else "off"
        for i in range(args.repeat):
            r = run(method, cache)
            first.setdefault(method, r["process_s"])
            print(
                f"{method:<18} run {i + 1}: process {r['process_s']:6.1f} s "
                f"(jaxseat.run {r['run_s']:6.1f} s), "
                f"{r['n']} points, peak hip_z {r['peak_hip_z_m']:.6e} m",
                flush=True,
            )
    if {"harmonic_balance", "transient"} <= set(first):
        print(
            f"first call: transient / harmonic balance = {first['transient'] / first['harmonic_balance']:.2f}"
        )


if __name__ == "__main__":
    main()
