"""Figure of the seat-geometry calibration (experiment (b)): H-point FRF before and after.

Matplotlib is imported lazily (Agg backend) through ``jaxseat.plots._common.pyplot``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from ..plots import MM, pyplot, save_png

PANELS = (("hip_z", "(a) vertical ζ"), ("hip_x", "(b) fore-aft ξ"))
STYLE = {
    "before": dict(color="0.45", marker="o", label="default geometry"),
    "after": dict(color="tab:blue", marker="x", label="calibrated"),
}


def _harmonic1(ds: xr.Dataset, var: str, accel_g: float) -> tuple[np.ndarray, np.ndarray]:
    d = ds.isel(direction=0)
    if "accel_g" in d.dims:
        d = d.sel(accel_g=accel_g, method="nearest")
    a = d[var].sel(harmonic=1)
    return a["freq_hz"].values, a.values


def plot_calibration(
    path: str | Path,
    freqs_hz: Sequence[float],
    linear: Mapping[str, Mapping[str, np.ndarray]],
    nonlinear: Mapping[str, xr.Dataset | None] | None = None,
    targets: Sequence = (),
    accel_g: float = 0.02,
    title: str | None = None,
) -> Path:
    """hip_z and hip_x harmonic-1 amplitude (mm, log axis) against frequency (Hz).

    Args:
        path: PNG to write.
        freqs_hz: frequencies of the linear curves (Hz).
        linear: {"before"/"after": {"hip_z": m, "hip_x": m}}: closed-form linear FRF (dashed).
        nonlinear: {"before"/"after": frequency-response Dataset of ``jaxseat.run`` or None}:
            the nonlinear steady state at ``accel_g`` (markers, first sweep direction).
        targets: objects with ``output`` and ``freq_hz`` (the target peaks, red dotted lines).
        accel_g: the level (g) to select from the datasets and to print in the title.
        title: figure title.
    """
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    f = np.asarray(freqs_hz, dtype=float)
    tops = []
    for ax, (var, label) in zip(axes, PANELS, strict=True):
        for key, st in STYLE.items():
            if key in linear and linear[key] is not None:
                amp = np.asarray(linear[key][var]) * MM
                tops.append(np.nanmax(amp))
                ax.plot(f, amp, ls="--", lw=1.0, color=st["color"], label=f"{st['label']}, linear")
            ds = (nonlinear or {}).get(key)
            if ds is not None:
                fn, an = _harmonic1(ds, var, accel_g)
                tops.append(np.nanmax(an * MM))
                ax.plot(
                    fn,
                    an * MM,
                    ls="-",
                    lw=1.2,
                    marker=st["marker"],
                    ms=4,
                    color=st["color"],
                    label=f"{st['label']}, nonlinear {accel_g:g} g",
                )
        for i, t in enumerate(t for t in targets if t.output == var):
            ax.axvline(
                t.freq_hz,
                color="tab:red",
                ls=":",
                lw=1.2,
                label="paper's peaks (Fig. 10)" if i == 0 else None,
            )
            ax.text(
                t.freq_hz,
                1.0,
                f" {t.freq_hz:g}",
                color="tab:red",
                fontsize=8,
                transform=ax.get_xaxis_transform(),
                va="top",
            )
        ax.set_yscale("log")
        ax.set_xlabel("frequency (Hz)")
        ax.set_title(f"{label}: H-point relative displacement, harmonic 1", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    if tops:
        top = float(np.nanmax(tops))
        axes[0].set_ylim(top * 1e-3, top * 3)
    axes[0].set_ylabel("amplitude (mm)")
    axes[1].legend(fontsize=7, loc="lower right")
    fig.suptitle(
        title or f"Seat-geometry calibration: H-point response at {accel_g:g} g before and after",
        fontsize=11,
    )
    fig.tight_layout()
    return save_png(fig, path)


__all__ = ["plot_calibration"]
