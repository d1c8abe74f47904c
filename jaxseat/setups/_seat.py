"""``model = "seat_occupant"``: the planar seat-occupant model's setup (config, models at their
static equilibria, its analyses and the layout of its frequency responses)."""

from __future__ import annotations

import time
from typing import ClassVar

import equinox as eqx
import jax
import numpy as np
import xarray as xr

from ..io._config import ModelSection, RunSpec
from ..io._results import unflatten, variable
from ..io._schema import ConfigError
from ..models.seat._model import SeatOccupant
from ._address import Address
from ._base import model_parameters
from ._foam import FoamModelSetup, foam_from_spec
from ._seat_analyses import (
    TRANSIENT_KEYS,
    _equilibrium_dataset,
    _models_at_equilibrium,
    _modes_dataset,
    _transient_dataset,
    equilibria,
)
from ._seat_config import OCCUPANT_GROUPS, SEAT_KEYS, parse_seat, point_dicts, seat_addresses
from ._seat_results import SEGMENT_OF, coordinate_coords, point_coords, q_units

POINT_LABELS = ("A", "B", "C", "D")  # neck, hip, knee, foot (see _seat_results.POINT_NAMES)
RELATIVE_OUTPUTS = ("hip_x", "hip_z", "neck_x")  # outputs stored as <name>, <name>_phase


@eqx.filter_jit
def _equilibrium_points(models: SeatOccupant):
    return jax.vmap(lambda m: m.points(m.q_guess))(models)


def _amp_phase(z):
    return np.abs(z), np.angle(z)


def _harmonic_variables(coeffs, z1, d3) -> dict:
    """hip_x, hip_z, neck_x (relative) and neck_z (absolute) per harmonic, with phases."""
    dh = (*d3, "harmonic")
    data = {}
    for name, i, desc in (
        ("hip_x", 0, "H-point fore-aft displacement relative to the seat"),
        ("hip_z", 1, "H-point vertical displacement relative to the seat"),
        ("neck_x", 2, "neck-point fore-aft displacement (absolute = relative: the base moves vertically)"),
    ):
        a, ph = _amp_phase(coeffs[..., i, 1:])
        data[name] = variable(dh, a, "m", f"peak amplitude of harmonic h: {desc}")
        data[f"{name}_phase"] = variable(
            dh, ph, "rad", f"phase of harmonic h, x ~ A cos(h w t + phase): {desc}"
        )
    neck_z = coeffs[..., 3, 1:].copy()
    neck_z[..., 0] += z1
    a, ph = _amp_phase(neck_z)
    data["neck_z"] = variable(dh, a, "m", "peak amplitude of harmonic h: neck-point absolute vertical motion")
    data["neck_z_phase"] = variable(dh, ph, "rad", "phase of harmonic h: neck-point absolute vertical motion")
    return data


def _ratio_variables(coeffs, z1, zdd1, d3, angles: list[int]) -> dict:
    """Transmissibilities, apparent mass, point motions and segment angles (harmonic 1)."""
    neck_z = coeffs[..., 3, 1] + z1
    data = {}
    for name, val, unit, desc in (
        ("sth_vertical", neck_z / z1, "1", "seat-to-head transmissibility |A_neck,z| / |z| (harmonic 1)"),
        (
            "sth_fore_aft",
            coeffs[..., 2, 1] / z1,
            "1",
            "cross-axis transmissibility |A_neck,x| / |z| (harmonic 1)",
        ),
        (
            "apparent_mass",
            coeffs[..., 11, 1] / zdd1,
            "kg",
            "vertical force of seat and floor on the occupant / base acceleration",
        ),
    ):
        data[name] = variable(d3, np.abs(val), unit, desc)
        data[f"{name}_phase"] = variable(d3, np.angle(val), "rad", f"phase of {name} relative to the base")
    pts = np.stack([coeffs[..., 2:4, 1], coeffs[..., 0:2, 1], coeffs[..., 4:6, 1], coeffs[..., 6:8, 1]], -2)
    pts[..., 1] += z1[..., None]  # absolute vertical motion
    a, ph = _amp_phase(pts)
    data["point_motion"] = variable(
        (*d3, "point", "axis"),
        a,
        "m",
        "harmonic-1 amplitude of the neck, hip, knee and foot (absolute z; x relative = absolute)",
    )
    data["point_motion_phase"] = variable(
        (*d3, "point", "axis"), ph, "rad", "harmonic-1 phase of the neck, hip, knee and foot"
    )
    a, ph = _amp_phase(coeffs[..., angles, 1])
    data["angle"] = variable(
        (*d3, "segment"), np.rad2deg(a), "deg", "harmonic-1 amplitude of the body angles"
    )
    data["angle_phase"] = variable((*d3, "segment"), ph, "rad", "harmonic-1 phase of the segment angles")
    return data


class SeatSetup(FoamModelSetup):
    """The seat-occupant model (:class:`~jaxseat.models.seat.SeatOccupant`): frequency response
    about the static equilibrium, equilibrium, linear modes and a transient time history."""

    model: ClassVar[str] = "seat_occupant"
    analyses: ClassVar[tuple[str, ...]] = (
        "frequency_response",
        "equilibrium",
        "modes",
        "transient",
        "ride",
    )
    sections: ClassVar[dict[str, dict]] = {"occupant": OCCUPANT_GROUPS, "seat": SEAT_KEYS}
    model_class: ClassVar[type] = SeatOccupant
    analysis_sections: ClassVar[dict[str, dict]] = {"transient": TRANSIENT_KEYS}
    # Chosen by measurement (see the docs: performance).
    steady_defaults: ClassVar[dict] = {"rtol": 1e-7, "atol": 1e-9, "continuation_time_constants": 3.0}
    fold_output: ClassVar[str] = "hip_z"

    def ride_signals(self) -> tuple[tuple[str, str, bool], ...]:
        """H-point (seat), hip fore-aft (backrest) and neck accelerations; seat-frame outputs,
        the frame moving vertically with the floor."""
        return (
            ("seat_accel_z", "hip_z", True),
            ("backrest_accel_x", "hip_x", False),
            ("neck_accel_z", "neck_z", True),
        )

    def parse(self, cfg: dict) -> ModelSection:
        return parse_seat(cfg)

    def build(self, spec: RunSpec, values: dict[str, np.ndarray]) -> SeatOccupant:
        """Models at their static equilibria (warm-started along the points; strict)."""
        foam = foam_from_spec(spec)
        points = point_dicts({k: values[k] for k in model_parameters(spec)})
        grid = {k: v for k, v in spec.grid.items() if k != "accel_g"}
        reports = equilibria(spec, foam, points, grid, strict=True)
        return _models_at_equilibrium(spec, foam, points, reports)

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

    def response_variables(self, spec: RunSpec, grid: dict, coeffs: np.ndarray, accels: np.ndarray, models):
        """The seat's per-output variables (relative hip/neck motion, absolute neck_z,
        transmissibilities, apparent mass, point motions, angles) and its equilibria."""
        d3 = (*grid, "direction", "freq_hz")
        omega = 2 * np.pi * np.asarray(spec.freqs)
        acc = accels[..., None, None]
        shape = coeffs.shape[:-2]
        z1 = np.broadcast_to(1j * acc / omega**2, shape)  # z = -(a/w^2) sin(wt) = (a/w^2) cos(wt + pi/2)
        zdd1 = np.broadcast_to(-1j * acc, shape)  # base acceleration a sin(wt) = a cos(wt - pi/2)
        names = models.output_names
        angles = [i for i, o in enumerate(names) if o in SEGMENT_OF]
        head = _harmonic_variables(coeffs, z1, d3) | _ratio_variables(coeffs, z1, zdd1, d3, angles)
        mgrid = {k: v for k, v in grid.items() if k != "accel_g"}
        mg = tuple(mgrid)
        q_eq = np.asarray(models.q_guess)
        tail = {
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
            "segment": xr.Variable(
                "segment", [SEGMENT_OF[names[i]] for i in angles], {"long_name": "rigid body"}
            ),
            **coordinate_coords(models),
        }
        return head, tail, coords

    def data_columns(self, outputs: tuple[str, ...] | None) -> dict[str, tuple[str, str]]:
        picks = outputs or ("hip_x", "hip_z")
        bad = [o for o in picks if o not in RELATIVE_OUTPUTS]
        if bad:
            raise ConfigError(
                f"fit data: outputs {bad} cannot be read from a seat Dataset; use hip_x, hip_z or neck_x "
                "(the model's relative outputs)"
            )
        return {o: (o, f"{o}_phase") for o in picks}

    def own_addresses(self) -> dict[str, Address]:
        return seat_addresses()
