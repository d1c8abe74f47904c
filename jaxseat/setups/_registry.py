"""The registry of setups (config name -> ``Setup``) and ``load_config``."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

from ..io import GENERIC_SECTIONS, ConfigError, RunSpec, analysis_kind, assemble_spec, suggest
from ._base import Setup

_SETUPS: dict[str, Setup] = {}


def register_setup(setup: Setup | type[Setup], replace: bool = False) -> Setup:
    """Make a model available to configs as ``model = setup.model``; returns the instance.

    Args:
        setup: a ``Setup`` instance or subclass (instantiated without arguments).
        replace: allow replacing a registered setup of the same name.
    """
    if isinstance(setup, type):
        setup = setup()
    if not isinstance(setup, Setup):
        raise TypeError(f"register_setup needs a jaxseat.setups.Setup, got {type(setup).__name__}")
    name = setup.model
    if name in _SETUPS and not replace and type(_SETUPS[name]) is not type(setup):
        raise ValueError(f"a setup for model = {name!r} is registered already; pass replace=True")
    taken = set(GENERIC_SECTIONS) | {"model"}
    for other in _SETUPS.values():
        if other.model != name:
            taken |= set(other.sections)
    clash = sorted(taken & set(setup.sections))
    if clash:
        raise ValueError(f"setup {name!r}: config section(s) {clash} belong to another part of the config")
    _SETUPS[name] = setup
    return setup


def get_setup(name: str) -> Setup:
    """The registered setup of ``model = name``; raises ConfigError naming the choices."""
    if name not in _SETUPS:
        raise ConfigError(f"config key 'model' = {name!r} is unknown; choose one of {sorted(_SETUPS)}")
    return _SETUPS[name]


def setup_names() -> tuple[str, ...]:
    """Registered model names, in registration order."""
    return tuple(_SETUPS)


def _read(config) -> tuple[dict, Path | None]:
    if isinstance(config, str | Path):
        path = Path(config)
        if not path.exists():
            raise ConfigError(f"config file {str(path)!r} does not exist")
        with open(path, "rb") as fh:
            try:
                return tomllib.load(fh), path.parent
            except tomllib.TOMLDecodeError as e:
                raise ConfigError(f"config file {str(path)!r} is not valid TOML: {e}") from None
    if isinstance(config, dict):
        return copy.deepcopy(config), None
    raise ConfigError(f"config must be a path or a dict, got {type(config).__name__}")


def _owners() -> dict[str, str]:
    """Config section -> the first registered model that owns it (own and analysis sections)."""
    out: dict[str, str] = {}
    for s in _SETUPS.values():
        for sec in (*s.sections, *s.analysis_sections):
            out.setdefault(sec, s.model)
    return out


def load_config(config: str | Path | dict) -> RunSpec:
    """Validate a run configuration given as a TOML path or a dict; return a ``RunSpec``."""
    cfg, base = _read(config)
    owners = _owners()
    top = {"model", *GENERIC_SECTIONS, *owners}
    for k in cfg:
        if k not in top:
            raise ConfigError(f"unknown config key '{k}'.{suggest(k, top)}")
    model = cfg.get("model")
    if model is None:
        raise ConfigError(f"config key 'model' is missing; set model = one of {sorted(_SETUPS)}")
    if not isinstance(model, str) or model not in _SETUPS:
        raise ConfigError(f"config key 'model' = {model!r} is unknown; choose one of {sorted(_SETUPS)}")
    setup = _SETUPS[model]
    own = {*setup.sections, *setup.analysis_sections}
    for sec, owner in owners.items():
        if sec in cfg and sec not in own:
            raise ConfigError(
                f"config section '{sec}' belongs to model = {owner!r}, not {model!r}; remove it"
            )
    parsed = setup.parse(cfg)
    all_kinds = tuple(dict.fromkeys(k for s in _SETUPS.values() for k in s.analyses))
    analysis = analysis_kind(cfg, model, setup.analyses, all_kinds)
    spec = assemble_spec(
        cfg, base, model, parsed, analysis, dict(setup.steady_defaults), dict(setup.analysis_sections)
    )
    spec.raw = setup.raw_config(spec.raw, analysis)
    axis = spec.excitation.get("axis", "z")
    axes = ("z",) if setup.model_class is None else tuple(setup.model_class.base_axes)
    if axis not in axes:
        raise ConfigError(
            f"config key 'excitation.axis' = {axis!r}: model = {model!r} is driven along {axes} only "
            f"(it has no {'fore-aft' if axis == 'x' else axis} freedom); remove excitation.axis or set it "
            f"to 'z'"
        )
    return spec
