"""Experiment (a): fit the foam block's damping (and foam terms) to the paper's reported peaks.

The paper reports, for the 2.5 kg block (Fig. 8), the frequency-response peak at 3.5 Hz for
0.01 g and at 2.8 Hz for 0.2 g, but not the damping c of those runs. Two variants are fitted by
the least-squares front end of the one optimizer driver (``jaxseat.identification.minimize``:
forward-mode Jacobians through the continuation sweeps, multi-start, L-BFGS):

- ``elastic``: the elastic polynomial plus a linear damper; only c is fitted.
- ``viscoelastic``: the full model with the Prony terms; c and a common scale on the Prony moduli
  a_i are fitted (the decay rates α_i are kept; two targets cannot pin more).

The residual of a level is log(f_peak / f_target), where f_peak is the peak of the harmonic-1
amplitude of an upward continuation sweep on a uniform grid, placed between grid points by a
parabola through the log amplitudes at the largest sample and its two neighbours (so it is a
smooth function of the parameters between grid-argmax changes).
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from jaxseat import table1
from jaxseat.analyses import peak_frequency
from jaxseat.identification import OptimizerSettings, build_problem, minimize
from jaxseat.setups import load_config

PAPER_PEAKS_HZ = {0.01: 3.5, 0.2: 2.8}  # Fig. 8(a), 8(c): 2.5 kg block
MASS = 2.5  # kg
# Hz: start, stop, step. The viscoelastic model's peaks span 3–6.5 Hz as the Prony scale moves,
# so its grid is wider and, to keep the creep-limited continuation sweeps affordable, coarser.
GRID = {"elastic": (2.0, 4.5, 0.05), "viscoelastic": (2.0, 7.0, 0.1)}
# Steady-state plan of the fits: the engine defaults, except a tighter convergence test.
STEADY = {"tol": 1e-6}
VARIANT_PARAMETERS = {
    "elastic": {"damping": {"init": 10.0, "lower": 0.5, "upper": 200.0}},
    "viscoelastic": {
        "damping": {"init": 10.0, "lower": 0.5, "upper": 200.0},
        "foam.a_scale": {"init": 0.5, "lower": 1e-3, "upper": 2.0},
    },
}


def variant_config(variant: str, damping: float = 10.0, a_scale: float = 1.0) -> dict:
    """Frequency-response config of one variant (up sweep on the variant's grid, both levels)."""
    start, stop, step = GRID[variant]
    cfg = {
        "model": "foam_block",
        "foam_block": {"mass": MASS, "damping": damping, "viscoelastic": variant == "viscoelastic"},
        "excitation": {"accel_g": sorted(PAPER_PEAKS_HZ)},
        "sweep": {"freq_hz": {"start": start, "stop": stop, "step": step}, "direction": "up", "harmonics": 1},
        "steady_state": dict(STEADY),
        "run": {"progress": False},
    }
    if a_scale != 1.0:
        cfg["foam"] = {"a": [float(a) * a_scale for a in np.asarray(table1().a)]}
    return cfg


def fit_variant(variant: str, starts: int = 3, lbfgs_steps: int = 10, progress=None) -> dict:
    """Fit one variant to the paper's two peaks; returns the fitted values and peaks (host)."""
    cfg = variant_config(variant)
    cfg["fit"] = {"parameters": VARIANT_PARAMETERS[variant]}
    spec = load_config(cfg)
    levels = sorted(PAPER_PEAKS_HZ)
    freqs = np.asarray(spec.freqs)
    table = {
        "freq_hz": np.tile(freqs, len(levels)),
        "accel_g": np.repeat(levels, len(freqs)),
        "harmonic": np.ones(len(freqs) * len(levels), int),
        "amplitude": np.ones(len(freqs) * len(levels)),  # unused: the residual is on the peaks
    }
    problem, params, addrs, *_ = build_problem(spec, table)
    targets = jnp.asarray([PAPER_PEAKS_HZ[g] for g in levels])
    fgrid = jnp.asarray(freqs)

    def peaks(theta):
        x, _ = problem.coefficients(theta)
        return peak_frequency(fgrid, jnp.abs(x).reshape(len(levels), len(freqs)))

    def residuals(theta):
        return jnp.log(peaks(theta) / targets)

    t0 = time.perf_counter()
    settings = OptimizerSettings(starts=starts, seed=1, adam_steps=0, lbfgs_steps=lbfgs_steps)
    opt = minimize(residuals, params, settings, progress)
    wall = time.perf_counter() - t0
    found = np.asarray(jax.jit(peaks)(jnp.asarray(opt.theta)))
    return {
        "variant": variant,
        "params": {a.name: float(v) for a, v in zip(addrs, opt.theta, strict=True)},
        "starts": {
            "theta": opt.theta_starts.tolist(),
            "loss": [float(x) for x in opt.loss_starts],
        },
        "peak_hz": {f"{g:g} g": float(f) for g, f in zip(levels, found, strict=True)},
        "target_hz": {f"{g:g} g": PAPER_PEAKS_HZ[g] for g in levels},
        "peak_error_hz": {
            f"{g:g} g": float(f - PAPER_PEAKS_HZ[g]) for g, f in zip(levels, found, strict=True)
        },
        "loss": opt.loss,
        "loss_history": [float(x) for x in opt.loss_history],
        "iterations": opt.iterations[1],
        "fisher_eigenvalues": opt.eigenvalues.tolist(),
        "grid_hz": list(GRID[variant]),
        "wall_time_s": wall,
    }


def verification_config(variant: str, params: dict) -> dict:
    """Config of the check run at the fitted values: up and down sweeps at 0.01, 0.1 and 0.2 g."""
    cfg = variant_config(variant, params["foam_block.damping"], params.get("foam.a_scale", 1.0))
    cfg["excitation"]["accel_g"] = [0.01, 0.1, 0.2]
    cfg["sweep"]["direction"] = "both"
    cfg["sweep"]["harmonics"] = 3
    return cfg


def sweep_peaks(ds) -> dict:
    """Harmonic-1 peak (grid argmax, Hz and mm) per level and direction of a verification run."""
    a = ds["amplitude"].sel(harmonic=1)
    out = {}
    for g in a["accel_g"].values:
        for d in a["direction"].values:
            x = a.sel(accel_g=g, direction=d)
            i = int(np.nanargmax(x.values))
            out[f"{g:g} g {d}"] = {"freq_hz": float(x["freq_hz"][i]), "amp_mm": float(x.values[i] * 1e3)}
    return out
