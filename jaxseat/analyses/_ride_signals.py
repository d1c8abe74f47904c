"""The floor signals of a ride: a measured record, a synthesized PSD or an ISO 8608 road.

Every excitation kind gives uniform samples at ``excitation.sample_rate`` for each point of its
excitation grid (``speed_kmh`` for a road, then ``scale``, then ``seed``; each a dimension only
when the config lists several values). Synthesized records are periodic, so the lead-in that lets
the start-up transient decay is the record's own end, wrapped round.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from ..comfort import (
    INPUT_CLASSES,
    input_spectrum,
    road_floor_acceleration,
    synthesis_frequencies,
    synthesize,
)
from ..io import RunSpec, grid_points, read_psd_csv, read_signal_csv, resample

EXCITATION_UNITS = {"speed_kmh": "km/h", "scale": "1", "seed": "1"}


@dataclass(frozen=True)
class FloorSignals:
    """Floor accelerations of the excitation grid.

    Attributes:
        grid: excitation grid dimensions -> values (in point order, C order).
        accel_z: (points, lead + n) vertical floor acceleration (m/s²), lead-in first.
        accel_x: the fore-aft one, or None when the excitation has none.
        fs: sample rate (Hz). lead: lead-in samples before the record.
    """

    grid: dict[str, list]
    accel_z: np.ndarray
    accel_x: np.ndarray | None
    fs: float
    lead: int

    @property
    def n(self) -> int:
        """Samples in the record (after the lead-in)."""
        return self.accel_z.shape[-1] - self.lead


def _as_list(v) -> list:
    return v if isinstance(v, list) else [v]


def _spectrum(exc: dict, duration: float, fs: float) -> tuple[np.ndarray, np.ndarray, tuple | None]:
    name = exc["spectrum"]
    if name in INPUT_CLASSES:
        f = np.asarray(synthesis_frequencies(duration, fs))
        return f, np.asarray(input_spectrum(name, f)), INPUT_CLASSES[name].band_hz
    f, psd = read_psd_csv(name)
    return f, psd, None


def _keys(seeds: list[int]):
    return jax.vmap(jax.random.PRNGKey)(jnp.asarray(seeds))


def floor_signals(spec: RunSpec) -> FloorSignals:
    """The floor signals of every excitation grid point of a ride."""
    exc = spec.excitation
    fs = float(exc["sample_rate"])
    kind = exc["kind"]
    grid: dict[str, list] = {}
    ax = None
    if kind == "signal":
        t, z, x = read_signal_csv(exc["file"])
        base_z = resample(t, z, fs)[None]
        base_x = None if x is None else resample(t, x, fs)[None]
        lead = 0
    else:
        seeds = _as_list(exc["seed"])
        duration = float(exc["duration"])
        if kind == "spectrum":
            f, psd, band = _spectrum(exc, duration, fs)
            base_z = np.asarray(synthesize(f, psd, duration, fs, _keys(seeds), band_hz=band))
        else:
            speeds = _as_list(exc["speed_kmh"])
            keys = _keys(seeds)
            base_z = np.concatenate(
                [
                    np.asarray(road_floor_acceleration(exc["road_class"], v, duration, fs, keys))
                    for v in speeds
                ]
            )
            if len(speeds) > 1:
                grid["speed_kmh"] = speeds
        base_x = None
        lead = min(int(round(exc["lead_in"] * fs)), base_z.shape[-1])
        base_z = np.concatenate([base_z[:, base_z.shape[-1] - lead :], base_z], -1)
    scales = _as_list(exc["scale"])
    if len(scales) > 1:
        grid["scale"] = scales
    if kind != "signal" and len(_as_list(exc["seed"])) > 1:
        grid["seed"] = _as_list(exc["seed"])
    # point order: (speed, scale, seed) in C order; base_z rows are (speed, seed)
    n_speed = len(grid.get("speed_kmh", [0]))
    n_seed = base_z.shape[0] // n_speed
    rows = base_z.reshape(n_speed, 1, n_seed, -1) * np.asarray(scales)[None, :, None, None]
    az = rows.reshape(-1, rows.shape[-1])
    if base_x is not None:
        ax = (base_x[None] * np.asarray(scales)[:, None, None]).reshape(-1, base_x.shape[-1])
    assert az.shape[0] == max(1, len(next(iter(grid_points(grid).values()), [0])))
    return FloorSignals(grid, az, ax, fs, lead)
