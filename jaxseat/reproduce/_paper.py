"""``jaxseat reproduce``: the seed paper's figures (foam block, seat, rides, the person on the
seat) and, with ``with_fits``, the identification experiments of ``experiments/paper``, with their
key numbers in ``summary.json``. With ``jobs > 1`` the independent parts run in spawned worker
processes that take over this process's JAX settings; each part computes what it computes alone,
so the numbers do not depend on ``jobs``."""

from __future__ import annotations

import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from ._common import rounded
from ._fits import reproduce_fits, thickness_ride_seat
from ._foam_block import reproduce_foam_block
from ._human_seat import reproduce_human_seat
from ._ride import reproduce_ride
from ._seat import add_spot_check, reproduce_seat, seat_figures, seat_spot_check

# JAX settings a worker process takes over from the parent (float64, the compilation cache).
_INHERITED = (
    "jax_enable_x64",
    "jax_compilation_cache_dir",
    "jax_persistent_cache_min_compile_time_secs",
)


def _jax_settings() -> dict:
    import jax

    return {k: jax.config.values[k] for k in _INHERITED if k in jax.config.values}


def _init_worker(settings: dict) -> None:
    import jax

    for k, v in settings.items():
        jax.config.update(k, v)


def _ride_time_points(with_fits: bool) -> dict:
    """The nonlinear rides of the ride figure: none, or with the fits at 30, 50 and 80 mm."""
    return {"time_points": (30, 50, 80), "time_seat": thickness_ride_seat} if with_fits else {}


def reproduce(outdir: Path, progress: bool = True, with_fits: bool = False, jobs: int = 1) -> dict:
    """Write Figs. 1, 6, 7, 8(a–c), 9(a–d), the seat's Figs. 10–12 (PNG + NetCDF + TOML) and the
    ride-comfort figures (``ride_*.png``) and the fitted person on the calibrated seat
    (``human_on_seat.*``) into ``outdir``; ``with_fits`` adds the identification
    experiments and the seat design under ``outdir/fits`` (and time-domain points to the ride
    figures). ``jobs``: worker processes (1: all in this process).

    Returns the key numbers (also written to ``outdir/summary.json``): compressions, natural
    frequencies, the Fig. 8/9 peaks and harmonic observations per foam mode, the seat's
    equilibrium, modes and Fig. 10–12 peaks (``"seat"``), the ride figures' numbers (``"ride"``),
    the convergence record of every sweep and the wall times (s).
    """
    if jobs < 1:
        raise ValueError(f"reproduce: jobs must be >= 1, got {jobs}")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    if jobs == 1:
        summary = reproduce_foam_block(outdir, progress)
        summary["seat"] = reproduce_seat(outdir, progress)
        q_seat = summary["seat"].get("equilibrium", {}).get("q")
        summary["ride"] = reproduce_ride(outdir, progress, q_seat, **_ride_time_points(with_fits))
        summary["human_on_seat"] = reproduce_human_seat(outdir, progress)
        if with_fits:  # identification experiments: outdir/fits/
            summary["fits"] = reproduce_fits(outdir / "fits", progress)
    else:
        summary = _reproduce_in_workers(outdir, progress, with_fits, jobs)
    summary["wall_time_s"] = rounded(time.perf_counter() - t_start)
    summary["jobs"] = jobs
    (outdir / "summary.json").write_text(json.dumps(summary, indent=1))
    if progress:
        print(f"[reproduce] done: {outdir}  ({summary['wall_time_s']:.1f} s, {jobs} processes)", flush=True)
    return summary


def _reproduce_in_workers(outdir: Path, progress: bool, with_fits: bool, jobs: int) -> dict:
    """``reproduce``'s parts in ``jobs`` spawned processes; the summary is the one-process one."""
    context = multiprocessing.get_context("spawn")  # a fork of a process that has run JAX can hang
    settings = _jax_settings()
    pool = ProcessPoolExecutor(jobs, mp_context=context, initializer=_init_worker, initargs=(settings,))
    try:
        seat = pool.submit(seat_figures, outdir, progress)
        foam = pool.submit(reproduce_foam_block, outdir, progress)
        spot = pool.submit(seat_spot_check, outdir)
        human = pool.submit(reproduce_human_seat, outdir, progress)
        fits = pool.submit(reproduce_fits, outdir / "fits", progress) if with_fits else None
        seat_summary, fr = seat.result()
        q_seat = seat_summary.get("equilibrium", {}).get("q")
        summary = foam.result()  # the ride's resonance figure reads the foam block's sweeps too
        ride = pool.submit(reproduce_ride, outdir, progress, q_seat, **_ride_time_points(with_fits))
        add_spot_check(seat_summary, fr, spot.result(), progress)
        summary["seat"] = seat_summary
        summary["ride"] = ride.result()
        summary["human_on_seat"] = human.result()
        if fits is not None:
            summary["fits"] = fits.result()
    except BaseException:  # a failed part: drop the parts not yet started, re-raise its error
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    return summary
