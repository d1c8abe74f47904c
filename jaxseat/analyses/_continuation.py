"""``[sweep] direction = "continuation"``: traced branches of periodic orbits as a labeled Dataset.

Every grid point (model parameters × level) gets one branch from the first to the last sweep
frequency (``jaxseat.engine.continuation``), vmapped in chunks of ``run.chunk_size`` and
sharded like the sweeps (the same chunk loop, ``jaxseat.analyses._chunks``). Points along a
branch are not on a common frequency grid, so the layout is (grid..., ``point``) with ``freq_hz``
a variable; folds and period doublings (``fold`` and ``period_doubling`` dims, NaN-padded) and the
hysteresis range come per grid point, and the ``folds`` attribute lists them as JSON.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import equinox as eqx
import jax
import numpy as np
import xarray as xr

from ..engine import (
    Branch,
    ContinuationSettings,
    SteadyStateSettings,
    SteadyStateSolver,
    branch_events,
    flag_meanings,
)
from ..io import RunSpec, coords_for, unflatten, variable
from ..setups import Setup
from ._chunks import run_chunks
from ._settings import continuation_settings, steady_settings, steady_solver


@eqx.filter_jit
def continuation_grid(models, accels, f_start: float, f_end: float, settings, cont, solver) -> Branch:
    """``solver.branch`` (``Shooting`` or ``HarmonicBalance``) vmapped over a batch of models
    (leading axis) and levels (m/s²)."""
    return jax.vmap(lambda m, a: solver.branch(m, a, f_start, f_end, settings, cont))(models, accels)


_DIMS = {
    "freq_hz": (),
    "arclength": (),
    "coeffs_re": ("output", "harmonic0"),
    "coeffs_im": ("output", "harmonic0"),
    "dfds": (),
    "pd_sign": (),
    "floquet_max": (),
    "newton": (),
    "valid": (),
    "diagnostics": ("diagnostic",),
}


@dataclass
class BranchKernel:
    """One chunk of branches (``continuation_grid``); no reordering, one progress unit."""

    spec: RunSpec
    settings: SteadyStateSettings
    cont: ContinuationSettings
    solver: SteadyStateSolver
    desc: str = "continuation"
    unit: str = "chunk"
    steps: int = 1
    bucket: bool = False
    dims: dict = field(
        default_factory=lambda: (
            {k: ("point_on_branch", *v) for k, v in _DIMS.items()}
            | {"n_points": (), "status": (), "reached_end": ()}
        )
    )

    def solve(self, models, accels, progress) -> dict[str, np.ndarray]:
        f_start, f_end = float(self.spec.freqs[0]), float(self.spec.freqs[-1])
        br = continuation_grid(models, accels, f_start, f_end, self.settings, self.cont, self.solver)
        pts = br.points
        c = np.asarray(pts.coeffs)
        data = {
            "freq_hz": np.asarray(br.freq_hz),
            "arclength": np.asarray(br.arclength),
            "coeffs_re": c.real,
            "coeffs_im": c.imag,
            "dfds": np.asarray(br.dfds),
            "pd_sign": np.asarray(br.pd_sign),
            "floquet_max": np.asarray(pts.stats["floquet_max"]),
            "newton": np.asarray(pts.iterations).astype(np.int32),
            "valid": np.asarray(br.valid),
            "diagnostics": np.asarray(pts.diagnostics, dtype=float),
            "n_points": np.asarray(br.n_points).astype(np.int32),
            "status": np.asarray(br.status).astype(np.int32),
            "reached_end": np.asarray(br.reached_end),
        }
        if not data["diagnostics"].shape[-1]:  # a model without diagnostics (nothing to store)
            del data["diagnostics"]
        return data


def branches(
    setup: Setup, spec: RunSpec, grid: dict, models, accels, out: Path | None, show: bool
) -> xr.Dataset:
    """Trace one branch per grid point (chunked, resumable) and lay them out as a Dataset."""
    kernel = BranchKernel(spec, steady_settings(spec), continuation_settings(spec), steady_solver(spec))
    flat, _ = run_chunks(spec, models, accels, kernel, out, show)
    return branch_dataset(setup, spec, grid, flat)


def _pad(rows: list[list[float]]) -> np.ndarray:
    width = max([len(r) for r in rows] + [1])
    out = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        out[i, : len(r)] = r
    return out


def _events(flat: dict, amplitude_output: int) -> list[dict]:
    """Folds and period doublings of every branch (amplitude: harmonic 1 of one output)."""
    return [
        branch_events(
            flat["freq_hz"][b],
            flat["arclength"][b],
            flat["dfds"][b],
            flat["pd_sign"][b],
            np.abs(
                flat["coeffs_re"][b, :, amplitude_output, 1]
                + 1j * flat["coeffs_im"][b, :, amplitude_output, 1]
            ),
        )
        for b in range(len(flat["n_points"]))
    ]


def _point_variables(setup: Setup, spec: RunSpec, grid: dict, flat: dict) -> dict:
    """Per-point variables of the branches (dims: grid..., point)."""
    dp = (*grid, "point")
    units = ", ".join(setup.outputs_for(spec)[1])
    coeffs = unflatten(flat["coeffs_re"] + 1j * flat["coeffs_im"], grid)  # (..., P, out, H+1)
    fm = unflatten(flat["floquet_max"], grid)
    valid = unflatten(flat["valid"], grid).astype(bool)
    diag = unflatten(flat["diagnostics"], grid) if "diagnostics" in flat else np.zeros((0,))
    return {
        "freq_hz": variable(dp, unflatten(flat["freq_hz"], grid), "Hz", "excitation frequency of the point"),
        "arclength": variable(dp, unflatten(flat["arclength"], grid), "1", "scaled pseudo-arclength"),
        "amplitude": variable(
            (*dp, "output", "harmonic"),
            np.abs(coeffs[..., 1:]),
            units,
            "peak amplitude of harmonic h of each output (units per output: output_units)",
        ),
        "phase": variable(
            (*dp, "output", "harmonic"),
            np.angle(coeffs[..., 1:]),
            "rad",
            "phase of harmonic h, x ~ A cos(h w t + phase), t = 0 at an upward zero crossing of z''",
        ),
        "mean_offset": variable((*dp, "output"), coeffs[..., 0].real, units, "mean"),
        "floquet_max": variable(dp, fm, "1", "largest Floquet multiplier modulus of the orbit"),
        "stable": variable(
            dp, valid & (fm <= 1.0 + 1e-9), "1", "no Floquet multiplier outside the unit circle"
        ),
        "fold_test": variable(
            dp, unflatten(flat["dfds"], grid), "Hz", "df/ds: frequency part of the tangent"
        ),
        "period_doubling_test": variable(
            dp, unflatten(flat["pd_sign"], grid), "1", "sign det(M + I): flips when a multiplier crosses -1"
        ),
        "newton_iterations": variable(dp, unflatten(flat["newton"], grid), "1", "corrector iterations"),
        "valid": variable(dp, valid, "1", "the point exists (branches end at different lengths)"),
        **setup.diagnostic_variables(spec, dp, diag, "continuation"),
    }


def _branch_variables(grid: dict, flat: dict, events: list[dict], amp_name: str, amp_unit: str) -> dict:
    """Per-branch variables: status, end, folds, period doublings and the hysteresis range."""
    g = tuple(grid)
    fold_f = _pad([[e["freq_hz"] for e in ev["folds"]] for ev in events])
    fold_a = _pad([[e["amplitude"] for e in ev["folds"]] for ev in events])
    pd_f = _pad([[e["freq_hz"] for e in ev["period_doublings"]] for ev in events])
    hyst = np.array([ev["hysteresis_hz"] or (np.nan, np.nan) for ev in events], dtype=float)
    return {
        "n_points": variable(g, unflatten(flat["n_points"], grid), "1", "points on the branch"),
        "status": variable(
            g, unflatten(flat["status"], grid), "1", "branch status code", flag_meanings=flag_meanings()
        ),
        "reached_end": variable(
            g, unflatten(flat["reached_end"], grid), "1", "branch reached the last frequency"
        ),
        "fold_freq_hz": variable(
            (*g, "fold"),
            unflatten(fold_f, grid),
            "Hz",
            "saddle-node folds (Hermite-interpolated extremum of f(s))",
        ),
        "fold_amplitude": variable(
            (*g, "fold"),
            unflatten(fold_a, grid),
            amp_unit,
            f"harmonic-1 amplitude of {amp_name} at each fold",
        ),
        "period_doubling_freq_hz": variable(
            (*g, "period_doubling"), unflatten(pd_f, grid), "Hz", "period-doubling points"
        ),
        "hysteresis_low_hz": variable(
            g, unflatten(hyst[:, 0], grid), "Hz", "lowest fold: hysteresis range start"
        ),
        "hysteresis_high_hz": variable(
            g, unflatten(hyst[:, 1], grid), "Hz", "highest fold: hysteresis range end"
        ),
    }


def _summarize(grid: dict, flat: dict, events: list[dict]) -> str:
    """The ``folds`` attribute (JSON), warning about branches that stopped early."""
    names = list(grid)
    flat_coords = [dict(zip(names, vals, strict=True)) for vals in np.ndindex(*[len(grid[k]) for k in names])]
    summary = []
    for b, ev in enumerate(events):
        at = {k: grid[k][i] for k, i in flat_coords[b].items()} if names else {}
        summary.append(
            {
                **at,
                "folds_hz": [round(e["freq_hz"], 6) for e in ev["folds"]],
                "period_doublings_hz": [round(e["freq_hz"], 6) for e in ev["period_doublings"]],
                "hysteresis_hz": None
                if ev["hysteresis_hz"] is None
                else [round(x, 6) for x in ev["hysteresis_hz"]],
            }
        )
    n_branch = len(events)
    short = [b for b in range(n_branch) if not flat["reached_end"][b]]
    if short:
        b = short[0]
        at = ", ".join(f"{k}={grid[k][i]}" for k, i in flat_coords[b].items()) or "the branch"
        last = np.nanmax(flat["freq_hz"][b]) if np.isfinite(flat["freq_hz"][b]).any() else float("nan")
        warnings.warn(
            f"{len(short)} of {n_branch} branch(es) stopped before sweep.freq_hz's last value ({at}: "
            f"status {int(flat['status'][b])}, {int(flat['n_points'][b])} points, up to {last:.4g} Hz). "
            "Raise continuation.max_points or continuation.ds_max (buffers full), or lower "
            "continuation.ds_min / loosen steady_state tolerances (status 4: step collapse).",
            stacklevel=4,
        )
    return json.dumps(summary)


def branch_dataset(setup: Setup, spec: RunSpec, grid: dict, flat: dict) -> xr.Dataset:
    """The Dataset of traced branches; folds are reported at the harmonic-1 amplitude of the
    setup's ``fold_output`` (default its first output)."""
    names, units = setup.outputs_for(spec)
    amp_out = names.index(setup.fold_output) if setup.fold_output else 0
    events = _events(flat, amp_out)
    data = {
        **_point_variables(setup, spec, grid, flat),
        **_branch_variables(grid, flat, events, names[amp_out], units[amp_out]),
    }
    coords = {
        **coords_for(grid, spec.units),
        "point": xr.Variable("point", np.arange(flat["freq_hz"].shape[1])),
        "output": xr.Variable("output", list(names)),
        "output_units": xr.Variable("output", list(units)),
        "harmonic": xr.Variable("harmonic", np.arange(1, spec.harmonics + 1), {"units": "1"}),
    }
    ds = xr.Dataset(data, coords=coords)
    ds.attrs["folds"] = _summarize(grid, flat, events)
    return ds
