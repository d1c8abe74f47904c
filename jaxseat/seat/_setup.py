"""``model = "seat_occupant"``: the planar seat-occupant model's setup (config, models at their
static equilibria, its analyses and the layout of its frequency responses)."""

from __future__ import annotations

import time
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from ..io import ConfigError, ModelSection, RunSpec, unflatten, variable
from ..setups import (
    SEATED_PERSON_KEYS,
    Address,
    FoamModelSetup,
    foam_from_spec,
    model_parameters,
    point_values,
    register_setup,
)
from ._model import SeatOccupant, output_names, output_units
from ._plot_geometry import plot_posture
from ._setup_analyses import (
    TRANSIENT_KEYS,
    _equilibrium_dataset,
    _models_at_equilibrium,
    _modes_dataset,
    _transient_dataset,
    equilibria,
)
from ._setup_config import (
    OCCUPANT_GROUPS,
    OCCUPANT_KEYS,
    SEAT_KEYS,
    SEGMENTS,
    excitation_axis,
    parse_seat,
    point_dicts,
    seat_addresses,
    seat_model,
)
from ._setup_extensions import derived_attrs
from ._setup_results import SEGMENT_OF, coordinate_coords, point_coords, q_units, segment_coords

POINT_LABELS = ("A", "B", "C", "D")  # neck, hip, knee, foot (see _seat_results.POINT_NAMES)
# outputs stored as <name>, <name>_phase (head_x with a head)
RELATIVE_OUTPUTS = ("hip_x", "hip_z", "neck_x", "head_x")


@eqx.filter_jit
def _equilibrium_points(models: SeatOccupant):
    return jax.vmap(lambda m: m.points(m.q_guess))(models)


def _amp_phase(z):
    return np.abs(z), np.angle(z)


def _relative(coeffs, z1, d3, idx: dict, specs) -> dict:
    """Per-harmonic amplitude and phase of outputs (name, output, absolute, unit, description);
    an absolute output (along the excitation axis) adds the base motion to harmonic 1."""
    dh = (*d3, "harmonic")
    data = {}
    for name, out, absolute, unit, desc in specs:
        c = coeffs[..., idx[out], 1:].copy()
        if absolute:
            c[..., 0] += z1
        a, ph = _amp_phase(c)
        if unit == "deg":  # angles in degrees, as in the rest of the results
            a = np.rad2deg(a)
        data[name] = variable(dh, a, unit, f"peak amplitude of harmonic h: {desc}")
        data[f"{name}_phase"] = variable(
            dh, ph, "rad", f"phase of harmonic h, x ~ A cos(h w t + phase): {desc}"
        )
    return data


def _harmonic_variables(coeffs, z1, d3, idx: dict, axis: str = "z") -> dict:
    """hip_x, hip_z, neck_x (relative) and neck_z (absolute) per harmonic, with phases; with a
    head head_x (relative), head_z (absolute) and head_angle, with a pivoting back back_angle.

    Under a fore-aft excitation (``axis = "x"``) every x output is relative to the seat (the
    seat frame moves fore-aft) and the z outputs are absolute (= relative: no vertical base motion).
    """
    if axis == "x":
        return _relative(coeffs, z1, d3, idx, _fore_aft_specs(idx))
    specs = [
        ("hip_x", "hip_x", False, "m", "H-point fore-aft displacement relative to the seat"),
        ("hip_z", "hip_z", False, "m", "H-point vertical displacement relative to the seat"),
        (
            "neck_x",
            "neck_x",
            False,
            "m",
            "neck-point fore-aft displacement (absolute = relative: the base moves vertically)",
        ),
        ("neck_z", "neck_z", True, "m", "neck-point absolute vertical motion"),
    ]
    if "head_x" in idx:
        specs += [
            (
                "head_x",
                "head_x",
                False,
                "m",
                "head centre-of-mass fore-aft displacement (absolute = relative)",
            ),
            ("head_z", "head_z", True, "m", "head centre-of-mass absolute vertical motion"),
            ("head_angle", "theta_head", False, "deg", "head angle theta_head about its equilibrium"),
        ]
    if "theta_back" in idx:
        specs.append(("back_angle", "theta_back", False, "deg", "seat-back angle about its equilibrium"))
    return _relative(coeffs, z1, d3, idx, specs)


def _fore_aft_specs(idx: dict) -> list:
    """The specs of ``_harmonic_variables`` under a fore-aft base excitation."""
    rel = "relative to the seat (the base moves fore-aft)"
    specs = [
        ("hip_x", "hip_x", False, "m", "H-point fore-aft displacement relative to the seat"),
        ("hip_z", "hip_z", False, "m", "H-point vertical displacement relative to the seat"),
        ("neck_x", "neck_x", False, "m", f"neck-point fore-aft displacement {rel}"),
        ("neck_z", "neck_z", False, "m", "neck-point vertical motion (absolute = relative)"),
    ]
    if "head_x" in idx:
        specs += [
            ("head_x", "head_x", False, "m", f"head centre-of-mass fore-aft displacement {rel}"),
            ("head_z", "head_z", False, "m", "head centre-of-mass vertical motion (absolute = relative)"),
            ("head_angle", "theta_head", False, "deg", "head angle theta_head about its equilibrium"),
        ]
    if "theta_back" in idx:
        specs.append(("back_angle", "theta_back", False, "deg", "seat-back angle about its equilibrium"))
    return specs


# Per excitation axis: the in-line and cross-axis seat-to-head names, the force output, the apparent
# mass's name and its description, the base-motion symbol.
_AXES = {
    "z": (
        "sth_vertical",
        "sth_fore_aft",
        "force_z",
        "apparent_mass",
        "vertical force of seat and floor",
        "z",
    ),
    "x": (
        "sth_fore_aft",
        "sth_vertical",
        "force_x",
        "apparent_mass_fore_aft",
        "fore-aft force of seat, back and floor",
        "x_b",
    ),
}


def _axis_ratios(coeffs, b1, bdd1, idx: dict, axis: str) -> list:
    """(name, numerator, denominator, unit, description) of the ratios under a base excitation along
    ``axis`` (base motion b, harmonic 1 ``b1``, its acceleration ``bdd1``): the in-line seat-to-head
    transmissibility (absolute: plus the base motion), the cross-axis one, the apparent mass along the
    axis (the cross-axis force would be a cross quantity: left out) and, with a head, the neck's."""
    head = "head_x" in idx
    where = "head centre of mass" if head else "neck"
    inline, cross, force, am, am_doc, sym = _AXES[axis]
    ax, cx = ("z", "x") if axis == "z" else ("x", "z")
    point = ("head_" if head else "neck_") + ax
    other = ("head_" if head else "neck_") + cx
    label = "seat-to-head" if axis == "z" else "seat-to-head fore-aft"
    ratios = [
        (inline, coeffs[..., idx[point], 1] + b1, b1, "1",
         f"{label} transmissibility |A_{where},{ax}| / |{sym}| (harmonic 1)"),
        (cross, coeffs[..., idx[other], 1], b1, "1",
         f"cross-axis transmissibility |A_{where},{cx}| / |{sym}|"),
        (am, coeffs[..., idx[force], 1], bdd1, "kg",
         f"{am_doc} on the occupant / {'base' if axis == 'z' else 'fore-aft base'} acceleration"),
    ]  # fmt: skip
    if head:
        neck = "seat-to-neck" if axis == "z" else "seat-to-neck fore-aft"
        ratios.append(
            (f"{inline}_neck", coeffs[..., idx["neck_" + ax], 1] + b1, b1, "1",
             f"{neck} transmissibility |A_neck,{ax}| / |{sym}| (harmonic 1)")
        )  # fmt: skip
    return ratios


def _ratio_variables(coeffs, z1, zdd1, d3, idx: dict, axis: str = "z") -> dict:
    """Transmissibilities, apparent mass, point motions and segment angles (harmonic 1).

    The seat-to-head transmissibility is taken at the head's centre of mass with a head, else
    at the neck point (the paper's); with a head the neck's is kept as ``sth_vertical_neck``.
    Under a fore-aft excitation (``axis = "x"``, ``z1``/``zdd1`` then the fore-aft base motion) the
    names follow the axis (``_axis_ratios``) and the point motions are absolute along x."""
    ratios = _axis_ratios(coeffs, z1, zdd1, idx, axis)
    return _ratio_data(coeffs, z1, d3, idx, ratios, 1 if axis == "z" else 0)


def _ratio_data(coeffs, b1, d3, idx: dict, ratios: list, along: int) -> dict:
    """The ratios, and the point motions and angles (harmonic 1); ``b1`` the base displacement
    phasor, along point axis ``along`` (0: x, 1: z), added to make the point motions absolute."""
    data = {}
    for name, num, den, unit, desc in ratios:
        val = num / den
        data[name] = variable(d3, np.abs(val), unit, desc)
        data[f"{name}_phase"] = variable(d3, np.angle(val), "rad", f"phase of {name} relative to the base")
    pair = lambda a, b: coeffs[..., [idx[a], idx[b]], 1]  # noqa: E731
    pts = np.stack(
        [
            pair("neck_x", "neck_z"),
            pair("hip_x", "hip_z"),
            pair("knee_x", "knee_z"),
            pair("foot_x", "foot_z"),
        ],
        -2,
    )
    pts[..., along] += b1[..., None]  # absolute motion along the excitation
    a, ph = _amp_phase(pts)
    other = "x relative = absolute" if along == 1 else "z relative = absolute"
    data["point_motion"] = variable(
        (*d3, "point", "axis"),
        a,
        "m",
        f"harmonic-1 amplitude of the neck, hip, knee and foot (absolute {'xz'[along]}; {other})",
    )
    data["point_motion_phase"] = variable(
        (*d3, "point", "axis"), ph, "rad", "harmonic-1 phase of the neck, hip, knee and foot"
    )
    a, ph = _amp_phase(coeffs[..., [i for n, i in idx.items() if n in SEGMENT_OF], 1])
    data["angle"] = variable(
        (*d3, "segment"), np.rad2deg(a), "deg", "harmonic-1 amplitude of the body angles"
    )
    data["angle_phase"] = variable((*d3, "segment"), ph, "rad", "harmonic-1 phase of the segment angles")
    return data


def _models_with_failures(spec, foam, points, reports) -> SeatOccupant:
    """Models of a grid where some points have no plausible equilibrium: those get a NaN
    ``q_guess``, which the steady-state solvers flag at once (status "nonfinite", NaN results)."""
    ok = [r is not None and r.converged and r.stable and r.plausible for r in reports]
    if not any(ok):
        raise ConfigError(
            "seat equilibrium: no grid point has a stable, plausible static equilibrium; check the "
            "seat and occupant values (run analysis.kind = 'equilibrium' on the grid to see each point)"
        )
    n_q = next(len(r.q) for r, good in zip(reports, ok, strict=True) if good)
    qs = [r.q if good else np.full(n_q, np.nan) for r, good in zip(reports, ok, strict=True)]
    axis = excitation_axis(spec)
    models = [seat_model(p, spec.extra, foam, q, axis) for p, q in zip(points, qs, strict=True)]
    return jax.tree.map(lambda *xs: jnp.stack(xs), *models)


class SeatSetup(FoamModelSetup):
    """The seat-occupant model (``SeatOccupant``): frequency response
    about the static equilibrium, equilibrium, linear modes and a transient time history."""

    model: ClassVar[str] = "seat_occupant"
    analyses: ClassVar[tuple[str, ...]] = (
        "frequency_response",
        "equilibrium",
        "modes",
        "transient",
        "ride",
        "seated_person",
    )
    sections: ClassVar[dict[str, dict]] = {"occupant": OCCUPANT_KEYS, "seat": SEAT_KEYS}
    model_class: ClassVar[type] = SeatOccupant
    analysis_sections: ClassVar[dict[str, dict]] = {
        "transient": TRANSIENT_KEYS,
        "seated_person": SEATED_PERSON_KEYS,
    }
    # Chosen by measurement (see the docs: performance).
    steady_defaults: ClassVar[dict] = {"rtol": 1e-7, "atol": 1e-9, "continuation_time_constants": 3.0}
    fold_output: ClassVar[str] = "hip_z"

    def ride_signals(self) -> tuple[tuple[str, str, bool], ...]:
        """H-point (seat), hip fore-aft (backrest) and neck accelerations; seat-frame outputs,
        the frame moving with the floor (vertically, and fore-aft under a fore-aft record)."""
        return (
            ("seat_accel_z", "hip_z", True),
            ("backrest_accel_x", "hip_x", "x"),
            ("neck_accel_z", "neck_z", True),
        )

    def parse(self, cfg: dict) -> ModelSection:
        return parse_seat(cfg)

    def build(self, spec: RunSpec, values: dict[str, np.ndarray]) -> SeatOccupant:
        """Models at their static equilibria (warm-started along the points; strict)."""
        foam = foam_from_spec(spec)
        points = point_dicts({k: values[k] for k in model_parameters(spec)})
        grid = {k: v for k, v in spec.grid.items() if k != "accel_g"}
        # A frequency-response or seated-person grid flags the points without a plausible
        # equilibrium (NaN results, ``equilibrium_ok`` / ``point_ok`` false) instead of failing; one
        # point, or another analysis, raises.
        strict = len(points) == 1 or spec.analysis not in ("frequency_response", "seated_person")
        reports = equilibria(spec, foam, points, grid, strict=strict)
        if strict:
            return _models_at_equilibrium(spec, foam, points, reports)
        return _models_with_failures(spec, foam, points, reports)

    def analyse(self, spec: RunSpec) -> xr.Dataset:
        t0 = time.perf_counter()
        foam = foam_from_spec(spec)
        kinds = {
            "equilibrium": _equilibrium_dataset,
            "modes": _modes_dataset,
            "transient": _transient_dataset,
        }
        if spec.analysis not in kinds:
            raise ConfigError(f"analysis.kind = {spec.analysis!r} does not apply to model = {self.model!r}")
        ds = kinds[spec.analysis](spec, foam)
        ds.attrs["wall_time_s"] = time.perf_counter() - t0
        return ds

    def figure(self, ds: xr.Dataset, path, title: str):
        """An equilibrium result with body points: the posture of its first grid point."""
        if ds.attrs.get("analysis") != "equilibrium" or "points" not in ds:
            return None
        grid = [d for d in ds["points"].dims if d not in ("point", "xz", "coord", "axis")]
        one = ds.isel({d: 0 for d in grid})
        if grid:
            where = ", ".join(f"{d} = {one[d].values}" for d in grid)
            title += f" (the first of {int(np.prod([ds.sizes[d] for d in grid]))} grid points: {where})"
        return plot_posture(one, path, title=title)

    def response_variables(self, spec: RunSpec, grid: dict, coeffs: np.ndarray, accels: np.ndarray, models):
        """The seat's per-output variables (relative hip/neck motion, absolute neck_z,
        transmissibilities, apparent mass, point motions, angles) and its equilibria."""
        d3 = (*grid, "direction", "freq_hz")
        omega = 2 * np.pi * np.asarray(spec.freqs)
        acc = accels[..., None, None]
        shape = coeffs.shape[:-2]
        z1 = np.broadcast_to(1j * acc / omega**2, shape)  # z = -(a/w^2) sin(wt) = (a/w^2) cos(wt + pi/2)
        zdd1 = np.broadcast_to(-1j * acc, shape)  # base acceleration a sin(wt) = a cos(wt - pi/2)
        mgrid = {k: v for k, v in grid.items() if k != "accel_g"}
        ok = np.all(np.isfinite(np.asarray(models.q_guess)), axis=-1)  # see _models_with_failures
        idx = {name: i for i, name in enumerate(models.output_names)}
        axis = excitation_axis(spec)  # z1, zdd1: the base motion along it
        head = _harmonic_variables(coeffs, z1, d3, idx, axis) | _ratio_variables(
            coeffs, z1, zdd1, d3, idx, axis
        )
        mg = tuple(mgrid)
        q_eq = np.asarray(models.q_guess)
        tail = {
            "equilibrium_ok": variable(
                mg,
                unflatten(ok, mgrid),
                "1",
                "a converged, stable, plausible static equilibrium (else the response is NaN)",
            ),
            "q_equilibrium": variable(
                (*mg, "coordinate"), unflatten(q_eq, mgrid), q_units(models), "equilibrium (SI units)"
            ),
            "equilibrium_points": variable(
                (*mg, "all_point", "axis"),
                unflatten(np.asarray(_equilibrium_points(models)), mgrid),
                "m",
                "equilibrium body points (seat frame)",
            ),
        }
        coords = {
            **point_coords(models, "point", POINT_LABELS),
            **point_coords(models, "all_point"),
            "axis": xr.Variable("axis", ["x", "z"]),
            **segment_coords(models),
            **coordinate_coords(models),
        }
        return head, tail, coords

    def result_attrs(self, spec: RunSpec) -> dict:
        """``derived_parameters`` (JSON): every value derived from ``occupant.body``,
        ``occupant.head`` and ``seat.back_pivot`` (none without them)."""
        grid, values = point_values(spec, model_parameters(spec))
        attrs = derived_attrs(point_dicts(values), spec.extra, grid, tuple(OCCUPANT_GROUPS), SEGMENTS)
        if excitation_axis(spec) == "x":
            attrs["excitation_axis"] = (
                "x: fore-aft base excitation; sth_fore_aft and apparent_mass_fore_aft are in-line, "
                "sth_vertical is cross-axis, the vertical apparent_mass is not computed"
            )
        return attrs

    def outputs_for(self, spec: RunSpec) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """The model's outputs: the paper's twelve, the head's and the back's when on, then
        ``force_x``."""
        head, back = spec.extra.get("head", False), spec.extra.get("back_pivot", False)
        return output_names(head, back), output_units(head, back)

    def data_columns(self, outputs: tuple[str, ...] | None) -> dict[str, tuple[str, str]]:
        picks = outputs or ("hip_x", "hip_z")
        bad = [o for o in picks if o not in RELATIVE_OUTPUTS]
        if bad:
            raise ConfigError(
                f"fit data: outputs {bad} cannot be read from a seat Dataset; use hip_x, hip_z, neck_x or "
                "(with a head) head_x: the model's relative outputs"
            )
        return {o: (o, f"{o}_phase") for o in picks}

    def own_addresses(self) -> dict[str, Address]:
        return seat_addresses()


register_setup(SeatSetup)
