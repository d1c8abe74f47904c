"""Backend of the foam-identification command,
``jaxseat fit-foam DATA.csv --out foam.toml [--plot P] [--joint] [--n-prony N] [--strain-max X]``.

Reads a cyclic compression record (``jaxseat.io._cyclic_data.read_cyclic_csv``), identifies
the foam law in two stages (``jaxseat.identification.two_stage_fit``), optionally refines all
parameters jointly (``jaxseat.identification.joint_refine``), and writes a ``[foam]`` TOML and a PNG.
Bad input raises ``jaxseat.io._cyclic_data.CyclicDataError`` (a ``ConfigError``), which the
CLI prints. Float64 is assumed (the CLI enables it).
"""

from __future__ import annotations

import math
import sys
import time as _time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..foam import DEFAULT_STRAIN_MAX, FoamParams
from ..identification import joint_refine, monotone_limit, two_stage_fit
from ..io import CyclicDataError, read_cyclic_csv, write_foam_toml


def _fmt(x) -> str:
    return "[" + ", ".join(f"{float(v):.4g}" for v in np.asarray(x).ravel()) + "]"


def run_fit_foam(
    data: str | Path,
    out: str | Path,
    plot: str | Path | None = None,
    joint: bool = False,
    n_prony: int = 2,
    strain_max: float = DEFAULT_STRAIN_MAX,
) -> dict[str, Any]:
    """Fit, write ``out`` (TOML) and the PNG, and return a summary dict (parameters, rms in Pa, paths).

    If the fitted polynomial stops rising before ``strain_max``, the written ``strain_max`` is
    lowered to 0.99 of that strain (rounded down to 0.001) and ``strain_max_lowered`` is set, so
    that the TOML passes the run-time monotonicity check.
    """
    if not 0 < strain_max < 1:
        raise CyclicDataError(f"--strain-max = {strain_max} must lie in (0, 1)")
    if n_prony < 1:
        raise CyclicDataError(f"--n-prony = {n_prony} must be >= 1")
    t0 = _time.perf_counter()
    t, e, s = read_cyclic_csv(data)
    fit = two_stage_fit(t, e, s, n_prony=n_prony, strain_max=strain_max)
    two_stage_rms = fit.rms
    if joint:
        fit = joint_refine(t, e, s, fit)
    lowered = None
    limit = monotone_limit(fit.foam)
    if limit is not None:
        lowered = math.floor(0.99 * limit * 1000) / 1000
        f = fit.foam
        fit = replace(fit, foam=FoamParams(f.k, f.a, f.alpha, lowered))
    seconds = _time.perf_counter() - t0
    foam = fit.foam
    out = Path(out)
    png = Path(plot) if plot else out.with_suffix(".png")
    how = "two-stage identification" + (" + joint refinement (diffrax, Adam + L-BFGS)" if joint else "")
    notes = []
    if lowered is not None:
        notes.append(
            f"strain_max lowered from {strain_max} to {lowered}: the polynomial stops rising at {limit:.4g}."
        )
    comment = "\n".join(
        [
            f"Foam law identified by jaxseat fit-foam from {Path(data).name} ({how}).",
            f"{t.size} samples, {fit.cycles_used} cycle(s) in stage 1, {n_prony} Prony term(s), "
            f"{foam.k.shape[0]} polynomial coefficients.",
            f"rms stress residual over the record: {fit.rms:.4g} Pa; stage-1 (loop width) residual "
            f"{fit.rms_stage1:.4g} Pa.",
        ]
        + notes
    )
    write_foam_toml(foam, out, comment)
    from ..plots import plot_foam_fit

    plot_foam_fit(t, e, s, fit, png, title=f"{Path(data).name}: {how}")
    return {
        "k": np.asarray(foam.k).tolist(),
        "a": np.asarray(foam.a).tolist(),
        "alpha": np.asarray(foam.alpha).tolist(),
        "strain_max": float(foam.strain_max),
        "strain_max_lowered": lowered,
        "rms_pa": fit.rms,
        "rms_stage1_pa": fit.rms_stage1,
        "rms_stage2_pa": fit.rms_stage2,
        "two_stage_rms_pa": two_stage_rms,
        "joint_rms_pa": fit.rms if joint else None,
        "joint_improved": (fit.rms < two_stage_rms) if joint else None,
        "joint_loss_rms_pa": (fit.joint_rms_before, fit.joint_rms_after) if joint else None,
        "iterations": fit.iterations,
        "samples": int(t.size),
        "cycles_used": fit.cycles_used,
        "seconds": seconds,
        "toml": str(out),
        "png": str(png),
        "fit": fit,
    }


def fit_foam_command(
    data: str,
    out: str,
    plot: str | None = None,
    joint: bool = False,
    n_prony: int = 2,
    strain_max: float = DEFAULT_STRAIN_MAX,
    quiet: bool = False,
) -> int:
    """``jaxseat fit-foam``: fit, write the TOML (``out``) and the PNG (``plot``, default ``out`` with
    ``.png``), print a short summary unless ``quiet``. Returns 0; raises ``CyclicDataError`` on bad input.
    """
    r = run_fit_foam(data, out, plot=plot, joint=joint, n_prony=n_prony, strain_max=strain_max)
    if not quiet:
        print(f"fit-foam: {r['samples']} samples, {r['cycles_used']} cycle(s), {r['seconds']:.1f} s")
        print(f"  a     = {_fmt(r['a'])} Pa")
        print(f"  alpha = {_fmt(r['alpha'])} 1/s")
        print(f"  k     = {_fmt(r['k'])} Pa")
        print(f"  strain_max = {r['strain_max']}")
        print(
            f"  rms residual: stage 1 (loop width) {r['rms_stage1_pa']:.4g} Pa, "
            f"record {r['two_stage_rms_pa']:.4g} Pa"
        )
        if joint:
            change = "improved" if r["joint_improved"] else "did not improve"
            print(
                f"  joint refinement {change} the record rms: "
                f"{r['two_stage_rms_pa']:.4g} -> {r['joint_rms_pa']:.4g} Pa"
            )
        if r["strain_max_lowered"] is not None:
            print(
                "warning: the fitted polynomial stops rising before the requested strain_max; wrote "
                f"strain_max = {r['strain_max']}",
                file=sys.stderr,
            )
        print(f"wrote {r['toml']} and {r['png']}")
    return 0
