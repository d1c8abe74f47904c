"""Figure of a modes result: natural frequencies per mode and variant, and, where the result has
body-point mode shapes (the seat), each mode drawn over the equilibrium stick figure."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ._common import STICK_NAMES, points_by_letter, pyplot, save_png

DRAWN_MOTION = 0.08  # m: the largest point displacement of a shape as drawn


def _first_point(da: xr.DataArray, keep: tuple[str, ...]) -> xr.DataArray:
    for d in [d for d in da.dims if d not in keep]:
        da = da.isel({d: 0})
    return da


def _bars(ax, ds: xr.Dataset) -> None:
    fn = _first_point(ds["natural_frequency"], ("variant", "mode"))
    variants = [str(v) for v in fn["variant"].values] if "variant" in fn.dims else [""]
    labels = _first_point(ds["mode_label"], ("variant", "mode")) if "mode_label" in ds else None
    modes = fn["mode"].values
    width = 0.8 / len(variants)
    for k, v in enumerate(variants):
        vals = fn.sel(variant=v).values if v else fn.values
        x = np.arange(len(modes)) + (k - (len(variants) - 1) / 2) * width
        bars = ax.bar(x, vals, width, label=v or None)
        text = [f"{f:.2f}" for f in vals]
        if labels is not None:
            lab = labels.sel(variant=v).values if v else labels.values
            text = [f"{t}\n{b}" for t, b in zip(text, lab, strict=True)]
        ax.bar_label(bars, labels=text, fontsize=7)
    ax.set_xticks(np.arange(len(modes)), [str(m) for m in modes])
    ax.set_xlabel("mode")
    ax.set_ylabel("natural frequency (Hz)")
    ax.set_ylim(0, 1.3 * float(np.nanmax(fn.values)))
    ax.grid(alpha=0.3, axis="y")
    if variants != [""]:
        ax.legend(fontsize=8, loc="upper left")


def _shape_panel(ax, eq: dict, disp: dict, title: str) -> None:
    """The equilibrium stick figure (grey) and the shape at ± the drawn scale."""
    stick = [p for p in STICK_NAMES if p in eq]
    x0 = np.array([eq[p] for p in stick])
    d = np.array([disp[p] for p in stick])
    big = np.nanmax(np.linalg.norm(np.array(list(disp.values())), axis=-1))
    s = DRAWN_MOTION / big if np.isfinite(big) and big > 0 else 0.0
    ax.plot(x0[:, 0], x0[:, 1], color="0.6", lw=2.0, marker="o", ms=4, label="equilibrium")
    for sign, color in ((1, "tab:red"), (-1, "tab:blue")):
        xy = x0 + sign * s * d
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            color=color,
            lw=1.4,
            marker="o",
            ms=3,
            label=f"{'+' if sign > 0 else '−'} shape",
        )
    for p, xy in zip(stick, x0, strict=True):
        ax.annotate(STICK_NAMES[p], xy, textcoords="offset points", xytext=(4, 4), fontsize=7, color="0.35")
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x (m)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(alpha=0.3)


def plot_modes(ds: xr.Dataset, path: str | Path, title: str | None = None) -> Path:
    """Natural frequencies per mode (bars, labelled with the dominant motion where the result
    has one) and, with ``mode_displacement`` and ``points``, each mode shape of the last variant
    (the viscoelastic one for the seat) drawn at ±8 cm over the equilibrium; grids: the first point."""
    plt = pyplot()
    shapes = "mode_displacement" in ds and "points" in ds
    if not shapes:
        fig, ax = plt.subplots(figsize=(7, 4.2))
        _bars(ax, ds)
        ax.set_title(title or "natural frequencies", fontsize=10)
        fig.tight_layout()
        return save_png(fig, path)
    n = ds.sizes["mode"]
    fig = plt.figure(figsize=(max(8.0, 2.6 * n), 6.4))
    grid = fig.add_gridspec(2, n, height_ratios=(1.0, 1.0))
    _bars(fig.add_subplot(grid[0, :]), ds)
    disp = _first_point(ds["mode_displacement"], ("variant", "mode", "point", "axis"))
    variant = str(disp["variant"].values[-1]) if "variant" in disp.dims else ""
    if variant:
        disp = disp.sel(variant=variant)
    fn = _first_point(ds["natural_frequency"], ("variant", "mode"))
    fn = fn.sel(variant=variant) if variant else fn
    lab = _first_point(ds["mode_label"], ("variant", "mode")) if "mode_label" in ds else None
    lab = lab.sel(variant=variant) if (lab is not None and variant) else lab
    eq = points_by_letter(_first_point(ds["points"], ("point", "axis")))
    axes = []
    for k in range(n):
        ax = fig.add_subplot(grid[1, k], sharex=axes[0] if axes else None, sharey=axes[0] if axes else None)
        name = f"mode {int(fn['mode'].values[k])}: {float(fn.values[k]):.2f} Hz"
        if lab is not None:
            name += f"\n{lab.values[k]}"
        _shape_panel(ax, eq, points_by_letter(disp.isel(mode=k)), name)
        axes.append(ax)
    axes[0].set_ylabel("z (m)", fontsize=8)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    shown = f"shapes: {variant} variant, drawn at {DRAWN_MOTION * 100:g} cm largest point motion"
    fig.suptitle((title or "natural frequencies and mode shapes") + f"\n{shown}", fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return save_png(fig, path)
