"""Helpers of the paper's experiments: the rounding of reported numbers and progress lines."""

from __future__ import annotations

import time
from collections.abc import Callable


def rounded(x) -> float:
    """``x`` as a float rounded to 6 decimals (the precision of the reported numbers)."""
    return round(float(x), 6)


def logger(progress: bool, prefix: str) -> Callable[[str, float], None]:
    """A ``log(message, t0)`` that prints the message and the seconds since ``t0`` when
    ``progress`` is on."""

    def log(msg: str, t0: float) -> None:
        if progress:
            print(f"[{prefix}] {msg}  ({time.perf_counter() - t0:.1f} s)", flush=True)

    return log
