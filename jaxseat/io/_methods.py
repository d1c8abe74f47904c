"""Settings tables of the periodic-orbit methods: ``[continuation]``, ``[harmonic_balance]`` and
``[shooting]``."""

from __future__ import annotations

from typing import Any

from ..engine import SOLVERS, ContinuationSettings, HarmonicBalance, Shooting
from ._schema import ConfigError, keys_of, section

METHODS = tuple(SOLVERS)  # the solvers a config names in sweep.method
CONTINUATION_KEYS = keys_of(ContinuationSettings)
HARMONIC_BALANCE_KEYS = keys_of(HarmonicBalance)
SHOOTING_KEYS = keys_of(Shooting)
# The solvers with a config section of their own: the section is named as sweep.method names them.
SOLVER_KEYS = {"harmonic_balance": HARMONIC_BALANCE_KEYS, "shooting": SHOOTING_KEYS}


def solver_section(cfg: dict, method: str, harmonics: int, direction: str) -> dict[str, Any]:
    """The validated settings table of the run's solver (``[harmonic_balance]``, ``[shooting]``;
    empty for a solver without one): the fields of its solver object."""
    for name in SOLVER_KEYS:
        if name in cfg and name != method:
            raise ConfigError(
                f"config section '{name}' applies only with sweep.method = '{name}', got {method!r}"
            )
    if method == "shooting" and direction == "continuation":
        if "shooting" in cfg:
            raise ConfigError(
                "config section 'shooting' sets the sweeps' shooting; a continuation branch's corrector "
                "is set in [continuation]: move the keys there or drop the section"
            )
        return {}
    if method not in SOLVER_KEYS:
        return {}
    tab = section(cfg, method, SOLVER_KEYS[method])
    if method != "harmonic_balance":
        return tab
    if tab["harmonics"] < harmonics:
        raise ConfigError(
            f"config key 'harmonic_balance.harmonics' = {tab['harmonics']} must be >= sweep.harmonics = "
            f"{harmonics} (the output harmonics come from the state's series)"
        )
    if tab["samples"] <= 2 * tab["harmonics"]:
        raise ConfigError(
            f"config key 'harmonic_balance.samples' = {tab['samples']} must exceed 2 x "
            f"harmonic_balance.harmonics = {2 * tab['harmonics']} (aliasing)"
        )
    return tab
