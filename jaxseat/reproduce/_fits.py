"""``jaxseat reproduce --with-fits``: the identification experiments, which live with the paper's
other experiment scripts in ``experiments/paper`` of a source checkout (``fits.reproduce_fits``),
and the nonlinear rides they add to the ride figure (``seat_design.thickness_ride_seat``)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def _experiment(module: str):
    """The module ``experiments/paper/<module>.py``."""
    if not (EXPERIMENTS / "paper" / f"{module}.py").is_file():
        raise FileNotFoundError(
            f"{EXPERIMENTS / 'paper'}: --with-fits runs the experiment scripts of a source checkout "
            "(git clone, pip install -e .)"
        )
    if str(EXPERIMENTS) not in sys.path:
        sys.path.insert(0, str(EXPERIMENTS))
    return importlib.import_module(f"paper.{module}")


def reproduce_fits(outdir: Path, progress: bool = True) -> dict:
    """Run ``experiments/paper/fits.py``'s ``reproduce_fits`` into ``outdir``; returns its numbers."""
    return _experiment("fits").reproduce_fits(Path(outdir), progress)


def thickness_ride_seat(thickness_mm: float, name: str, duration: float, fs: float):
    """SEAT per seed of the nonlinear rides at one cushion foam thickness (mm) under input ``name``
    (``experiments/paper/seat_design.py``)."""
    return _experiment("seat_design").thickness_ride_seat(thickness_mm, name, duration, fs)
