"""Experiment (b): calibrate the unpublished seat geometry to the paper's Fig. 10 H-point peaks.

Targets (paper, 0.02 g, c = 40 N s/m): vertical peaks 6.25 and 10.75 Hz, fore-aft peaks 6.75 and
10.75 Hz. The run and its report live in ``paper/calibration_report.py`` (``calibrate_seat_report``,
also called by ``jaxseat reproduce --with-fits``). This script starts from ``configs/examples/seat_frf.toml``,
writes the calibrated seat to ``configs/examples/seat_frf_calibrated.toml`` and the report to
``<out_dir>/seat_calibration.{md,json,png}``.

Usage: python experiments/calibrate_seat.py [out_dir]   (about 4-8 min on 2 CPU cores)
"""

import jax

jax.config.update("jax_enable_x64", True)  # before any JAX computation

import sys  # noqa: E402
import tomllib  # noqa: E402
from pathlib import Path  # noqa: E402

from paper.calibration_report import calibrate_seat_report  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
BASE_TOML = ROOT / "configs" / "examples" / "seat_frf.toml"
CALIBRATED_TOML = ROOT / "configs" / "examples" / "seat_frf_calibrated.toml"


def main(out_dir="results/fits", progress=True, compare_default=True) -> dict:
    with open(BASE_TOML, "rb") as fh:
        base = tomllib.load(fh)
    return calibrate_seat_report(
        out_dir, progress, compare_default, config_path=CALIBRATED_TOML, base_config=base, root=ROOT
    )


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/fits")
