"""The posture study's mannequin table and the paper's qualitative claims checked against it.

Claims (see the docs: posture_study):

- a backrest raises the resonance frequency, the seat-to-head transmissibility and the apparent
  mass (Rakheja et al., as cited by the paper). The passive model cannot sit without a back (the
  torso would fall), so the claim is tested as "more back support" (the back foam's contact area
  scaled) at each back angle;
- a flexible seat back lowers the resonance frequencies (the paper's conclusion (b)): the pivoting
  back against the rigid one;
- the trend of the modes and of the STH peak with the seat-back angle (no claim in the paper; the
  model's own result).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from .common import rounded

N_MODES = 4  # the lowest modes compared and tabulated


def _r(x):
    x = float(x)
    return rounded(x) if np.isfinite(x) else None


def _ok(p: xr.Dataset) -> bool:
    return int(p["status"]) == 0


def _reference_lane(ds: xr.Dataset) -> int:
    occ, sup = ds["occupant"].values, ds["back_support"].values
    return int(np.flatnonzero((occ == "mannequin") & (sup == 1.0))[0])


def _point(p: xr.Dataset) -> dict:
    return {
        "status": str(p["status_name"].values) if "status_name" in p else int(p["status"]),
        "natural_frequency_hz": [_r(x) for x in p["natural_frequency"].values[:N_MODES]],
        "natural_frequency_prony_hz": [_r(x) for x in p["natural_frequency_prony"].values[:N_MODES]],
        "sth_peak": {"freq_hz": _r(p["sth_peak_hz"]), "value": _r(p["sth_peak"])},
        "hip_peak": {
            "freq_hz": _r(p["hip_transmissibility_peak_hz"]),
            "value": _r(p["hip_transmissibility_peak"]),
        },
        "apparent_mass_peak": {"freq_hz": _r(p["apparent_mass_peak_hz"]), "kg": _r(p["apparent_mass_peak"])},
    }


def mannequin_table(ds: xr.Dataset) -> tuple[dict, str]:
    """The mannequin on the paper's pan, full back support: frequencies and peaks per variant and
    back angle (ok points only), as a dict and a Markdown table."""
    lane = _reference_lane(ds)
    table: dict = {}
    lines = [
        "| variant | back (deg) | natural frequencies, elastic (Hz) | with the Prony modulus (Hz) | "
        "STH peak (Hz, value) | H-point peak (Hz, value) | apparent mass peak (Hz, kg) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for v in ds["variant"].values:
        table[str(v)] = {}
        for b in ds["back_angle"].values:
            p = ds.sel(variant=v, back_angle=b, lane=lane)
            if not _ok(p):
                table[str(v)][f"{b:g}"] = {"status": str(p["reason"].values)}
                lines.append(f"| {v} | {b:g} | flagged: {p['reason'].values} | | | | |")
                continue
            row = _point(p)
            table[str(v)][f"{b:g}"] = row

            def fmt(xs):
                return ", ".join(f"{x:.2f}" for x in xs if x is not None)

            s, h, a = row["sth_peak"], row["hip_peak"], row["apparent_mass_peak"]
            lines.append(
                f"| {v} | {b:g} | {fmt(row['natural_frequency_hz'])} | "
                f"{fmt(row['natural_frequency_prony_hz'])} | {s['freq_hz']:.2f}, {s['value']:.3f} | "
                f"{h['freq_hz']:.2f}, {h['value']:.3f} | {a['freq_hz']:.2f}, {a['kg']:.1f} |"
            )
    return table, "\n".join(lines) + "\n"


def _support_claim(ds: xr.Dataset) -> dict:
    """More back support (the back foam's area ×f): resonance, STH and apparent mass peaks."""
    sel = (ds["occupant"].values == "mannequin") & (ds["pan_angle"].values == ds["pan_angle"].values[0])
    lanes = np.flatnonzero(sel)
    lanes = lanes[np.argsort(ds["back_support"].values[lanes])]
    per_angle, verdicts = {}, []
    for b in ds["back_angle"].values:
        d = ds.sel(variant="none", back_angle=b, lane=lanes)
        good = d["status"].values == 0
        if good.sum() < 2:
            continue
        d = d.isel(lane=np.flatnonzero(good))
        rows = {
            "back_support": d["back_support"].values.tolist(),
            "sth_peak_hz": [_r(x) for x in d["sth_peak_hz"].values],
            "sth_peak": [_r(x) for x in d["sth_peak"].values],
            "apparent_mass_peak_kg": [_r(x) for x in d["apparent_mass_peak"].values],
            "f1_hz": [_r(x) for x in d["natural_frequency"].values[:, 0]],
        }
        pairs = (
            ("sth_peak_frequency", "sth_peak_hz"),
            ("sth", "sth_peak"),
            ("apparent_mass", "apparent_mass_peak"),
        )
        rises = {k: bool(np.all(np.diff(d[v].values) > 0)) for k, v in pairs}
        rises["first_mode"] = bool(np.all(np.diff(d["natural_frequency"].values[:, 0]) > 0))
        rows["rises"] = rises
        verdicts.append(rises["sth_peak_frequency"] and rises["sth"] and rises["apparent_mass"])
        per_angle[f"{b:g}"] = rows
    return {
        "claim": "a backrest raises the resonance frequency, the seat-to-head transmissibility and the "
        "apparent mass (Rakheja et al., cited by the paper); tested as more back support (back foam "
        "area scaled), headless mannequin, rigid back",
        "per_back_angle": per_angle,
    } | _verdict(verdicts)


def _verdict(verdicts: list[bool]) -> dict:
    """A claim is reproduced where every comparison that could be made agrees (and one could)."""
    return {
        "reproduced": bool(verdicts) and all(verdicts),
        "reproduced_at": sum(verdicts),
        "of": len(verdicts),
    }


def _pivot_claim(ds: xr.Dataset) -> dict:
    """Pivoting against rigid back, mannequin: the lowest N_MODES elastic frequencies."""
    lane = _reference_lane(ds)
    rows, verdicts = {}, []
    for rigid, flexible in (("none", "back"), ("head", "head+back")):
        if rigid not in ds["variant"].values or flexible not in ds["variant"].values:
            continue
        for b in ds["back_angle"].values:
            p0, p1 = (ds.sel(variant=v, back_angle=b, lane=lane) for v in (rigid, flexible))
            if not (_ok(p0) and _ok(p1)):
                continue
            f0, f1 = p0["natural_frequency"].values[:N_MODES], p1["natural_frequency"].values[:N_MODES]
            lower = bool(np.all(f1 < f0))
            verdicts.append(lower)
            rows[f"{flexible} vs {rigid}, {b:g} deg"] = {
                "rigid_hz": [_r(x) for x in f0],
                "pivoting_hz": [_r(x) for x in f1],
                "all_lower": lower,
                "sth_peak_rigid": [_r(p0["sth_peak_hz"]), _r(p0["sth_peak"])],
                "sth_peak_pivoting": [_r(p1["sth_peak_hz"]), _r(p1["sth_peak"])],
            }
    return {
        "claim": "a flexible (pivoting) seat back lowers the resonance frequencies "
        "(the paper's conclusion (b))",
        "comparisons": rows,
    } | _verdict(verdicts)


def _trend(ds: xr.Dataset) -> dict:
    """Modes and STH peak of the mannequin from the most upright to the most reclined ok back."""
    lane = _reference_lane(ds)
    out = {}
    for v in ds["variant"].values:
        d = ds.sel(variant=v, lane=lane)
        good = np.flatnonzero(d["status"].values == 0)
        if len(good) < 2:
            out[str(v)] = {"ok_back_angles": [float(d["back_angle"].values[i]) for i in good]}
            continue
        d = d.isel(back_angle=good)
        f = d["natural_frequency"].values[:, :N_MODES]
        out[str(v)] = {
            "back_angles": d["back_angle"].values.tolist(),
            "modes_hz_first_last": [[_r(a), _r(b)] for a, b in zip(f[0], f[-1], strict=True)],
            "mode_slopes_hz_per_deg": [
                _r(np.polyfit(d["back_angle"].values, f[:, k], 1)[0]) for k in range(f.shape[1])
            ],
            "sth_peak_hz_first_last": [_r(d["sth_peak_hz"].values[0]), _r(d["sth_peak_hz"].values[-1])],
            "sth_peak_first_last": [_r(d["sth_peak"].values[0]), _r(d["sth_peak"].values[-1])],
        }
    return {
        "claim": "trend of the modes and the STH peak with the seat-back angle (mannequin)",
        "variants": out,
    }


def claims(ds: xr.Dataset) -> dict:
    """The paper's qualitative claims against the study (see the module docstring)."""
    out = {"back_support": _support_claim(ds) if "none" in ds["variant"].values else None}
    out["pivoting_back"] = _pivot_claim(ds)
    out["back_angle_trend"] = _trend(ds)
    return out
