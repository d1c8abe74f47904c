"""The frequency response of any registered model: sweeps over a parameter grid, as a Dataset.

The setup builds the models of the model grid (the grid without the excitation level); each is
swept at every level in chunks (``jaxseat.analyses._chunks``). The Dataset's model-specific
variables come from the setup's hooks; the status, convergence and solver variables are shared.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from ..engine import (
    STEADY_STATE_STATUSES,
    G,
    SteadyStateSettings,
    SteadyStateSolver,
    direction_labels,
    flag_meanings,
    sweep_grid,
)
from ..io import RunSpec, coords_for, unflatten, variable
from ..setups import Setup, model_parameters, point_values
from ._chunks import run_chunks
from ._continuation import branches
from ._settings import steady_settings, steady_solver


def grid_models(setup: Setup, spec: RunSpec):
    """(grid, batched models, levels in m/s², model-grid models) of a run's full grid.

    The setup builds one model per point of the model grid (the grid without ``accel_g``, which
    is the last grid dimension); every level of a model point shares that model.
    """
    names = model_parameters(spec)
    grid, values = point_values(spec, (*names, "accel_g"))
    _, mvalues = point_values(spec, names)
    models_m = setup.build(spec, mvalues)
    n_levels = len(grid.get("accel_g", [0]))
    idx = np.arange(len(values["accel_g"])) // n_levels
    models = jax.tree.map(lambda x: x[idx], models_m)
    return grid, models, values["accel_g"] * G, models_m


HB_VARIABLES = {
    "hb_residual": ("1", "harmonic balance: relative residual of the balance at the solution"),
    "period_defect": ("1", "one period of time integration from the orbit: mismatch relative to its size"),
    "harmonics_used": ("1", "harmonics H of the state's Fourier series"),
}


def point_stats(solver: SteadyStateSolver) -> tuple[str, ...]:
    """The per-point numbers of ``solver``'s ``Solution.stats`` that a frequency response stores
    (``floquet_max`` and the harmonic-balance variables that it fills)."""
    return tuple(k for k in ("floquet_max", *HB_VARIABLES) if k in solver.stats)


@dataclass
class SweepKernel:
    """One chunk of frequency sweeps (``jaxseat.engine.sweep_grid``)."""

    spec: RunSpec
    settings: SteadyStateSettings
    solver: SteadyStateSolver
    desc: str = "frequency response"
    bucket: bool = True
    dims: dict = field(default_factory=dict)
    steps: int = 1
    unit: str = "chunk"

    def __post_init__(self):
        per_freq = self.spec.direction != "independent"  # continuation sweeps report each step
        self.steps = len(self.spec.freqs) if per_freq else 1
        self.unit = "freq step" if per_freq else "chunk"
        df = ("direction", "freq_hz")
        self.dims = {
            "coeffs_re": (*df, "output", "harmonic0"),
            "coeffs_im": (*df, "output", "harmonic0"),
            "diagnostics": (*df, "diagnostic"),
            **{k: df for k in ("converged", "status", "windows", "steps", *point_stats(self.solver))},
        }

    def solve(self, models, accels, progress) -> dict[str, np.ndarray]:
        spec = self.spec
        res = sweep_grid(
            models,
            accels,
            jnp.asarray(spec.freqs),
            self.settings,
            spec.direction,
            progress,
            self.solver,
        )
        c = np.asarray(res.coeffs)
        data = {
            "coeffs_re": c.real,
            "coeffs_im": c.imag,
            "converged": np.asarray(res.converged),
            "status": np.asarray(res.status).astype(np.int32),
            "diagnostics": np.asarray(res.diagnostics, dtype=float),
            "windows": np.asarray(res.iterations).astype(np.int32),
            "steps": np.asarray(res.steps).astype(np.int64),
        }
        if not data["diagnostics"].shape[-1]:  # a model without diagnostics (nothing to store)
            del data["diagnostics"]
        data |= {k: np.asarray(res.stats[k], dtype=float) for k in point_stats(self.solver)}
        return data


def status_variables(setup: Setup, spec: RunSpec, flat: dict, grid: dict, dims: tuple[str, ...]) -> dict:
    """The per-point status variables of a frequency response (shared by all models)."""
    out = {}
    if "floquet_max" in flat:  # shooting: stability of each orbit
        fm = unflatten(flat["floquet_max"], grid)
        out["floquet_max"] = variable(dims, fm, "1", "largest Floquet multiplier modulus of the orbit")
        out["stable"] = variable(dims, fm <= 1.0 + 1e-9, "1", "no Floquet multiplier outside the unit circle")
    for k, (unit, text) in HB_VARIABLES.items():
        if k in flat:
            out[k] = variable(dims, unflatten(flat[k], grid), unit, text)
    diag = unflatten(flat["diagnostics"], grid) if "diagnostics" in flat else np.zeros((0,))
    return out | {
        "converged": variable(dims, unflatten(flat["converged"], grid), "1", "two windows agreed within tol"),
        "status": variable(
            dims,
            unflatten(flat["status"], grid),
            "1",
            "solver status code",
            flag_meanings=flag_meanings(STEADY_STATE_STATUSES),
        ),
        **setup.diagnostic_variables(spec, dims, diag, "frequency_response"),
        "windows": variable(dims, unflatten(flat["windows"], grid), "1", "analysis windows integrated"),
        "solver_steps": variable(dims, unflatten(flat["steps"], grid), "1", "solver steps per steady state"),
    }


def frequency_response(setup: Setup, spec: RunSpec, out: Path | None, show: bool) -> xr.Dataset:
    """Sweeps of every grid point (or, with ``sweep.direction = "continuation"``, branches)."""
    t0 = time.perf_counter()
    grid, models, accels, models_m = grid_models(setup, spec)
    if spec.direction == "continuation":
        ds = branches(setup, spec, grid, models, accels, out, show)
        ds.attrs["wall_time_s"] = time.perf_counter() - t0
        return ds
    flat, _ = run_chunks(
        spec,
        models,
        accels,
        SweepKernel(spec, steady_settings(spec), steady_solver(spec)),
        out,
        show,
    )
    d3 = (*grid, "direction", "freq_hz")
    coeffs = unflatten(flat["coeffs_re"] + 1j * flat["coeffs_im"], grid)  # (..., dir, f, out, H+1)
    acc = unflatten(accels, grid)
    head, tail, extra_coords = setup.response_variables(spec, grid, coeffs, acc, models_m)
    base_amp = acc[..., None, None] / (2 * np.pi * np.asarray(spec.freqs)) ** 2
    base_amp = np.broadcast_to(base_amp, coeffs.shape[:-2])
    data = {
        **head,
        "base_amplitude": variable(d3, base_amp, "m", "base displacement amplitude accel/omega^2"),
        **status_variables(setup, spec, flat, grid, d3),
        **tail,
    }
    coords = {
        **coords_for(grid, spec.units),
        "direction": xr.Variable("direction", list(direction_labels(spec.direction))),
        "freq_hz": xr.Variable("freq_hz", np.asarray(spec.freqs), {"units": "Hz"}),
        "harmonic": xr.Variable("harmonic", np.arange(1, spec.harmonics + 1), {"units": "1"}),
        **extra_coords,
    }
    ds = xr.Dataset(data, coords=coords)
    ds.attrs["wall_time_s"] = time.perf_counter() - t0
    return ds
