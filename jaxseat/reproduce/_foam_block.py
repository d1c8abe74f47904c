"""The foam-law and foam-block figures (Figs. 1, 6, 7, 8(a–c), 9(a–d), the Fig. 8 (c) branch):
PNG, the NetCDF slice behind it and the resolved config of its shipped run (``configs/``), in
both foam modes (elastic + damper, viscoelastic), and their key numbers."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import xarray as xr

from .. import plots
from ..analyses import find_peaks, global_peak, run
from ..io import to_netcdf
from ._common import config, config_path, logger, rounded, write_config, write_dataset

_FRF = config("foam_frf_elastic")  # both modes run the same masses, levels and grid
MASSES = tuple(_FRF["foam_block"]["mass"])  # kg, the paper's four riding masses (Fig. 6)
LEVELS = tuple(_FRF["excitation"]["accel_g"])  # g, peak base acceleration (Fig. 8)
DAMPING_ALT, DAMPING = _FRF["foam_block"]["damping"]  # N s/m: the project default, the figures' c
MODES = {"elastic": False, "viscoelastic": True}


# --- measurements ------------------------------------------------------------------------------
def _peak(a: xr.DataArray) -> dict:
    """Global maximum of a 1-D amplitude curve over freq_hz: {freq_hz, amp_mm}."""
    p = global_peak(a["freq_hz"].values, a.values)
    if p is None:
        return {"freq_hz": None, "amp_mm": None}
    return {"freq_hz": rounded(p["freq_hz"]), "amp_mm": rounded(p["value"] * 1e3)}


def _local_peak(a: xr.DataArray, lo: float, hi: float) -> dict:
    """Largest interior local maximum of ``a`` with lo <= f <= hi (None if the curve is monotone there)."""
    p = find_peaks(a["freq_hz"].values, a.values, n=1, band=(lo, hi))
    if not p:
        return {"freq_hz": None, "amp_mm": None}
    return {"freq_hz": rounded(p[0]["freq_hz"]), "amp_mm": rounded(p[0]["value"] * 1e3)}


def _quality(ds: xr.Dataset) -> dict:
    return {
        "points": int(ds["converged"].size),
        "converged_fraction": rounded(ds["converged"].astype(bool).mean()),
        "failed": int((ds["status"] != 0).sum()),
        "max_strain": rounded(ds["max_strain"].max()),
        "strain_out_of_range_points": int(ds["strain_out_of_range"].astype(bool).sum()),
        "max_liftoff_fraction": rounded(ds["liftoff_fraction"].max()),
        "wall_time_s": rounded(ds.attrs.get("wall_time_s", np.nan)),
    }


def measure_response(ds: xr.Dataset) -> dict:
    """Key numbers of Figs. 8 and 9 from one frequency-response dataset (dims mass, accel_g, ...).

    - ``fig8``: 2.5 kg: harmonic-1 peak per level and sweep direction; at 0.1 g the harmonic-1
      local peak in the superharmonic window 0.35–0.65 × (0.01 g peak frequency) and harmonic 2
      there.
    - ``fig9``: per mass at 0.2 g and per direction: harmonic-1 peak (and the 0.01 g peak it moved
      from), local peaks of harmonics 1–3 near half the 0.2 g peak frequency (0.35–0.65 ×) and of
      harmonic 3 near a third of it (0.25–0.42 ×).
    - ``hysteresis``: per mass and level, the largest harmonic-1 difference between the up and
      down sweeps, and the frequency span where they differ by more than 1 % of the peak.
    """
    amp = ds["amplitude"]
    out: dict = {"fig8": {}, "fig9": {}}
    a25 = amp.sel(mass=2.5)
    for g in LEVELS:
        out["fig8"][f"{g:g}g"] = {
            d: _peak(a25.sel(accel_g=g, direction=d, harmonic=1)) for d in ("up", "down")
        }
    f_lin = out["fig8"]["0.01g"]["up"]["freq_hz"]
    sup = {}
    for d in ("up", "down"):
        a1 = a25.sel(accel_g=0.1, direction=d, harmonic=1)
        lp = _local_peak(a1, 0.35 * f_lin, 0.65 * f_lin)
        h2 = a25.sel(accel_g=0.1, direction=d, harmonic=2)
        lp["h2_amp_mm_there"] = (
            None if lp["freq_hz"] is None else rounded(h2.sel(freq_hz=lp["freq_hz"]) * 1e3)
        )
        lp["h2_local_peak"] = _local_peak(h2, 0.35 * f_lin, 0.65 * f_lin)
        sup[d] = lp
    out["fig8"]["superharmonic_0.1g"] = sup
    out["hysteresis"] = {}
    for m in MASSES:
        for g in LEVELS:
            a1 = amp.sel(mass=m, accel_g=g, harmonic=1)
            diff = np.abs(a1.sel(direction="up") - a1.sel(direction="down"))
            apart = diff["freq_hz"].values[(diff > 0.01 * a1.max()).values]
            out["hysteresis"][f"{m:g}kg_{g:g}g"] = {
                "max_up_down_diff_mm": rounded(diff.max() * 1e3),
                "branches_differ_hz": [rounded(apart.min()), rounded(apart.max())] if apart.size else None,
            }
    for m in MASSES:
        row = {}
        for d in ("up", "down"):
            a = amp.sel(mass=m, accel_g=0.2, direction=d)
            p = _peak(a.sel(harmonic=1))
            low = _peak(amp.sel(mass=m, accel_g=0.01, direction=d, harmonic=1))
            fp = p["freq_hz"]
            row[d] = {
                "peak_0.2g": p,
                "peak_0.01g": low,
                "shift_hz": None if fp is None else rounded(fp - low["freq_hz"]),
                "half": {f"h{h}": _local_peak(a.sel(harmonic=h), 0.35 * fp, 0.65 * fp) for h in (1, 2, 3)},
                "third_h3": _local_peak(a.sel(harmonic=3), 0.25 * fp, 0.42 * fp),
            }
        out["fig9"][f"{m:g}kg"] = row
    return out


# --- figures -----------------------------------------------------------------------------------
Log = Callable[[str, float], None]


def _fig1(outdir: Path, summary: dict, log: Log) -> None:
    """Fig. 1: the Table 1 foam law in the paper's cyclic test (3 cycles, 0.0043 1/s, to 66.7 %)."""
    t0 = time.perf_counter()
    cyc = config("fig01_cyclic")["cyclic_test"]
    rate, peak, cycles = cyc["strain_rate"], cyc["strain_peak"], cyc["cycles"]
    ds1 = run(config_path("fig01_cyclic"), progress=False)
    ds1.attrs["figure"] = "Fig. 1: cyclic compression test of the Table 1 foam law"
    to_netcdf(ds1, outdir / "fig01.nc")
    write_config(ds1, outdir / "fig01.toml", "cyclic compression test behind fig01")
    test = SimpleNamespace(
        strain=ds1["strain"].values,
        stress=ds1["stress"].values,
        elastic=ds1["elastic_stress"].values,
        cycle=ds1["cycle"].values,
        loading=ds1["loading"].values,
    )
    plots.plot_cyclic(
        test,
        outdir / "fig01.png",
        title=f"Fig. 1: Table 1 foam law, {cycles} cycles to {peak * 100:.1f} % at {rate} 1/s",
    )
    top = test.stress.max()
    summary["fig1"] = {
        "peak_stress_kPa": rounded(top / 1e3),
        "cycle1_peak_kPa": rounded(test.stress[test.cycle == 0].max() / 1e3),
    }
    log("fig01.png  cyclic stress-strain loops", t0)


def _figs6_7(outdir: Path, summary: dict, log: Log) -> xr.DataArray:
    """Figs. 6 and 7: statics and linearized natural frequencies, both modes in one run; returns
    the natural frequencies (Hz, dims mass × viscoelastic × form)."""
    t0 = time.perf_counter()
    nat = run(config_path("foam_natural_frequency"), progress=False)
    comp = nat["compression"].sel(viscoelastic=False)
    write_dataset(
        nat[["compression", "equilibrium_height", "static_force"]].sel(viscoelastic=False),
        outdir / "fig06",
        "compression at viscoelastic = false (identical for true: Prony states rest at 0)",
    )
    plots.plot_compression(
        nat, MASSES, outdir / "fig06.png", title="Fig. 6: static compression vs block mass"
    )
    log("fig06.png  compression vs mass", t0)
    t0 = time.perf_counter()
    write_dataset(nat, outdir / "fig07", "all masses and both foam modes")
    plots.plot_natural_frequency(
        nat,
        MASSES,
        outdir / "fig07.png",
        title=f"Fig. 7: linearized natural frequency (c = {DAMPING:g} N s/m)",
    )
    fn = nat["natural_frequency"]
    summary["fig6_compression_pct"] = {f"{m:g}kg": rounded(comp.sel(mass=m) * 100) for m in MASSES}
    summary["fig7_natural_frequency_hz"] = {
        f"{m:g}kg": {
            "elastic_only": rounded(fn.sel(mass=m, viscoelastic=False, form="elastic")),
            "dynamic_elastic_mode": rounded(fn.sel(mass=m, viscoelastic=False, form="dynamic")),
            "dynamic_viscoelastic_mode": rounded(fn.sel(mass=m, viscoelastic=True, form="dynamic")),
            "damped_viscoelastic_mode": rounded(nat["damped_frequency"].sel(mass=m, viscoelastic=True)),
        }
        for m in MASSES
    }
    summary["capacity_mass_range_kg"] = [rounded(nat["mass"].min()), rounded(nat["mass"].max())]
    log("fig07.png  natural frequency vs mass", t0)
    return fn


def _figs8_9_variant(d: xr.Dataset, tag: str, c: float, mode_label: str, fn_mode: xr.DataArray, outdir: Path):
    """Figs. 8 (2.5 kg, three levels) and 9 (0.2 g, four masses) of one foam mode and damper
    ``c`` (N s/m); ``fn_mode``: the natural frequency (Hz) per mass drawn in every panel."""
    f_form = str(fn_mode["form"].values)
    title = f"{mode_label}, c = {c:g} N s/m"
    d8 = d.sel(mass=2.5)
    write_dataset(d8, outdir / f"fig08_{tag}", f"mass = 2.5 kg, damping = {c:g} N s/m")
    f25 = float(fn_mode.sel(mass=2.5))
    panels = [
        (f"({letter}) 2.5 kg, {g:g} g", d8.sel(accel_g=g), f25)
        for letter, g in zip("abc", LEVELS, strict=True)
    ]
    fn_label = f"linearized f_n ({f_form})"
    plots.plot_response_panels(
        panels,
        outdir / f"fig08_{tag}.png",
        f"Fig. 8: 2.5 kg riding mass, {title}",
        ncols=3,
        fn_label=fn_label,
    )
    d9 = d.sel(accel_g=0.2)
    write_dataset(d9, outdir / f"fig09_{tag}", f"accel_g = 0.2, damping = {c:g} N s/m")
    panels = [
        (f"({letter}) {m:g} kg, 0.2 g", d9.sel(mass=m), float(fn_mode.sel(mass=m)))
        for letter, m in zip("abcd", MASSES, strict=True)
    ]
    plots.plot_response_panels(
        panels,
        outdir / f"fig09_{tag}.png",
        f"Fig. 9: 0.2 g base acceleration, {title}",
        ncols=2,
        fn_label=fn_label,
    )
    return d8


def _figs8_9(outdir: Path, summary: dict, fn: xr.DataArray, log: Log) -> xr.Dataset | None:
    """Figs. 8 and 9: one frequency-response run per foam mode, sliced per figure; returns the
    2.5 kg, 0.2 g, c = DAMPING_ALT sweeps (the case with several solutions) or None."""
    fold_sweep = None
    for mode, visc in MODES.items():
        t0 = time.perf_counter()
        ds = run(config_path(f"foam_frf_{mode}"), progress=False)
        log(
            f"frequency response, {mode} ({ds.sizes['mass'] * ds.sizes['accel_g']} cases x 2 sweeps x "
            f"{ds.sizes['freq_hz']} frequencies)",
            t0,
        )
        t0 = time.perf_counter()
        f_form = "dynamic" if visc else "elastic"
        fn_mode = fn.sel(viscoelastic=visc, form=f_form)
        variants = [(DAMPING, "")]
        if "damping" in ds.dims:
            variants.append((DAMPING_ALT, f"_c{DAMPING_ALT:g}"))
        mode_label = "elastic + damper (viscoelastic = false)" if not visc else "viscoelastic (Prony terms)"
        for c, suffix in variants:
            d = ds.sel(damping=c) if "damping" in ds.dims else ds
            tag = f"{mode}{suffix}"
            d8 = _figs8_9_variant(d, tag, c, mode_label, fn_mode, outdir)
            if tag == f"elastic_c{DAMPING_ALT:g}":
                fold_sweep = d8.sel(accel_g=0.2)
            summary[tag] = {"quality": _quality(d), **measure_response(d)}
            summary[tag]["quality"]["wall_time_s"] = rounded(ds.attrs.get("wall_time_s", np.nan))
        log(
            f"fig08_{mode}.png, fig09_{mode}.png  "
            f"(converged {summary[mode]['quality']['converged_fraction']:.4f}, "
            f"failed {summary[mode]['quality']['failed']})",
            t0,
        )
    return fold_sweep


def _continuation_figure(sweep: xr.Dataset, outdir: Path) -> dict:
    """Trace the 2.5 kg, 0.2 g, c = 10 N s/m branch through its folds and draw it over the
    Fig. 8 (c) up/down sweeps (``sweep``: dims direction × freq_hz)."""
    branch = run(config_path("foam_continuation"), progress=False)
    folds = np.sort(branch["fold_freq_hz"].values[np.isfinite(branch["fold_freq_hz"].values)])
    plots.plot_branch(
        branch,
        outdir / "fig08_continuation.png",
        sweep=sweep,
        title=(
            f"Fig. 8 (c) traced through its folds: 2.5 kg, 0.2 g, c = {DAMPING_ALT:g} N s/m "
            "(elastic + damper)"
        ),
        zoom=(2.8, 3.6),
    )
    f = sweep["freq_hz"].values
    amp = sweep["amplitude"].sel(harmonic=1)
    jumps = {}
    for d in ("up", "down"):
        j = plots.sweep_jumps(f, amp.sel(direction=d).values)
        jumps[d] = [rounded(f[j]), rounded(f[j + 1])]
    return {
        "folds_hz": [round(rounded(x), 5) for x in folds],
        "sweep_jumps_hz": jumps,
        "unstable_points": int((~branch["stable"].values[: int(branch["n_points"])].astype(bool)).sum()),
        "points": int(branch["n_points"]),
    }


def reproduce_foam_block(outdir: Path, progress: bool = True) -> dict:
    """Write Figs. 1, 6, 7, 8(a–c), 9(a–d) and the Fig. 8 (c) continuation (PNG + NetCDF + TOML)
    into ``outdir``; return their key numbers: compressions, natural frequencies, the Fig. 8/9
    peaks and harmonic observations per foam mode, and the convergence record of every sweep."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    log = logger(progress)
    summary: dict = {"damping_N_s_per_m": DAMPING, "damping_alt_N_s_per_m": DAMPING_ALT}
    _fig1(outdir, summary, log)
    fn = _figs6_7(outdir, summary, log)
    fold_sweep = _figs8_9(outdir, summary, fn, log)
    if fold_sweep is not None:  # the Fig. 8 (c) hysteresis traced through its folds
        t0 = time.perf_counter()
        summary["continuation"] = _continuation_figure(fold_sweep, outdir)
        log(f"fig08_continuation.png  folds {summary['continuation']['folds_hz']} Hz", t0)
    return summary


__all__ = ["measure_response", "reproduce_foam_block"]
