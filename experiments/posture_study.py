"""Posture and occupant study (issue 14, item 5): equilibrium, natural frequencies and the linear
H-point / seat-to-head responses of the seat-occupant model against the seat-back angle, the
seat-pan angle, the occupant's size and the back support, with the head and the pivoting seat back
off and on. The study lives in ``paper/posture.py`` (``posture_study``, also run by
``jaxseat reproduce --with-fits``); see docs/posture_study.md.

Usage: python experiments/posture_study.py [--out results/fits/posture]
"""

import jax

jax.config.update("jax_enable_x64", True)  # before any JAX computation

import argparse  # noqa: E402
import json  # noqa: E402

from paper.posture import posture_study  # noqa: E402


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/fits/posture", help="output folder")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)
    summary = posture_study(args.out, progress=not args.quiet)
    print(json.dumps({k: summary[k] for k in ("points", "status_counts", "wall_time_s")}, indent=1))
    return summary


if __name__ == "__main__":
    main()
