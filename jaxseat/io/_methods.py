"""Settings tables of the periodic-orbit methods: ``[continuation]`` and ``[harmonic_balance]``."""

from __future__ import annotations

import math
from typing import Any

from ..engine import SOLVERS
from ..engine._harmonic_balance import FLOQUET_METHODS as FLOQUET
from ._schema import ConfigError, Key, nonneg, positive, section

METHODS = tuple(SOLVERS)  # the solvers a config names in sweep.method
CONTINUATION_KEYS = {
    "max_points": Key("int", 400, "points per branch (buffer size)", lambda n: n >= 3, ">= 3"),
    "ds0": Key("float", 0.005, "first arclength step (scaled)", positive, "> 0"),
    "ds_min": Key("float", 1e-6, "smallest arclength step (scaled)", positive, "> 0"),
    "ds_max": Key("float", 0.02, "largest arclength step (scaled)", positive, "> 0"),
    "newton_iterations": Key("int", 6, "corrector iterations per step", lambda n: n >= 2, ">= 2"),
    "newton_tol": Key("float", 1e-9, "relative corrector residual", positive, "> 0"),
    "max_turn": Key("float", 0.3, "rad", lambda x: 0 < x < math.pi, "in (0, pi)", "largest tangent turn"),
    "warmup_cycles": Key("int", 10, "periods before the first orbit", nonneg, ">= 0"),
}

HARMONIC_BALANCE_KEYS = {
    "harmonics": Key("int", 8, "", lambda h: h >= 1, ">= 1", "harmonics H of the state's Fourier series"),
    "samples": Key("int", 64, "per period", lambda n: n >= 4, ">= 4", "time samples N per period (N > 2H)"),
    "tol": Key("float", 1e-9, "relative", lambda x: x > 0, "> 0", "Newton tolerance on the balance residual"),
    "max_iterations": Key("int", 30, "", lambda n: n >= 1, ">= 1", "Newton iterations per attempt"),
    "verify": Key("bool", True, "", None, "", "integrate one period from each orbit (period_defect)"),
    "floquet": Key(
        "str",
        "monodromy",
        "",
        lambda s: s in FLOQUET,
        f"one of {FLOQUET}",
        "Floquet multipliers: one monodromy period, Hill's eigenvalues, or none",
    ),
    "defect_tol": Key(
        "float",
        1e-3,
        "relative",
        lambda x: x > 0,
        "> 0",
        "largest period_defect of a trusted orbit (else status 6)",
    ),
    "verify_max_steps": Key(
        "int", 4096, "steps", lambda n: n >= 1, ">= 1", "step limit of the verification / monodromy period"
    ),
    "line_search": Key(
        "int", 8, "halvings", nonneg, ">= 0", "step halvings of the line search per iteration"
    ),
    "retry": Key(
        "bool", True, "", None, "", "sweeps: retry a failed or unstable warm start from equilibrium"
    ),
    "homotopy": Key("int", 4, "levels", nonneg, ">= 0", "levels of each fallback homotopy (0: none)"),
    "first_pass_iterations": Key(
        "int", 12, "", lambda n: n >= 1, ">= 1", "Newton iterations of a batch's first pass (no retries)"
    ),
    "refine": Key("bool", True, "", None, "", "second pass of a batch at 2H harmonics and 2N samples"),
}


def harmonic_balance_section(cfg: dict, method: str, harmonics: int) -> dict[str, Any]:
    """The validated ``[harmonic_balance]`` table (empty unless ``sweep.method`` uses it)."""
    if method != "harmonic_balance":
        if "harmonic_balance" in cfg:
            raise ConfigError(
                "config section 'harmonic_balance' applies only with sweep.method = 'harmonic_balance', "
                f"got {method!r}"
            )
        return {}
    hb = section(cfg, "harmonic_balance", HARMONIC_BALANCE_KEYS)
    if hb["harmonics"] < harmonics:
        raise ConfigError(
            f"config key 'harmonic_balance.harmonics' = {hb['harmonics']} must be >= sweep.harmonics = "
            f"{harmonics} (the output harmonics come from the state's series)"
        )
    if hb["samples"] <= 2 * hb["harmonics"]:
        raise ConfigError(
            f"config key 'harmonic_balance.samples' = {hb['samples']} must exceed 2 x "
            f"harmonic_balance.harmonics = {2 * hb['harmonics']} (aliasing)"
        )
    return hb
