"""Figures of the posture and occupant study (``experiments/paper/posture.py``).

Each figure reads the study's Dataset (dims variant, back_angle, lane; lane coordinates occupant,
pan_angle, back_support) and shows only the points whose equilibrium is converged, stable and
plausible (``status == 0``); flagged points leave gaps.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ..plots import pyplot, save_png

VARIANT_STYLE = {
    "none": dict(color="black", marker="o"),
    "head": dict(color="tab:blue", marker="s"),
    "back": dict(color="tab:red", marker="^"),
    "head+back": dict(color="tab:green", marker="D"),
}
OCCUPANT_COLORS = {
    "mannequin": "black",
    "female_5th": "tab:purple",
    "male_50th": "tab:orange",
    "male_95th": "tab:brown",
}


def _lane(ds: xr.Dataset, occupant="mannequin", support=1.0, pan=None) -> int:
    occ, sup, pa = ds["occupant"].values, ds["back_support"].values, ds["pan_angle"].values
    pan = pa[0] if pan is None else pan
    return int(np.flatnonzero((occ == occupant) & (sup == support) & (pa == pan))[0])


def _masked(d: xr.Dataset, var: str) -> np.ndarray:
    a = np.array(d[var].values, float)
    bad = d["status"].values != 0
    a[bad] = np.nan
    return a


def _modes(ds: xr.Dataset, path: Path) -> Path:
    plt = pyplot()
    variants = list(ds["variant"].values)
    fig, axes = plt.subplots(1, len(variants), figsize=(3.6 * len(variants), 3.8), sharey=True, squeeze=False)
    lane = _lane(ds)
    b = ds["back_angle"].values
    for ax, v in zip(axes[0], variants, strict=True):
        d = ds.sel(variant=v, lane=lane)
        bad = d["status"].values != 0
        for var, style, label in (
            ("natural_frequency", "-", "elastic foam"),
            ("natural_frequency_prony", ":", "instantaneous Prony modulus"),
        ):
            f = np.array(d[var].values, float)
            f[bad] = np.nan
            for k in range(f.shape[1]):
                if np.isfinite(f[:, k]).any():
                    ax.plot(
                        b,
                        f[:, k],
                        style,
                        marker=".",
                        color=f"C{k}",
                        label=f"mode {k + 1}, {label}" if v == variants[0] else None,
                    )
        ax.set_title(f"variant: {v}", fontsize=10)
        ax.set_xlabel("seat-back angle (deg)")
        ax.set_ylim(0, 16)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("natural frequency (Hz)")
    fig.legend(loc="lower center", ncol=4, fontsize=7, frameon=False)
    fig.suptitle(
        "Mannequin, 4° pan: natural frequencies against the seat-back angle (gaps: flagged points)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.16, 1, 0.95))
    return save_png(fig, path)


def _peaks(ds: xr.Dataset, path: Path) -> Path:
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    lane = _lane(ds)
    b = ds["back_angle"].values
    panels = (
        ("sth_peak_hz", "STH peak frequency (Hz)"),
        ("sth_peak", "STH peak value (1)"),
        ("hip_transmissibility_peak_hz", "H-point peak frequency (Hz)"),
        ("hip_transmissibility_peak", "H-point peak transmissibility (1)"),
    )
    for ax, (var, label) in zip(axes.flat, panels, strict=True):
        for v in ds["variant"].values:
            d = ds.sel(variant=v, lane=lane)
            ax.plot(b, _masked(d, var), label=str(v), **VARIANT_STYLE.get(str(v), {}))
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("seat-back angle (deg)")
    axes[0, 0].legend(fontsize=8, title="variant", title_fontsize=8)
    fig.suptitle(
        "Mannequin, 4° pan: vertical transmissibility peaks (linear response, 0.5–15 Hz); STH at the "
        "head's centre of mass with a head, the neck point without",
        fontsize=9,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return save_png(fig, path)


def _equilibrium(ds: xr.Dataset, path: Path) -> Path:
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
    b = ds["back_angle"].values
    d0 = ds.sel(variant=ds["variant"].values[0])
    for occ in dict.fromkeys(ds["occupant"].values):
        d = d0.sel(lane=_lane(ds, str(occ)))
        c = OCCUPANT_COLORS.get(str(occ), None)
        axes[0].plot(b, 1e3 * _masked(d, "hip_x"), marker="o", color=c, label=str(occ))
        axes[1].plot(b, 1e3 * _masked(d, "hip_z"), marker="o", color=c, label=str(occ))
        axes[2].plot(b, _masked(d, "strain_bottom_max"), marker="o", color=c, label=f"{occ}, bottom")
        axes[2].plot(b, _masked(d, "strain_back_max"), marker="x", ls="--", color=c, label=f"{occ}, back")
    for ax, label in zip(
        axes,
        ("H-point x (mm, seat frame)", "H-point z (mm, seat frame)", "largest foam strain (1)"),
        strict=True,
    ):
        ax.set_xlabel("seat-back angle (deg)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[2].legend(fontsize=6, ncol=2)
    fig.suptitle(
        f"Equilibrium by occupant, variant {d0['variant'].values}, 4° pan (gaps: flagged points)", fontsize=10
    )
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return save_png(fig, path)


def _curves(ds: xr.Dataset, path: Path) -> Path:
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
    lane = _lane(ds)
    b0 = ds["back_angle"].values[0]
    f = ds["freq_hz"].values
    for v in ds["variant"].values:
        d = ds.sel(variant=v, lane=lane, back_angle=b0)
        if int(d["status"]) != 0:
            continue
        for ax, curve in zip(axes, ds["curve"].values, strict=True):
            ax.plot(
                f, d["curves"].sel(curve=curve).values, color=VARIANT_STYLE[str(v)]["color"], label=str(v)
            )
    for ax, label in zip(
        axes,
        (
            "H-point vertical transmissibility (1)",
            "seat-to-head vertical transmissibility (1)",
            "apparent mass (kg)",
        ),
        strict=True,
    ):
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, title="variant", title_fontsize=8)
    fig.suptitle(f"Mannequin, 4° pan, {b0:g}° back: linear response to vertical base motion", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return save_png(fig, path)


def _lanes_panel(ds: xr.Dataset, path: Path) -> Path:
    """STH peak and first natural frequency for every lane at the first back angle, per variant."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.4))
    b0 = ds["back_angle"].values[0]
    labels = [
        f"{o}\npan {p:g}°" + (f"\nback ×{s:g}" if s != 1.0 else "")
        for o, p, s in zip(
            ds["occupant"].values, ds["pan_angle"].values, ds["back_support"].values, strict=True
        )
    ]
    x = np.arange(len(labels))
    for k, v in enumerate(ds["variant"].values):
        d = ds.sel(variant=v, back_angle=b0)
        off = (k - 1.5) * 0.12
        sty = VARIANT_STYLE.get(str(v), {})
        f1 = np.array(d["natural_frequency"].values[:, 0], float)
        f1[d["status"].values != 0] = np.nan
        axes[0].plot(x + off, f1, ls="none", label=str(v), **sty)
        axes[1].plot(x + off, _masked(d, "sth_peak"), ls="none", label=str(v), **sty)
    for ax, label in zip(axes, ("first natural frequency, elastic (Hz)", "STH peak value (1)"), strict=True):
        ax.set_xticks(x, labels, fontsize=7)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, title="variant", title_fontsize=8)
    fig.suptitle(
        f"Occupant size, pan angle and back support at {b0:g}° back (missing: flagged points)", fontsize=10
    )
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return save_png(fig, path)


def plot_posture_study(ds: xr.Dataset, outdir: str | Path) -> list[Path]:
    """Write the study's figures into ``outdir``: ``posture_modes.png`` (natural frequencies
    against the back angle per variant), ``posture_peaks.png`` (STH and H-point transmissibility
    peaks), ``posture_equilibrium.png`` (H-point and strains per occupant), ``posture_curves.png``
    (the mannequin's responses) and ``posture_lanes.png`` (occupants, pan angles, back support)."""
    outdir = Path(outdir)
    return [
        _modes(ds, outdir / "posture_modes.png"),
        _peaks(ds, outdir / "posture_peaks.png"),
        _equilibrium(ds, outdir / "posture_equilibrium.png"),
        _curves(ds, outdir / "posture_curves.png"),
        _lanes_panel(ds, outdir / "posture_lanes.png"),
    ]
