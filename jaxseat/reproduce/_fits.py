"""``jaxseat reproduce --with-fits``: the identification experiments, which live with the paper's
other experiment scripts in ``experiments/paper`` of a source checkout (``fits.reproduce_fits``)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def reproduce_fits(outdir: Path, progress: bool = True) -> dict:
    """Run ``experiments/paper/fits.py``'s ``reproduce_fits`` into ``outdir``; returns its numbers."""
    if not (EXPERIMENTS / "paper" / "fits.py").is_file():
        raise FileNotFoundError(
            f"{EXPERIMENTS / 'paper'}: --with-fits runs the experiment scripts of a source checkout "
            "(git clone, pip install -e .)"
        )
    if str(EXPERIMENTS) not in sys.path:
        sys.path.insert(0, str(EXPERIMENTS))
    return importlib.import_module("paper.fits").reproduce_fits(Path(outdir), progress)
