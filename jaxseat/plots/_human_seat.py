"""The figure of a person on a seat beside the seat's calibration occupant: H-point and floor-to-head
transmissibility, normalized apparent mass (with a rigid-seat reference), SEAT per input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ..io import read_biodynamic_data
from ._common import pyplot, save_png

_STYLE = {"mannequin": ("C1", "--"), "person": ("C0", "-")}


def plot_human_on_seat(ds: xr.Dataset, path: str | Path, reference: str | Path | None = None) -> Path:
    """Write the PNG of a ``seated_person`` result (``reference``: a
    biodynamic data file of a normalized apparent mass drawn for comparison); returns the path."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11.0, 8.0))
    f = ds["freq_hz"].values
    show = (f >= 0.5) & (f <= 20.0)
    panels = (
        ("hpoint_transmissibility", "floor to H-point transmissibility (1)"),
        ("head_transmissibility", "floor to head transmissibility (1)\n(mannequin: neck point)"),
        ("normalized_apparent_mass", "normalized apparent mass (1)"),
    )
    for ax, (name, label) in zip(axes.flat, panels, strict=False):
        for occ in ds["occupant"].values:
            color, ls = _STYLE.get(str(occ), ("k", "-"))
            ax.plot(f[show], ds[name].sel(occupant=occ).values[show], color=color, ls=ls, label=str(occ))
        ax.set_ylabel(label)
        ax.set_xlabel("frequency (Hz)")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    if reference is not None:
        ref = read_biodynamic_data(reference, "normalized_apparent_mass")
        axes[1, 0].plot(
            ref["freq_hz"], ref["modulus"], "k:", lw=2.0, label="people, rigid seat (Fairley & Griffin 1989)"
        )
    for ax in axes.flat[:3]:
        ax.legend(fontsize=8)
    ax = axes[1, 1]
    inputs = [str(i) for i in ds["input"].values]
    x = np.arange(len(inputs))
    for k, occ in enumerate(ds["occupant"].values):
        color, _ = _STYLE.get(str(occ), ("k", "-"))
        ax.bar(x + (k - 0.5) * 0.4, ds["SEAT"].sel(occupant=occ).values, 0.4, color=color, label=str(occ))
    ax.axhline(1.0, color="0.4", lw=0.8)
    ax.set_xticks(x, [i.replace("ISO 8608 ", "road ") for i in inputs], rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("SEAT, Wk (1)")
    ax.legend(fontsize=8)
    fig.suptitle(ds.attrs.get("title", ""), fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)
