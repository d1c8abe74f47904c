"""Ride-comfort figures: weighting curves, an EM-class ride, SEAT against foam thickness, the seat
design's transmissibility before/after against the input PSD, and resonance against level."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ._common import pyplot, save_png


def plot_weightings(ds: xr.Dataset, path: str | Path) -> Path:
    """|W(f)| of every weighting in ``ds["magnitude"]`` (dims weighting × freq_hz), log-log."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.4))
    for w in ds["weighting"].values:
        ax.loglog(ds["freq_hz"], ds["magnitude"].sel(weighting=w), label=str(w))
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|W| (1)")
    ax.set_ylim(1e-3, 2.0)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(ncol=4, fontsize=8, loc="lower center")
    ax.set_title("ISO 2631-1 / ISO 8041-1 frequency weightings", fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)


def plot_ride_record(ds: xr.Dataset, path: str | Path) -> Path:
    """Floor and seat Wk-weighted accelerations (top) and their 1 s running r.m.s. (bottom) over
    ``time``; variables ``floor_w``, ``seat_w``, ``floor_running_rms``, ``seat_running_rms`` (m/s²)."""
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 5.6), sharex=True)
    t = ds["time"].values
    for name, lab, c in (("floor", "floor", "tab:gray"), ("seat", "seat (H-point)", "tab:red")):
        a1.plot(t, ds[f"{name}_w"], lw=0.6, color=c, label=lab)
        a2.plot(t, ds[f"{name}_running_rms"], lw=1.2, color=c, label=lab)
    a1.set_ylabel("Wk-weighted accel. (m/s²)")
    a2.set_ylabel("1 s running r.m.s. (m/s²)")
    a2.set_xlabel("time (s)")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8, loc="upper right")
    a1.set_title(ds.attrs.get("title", "seat ride"), fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)


def plot_seat_vs_thickness(ds: xr.Dataset, path: str | Path) -> Path:
    """SEAT against cushion foam thickness: ``SEAT_linear`` on the grid ``thickness_mm`` (line) and
    ``SEAT_time`` on ``thickness_time_mm`` (points, mean over seeds, error bars the seed range)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(ds["thickness_mm"], ds["SEAT_linear"], "-", color="black", label="spectral shortcut (linearized)")
    if "SEAT_time" in ds:
        st = ds["SEAT_time"]
        mean = st.mean("seed").values
        lo, hi = mean - st.min("seed").values, st.max("seed").values - mean
        ax.errorbar(
            ds["thickness_time_mm"], mean, yerr=[lo, hi], fmt="o", color="tab:red", capsize=3,
            label=f"nonlinear ride, {st.sizes['seed']} seeds",
        )  # fmt: skip
    ax.set_xlabel("seat-cushion foam thickness (mm)")
    ax.set_ylabel("SEAT, Wk r.m.s. (1)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(ds.attrs.get("title", "SEAT against foam thickness"), fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)


def plot_seat_design(ds: xr.Dataset, path: str | Path) -> Path:
    """Per ``input``: |T(f)| of the H-point before/after the design (left axis) and the floor PSD
    (right axis, (m/s²)²/Hz); variables ``transmissibility`` (dims input × design × freq_hz), ``psd``."""
    plt = pyplot()
    inputs = list(ds["input"].values)
    fig, axes = plt.subplots(1, len(inputs), figsize=(6.0 * len(inputs), 4.3), squeeze=False)
    for ax, name in zip(axes[0], inputs, strict=True):
        f = ds["freq_hz"].values
        for d, c in zip(ds["design"].values, ("tab:gray", "tab:red"), strict=False):
            label = f"{d}: SEAT {float(ds['SEAT_linear'].sel(input=name, design=d)):.3f}"
            ax.plot(f, ds["transmissibility"].sel(input=name, design=d), color=c, label=label)
        ax.set_xscale("log")
        ax.set_xlim(0.5, f.max())
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("|T| H-point / floor (1)")
        ax.grid(True, which="both", alpha=0.3)
        ax2 = ax.twinx()
        ax2.fill_between(
            f, 0.0, ds["psd"].sel(input=name).values, color="tab:blue", alpha=0.18, label="floor PSD"
        )
        ax2.set_ylabel("floor PSD ((m/s²)²/Hz)", color="tab:blue")
        ax2.set_ylim(bottom=0.0)
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=8, loc="upper left")
        ax.set_title(f"input {name}", fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)


def plot_resonance_vs_level(ds: xr.Dataset, path: str | Path) -> Path:
    """Resonance frequency of the apparent mass (``resonance_hz``, dims model × level) against the
    excitation level (``level`` in g), one line per model."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for m in ds["model"].values:
        r = ds["resonance_hz"].sel(model=m)
        ok = np.isfinite(r.values)
        ax.plot(ds["level"].values[ok], r.values[ok], "o-", label=str(m))
    ax.set_xscale("log")
    ax.set_xlabel("excitation level (g)")
    ax.set_ylabel("apparent-mass resonance (Hz)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("resonance of the apparent mass against excitation level", fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)


def plot_normalized_apparent_mass(panels, path: str | Path) -> Path:
    """One panel per (title, DataArray of the normalized apparent mass with dims accel_g × freq_hz,
    resonance DataArray over accel_g): a curve per level, its resonance marked."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(panels), figsize=(5.4 * len(panels), 4.0), squeeze=False)
    for ax, (title, nam, res) in zip(axes[0], panels, strict=True):
        for g in nam["accel_g"].values:
            line = ax.plot(nam["freq_hz"], nam.sel(accel_g=g), label=f"{g:g} g")[0]
            fr = float(res.sel(accel_g=g))
            if np.isfinite(fr):
                ax.axvline(fr, color=line.get_color(), lw=0.8, ls=":")
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("apparent mass / low-frequency value (1)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, title="peak base accel.", title_fontsize=8)
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)
