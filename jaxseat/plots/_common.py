"""Shared style and helpers of every jaxseat figure.

Conventions (as in the seed paper): harmonic 1, 2, 3 are drawn with the markers x, + and o.
Continuation sweeps are drawn solid (frequency increasing) and dashed with lighter markers
(frequency decreasing), so jumps and hysteresis show as the two curves parting. Points whose
steady state failed (``status != 0``) or did not converge are circled in red. Matplotlib runs on
the non-interactive Agg backend, imported only when a figure is drawn.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

HARMONIC_MARKERS = {1: "x", 2: "+", 3: "o"}
HARMONIC_COLORS = {1: "black", 2: "tab:blue", 3: "tab:orange"}
DIRECTION_STYLE = {
    "up": dict(linestyle="-", alpha=1.0, fill=True),
    "down": dict(linestyle="--", alpha=0.65, fill=False),
    "independent": dict(linestyle="-", alpha=1.0, fill=True),
}
MM = 1e3  # m -> mm
STICK_NAMES = {"A": "neck", "B": "hip", "C": "knee", "D": "foot"}  # the seat's stick figure


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_png(fig, path: str | Path, dpi: int = 130) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    pyplot().close(fig)
    return path


def bad_points(ds: xr.Dataset) -> xr.DataArray:
    """True where a steady state failed (status != 0) or did not converge."""
    return (ds["status"] != 0) | ~ds["converged"].astype(bool)


def points_by_letter(da: xr.DataArray, dim: str = "point") -> dict[str, np.ndarray]:
    """{letter of the paper's figures: values} along ``dim`` of a seat result. Results name their
    points (neck, hip, …) and keep the letters in a ``<dim>_label`` coordinate; older results
    used the letters as the coordinate itself."""
    lab = f"{dim}_label"
    letters = da[lab].values if lab in da.coords else da[dim].values
    return {str(p): da.isel({dim: i}).values for i, p in enumerate(letters)}
