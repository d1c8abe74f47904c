"""Settings tables of the periodic-orbit methods: ``[continuation]`` and ``[harmonic_balance]``."""

from __future__ import annotations

from typing import Any

from ..engine import SOLVERS, ContinuationSettings, HarmonicBalance
from ._schema import ConfigError, keys_of, section

METHODS = tuple(SOLVERS)  # the solvers a config names in sweep.method
CONTINUATION_KEYS = keys_of(ContinuationSettings)
HARMONIC_BALANCE_KEYS = keys_of(HarmonicBalance)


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
