"""The one chunk loop of every grid analysis: order, pad, shard, solve, store, resume, report.

A grid of batched models (leading axis = grid point) is solved in chunks of ``run.chunk_size``
points, each padded to one compiled shape and sharded over ``run.devices`` devices. With ``out``
and more than one chunk, finished chunks are stored next to it (``ChunkStore``)
so an interrupted run resumes. A ``ChunkKernel`` says what one chunk computes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import jax
import jax.numpy as jnp
import numpy as np

from ..engine import NullProgress, TqdmProgress, grid_order, grid_sharding, inverse, shard_leading
from ..io import ChunkStore, ConfigError, RunSpec


class ChunkKernel(Protocol):
    """What one chunk of a grid analysis computes.

    Attributes:
        dims: result name -> its dimensions after the point axis (for the chunk files).
        desc, unit: progress-bar label and unit.
        steps: progress units per chunk (1, or the frequency steps a compiled sweep reports).
        bucket: whether ``run.bucket`` may reorder the points (straggler control).
    """

    dims: dict[str, tuple[str, ...]]
    desc: str
    unit: str
    steps: int
    bucket: bool

    def solve(self, models, accels, progress) -> dict[str, np.ndarray]:
        """Host arrays (leading axis = chunk point) of one chunk; ``progress`` hears steps."""
        ...


@dataclass(frozen=True)
class ChunkPlan:
    """(sharding or None, points per chunk, number of chunks) of a grid."""

    sharding: object
    chunk: int
    n_chunks: int


def chunk_plan(spec: RunSpec, n_points: int) -> ChunkPlan:
    """Chunks of ``run.chunk_size`` rounded up to whole shares of the ``run.devices`` devices."""
    try:
        sharding = grid_sharding(spec.run["devices"])
    except ValueError as e:
        raise ConfigError(str(e)) from None
    n_dev = 1 if sharding is None else sharding.mesh.size
    chunk = min(spec.run["chunk_size"], n_points)
    chunk = -(-chunk // n_dev) * n_dev  # whole shares per device (the last chunk is padded)
    return ChunkPlan(sharding, chunk, -(-n_points // chunk))


def solve_chunk(kernel: ChunkKernel, models, accels, progress) -> dict[str, np.ndarray]:
    """One compiled chunk (the single call site of every chunk solve; tests count calls here)."""
    return kernel.solve(models, accels, progress)


def run_chunks(
    spec: RunSpec, models_all, accels_all: np.ndarray, kernel: ChunkKernel, out: Path | None, show: bool
) -> tuple[dict[str, np.ndarray], float]:
    """Solve every grid point in chunks; returns (flat results in grid order, seconds).

    ``models_all`` has a leading grid-point axis on every array leaf, ``accels_all`` the peak base
    acceleration (m/s²) per point. With ``kernel.bucket`` and ``run.bucket = "cost"`` the points are
    ordered by a cost proxy before chunking (``jaxseat.engine._buckets``), a deterministic order,
    so a resumed run finds the same chunks; results come back in grid order.
    """
    n_points = len(accels_all)
    plan = chunk_plan(spec, n_points)
    store = ChunkStore(out, spec.toml()) if out is not None and plan.n_chunks > 1 else None
    if kernel.bucket:
        order = grid_order(models_all, accels_all, spec.run["bucket"], plan.n_chunks)
    else:
        order = np.arange(n_points)
    bar = TqdmProgress(plan.n_chunks * kernel.steps, kernel.desc, kernel.unit) if show else NullProgress()
    parts = []
    t0 = time.perf_counter()
    try:
        for i in range(plan.n_chunks):
            pos = np.arange(i * plan.chunk, (i + 1) * plan.chunk)
            valid = pos < n_points
            idx = order[np.minimum(pos, n_points - 1)]  # pad the last chunk with its last point
            if store is not None and store.done(i):
                parts.append({k: v[valid] for k, v in store.load(i).items()})
                bar.advance_to((i + 1) * kernel.steps)
                continue
            models = shard_leading(jax.tree.map(lambda x, i=idx: x[i], models_all), plan.sharding)
            accels = shard_leading(jnp.asarray(np.asarray(accels_all)[idx]), plan.sharding)
            reporter = None
            if show and kernel.steps > 1:  # the compiled sweep reports its steps
                bar.offset = i * kernel.steps
                reporter = bar
            data = solve_chunk(kernel, models, accels, reporter)
            jax.effects_barrier()
            data = {k: v[valid] for k, v in data.items()}
            if store is not None:
                store.save(i, data, kernel.dims)
            parts.append(data)
            bar.advance_to((i + 1) * kernel.steps)
    finally:
        bar.close()
    elapsed = time.perf_counter() - t0
    back = inverse(order)
    flat = {k: np.concatenate([p[k] for p in parts])[back] for k in parts[0]}
    if store is not None:
        store.cleanup()
    return flat, elapsed
