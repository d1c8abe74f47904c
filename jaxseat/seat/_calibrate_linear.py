"""Host-side pieces of a seat calibration: the seat of a config, its checked equilibria, and the
peaks of its closed-form linear H-point frequency response."""

from __future__ import annotations

import copy
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import ArrayLike, Float

from ..analyses import find_peaks
from ..engine import G
from ..setups import foam_from_spec, get_setup, load_config
from ._calibrate_objective import ObjectiveSettings
from ._calibrate_parameters import OUTPUT_INDEX, apply_parameters
from ._model import Equilibrium, SeatOccupant, initial_posture
from ._setup import SeatSetup
from ._setup_config import seat_model
from ._statics import EquilibriumReport, linear_response, seat_equilibrium

DEFAULT_SEAT_CONFIG: dict = {"model": "seat_occupant", "analysis": {"kind": "equilibrium"}}


def base_model_from_config(base_config: dict | None = None) -> tuple[SeatOccupant, dict]:
    """(SeatOccupant, resolved grouped config) of a single-seat ``seat_occupant`` config
    (default: the model's defaults, ``DEFAULT_SEAT_CONFIG``)."""
    cfg = copy.deepcopy(DEFAULT_SEAT_CONFIG if base_config is None else base_config)
    spec = load_config(cfg)
    if not isinstance(get_setup(spec.model), SeatSetup):
        raise ValueError(f"calibrate_seat needs model = 'seat_occupant', got {spec.model!r}")
    varied = sorted(k for k in spec.grid if k != "accel_g")
    if varied:
        raise ValueError(
            f"calibrate_seat takes one seat, but {varied} have several values: "
            "remove the list values from [occupant]/[seat]"
        )
    point = {k: v for k, v in spec.params.items() if k != "accel_g"}
    return seat_model(point, spec.extra, foam_from_spec(spec)), spec.raw


def settle_equilibrium(model: SeatOccupant) -> EquilibriumReport:
    """Checked equilibrium by damped settling from the generic posture of this seat (raises
    ``EquilibriumError``)."""
    q0 = initial_posture(model.occupant, model.seat)
    return seat_equilibrium(model, q0, settle_first=True)


def continue_equilibrium(
    base: SeatOccupant, names, theta_from, q_from, theta_to, steps: int = 8
) -> EquilibriumReport:
    """Equilibrium at ``theta_to`` by Newton continuation along the straight line from
    (``theta_from``, ``q_from``) in ``steps`` steps, each checked (raises EquilibriumError)."""
    q = jnp.asarray(q_from)
    rep = None
    for a in np.linspace(0, 1, steps + 1)[1:]:
        th = (1 - a) * np.asarray(theta_from) + a * np.asarray(theta_to)
        rep = seat_equilibrium(apply_parameters(base, names, th), q, settle_first=False)
        q = jnp.asarray(rep.q)
    return rep


@eqx.filter_jit
def _frf(model, eq, freqs, accel):
    return jax.vmap(lambda f: linear_response(model, eq, f, accel))(freqs)


def linear_frf(
    model: SeatOccupant, eq: Equilibrium, freqs_hz: Float[ArrayLike, " F"], accel_g: float = 0.02
) -> dict[str, np.ndarray]:
    """Linear |hip_z|, |hip_x| (m) at ``freqs_hz`` for a base acceleration ``accel_g`` (g)."""
    resp = np.abs(np.asarray(_frf(model, eq, jnp.asarray(freqs_hz, dtype=float), accel_g * G)))
    return {name: resp[:, k] for name, k in OUTPUT_INDEX.items()}


def linear_peaks(model: SeatOccupant, eq: Equilibrium, settings: ObjectiveSettings | None = None) -> dict:
    """All interior local maxima (``jaxseat.analyses.find_peaks``) of the linear |hip_z|,
    |hip_x| on the settings' grid (host): {output: [{"freq_hz", "amp_mm"}, ...]} and the ratio of
    the largest vertical to the largest fore-aft amplitude."""
    s = ObjectiveSettings() if settings is None else settings
    freqs = s.grid()
    curves = linear_frf(model, eq, freqs, s.accel_g)
    out: dict[str, Any] = {}
    for name in OUTPUT_INDEX:
        peaks = find_peaks(freqs, curves[name])
        out[name] = [{"freq_hz": p["freq_hz"], "amp_mm": p["value"] * 1e3} for p in peaks]
    out["vertical_over_fore_aft"] = float(curves["hip_z"].max() / curves["hip_x"].max())
    return out
