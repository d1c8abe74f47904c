"""Sharding a batch of grid points over devices with JAX's own machinery (no scheduler of ours).

The grid axis (the leading axis of every array leaf of a batched model, and of the levels) is
split over a 1-D mesh named ``"grid"`` with ``NamedSharding``; ``jit(vmap(...))`` of the sweep then
runs each device's share. The mesh uses ``AxisType.Auto``: diffrax 0.7.2 fails under the default
Explicit axis type (diffrax issues #735, #738). On several hosts, call
``jax.distributed.initialize()`` first; ``jax.devices()`` then lists every host's devices and the
same code shards over all of them (see ``experiments/multihost_sweep.py``).
"""

from __future__ import annotations

import jax
from jax.sharding import AxisType, NamedSharding
from jax.sharding import PartitionSpec as P


def n_devices(devices: int | str) -> int:
    """Number of devices a ``[run] devices`` setting asks for ("all" or a count ≥ 1)."""
    available = jax.device_count()
    n = available if devices == "all" else int(devices)
    if n < 1 or n > available:
        raise ValueError(
            f"run.devices = {devices!r} but {available} device(s) are visible; use 'all' or 1..{available}"
        )
    return n


def grid_sharding(devices: int | str) -> NamedSharding | None:
    """``NamedSharding`` of a leading grid axis over the first N devices (None for one device)."""
    n = n_devices(devices)
    if n == 1:
        return None
    mesh = jax.make_mesh((n,), ("grid",), axis_types=(AxisType.Auto,), devices=jax.devices()[:n])
    return NamedSharding(mesh, P("grid"))


def shard_leading(tree, sharding: NamedSharding | None):
    """Place every array leaf of ``tree`` with its leading axis split over the mesh."""
    if sharding is None:
        return tree
    return jax.tree.map(lambda x: jax.device_put(x, sharding) if isinstance(x, jax.Array) else x, tree)
