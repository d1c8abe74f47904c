"""The seat-occupant model's own analyses: equilibria (warm-started along the grid), the
equilibrium and modes Datasets and a transient time history."""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from ..engine import G, Harmonic
from ..foam import FoamParams
from ..io import ConfigError, Key, RunSpec, coords_for, nonneg, positive, unflatten, variable
from ..setups import point_values
from ._model import SeatOccupant
from ._settle import EquilibriumError
from ._setup_config import excitation_axis, point_dicts, seat_model
from ._setup_results import (
    MODE_SCALE,
    MOTIONS,
    coordinate_coords,
    element_coords,
    element_end_points,
    mode_labels,
    mode_motions,
    mode_point_shapes,
    motion_coords,
    point_coords,
    posture_variables,
    q_units,
    segment_angles_deg,
    segment_coords,
)
from ._statics import EquilibriumReport, impulse_frequencies, linear_modes, seat_equilibrium, undamped_variant

VARIANTS = ("elastic", "viscoelastic")

TRANSIENT_KEYS = {
    "freq_hz": Key("float", 6.25, "Hz", positive, "> 0", "excitation frequency"),
    "duration": Key("float", 5.0, "s", positive, "> 0", "simulated time"),
    "sample_rate": Key("float", 200.0, "Hz", positive, "> 0", "output samples per second"),
    "conservative": Key("bool", False, "", doc="undamped elastic variant, no excitation (energy check)"),
    "initial_speed": Key("float", 0.0, "m/s", nonneg, ">= 0", "random velocity kick on the constraint"),
}


def _point_dicts(spec: RunSpec, include_accel: bool) -> tuple[dict, list[dict]]:
    """(grid, per-point parameter dicts) of the run, with or without the excitation level."""
    names = [k for k in spec.params if include_accel or k != "accel_g"]
    grid, values = point_values(spec, names)
    return grid, point_dicts(values)


def _describe(point: dict, grid: dict) -> str:
    if not grid:
        return "the configured seat"
    return "grid point " + ", ".join(f"{k} = {point[k]:g}" for k in grid)


def equilibria(spec: RunSpec, foam: FoamParams, points: list[dict], grid: dict, strict: bool):
    """Equilibrium reports per grid point, warm-started along the grid (parameter continuation).

    Each point starts Newton from the previous point's equilibrium; where that fails (a fold of
    the branch, or the first point) it settles from the generic posture instead. With ``strict``
    any failure raises a ConfigError naming the point; otherwise failed points are None.
    """
    reports: list[EquilibriumReport | None] = []
    prev = None
    for p in points:
        model = seat_model(p, spec.extra, foam)
        rep, err = None, None
        attempts = ([(prev, False)] if prev is not None else []) + [(None, True)]
        for q0, settle_first in attempts:
            try:
                rep = seat_equilibrium(model, q0, settle_first=settle_first)
                break
            except EquilibriumError as e:
                err = e
        if rep is None:
            if strict:
                raise ConfigError(f"seat equilibrium at {_describe(p, grid)}: {err}") from None
            try:  # report the unchecked result so the user sees what failed
                rep = seat_equilibrium(model, None, settle_first=True, raise_on_failure=False)
            except EquilibriumError:
                rep = None
        else:
            prev = rep.q
        reports.append(rep)
    return reports


def _models_at_equilibrium(spec, foam, points, reports) -> SeatOccupant:
    axis = excitation_axis(spec)
    models = [seat_model(p, spec.extra, foam, r.q, axis) for p, r in zip(points, reports, strict=True)]
    return jax.tree.map(lambda *xs: jnp.stack(xs), *models)


def _equilibrium_dataset(spec: RunSpec, foam: FoamParams) -> xr.Dataset:
    grid, points = _point_dicts(spec, include_accel=False)
    reports = equilibria(spec, foam, points, grid, strict=len(points) == 1)
    model = seat_model(points[0], spec.extra, foam)  # names and sizes (coordinates, points)
    nb, nk = spec.extra["elements"]["bottom"], spec.extra["elements"]["back"]
    nq, npt = model.n_q, len(model.point_names)
    g = tuple(grid)

    def stack(fn, shape, dtype=float):
        out = np.full((len(points), *shape), np.nan if dtype is float else False, dtype=dtype)
        for i, r in enumerate(reports):
            if r is not None:
                out[i] = fn(r)
        return unflatten(out, grid)

    q = stack(lambda r: r.q, (nq,))
    ends = np.full((len(points), nb + nk, 4), np.nan)
    for i, (p, r) in enumerate(zip(points, reports, strict=True)):
        if r is not None:
            ends[i] = element_end_points(seat_model(p, spec.extra, foam), r.q)
    data = {
        "q": variable(
            (*g, "coordinate"),
            q,
            q_units(model),
            "static equilibrium coordinates in SI units (per coordinate: coordinate_units): the "
            "H-point (xi, zeta) in the seat frame and the body angles from +x",
        ),
        **posture_variables(g, q, stack, unflatten(ends, grid)),
        "strain_bottom": variable(
            (*g, "element_bottom"), stack(lambda r: r.strains[:nb], (nb,)), "1", "seat-bottom foam strains"
        ),
        "strain_back": variable(
            (*g, "element_back"), stack(lambda r: r.strains[nb:], (nk,)), "1", "seat-back foam strains"
        ),
        "force_bottom": variable(
            (*g, "element_bottom"), stack(lambda r: r.forces[:nb], (nb,)), "N", "seat-bottom element forces"
        ),
        "force_back": variable(
            (*g, "element_back"), stack(lambda r: r.forces[nb:], (nk,)), "N", "seat-back element forces"
        ),
        "floor_force": variable(g, stack(lambda r: r.floor_force, ()), "N", "floor normal force on the foot"),
        "constraint_multiplier": variable(
            g, stack(lambda r: r.lam, ()), "N", "lambda (force = lambda*grad phi)"
        ),
        "residual": variable(g, stack(lambda r: r.residual, ()), "N", "norm of the equilibrium equations"),
        "points": variable(
            (*g, "point", "axis"), stack(lambda r: r.points, (npt, 2)), "m", "body points in the seat frame"
        ),
        "stable": variable(
            g,
            stack(lambda r: r.stable, (), bool),
            "1",
            "reduced stiffness on the constraint tangent space > 0",
        ),
        "plausible": variable(
            g, stack(lambda r: r.plausible, (), bool), "1", "plausibility checks (see the docs: model/seat)"
        ),
        "converged": variable(
            g,
            stack(lambda r: r.converged, (), bool),
            "1",
            "Newton residual below 1e-10 of the weight plus the joint stiffnesses",
        ),
    }
    coords = {
        **coords_for(grid, spec.units),
        **coordinate_coords(model),
        **segment_coords(model),
        "element_bottom": xr.Variable("element_bottom", np.arange(1, nb + 1)),
        "element_back": xr.Variable("element_back", np.arange(1, nk + 1)),
        **element_coords(nb, nk),
        **point_coords(model),
        "axis": xr.Variable("axis", ["x", "z"]),
    }
    return xr.Dataset(data, coords=coords)


def _mode_arrays(models: list[SeatOccupant], reports: list[EquilibriumReport], good: list[bool]):
    """Per grid point and variant: frequencies and impulse frequencies (Hz), q shapes, point
    displacements and motion scores of the modes (see ``_seat_results``); NaN where
    ``good`` is false (no plausible equilibrium)."""
    m0 = models[0]
    n, nq, npt, nm = len(models), m0.n_q, len(m0.point_names), m0.n_q - 1
    freqs, impulse = np.full((n, 2, nm), np.nan), np.full((n, 2, nm), np.nan)
    shapes = np.full((n, 2, nq, nm), np.nan)
    disp = np.full((n, 2, nm, npt, 2), np.nan)
    scores = np.full((n, 2, nm, len(MOTIONS)), np.nan)
    for i, (model, r) in enumerate(zip(models, reports, strict=True)):
        if not good[i]:
            continue
        for j, v in enumerate(VARIANTS):
            f, sh = linear_modes(model, r.equilibrium, v)
            freqs[i, j] = np.asarray(f)
            disp[i, j], shapes[i, j] = mode_point_shapes(model, r.q, sh)
            scores[i, j] = mode_motions(model, disp[i, j], shapes[i, j])
            fi = impulse_frequencies(model, r.equilibrium, v)
            impulse[i, j, : min(len(fi), nm)] = fi[:nm]
    return freqs, impulse, shapes, disp, scores


def _modes_dataset(spec: RunSpec, foam: FoamParams) -> xr.Dataset:
    grid, points = _point_dicts(spec, include_accel=False)
    reports = equilibria(spec, foam, points, grid, strict=len(points) == 1)  # a grid flags points
    good = [r is not None and r.converged and r.stable and r.plausible for r in reports]
    models = [
        seat_model(p, spec.extra, foam, q_guess=r.q if ok else None)
        for p, r, ok in zip(points, reports, good, strict=True)
    ]
    m0 = models[0]
    nm = m0.n_q - 1
    freqs, impulse, shapes, disp, scores = _mode_arrays(models, reports, good)
    g = tuple(grid)
    nan_q, nan_pts = np.full(m0.n_q, np.nan), np.full((len(m0.point_names), 2), np.nan)
    q = np.stack([r.q if ok else nan_q for r, ok in zip(reports, good, strict=True)])
    scale = f"scaled so the point that moves most moves {MODE_SCALE:g} m; largest point component positive"
    data = {
        "natural_frequency": variable(
            (*g, "variant", "mode"),
            unflatten(freqs, grid),
            "Hz",
            "undamped linearized natural frequency on the constraint tangent space",
        ),
        "impulse_frequency": variable(
            (*g, "variant", "mode"),
            unflatten(impulse, grid),
            "Hz",
            "natural frequency from the impulse response of the undamped system (FFT peaks)",
        ),
        "mode_label": variable(
            (*g, "variant", "mode"),
            unflatten(mode_labels(scores), grid),
            "",
            "dominant motion of the mode (largest of mode_motion; see the docs: model/seat_results)",
        ),
        "mode_displacement": variable(
            (*g, "variant", "mode", "point", "axis"),
            unflatten(disp, grid),
            "m",
            f"mode shape as body-point displacements (seat frame), {scale}",
        ),
        "mode_rotation": variable(
            (*g, "variant", "mode", "segment"),
            unflatten(np.rad2deg(np.moveaxis(shapes[:, :, 2:], 2, 3)), grid),
            "deg",
            f"body rotations of the mode shape, {scale}",
        ),
        "mode_motion": variable(
            (*g, "variant", "mode", "motion"),
            unflatten(scores, grid),
            "m",
            "displacement each candidate motion gives a body point in the mode (the label is the largest)",
        ),
        "mode_shape": variable(
            (*g, "variant", "coordinate", "mode"),
            unflatten(shapes, grid),
            q_units(m0),
            f"mode shapes in q (per coordinate: coordinate_units), {scale}",
        ),
        "q": variable((*g, "coordinate"), unflatten(q, grid), q_units(m0), "equilibrium (SI units)"),
        "points": variable(
            (*g, "point", "axis"),
            unflatten(
                np.stack([r.points if ok else nan_pts for r, ok in zip(reports, good, strict=True)]), grid
            ),
            "m",
            "equilibrium body points in the seat frame",
        ),
        "equilibrium_ok": variable(
            g, unflatten(np.asarray(good), grid), "1", "a converged, stable, plausible equilibrium (else NaN)"
        ),
        "segment_angle": variable(
            (*g, "segment"), unflatten(segment_angles_deg(q), grid), "deg", "equilibrium body angles from +x"
        ),
    }
    coords = {
        **coords_for(grid, spec.units),
        "variant": xr.Variable("variant", list(VARIANTS)),
        "mode": xr.Variable("mode", np.arange(1, nm + 1)),
        **coordinate_coords(m0),
        **segment_coords(m0),
        **point_coords(m0),
        "axis": xr.Variable("axis", ["x", "z"]),
        **motion_coords(),
    }
    ds = xr.Dataset(data, coords=coords)
    ds["variant"].attrs["long_name"] = (
        "elastic: foam polynomial only; viscoelastic: plus the instantaneous Prony modulus"
    )
    return ds


@eqx.filter_jit
def _transient_arrays(model: SeatOccupant, eq, drive: Harmonic, y0, ts, rtol, atol):
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(lambda t, y, a: model.vector_field(t, y, drive, eq)),
        diffrax.Tsit5(),
        0.0,
        ts[-1],
        1e-3,
        y0,
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
        max_steps=2_000_000,
        throw=False,
    )

    def per_time(t, y):
        q, qd, s = model.unpack(y, eq)
        zdd, xdd = model.base_accelerations(drive, t)
        qdd, lam, _, kin = model.accelerations(q, qd, s, zdd, xdd=xdd)
        return dict(
            q=q,
            points=model.points(q),
            constraint=kin.phi,
            floor_force=lam * model.floor_normal_factor(q),
            kinetic=model.kinetic_energy(q, qd),
            gravity=model.gravity_energy(q),
            foam=model.foam_energy(q) + model.joint_energy(q),  # neck and pin springs (0 without)
            strains=kin.eps,
        )

    return jax.vmap(per_time)(ts, sol.ys), sol.result == diffrax.RESULTS.successful


def _transient_dataset(spec: RunSpec, foam: FoamParams) -> xr.Dataset:
    grid, points = _point_dicts(spec, include_accel=True)
    if len(points) != 1:
        raise ConfigError("analysis.kind = 'transient' takes one seat and one level; remove the list values")
    p = points[0]
    tr = spec.sections["transient"]
    rep = equilibria(spec, foam, [p], {}, strict=True)[0]
    model = seat_model(p, spec.extra, foam, rep.q, excitation_axis(spec))
    accel = p["accel_g"] * G
    if tr["conservative"]:
        model = undamped_variant(model, "elastic")
        accel = 0.0
    eq = model.prepare()
    y0 = model.initial_state(eq)
    if tr["initial_speed"] > 0:  # a velocity kick on the constraint tangent space
        basis = np.asarray(model.tangent_basis(eq.q))
        v = basis @ np.random.default_rng(0).standard_normal(basis.shape[1])
        y0 = y0.at[model.n_q : 2 * model.n_q].set(tr["initial_speed"] * v / np.linalg.norm(v))
    n = int(round(tr["duration"] * tr["sample_rate"])) + 1
    ts = jnp.linspace(0.0, tr["duration"], n)
    drive = Harmonic(jnp.asarray(tr["freq_hz"]), jnp.asarray(accel))
    st = spec.steady_state
    arr, ok = _transient_arrays(model, eq, drive, y0, ts, st["rtol"], st["atol"])
    arr = {k: np.asarray(v) for k, v in arr.items()}
    if not bool(ok):
        for v in arr.values():
            v[...] = np.nan
    nb = spec.extra["elements"]["bottom"]
    t = ("time",)
    data = {
        "q": variable((*t, "coordinate"), arr["q"], q_units(model), "generalized coordinates (SI units)"),
        "segment_angle": variable(
            (*t, "segment"), segment_angles_deg(arr["q"]), "deg", "body angles from +x (seat frame)"
        ),
        "points": variable((*t, "point", "axis"), arr["points"], "m", "body points in the seat frame"),
        "constraint_residual": variable(
            t, arr["constraint"], "m", "floor-pan constraint phi (0 on the floor)"
        ),
        "floor_force": variable(t, arr["floor_force"], "N", "floor normal force on the foot"),
        "kinetic_energy": variable(t, arr["kinetic"], "J", "kinetic energy relative to the seat frame"),
        "gravity_energy": variable(t, arr["gravity"], "J", "g * sum m y_G (seat frame)"),
        "foam_energy": variable(
            t, arr["foam"], "J", "elastic energy stored in the foam elements (and the neck and pin springs)"
        ),
        "total_energy": variable(
            t, arr["kinetic"] + arr["gravity"] + arr["foam"], "J", "kinetic + gravity + foam elastic"
        ),
        "strain_bottom": variable((*t, "element_bottom"), arr["strains"][:, :nb], "1", "seat-bottom strains"),
        "strain_back": variable((*t, "element_back"), arr["strains"][:, nb:], "1", "seat-back strains"),
        "base_displacement": variable(
            t, np.asarray(jax.vmap(drive.displacement)(ts)), "m", f"{model.excitation_axis}(t)"
        ),
    }
    coords = {
        "time": xr.Variable("time", np.asarray(ts), {"units": "s"}),
        **coordinate_coords(model),
        **segment_coords(model),
        **point_coords(model),
        "axis": xr.Variable("axis", ["x", "z"]),
        "element_bottom": xr.Variable("element_bottom", np.arange(1, nb + 1)),
        "element_back": xr.Variable("element_back", np.arange(1, spec.extra["elements"]["back"] + 1)),
    }
    ds = xr.Dataset(data, coords=coords)
    ds.attrs["solver_ok"] = int(bool(ok))
    return ds
