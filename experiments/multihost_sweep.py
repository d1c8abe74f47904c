"""Shard a foam-block grid over every device of every host with JAX's own machinery.

Run one copy per host (process), e.g. on two hosts:

    python experiments/multihost_sweep.py --coordinator host0:1234 --processes 2 --process-id 0
    python experiments/multihost_sweep.py --coordinator host0:1234 --processes 2 --process-id 1

Without ``--coordinator`` it runs as a single process over the local devices (to try it on one
machine with several CPU devices: ``XLA_FLAGS=--xla_force_host_platform_device_count=4``).

Each process builds only its own share of the grid (its rows of the mass × level grid), turns it
into one global array per model field with ``jax.make_array_from_process_local_data`` on a 1-D
``AxisType.Auto`` mesh over all devices (``jax.devices()`` lists every host's after
``jax.distributed.initialize``), and calls the same compiled ``jaxseat.sweep_grid``. The result is
gathered to every process with ``multihost_utils.process_allgather``.
"""

import argparse

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from jax.experimental import multihost_utils  # noqa: E402
from jax.sharding import AxisType, NamedSharding  # noqa: E402
from jax.sharding import PartitionSpec as P  # noqa: E402

import jaxseat  # noqa: E402
from jaxseat.foam_block import build_foam_blocks  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--coordinator", help="host:port of process 0 (omit for one process)")
    ap.add_argument("--processes", type=int, default=1)
    ap.add_argument("--process-id", type=int, default=0)
    ap.add_argument("--points-per-device", type=int, default=4)
    args = ap.parse_args()
    if args.coordinator:
        jax.distributed.initialize(args.coordinator, args.processes, args.process_id)

    mesh = jax.make_mesh((jax.device_count(),), ("grid",), axis_types=(AxisType.Auto,))
    sharding = NamedSharding(mesh, P("grid"))
    n_global = args.points_per_device * jax.device_count()
    masses = np.linspace(1.0, 2.5, n_global)  # the global grid (here: masses at one level)
    # This process's rows: the ones its addressable devices hold.
    per_process = n_global // jax.process_count()
    rows = slice(jax.process_index() * per_process, (jax.process_index() + 1) * per_process)
    local = {
        "mass": masses[rows],
        "damping": np.full(per_process, 12.0),
        "viscoelastic": np.zeros(per_process),
        "area": np.full(per_process, 0.0762**2),
        "height": np.full(per_process, 0.0762),
    }
    local_models = build_foam_blocks(local, jaxseat.table1())
    models = jax.tree.map(
        lambda x: jax.make_array_from_process_local_data(sharding, np.asarray(x)), local_models
    )
    accels = jax.make_array_from_process_local_data(sharding, np.full(per_process, 0.1 * 9.81))
    freqs = jnp.linspace(2.0, 5.0, 13)
    settings = jaxseat.SteadyStateSettings(harmonics=2)
    res = jaxseat.sweep_grid(models, accels, freqs, settings, "up")
    amp = np.abs(np.asarray(multihost_utils.process_allgather(res.coeffs[:, 0, :, 0, 1], tiled=True)))
    if jax.process_index() == 0:
        peak = freqs[np.argmax(amp, axis=1)]
        print(f"{jax.process_count()} process(es), {jax.device_count()} device(s), {n_global} grid points")
        for m, f in zip(masses, np.asarray(peak), strict=True):
            print(f"mass {m:.3f} kg: harmonic-1 peak at {f:.2f} Hz")


if __name__ == "__main__":
    main()
