"""Diagnostics figure of a frequency-response fit: data against the fitted (and initial) model,
the loss history, and the eigenvalues of the Fisher information."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._biodynamic_fit import plot_biodynamic_fit
from ._common import pyplot, save_png


def _conditions(data: dict) -> list[tuple]:
    keys = [k for k in ("accel_g", "mass", "direction") if k in data]
    rows = list(zip(*[data[k] for k in keys], strict=True))
    return keys, sorted(set(rows), key=str)


def plot_fit(result, path: str | Path) -> Path:
    """Write the diagnostics PNG of a ``FitResult``; returns the path."""
    if "quantity" in result.data:
        return plot_biodynamic_fit(result, path)
    plt = pyplot()
    data = result.data
    panels = sorted({(o, int(h)) for o, h in zip(data["output"], data["harmonic"], strict=True)})
    n = len(panels) + 2
    cols = 2 if n == 4 else min(n, 3)  # no row of empty axes
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.0 * cols, 3.8 * rows), squeeze=False)
    axes = axes.ravel()
    keys, conds = _conditions(data)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, (out, h) in zip(axes, panels, strict=False):
        for j, cond in enumerate(conds):
            sel = (data["output"] == out) & (data["harmonic"] == h)
            for k, v in zip(keys, cond, strict=True):
                sel &= data[k] == v
            if not sel.any():
                continue
            f = data["freq_hz"][sel]
            order = np.argsort(f)
            c = colors[j % len(colors)]
            label = ", ".join(
                f"{k}={v:g}" if not isinstance(v, str) else v for k, v in zip(keys, cond, strict=True)
            )
            ax.semilogy(f[order], data["amplitude"][sel][order], "o", ms=4, color=c, label=f"data {label}")
            ax.semilogy(f[order], result.fitted["amplitude"][sel][order], "-", color=c, label="fitted")
            ax.semilogy(
                f[order], result.initial["amplitude"][sel][order], ":", color=c, alpha=0.7, label="initial"
            )
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel(f"{out}, harmonic {h} amplitude")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    ax = axes[len(panels)]
    hist = result.optimum.history_starts
    for s in range(hist.shape[1]):
        ax.semilogy(
            hist[:, s], color="0.7" if s != int(np.argmin(result.optimum.loss_starts)) else "C3", lw=1
        )
    n_adam = result.optimum.iterations[0]
    if n_adam:
        ax.axvline(n_adam, color="k", ls="--", lw=0.8)
        ax.text(n_adam, ax.get_ylim()[1], " L-BFGS", va="top", fontsize=8)
    ax.set_xlabel("iteration (Adam, then L-BFGS)")
    ax.set_ylabel("loss  Σr²/N")
    ax.set_title("loss history (red: best start)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax = axes[len(panels) + 1]
    ev = np.maximum(result.optimum.eigenvalues, 1e-300)
    ax.bar(range(len(ev)), ev, color=["C3" if e < 1e-6 * ev.max() else "C0" for e in ev])
    ax.set_yscale("log")
    ax.set_xticks(range(len(ev)), [str(i + 1) for i in range(len(ev))])
    ax.set_xlim(-0.6, len(ev) - 0.4)
    ax.set_xlabel("eigenvalue, smallest first" if len(ev) > 1 else "eigenvalue (one parameter)")
    ax.set_ylabel("eigenvalue of diag(θ)JᵀJ diag(θ)")
    text = "\n".join(
        f"{k} = {v:.4g} ± {result.stderr[k]:.2g}" + ("" if result.identifiable[k] else " (not identified)")
        for k, v in result.params.items()
    )
    ax.set_title(text, fontsize=8)
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    return save_png(fig, path, dpi=110)


def plot_sdof_fit(datasets: dict, results: dict, targets: dict, path: str | Path) -> Path:
    """Experiment (a): the fitted foam-block FRFs (up solid, down dashed) per variant, with the
    paper's peak frequencies as vertical lines."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(datasets), figsize=(6.0 * len(datasets), 4.2), squeeze=False)
    for ax, (variant, ds) in zip(axes[0], datasets.items(), strict=True):
        a = ds["amplitude"].sel(harmonic=1)
        for j, g in enumerate(a["accel_g"].values):
            c = f"C{j}"
            for d, ls in (("up", "-"), ("down", "--")):
                x = a.sel(accel_g=g, direction=d)
                ax.semilogy(x["freq_hz"], x * 1e3, ls, color=c, lw=1.2, label=f"{g:g} g {d}")
        for g, f in targets.items():
            ax.axvline(f, color="k", lw=0.8, ls=":")
            ax.text(f, ax.get_ylim()[1], f" paper {g:g} g", rotation=90, va="top", fontsize=7)
        p = results[variant]["params"]
        title = ", ".join(f"{k.split('.')[-1]} = {v:.4g}" for k, v in p.items())
        ax.set_title(f"{variant}: {title}", fontsize=9)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("harmonic-1 amplitude (mm)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return save_png(fig, path, dpi=110)
