#!/usr/bin/env python
"""Scan the unpublished foam-block damper c against the paper's Fig. 8 peaks (2.5 kg).

The elastic + damper model (viscoelastic = false) is swept up and down at 0.01 g and 0.2 g on a
0.05 Hz grid for several c. The paper reports 3.5 Hz at 0.01 g and 2.8 Hz at 0.2 g.
Usage: python experiments/damping_scan_foam_block.py   (about 70 s on 2 CPU cores)
"""

from __future__ import annotations

import jax

jax.config.update("jax_enable_x64", True)  # before any JAX computation

import jaxseat  # noqa: E402

DAMPING = [2.5, 5.0, 7.5, 10.0, 11.0, 12.5, 13.5, 15.0, 16.5, 17.5, 20.0]  # N s/m
CONFIG = {
    "model": "foam_block",
    "foam_block": {"mass": 2.5, "damping": DAMPING, "viscoelastic": False},
    "excitation": {"accel_g": [0.01, 0.2]},
    "sweep": {"freq_hz": {"start": 1.0, "stop": 6.0, "step": 0.05}, "direction": "both", "harmonics": 3},
    "steady_state": {"transient_seconds": 10.0, "max_windows": 32, "rtol": 1e-6},
    "run": {"progress": False},
}


def main() -> int:
    ds = jaxseat.run(CONFIG)
    print(f"converged {float(ds['converged'].mean()):.4f}, failed {int((ds['status'] != 0).sum())}")
    a1 = ds["amplitude"].sel(harmonic=1)
    print(
        "c (N s/m) | 0.01 g peak up/down (Hz) | 0.2 g peak up/down (Hz) | 0.2 g peak amplitude up/down (mm)"
    )
    for c in DAMPING:
        cols = []
        for g in (0.01, 0.2):
            pk = [a1.sel(damping=c, accel_g=g, direction=d) for d in ("up", "down")]
            cols.append(" / ".join(f"{float(p.idxmax('freq_hz')):.2f}" for p in pk))
        amp = " / ".join(f"{float(p.max()) * 1e3:.1f}" for p in pk)
        print(f"{c:5.1f} | {cols[0]} | {cols[1]} | {amp}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
