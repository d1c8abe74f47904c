"""Seat-occupant geometry in the seat frame, and the static-equilibrium posture figure.

Geometry is drawn in the seat frame (origin at the seat corner, x forward, z up, metres). The
seat pan, seat back and floor pan are read from the run's resolved config (``attrs["config"]``),
falling back to the project defaults when a dataset carries none. The foam elements are drawn
from the element end points an equilibrium Dataset carries (``element_body_x`` … ``element_base_z``);
the figures never rebuild a model.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import xarray as xr

from ..plots import STICK_NAMES, points_by_letter, pyplot, save_png
from ._support import FLOOR_SHAPE_DIVISOR

STICK_POINTS = ("A", "B", "C", "D")  # neck, hip, knee, foot
DEFAULT_GEOMETRY = dict(seat_pan=4.0, seat_back=110.0, floor_pan=40.0, corner_x=0.899, depth=0.163)
# (a list in the config, i.e. a grid of seats, keeps the default: the figures draw one seat)
ELEMENT_VARIABLES = ("element_body_x", "element_body_z", "element_base_x", "element_base_z")


# --- geometry ----------------------------------------------------------------------------------
def _config(ds: xr.Dataset) -> dict | None:
    text = ds.attrs.get("config")
    if not text:
        return None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return None


def seat_geometry(ds: xr.Dataset) -> dict:
    """Seat-pan / seat-back / floor angles (deg) and the floor corner (m) of the run behind ``ds``."""
    geo = dict(DEFAULT_GEOMETRY, thickness_bottom=0.05, thickness_back=0.05)
    seat = (_config(ds) or {}).get("seat", {})
    groups = {"angles": ("seat_pan", "seat_back", "floor_pan"), "floor": ("corner_x", "depth")}
    for group, keys in {**groups, "foam_thickness": ("bottom", "back")}.items():
        for k in keys:
            v = seat.get(group, {}).get(k)
            name = f"thickness_{k}" if group == "foam_thickness" else k
            if isinstance(v, int | float):
                geo[name] = float(v)
            elif v is not None and group == "foam_thickness":
                # a grid of thicknesses: the one seat drawn is a selected grid point, whose value
                # is a scalar coordinate; else draw no foam surface
                c = ds.coords.get(f"foam_thickness_{k}")
                geo[name] = float(c) if c is not None and c.ndim == 0 else None
    return geo


def _floor_curve(geo: dict, x_min: float, x_max: float, z_max: float):
    """Points (x, z) of the floor pan φ = 0 in the seat frame, clipped to a window."""
    beta = np.deg2rad(geo["floor_pan"])
    a = geo["corner_x"] / FLOOR_SHAPE_DIVISOR
    yf = np.geomspace(1e-5, geo["depth"] + z_max + 0.2, 2000)
    xf = -a * np.sin(beta) / yf + yf / np.tan(beta)
    x, z = xf + geo["corner_x"], yf - geo["depth"]
    keep = (x >= x_min) & (x <= x_max) & (z <= z_max)
    return x[keep], z[keep]


def _draw_seat(ax, geo: dict, x_lim, z_lim, shift: float = 0.0, thickness=True, **style):
    """Rigid seat pan and back lines through the corner, the floor pan, optionally the free foam
    surface (dashed, at the foam thickness from each support line); ``shift`` moves it all up."""
    kw = dict(color="0.25", lw=2.0, solid_capstyle="round")
    kw.update(style)
    a, ts = np.deg2rad(geo["seat_pan"]), np.deg2rad(geo["seat_back"])
    e_pan, e_back = np.array([np.cos(a), np.sin(a)]), np.array([np.cos(ts), np.sin(ts)])
    ax.plot([0, 0.62 * e_pan[0]], [shift, shift + 0.62 * e_pan[1]], **kw)
    ax.plot([0, 0.85 * e_back[0]], [shift, shift + 0.85 * e_back[1]], **kw)
    if thickness:
        n_pan, n_back = np.array([-np.sin(a), np.cos(a)]), np.array([np.sin(ts), -np.cos(ts)])
        for e, n, t, length in (
            (e_pan, n_pan, geo.get("thickness_bottom"), 0.62),
            (e_back, n_back, geo.get("thickness_back"), 0.85),
        ):
            if t:
                p0, p1 = t * n, t * n + length * e
                ax.plot([p0[0], p1[0]], [shift + p0[1], shift + p1[1]], color="0.6", lw=0.8, ls="--")
    x, z = _floor_curve(geo, 0.25, x_lim[1], z_lim[1])
    ax.plot(x, z + shift, **kw)


def _stick(ax, pts: dict, **style):
    """Torso A–B, femur B–C, shin C–D as one polyline; ``pts`` maps point name -> (x, z)."""
    xy = np.array([pts[p] for p in STICK_POINTS])
    return ax.plot(xy[:, 0], xy[:, 1], **style)


def _window(points_xz: np.ndarray):
    lo = np.minimum(points_xz.min(axis=0), [-0.25, -0.2]) - 0.06
    hi = np.maximum(points_xz.max(axis=0), [1.1, 0.75]) + 0.06
    return (lo[0], hi[0]), (lo[1], hi[1])


def _finish_geometry_axes(ax, x_lim, z_lim):
    ax.set_xlim(*x_lim)
    ax.set_ylim(*z_lim)
    ax.set_aspect("equal")
    ax.set_xlabel("x, forward (m)")
    ax.set_ylabel("z, up (m)")
    ax.grid(alpha=0.25)


# --- posture -----------------------------------------------------------------------------------
def element_points(eq_ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray] | None:
    """(body-side, base-side) end points (m, shape (n_element, 2), x and z) of the foam elements
    of a one-seat equilibrium Dataset, bottom elements first; None when it carries none."""
    if not all(v in eq_ds for v in ELEMENT_VARIABLES):
        return None
    bx, bz, sx, sz = (eq_ds[v].transpose(..., "element").values for v in ELEMENT_VARIABLES)
    if bx.ndim != 1:
        return None  # a grid of seats: the figure draws one
    return np.stack([bx, bz], axis=-1), np.stack([sx, sz], axis=-1)


def _draw_elements(fig, ax, eq_ds: xr.Dataset, body: np.ndarray, base: np.ndarray, strains: np.ndarray):
    """The foam elements coloured by strain, the skin line and the profile depth at each element."""
    from matplotlib.collections import LineCollection

    q = eq_ds["q"].values
    nb = eq_ds.sizes["element_bottom"]
    vmax = max(float(np.nanmax(strains)), 0.05)
    lc = LineCollection(np.stack([body, base], axis=1), cmap="viridis", lw=4.0, zorder=3)
    lc.set_array(np.clip(strains, 0, None))
    lc.set_clim(0, vmax)
    ax.add_collection(lc)
    out = strains <= 0
    if out.any():
        ax.plot(body[out, 0], body[out, 1], "x", color="0.5", ms=5, label="element out of contact")
    ax.plot(body[:, 0], body[:, 1], ".", color="0.2", ms=4, zorder=4)
    # the profile depth: the skin point's foot on its segment axis (femur for the bottom elements,
    # torso for the back), i.e. the skin point projected onto the axis through the hip B
    hip = q[:2]
    axis_dir = np.concatenate(
        [
            np.tile([np.cos(q[3]), np.sin(q[3])], (nb, 1)),
            np.tile([np.cos(q[2]), np.sin(q[2])], (len(body) - nb, 1)),
        ]
    )
    axis_pts = hip + np.sum((body - hip) * axis_dir, axis=1)[:, None] * axis_dir
    for a_pt, p_pt in zip(axis_pts, body, strict=True):
        ax.plot([a_pt[0], p_pt[0]], [a_pt[1], p_pt[1]], color="0.7", lw=0.8, zorder=2)
    ax.plot(body[:nb, 0], body[:nb, 1], color="0.5", lw=0.8, zorder=2)
    ax.plot(body[nb:, 0], body[nb:, 1], color="0.5", lw=0.8, zorder=2)
    ax.plot([], [], color="0.5", lw=0.8, label="skin line (profile depth)")
    cb = fig.colorbar(lc, ax=ax, shrink=0.7, pad=0.02)
    cb.set_label("foam strain (compression)")


def _posture_text(eq_ds: xr.Dataset, strains: np.ndarray) -> str:
    q = eq_ds["q"].values
    nb = eq_ds.sizes["element_bottom"]
    deg = np.rad2deg(q[2:])
    bodies = [str(b) for b in eq_ds["segment"].values] if "segment" in eq_ds.coords else ["θ₁", "θ₂", "θ₃"]
    return "\n".join(
        [
            f"H-point (hip) x, z = {q[0] * 1e3:.1f}, {q[1] * 1e3:.1f} mm",
            "angles " + ", ".join(f"{n} {d:.2f}°" for n, d in zip(bodies, deg, strict=False)),
            f"floor force = {float(eq_ds['floor_force']):.1f} N",
            f"bottom strains {strains[:nb].min():.3f}…{strains[:nb].max():.3f}, "
            f"Σ F = {float(eq_ds['force_bottom'].sum()):.0f} N",
            f"back strains {strains[nb:].min():.3f}…{strains[nb:].max():.3f}, "
            f"Σ F = {float(eq_ds['force_back'].sum()):.0f} N",
            f"stable: {bool(eq_ds['stable'])}, plausible: {bool(eq_ds['plausible'])}",
        ]
    )


def plot_posture(eq_ds: xr.Dataset, path: str | Path, title: str | None = None) -> Path:
    """The static equilibrium posture (one seat): stick figure, centres of mass, seat lines, floor
    pan and the foam elements coloured by strain.

    ``eq_ds``: an ``analysis.kind = "equilibrium"`` result of one seat. The elements are drawn
    from its ``element_body_*`` / ``element_base_*`` end points (none when it has no such
    variables).
    """
    plt = pyplot()
    pts = eq_ds["points"]
    pxz = points_by_letter(pts)
    geo = seat_geometry(eq_ds)
    fig, ax = plt.subplots(figsize=(8.2, 5.9))
    x_lim, z_lim = _window(pts.values)
    _draw_seat(ax, geo, x_lim, z_lim)
    strains = np.concatenate([eq_ds["strain_bottom"].values, eq_ds["strain_back"].values])
    ends = element_points(eq_ds)
    if ends is not None:
        _draw_elements(fig, ax, eq_ds, *ends, strains)
    _stick(
        ax, pxz, color="black", lw=2.4, marker="o", ms=6, mfc="white", zorder=5, label="torso, femur, shin"
    )
    gx = np.array([pxz[g] for g in ("G1", "G2", "G3") if g in pxz])
    ax.plot(gx[:, 0], gx[:, 1], "P", color="tab:red", ms=9, zorder=6, label="centres of mass")
    for p, off in zip(STICK_POINTS, ((-14, 6), (-14, -14), (6, 6), (6, -12)), strict=True):
        ax.annotate(STICK_NAMES[p], pxz[p], textcoords="offset points", xytext=off, fontsize=9, weight="bold")
    ax.text(
        0.98,
        0.98,
        _posture_text(eq_ds, strains),
        transform=ax.transAxes,
        ha="right",
        va="top",
        fontsize=8,
        bbox=dict(boxstyle="round", fc="white", ec="0.7"),
    )
    ax.plot([], [], color="0.25", lw=2, label="seat pan, seat back, floor pan")
    ax.plot([], [], color="0.6", lw=0.8, ls="--", label="free foam surface")
    _finish_geometry_axes(ax, x_lim, z_lim)
    ax.set_title(title or "Seat-occupant static equilibrium (seat frame)", fontsize=10)
    fig.legend(*ax.get_legend_handles_labels(), loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return save_png(fig, path)
