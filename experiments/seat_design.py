"""Seat design by gradient: minimize the seat's SEAT under EM6 and under an ISO 8608 class-C road at
60 km/h over cushion foam thickness, foam stiffness scale and element damping, with the H-point within
±10 mm of the default; check the gradient against central differences and verify before/after with the
nonlinear ride analysis over 16 seeds (see :func:`jaxseat.reproduce.seat_design`; also run by
``jaxseat reproduce --with-fits``).

Usage: python experiments/seat_design.py [out_dir]

Time: the design itself (settle, gradient check, both optimizations) took 4.2 min on the shared
2-core machine under load 7-11; each 16-seed verification ride 6-10 min there (see docs/ride.md).
"""

import os

# Two 16-seed seat rides in this session hung for good inside XLA:CPU's multithreaded Eigen pool
# (every thread idle in a futex wait, the main thread in BlockUntilReady); single-threaded Eigen is
# the known workaround. Set before JAX starts.
os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "") + " --xla_cpu_multi_thread_eigen=false").strip()

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)  # before any JAX computation

import sys  # noqa: E402

from jaxseat.reproduce import seat_design  # noqa: E402

if __name__ == "__main__":
    seat_design(sys.argv[1] if len(sys.argv) > 1 else "results/fits")
