"""Experiment (a): fit the foam block's damping to the paper's 2.5 kg peaks (Fig. 8).

Targets: 3.5 Hz at 0.01 g and 2.8 Hz at 0.2 g (harmonic-1 peak of an upward sweep). Variants:
elastic polynomial + damper (c fitted) and the full viscoelastic model (c and a common scale on
the Prony moduli fitted). Each fit is checked by up and down sweeps at 0.01, 0.1 and 0.2 g.
Writes results/fits/sdof_damping_fit.{json,png} and one NetCDF per variant. The same runs are
part of ``jaxseat reproduce --with-fits``.
"""

import jax

jax.config.update("jax_enable_x64", True)

import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

from paper.fits import sdof_experiment  # noqa: E402


def main(out_dir: str = "results/fits", progress: bool = True) -> dict:
    return sdof_experiment(Path(out_dir), progress)


if __name__ == "__main__":
    res = main(*sys.argv[1:2])
    print(json.dumps({v: {"params": r["params"], "peak_hz": r["peak_hz"]} for v, r in res.items()}, indent=1))
