"""Seat design by gradient: minimize the seat's SEAT under EM6 and under an ISO 8608 class-C road at
60 km/h over cushion foam thickness, foam stiffness scale and element damping, with the H-point within
±10 mm of the default; check the gradient against central differences and verify before/after with the
nonlinear ride analysis over 16 seeds (see ``paper/seat_design.py``; also run by
``jaxseat reproduce --with-fits``).

Usage: python experiments/seat_design.py [out_dir]

Time: the design itself (settle, gradient check, both optimizations) took 4.2 min on the shared
2-core machine under load 7-11; each 16-seed verification ride 6 min or more there, and some hung
inside XLA:CPU (see docs/ride.md).
"""

import jax

jax.config.update("jax_enable_x64", True)  # before any JAX computation

import sys  # noqa: E402

from paper.seat_design import seat_design  # noqa: E402

if __name__ == "__main__":
    seat_design(sys.argv[1] if len(sys.argv) > 1 else "results/fits")
