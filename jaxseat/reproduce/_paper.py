"""``jaxseat reproduce``: every figure of the seed paper, and the identification experiments.

:func:`reproduce` writes the foam-law and foam-block figures (:mod:`._foam_block`), the seat
figures (:mod:`._seat`) and, with ``with_fits``, the identification experiments (:mod:`._fits`)
into one directory, with the key numbers of all of them in ``summary.json``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from ._common import rounded
from ._fits import reproduce_fits
from ._foam_block import reproduce_foam_block
from ._ride import reproduce_ride
from ._seat import reproduce_seat


def reproduce(outdir: Path, progress: bool = True, with_fits: bool = False) -> dict:
    """Write Figs. 1, 6, 7, 8(a–c), 9(a–d), the seat's Figs. 10–12 (PNG + NetCDF + TOML) and the
    ride-comfort figures (``ride_*.png``) into ``outdir``; ``with_fits`` adds the identification
    experiments and the seat design under ``outdir/fits`` (and time-domain points to the ride figures).

    Returns the key numbers (also written to ``outdir/summary.json``): compressions, natural
    frequencies, the Fig. 8/9 peaks and harmonic observations per foam mode, the seat's
    equilibrium, modes and Fig. 10–12 peaks (``"seat"``), the ride figures' numbers (``"ride"``),
    the convergence record of every sweep and the wall times (s).
    """
    outdir = Path(outdir)
    t_start = time.perf_counter()
    summary = reproduce_foam_block(outdir, progress)
    summary["seat"] = reproduce_seat(outdir, progress)
    q_seat = summary["seat"].get("equilibrium", {}).get("q")
    summary["ride"] = reproduce_ride(outdir, progress, q_seat, time_points=(30, 50, 80) if with_fits else ())
    if with_fits:  # identification experiments: outdir/fits/
        summary["fits"] = reproduce_fits(outdir / "fits", progress)
    summary["wall_time_s"] = rounded(time.perf_counter() - t_start)
    (outdir / "summary.json").write_text(json.dumps(summary, indent=1))
    if progress:
        print(f"[reproduce] done: {outdir}  ({summary['wall_time_s']:.1f} s)", flush=True)
    return summary
