"""The seat-occupant figures (Figs. 10–12), its equilibrium, modes and a transient spot check of
the harmonic-balance sweep, from the shipped configs, with their key numbers (``"seat"`` in
``summary.json``). Fig. 11 shows this model's own peaks: the paper's seat geometry is unpublished
(see the docs: model/seat)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import xarray as xr

from .. import seat
from ..analyses import find_peaks, run
from ._common import config, config_path, logger, rounded, write_dataset

SEAT_LEVELS = tuple(config("seat_frf")["excitation"]["accel_g"])  # g, Fig. 12 (Figs. 10, 11 at the first)
# the transient spot check (configs/seat_spot_check.toml): the 0.02 g peaks and two flanks
SPOT_FREQ_HZ = tuple(config("seat_spot_check")["sweep"]["freq_hz"])

SPOT_OUTPUTS = ("hip_z", "hip_x", "sth_vertical", "sth_fore_aft")


def measure_spot_check(fr: xr.Dataset, spot: xr.Dataset) -> dict:
    """Harmonic-1 (STH: ratio) differences of the transient spot points from the sweep, relative
    to the largest value of the same level's sweep, at the points where both are trusted."""
    sweep = fr.isel(direction=0)
    a = sweep.sel(freq_hz=list(SPOT_FREQ_HZ), method="nearest", tolerance=1e-9)  # on the sweep's grid
    b = spot.isel(direction=0)

    def trusted(d):
        return (d["status"].values == 0) & d["converged"].values.astype(bool)

    def first(x):  # harmonic 1 where there are harmonics, as (level, frequency)
        return (x.sel(harmonic=1) if "harmonic" in x.dims else x).transpose("accel_g", "freq_hz")

    both = trusted(a) & trusted(b)
    out: dict = {
        "points": int(both.size),
        "compared": int(both.sum()),
        "transient_converged": int(trusted(b).sum()),
    }
    for var in SPOT_OUTPUTS:
        scale = first(sweep[var]).max("freq_hz").values[:, None]
        rel = np.abs(first(a[var]).values - first(b[var]).values) / scale
        out[f"{var}_max_rel_diff"] = rounded(np.nanmax(np.where(both, rel, np.nan))) if both.any() else None
    return out


# --- measurements ------------------------------------------------------------------------------
def _peaks(a: xr.DataArray, scale: float = 1e3, key: str = "amp_mm", n: int = 2) -> list[dict]:
    peaks = find_peaks(a["freq_hz"].values, a.values, n)
    return [{"freq_hz": rounded(p["freq_hz"]), key: rounded(p["value"] * scale)} for p in peaks]


def _nearest_mode(f: float, modes_hz) -> dict:
    m = np.asarray(modes_hz, float)
    i = int(np.argmin(np.abs(m - f)))
    return {"mode": i + 1, "mode_hz": rounded(m[i]), "offset_hz": rounded(f - m[i])}


def measure_equilibrium(eq: xr.Dataset) -> dict:
    q = eq["q"].values
    sb, sk = eq["strain_bottom"].values, eq["strain_back"].values
    return {
        "q": {
            "xi_m": rounded(q[0]),
            "zeta_m": rounded(q[1]),
            "theta1_deg": rounded(np.rad2deg(q[2])),
            "theta2_deg": rounded(np.rad2deg(q[3])),
            "theta3_deg": rounded(np.rad2deg(q[4])),
        },
        "floor_force_N": rounded(eq["floor_force"]),
        "constraint_multiplier_N": rounded(eq["constraint_multiplier"]),
        "hip_above_pan_m": rounded(eq["hip_distance_to_pan"]),
        "hip_in_front_of_back_m": rounded(eq["hip_distance_to_back"]),
        "foot_height_m": rounded(eq["foot_above_floor"]),
        "strain_bottom_range": [rounded(sb.min()), rounded(sb.max())],
        "strain_back_range": [rounded(sk.min()), rounded(sk.max())],
        "elements_in_contact": {"bottom": int((sb > 0).sum()), "back": int((sk > 0).sum())},
        "force_bottom_sum_N": rounded(eq["force_bottom"].sum()),
        "force_back_sum_N": rounded(eq["force_back"].sum()),
        "residual_N": float(eq["residual"]),
        "stable": bool(eq["stable"]),
        "plausible": bool(eq["plausible"]),
        "converged": bool(eq["converged"]),
    }


def measure_modes(md: xr.Dataset) -> dict:
    fn, fi = md["natural_frequency"], md["impulse_frequency"]
    return {
        str(v): {
            "linearized_hz": [rounded(x) for x in fn.sel(variant=v).values],
            "impulse_fft_hz": [rounded(x) for x in fi.sel(variant=v).values],
        }
        for v in fn["variant"].values
    }


def measure_seat_response(fr: xr.Dataset, modes_hz) -> dict:
    """Key numbers of Figs. 10–12 from the seat frequency-response dataset (upward sweep)."""
    ds = fr.isel(direction=0)
    d0 = ds.sel(accel_g=SEAT_LEVELS[0])
    out: dict = {"direction": str(fr["direction"].values[0])}
    fig10 = {}
    for var in ("hip_z", "hip_x"):
        a = d0[var]
        pk = _peaks(a.sel(harmonic=1))
        for p in pk:
            p.update(nearest_linear_mode=_nearest_mode(p["freq_hz"], modes_hz))
        h1max = float(a.sel(harmonic=1).max())
        fig10[var] = {
            "peaks_h1": pk,
            "max_h1_mm": rounded(h1max * 1e3),
            "max_h2_over_max_h1": rounded(a.sel(harmonic=2).max() / h1max),
            "max_h3_over_max_h1": rounded(a.sel(harmonic=3).max() / h1max),
        }
    fig10["vertical_over_fore_aft_peak_ratio"] = rounded(
        d0["hip_z"].sel(harmonic=1).max() / d0["hip_x"].sel(harmonic=1).max()
    )
    out[f"fig10_{SEAT_LEVELS[0]:g}g"] = fig10
    fig12 = {}
    for g in SEAT_LEVELS:
        d = ds.sel(accel_g=g)
        sth = d["sth_vertical"]
        i = int(np.nanargmax(sth.values))
        fig12[f"{g:g}g"] = {
            "sth_vertical_peaks": _peaks(sth, scale=1.0, key="sth"),
            "sth_vertical_max": {"freq_hz": rounded(sth["freq_hz"][i]), "sth": rounded(sth.values[i])},
            "sth_fore_aft_peaks": _peaks(d["sth_fore_aft"], scale=1.0, key="ratio"),
            "hip_z_peaks_h1": _peaks(d["hip_z"].sel(harmonic=1)),
            "hip_x_peaks_h1": _peaks(d["hip_x"].sel(harmonic=1)),
        }
    out["fig12"] = fig12
    q = {
        "points": int(ds["converged"].size),
        "converged_fraction": rounded(ds["converged"].astype(bool).mean()),
        "failed": int((ds["status"] != 0).sum()),
        "not_converged": int((~ds["converged"].astype(bool)).sum()),
    }
    for name in ("max_strain", "liftoff_fraction"):
        if name in ds:
            q[f"max_{name}" if not name.startswith("max") else name] = rounded(ds[name].max())
    if "strain_out_of_range" in ds:
        q["strain_out_of_range_points"] = int(ds["strain_out_of_range"].astype(bool).sum())
    if "liftoff_fraction" in ds:
        q["points_with_liftoff"] = int((ds["liftoff_fraction"] > 0).sum())
    q["wall_time_s"] = rounded(fr.attrs.get("wall_time_s", np.nan))
    out["quality"] = q
    return out


# --- driver ------------------------------------------------------------------------------------
def reproduce_seat(outdir: Path, progress: bool = True) -> dict:
    """Write Figs. 10–12, the equilibrium posture, the modes table and the transient spot check
    (PNG/MD + NetCDF + TOML) into ``outdir``; return the measured numbers (see the module
    docstring)."""
    summary, fr = seat_figures(outdir, progress)
    add_spot_check(summary, fr, seat_spot_check(outdir), progress)
    return summary


def seat_spot_check(outdir: Path) -> xr.Dataset:
    """Run the transient spot check (``configs/seat_spot_check.toml``) and write it to
    ``outdir/seat_spot_check.nc``; it needs nothing of the sweep, so it may run beside it."""
    spot = run(config_path("seat_spot_check"), progress=False)
    note = "transient spot check of the harmonic-balance sweep"
    write_dataset(spot, Path(outdir) / "seat_spot_check", note)
    return spot


def add_spot_check(summary: dict, fr: xr.Dataset, spot: xr.Dataset, progress: bool = True) -> None:
    """Put the spot check's numbers (``measure_spot_check`` of the sweep ``fr`` against
    ``spot``) and its run's own wall time into the seat ``summary`` of ``seat_figures``, and
    print its progress line."""
    sc = summary["spot_check"] = measure_spot_check(fr, spot)
    wall = float(spot.attrs.get("wall_time_s", 0.0))
    summary["wall_time_s"]["spot_check"] = rounded(wall)
    msg = f"{sc['compared']} of {sc['points']} compared, hip_z {sc['hip_z_max_rel_diff']}"
    logger(progress)(f"seat_spot_check.nc  {msg}", time.perf_counter() - wall)


def seat_figures(outdir: Path, progress: bool = True) -> tuple[dict, xr.Dataset]:
    """Everything of ``reproduce_seat`` but the spot check: the summary (without
    ``"spot_check"``) and the sweep's variables that ``measure_spot_check`` compares."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    walls: dict = {}
    log = logger(progress)
    summary: dict = {}

    t0 = time.perf_counter()
    eq = run(config_path("seat_equilibrium"), progress=False)
    write_dataset(eq, outdir / "seat_posture", "static equilibrium of the default seat-occupant model")
    seat.plot_posture(eq, outdir / "seat_posture.png")
    summary["equilibrium"] = measure_equilibrium(eq)
    walls["equilibrium"] = rounded(time.perf_counter() - t0)
    log("seat_posture.png  static equilibrium", t0)

    t0 = time.perf_counter()
    md = run(config_path("seat_modes"), progress=False)
    write_dataset(md, outdir / "seat_modes", "undamped modes, both variants, both methods")
    seat.modes_table(md, outdir / "seat_modes.md")
    summary["modes"] = measure_modes(md)
    walls["modes"] = rounded(time.perf_counter() - t0)
    log("seat_modes.md  natural frequencies", t0)
    modes_hz = md["natural_frequency"].sel(variant="viscoelastic").values

    t0 = time.perf_counter()
    fr = run(config_path("seat_frf"), progress=False)
    walls["frequency_response"] = rounded(time.perf_counter() - t0)
    log(
        f"seat frequency response ({fr.sizes['accel_g']} levels x {fr.sizes['freq_hz']} frequencies)",
        t0,
    )
    t0 = time.perf_counter()
    resp = measure_seat_response(fr, modes_hz)
    summary.update(resp)
    g0 = SEAT_LEVELS[0]
    flags = [v for v in ("converged", "status", "liftoff_fraction", "max_strain") if v in fr]
    hip = [v for v in fr.data_vars if v.startswith("hip_")]
    write_dataset(fr[hip + flags].sel(accel_g=g0), outdir / "fig10_hpoint_frf", f"accel_g = {g0:g}, H-point")
    seat.plot_fig10(fr, outdir / "fig10_hpoint_frf.png", accel_g=g0, modes_hz=modes_hz)

    f11 = sorted({p["freq_hz"] for v in ("hip_z", "hip_x") for p in resp[f"fig10_{g0:g}g"][v]["peaks_h1"]})
    summary["fig11_freqs_hz"] = f11
    ods = ["point_motion", "point_motion_phase", "angle", "angle_phase", "base_amplitude"]
    sel11 = fr[ods + flags].sel(accel_g=g0).sel(freq_hz=f11)
    sel11["equilibrium_points"] = fr["equilibrium_points"]
    write_dataset(sel11, outdir / "fig11_deflection_shapes", f"accel_g = {g0:g}, the detected H-point peaks")
    seat.plot_fig11(fr, outdir / "fig11_deflection_shapes.png", f11, accel_g=g0)

    sth = [v for v in fr.data_vars if v.startswith(("sth_", "neck_z", "apparent_mass"))]
    write_dataset(fr[sth + flags], outdir / "fig12_sth", "all levels: neck-point transmissibility")
    seat.plot_fig12(fr, outdir / "fig12_sth.png")
    walls["figures"] = rounded(time.perf_counter() - t0)
    qual = summary["quality"]
    log(
        f"fig10_hpoint_frf.png, fig11_deflection_shapes.png, fig12_sth.png  "
        f"(converged {qual['converged_fraction']:.4f}, failed {qual['failed']})",
        t0,
    )
    walls["total"] = rounded(time.perf_counter() - t_start)
    summary["wall_time_s"] = walls
    return summary, fr[[*SPOT_OUTPUTS, "status", "converged"]]


__all__ = [
    "add_spot_check",
    "measure_seat_response",
    "reproduce_seat",
    "seat_figures",
    "seat_spot_check",
]
