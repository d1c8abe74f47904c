"""The ride-comfort figures: the ISO 2631-1 weightings, an EM6 ride of the linearized default
seat, SEAT (EM6) against the cushion foam thickness (Newton continuation of the equilibria, the
spectral shortcut; nonlinear rides at ``time_points``), and the apparent-mass resonance against
the level from the foam-block and seat responses already written."""

from __future__ import annotations

import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from .. import plots
from ..analyses import normalized_apparent_mass, resonance_vs_level
from ..comfort import (
    WEIGHTINGS,
    input_spectrum,
    running_rms,
    spectral_seat_value,
    synthesis_frequencies,
    synthesize,
    weighted,
)
from ..comfort import weighting as weighting_response
from ..io import to_netcdf
from ..seat import default_seat, thickness_response
from ._common import logger, rounded

RIDE_INPUT = "EM6"
RIDE_FS, RIDE_DURATION = 200.0, 20.0
THICKNESS_MM = tuple(np.arange(30.0, 100.1, 2.5))


def weighting_dataset(f_hz=None) -> xr.Dataset:
    """|W(f)| of every weighting (dims weighting × freq_hz)."""
    f = np.logspace(-1, np.log10(400.0), 300) if f_hz is None else np.asarray(f_hz)
    names = sorted(WEIGHTINGS)
    mag = np.stack([np.abs(np.asarray(weighting_response(n, f))) for n in names])
    return xr.Dataset(
        {"magnitude": (("weighting", "freq_hz"), mag, {"units": "1"})},
        coords={"weighting": names, "freq_hz": ("freq_hz", f, {"units": "Hz"})},
    )


def seat_at_equilibrium(q_seat: dict | None = None):
    """The default seat with ``q_guess`` at its equilibrium (``q_seat``: the ``reproduce`` summary's
    ``seat.equilibrium.q``; None settles it, ~10-25 s)."""
    if q_seat is None:
        return default_seat()
    thetas = [np.deg2rad(q_seat[f"theta{i}_deg"]) for i in (1, 2, 3)]
    return default_seat(np.array([q_seat["xi_m"], q_seat["zeta_m"], *thetas]))


def ride_record_dataset(trans: np.ndarray, seed: int = 0) -> xr.Dataset:
    """EM-class floor record and the linearized seat's periodic H-point response (its
    transmissibility ``trans`` on the record's bins), Wk-weighted, with 1 s running r.m.s. (m/s²)."""
    f = synthesis_frequencies(RIDE_DURATION, RIDE_FS)
    floor = synthesize(f, input_spectrum(RIDE_INPUT, f), RIDE_DURATION, RIDE_FS, jax.random.PRNGKey(seed))
    floor = np.asarray(floor)
    tr = np.asarray(trans).copy()
    tr[-1] = tr[-1].real  # the Nyquist cosine of a real record carries no phase
    seat = np.fft.irfft(np.fft.rfft(floor) * tr, n=floor.size)
    t = np.arange(floor.size) / RIDE_FS
    data = {}
    for name, sig in (("floor", floor), ("seat", seat)):
        w = weighted(jnp.asarray(sig), RIDE_FS, "Wk")
        data[f"{name}_w"] = ("time", np.asarray(w), {"units": "m/s^2"})
        data[f"{name}_running_rms"] = ("time", np.asarray(running_rms(w, RIDE_FS)), {"units": "m/s^2"})
    ds = xr.Dataset(data, coords={"time": ("time", t, {"units": "s"})})
    ratio = float(np.sqrt(np.mean(ds["seat_w"].values ** 2) / np.mean(ds["floor_w"].values ** 2)))
    ds.attrs.update(
        title=f"{RIDE_INPUT} ride of the default seat (linearized), seed {seed}: SEAT {ratio:.3f}",
        SEAT=ratio,
    )
    return ds


def thickness_dataset(resp: xr.Dataset, time_points=(), time_seat=None) -> xr.Dataset:
    """SEAT (EM6, spectral shortcut) on the thickness grid of ``resp``; with ``time_seat``
    ((thickness mm, input, duration s, fs Hz) -> SEAT per seed of nonlinear rides), those at
    ``time_points`` (mm)."""
    f = resp["freq_hz"].values
    psd = np.asarray(input_spectrum(RIDE_INPUT, f))
    seat = np.asarray(spectral_seat_value(resp["transmissibility"].values, f, psd, "Wk"))
    res = resp["equilibrium_residual"].values
    seat = np.where(res < 1e-6, seat, np.nan)  # an unconverged equilibrium is not drawn
    ds = xr.Dataset(
        {
            "SEAT_linear": ("thickness_mm", seat, {"units": "1"}),
            "h_point_height": resp["h_point_height"],
            "equilibrium_residual": resp["equilibrium_residual"],
        },
        coords={"thickness_mm": ("thickness_mm", resp["thickness_mm"].values, {"units": "mm"})},
        attrs={"title": f"SEAT under {RIDE_INPUT} against seat-cushion foam thickness"},
    )
    if time_points and time_seat is not None:
        vals = [np.asarray(time_seat(tp, RIDE_INPUT, RIDE_DURATION, RIDE_FS)) for tp in time_points]
        ds["SEAT_time"] = (("thickness_time_mm", "seed"), np.asarray(vals), {"units": "1"})
        ds = ds.assign_coords(thickness_time_mm=("thickness_time_mm", np.asarray(time_points, float)))
    return ds


RESONANCE_SOURCES = (
    ("foam block 2.5 kg, elastic", "fig08_elastic.nc"),
    ("foam block 2.5 kg, viscoelastic", "fig08_viscoelastic.nc"),
    ("seat (H-point force)", "fig12_sth.nc"),
)


def resonance_dataset(outdir: Path, path: Path | None = None) -> xr.Dataset | None:
    """Apparent-mass resonance (Hz) per level of the foam block (2.5 kg, Fig. 8) and the seat
    (Fig. 12), upward sweeps, from the frequency responses in ``outdir`` (None if absent); with
    ``path``, also the figure of the normalized apparent mass per level."""
    rows, panels = {}, []
    for label, name in RESONANCE_SOURCES:
        p = outdir / name
        if not p.exists():
            continue
        with xr.open_dataset(p) as d:
            d = d.load()
        d = d.sel(direction="up") if "direction" in d.dims else d
        r = resonance_vs_level(d)
        rows[label] = (d["accel_g"].values, r.values)
        panels.append((label, normalized_apparent_mass(d), r))
    if not rows:
        return None
    if path is not None:
        plots.plot_normalized_apparent_mass(panels, path)
    levels = np.unique(np.concatenate([lv for lv, _ in rows.values()]))
    res = np.full((len(rows), levels.size), np.nan)
    for i, (lv, r) in enumerate(rows.values()):
        res[i, np.searchsorted(levels, lv)] = r
    return xr.Dataset(
        {"resonance_hz": (("model", "level"), res, {"units": "Hz"})},
        coords={"model": list(rows), "level": ("level", levels, {"units": "g"})},
    )


def reproduce_ride(
    outdir: Path,
    progress: bool = True,
    q_seat: dict | None = None,
    time_points=(),
    thickness_mm=THICKNESS_MM,
    time_seat=None,
) -> dict:
    """Write the ride figures (PNG + NetCDF) into ``outdir``; return their key numbers. With
    ``time_seat`` (as in ``thickness_dataset``; ``--with-fits`` passes the experiments' rides)
    the thickness figure gets those at ``time_points`` (mm)."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    log = logger(progress)
    t_start = time.perf_counter()
    summary: dict = {}
    w = weighting_dataset()
    to_netcdf(w, outdir / "ride_weightings.nc")
    plots.plot_weightings(w, outdir / "ride_weightings.png")
    summary["Wk_at_1hz"] = rounded(np.abs(weighting_response("Wk", 1.0)))
    t0 = time.perf_counter()
    base, q0 = seat_at_equilibrium(q_seat)
    n = int(round(RIDE_DURATION * RIDE_FS))
    resp = thickness_response(base, q0, thickness_mm, np.arange(n // 2 + 1) / RIDE_DURATION)  # record bins
    i0 = int(np.argmin(np.abs(resp["thickness_mm"].values - 1e3 * float(base.seat.foam_thickness_bottom))))
    rec = ride_record_dataset(resp["transmissibility"].values[i0])
    to_netcdf(rec, outdir / "ride_em6_seat.nc")
    plots.plot_ride_record(rec, outdir / "ride_em6_seat.png")
    summary["em6_seat_linear_SEAT_seed0"] = rounded(rec.attrs["SEAT"])
    log("ride_weightings.png, ride_em6_seat.png", t0)
    t0 = time.perf_counter()
    th = thickness_dataset(resp, time_points, time_seat)
    to_netcdf(th, outdir / "ride_seat_vs_thickness.nc")
    plots.plot_seat_vs_thickness(th, outdir / "ride_seat_vs_thickness.png")
    summary["seat_vs_thickness"] = {  # None: the equilibrium did not converge
        f"{t:g}mm": rounded(s) if np.isfinite(s) else None
        for t, s in zip(th["thickness_mm"].values, th["SEAT_linear"].values, strict=True)
    }
    if "SEAT_time" in th:
        summary["seat_vs_thickness_time_domain"] = {
            f"{t:g}mm": rounded(s)
            for t, s in zip(th["thickness_time_mm"].values, th["SEAT_time"].mean("seed").values, strict=True)
        }
    log("ride_seat_vs_thickness.png", t0)
    res = resonance_dataset(outdir, outdir / "ride_apparent_mass.png")
    if res is not None:
        to_netcdf(res, outdir / "ride_resonance_vs_level.nc")
        plots.plot_resonance_vs_level(res, outdir / "ride_resonance_vs_level.png")
        summary["resonance_vs_level_hz"] = {
            str(m): {
                f"{lv:g}g": rounded(v)
                for lv, v in zip(res["level"].values, res["resonance_hz"].sel(model=m).values, strict=True)
                if np.isfinite(v)
            }
            for m in res["model"].values
        }
    summary["wall_time_s"] = rounded(time.perf_counter() - t_start)
    return summary
