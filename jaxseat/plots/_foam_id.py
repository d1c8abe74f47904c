"""Figure of a foam identification: the record against the fitted law, and the stage-1 fit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from jaxtyping import ArrayLike, Float

from ..identification import FoamFit, stress_prediction
from ._common import pyplot, save_png


def plot_foam_fit(
    time: Float[ArrayLike, " T"],
    strain: Float[ArrayLike, " T"],
    stress: Float[ArrayLike, " T"],
    fit: FoamFit,
    path: str | Path,
    title: str | None = None,
) -> Path:
    """Write a PNG: (left) recorded stress–strain loop vs the fitted model along the same strain
    history, (right) the loop width Δσ = σ_load − σ_unload vs its stage-1 (Prony) fit. Returns path.
    """
    plt = pyplot()
    e = np.asarray(strain, float)
    s = np.asarray(stress, float)
    model = np.asarray(stress_prediction(fit.foam, time, e))
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4.3), gridspec_kw={"width_ratios": [3, 2]})
    ax.plot(e * 100, s / 1e3, ".", color="0.6", ms=2.5, label="record")
    ax.plot(e * 100, model / 1e3, "-", color="black", lw=1.3, label=f"model ({fit.method.replace('_', '-')})")
    ax.set_xlabel("compressive strain ε (%)")
    ax.set_ylabel("stress σ (kPa)")
    ax.set_title(f"stress–strain: rms residual {fit.rms:.3g} Pa", fontsize=10)
    ax.legend(loc="upper left", fontsize=9)
    ax.grid(alpha=0.3)
    order = np.argsort(fit.delta_strain, kind="stable")
    ax2.plot(fit.delta_strain * 100, fit.delta_data / 1e3, ".", color="0.6", ms=2.5, label="record")
    ax2.plot(
        fit.delta_strain[order] * 100,
        fit.delta_model[order] / 1e3,
        "-",
        color="tab:red",
        lw=1.3,
        label="Prony fit",
    )
    ax2.set_xlabel("compressive strain ε (%)")
    ax2.set_ylabel("Δσ = σ_load − σ_unload (kPa)")
    ax2.set_title(f"stage 1: rms residual {fit.rms_stage1:.3g} Pa", fontsize=10)
    ax2.legend(loc="lower center", fontsize=9)
    ax2.grid(alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return save_png(fig, path)
