"""Config schema machinery: typed keys, grouped keys, validation with errors that name the key.

A schema is a mapping key -> ``Key`` (or ``Group`` for a table of scalars such as
``mass = {torso = ..., femur = ...}``). The validators here know no model; the model schemas
live with their setups (``jaxseat.setups``), the generic sections in ``jaxseat.io._config``.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple


class ConfigError(ValueError):
    """A run configuration is invalid; the message names the key and how to fix it."""


def positive(x) -> bool:
    return x > 0


def nonneg(x) -> bool:
    return x >= 0


# kind: "float", "int", "bool", "str", "floats" (list of floats), "strs", "table", "freqs",
# "devices", "grid_float" / "grid_bool" (a scalar, or a list that becomes a grid dimension).
KINDS = (
    "float",
    "int",
    "bool",
    "str",
    "floats",
    "strs",
    "table",
    "freqs",
    "devices",
    "grid_float",
    "grid_bool",
)


@dataclass(frozen=True)
class Key:
    """One config key.

    Attributes:
        kind: value type (see ``KINDS``).
        default: value when the key is absent (None: no default).
        unit: physical unit ("1" dimensionless, "" none) or a short note.
        check: predicate on a valid value (None: any value of the kind).
        rule: the predicate in words, used in error messages ("> 0").
        doc: one-line description (for the configuration reference).
    """

    kind: str
    default: Any
    unit: str
    check: Any = None
    rule: str = ""
    doc: str = ""


class Group(NamedTuple):
    """A table of scalars ``name = {sub = value, ...}``; each sub key becomes the flat parameter
    ``name_sub`` (a list value makes it a grid dimension of that name).

    Attributes:
        defaults: sub key -> default value (the table's keys, in order).
        unit, check, rule, doc: as in ``Key``, shared by every sub key.
        fields: optional sub key -> name of the model field the value sets (for setups).
    """

    defaults: dict[str, Any]
    unit: str
    check: Any = None
    rule: str = ""
    doc: str = ""
    fields: dict[str, str] | None = None


class Table(NamedTuple):
    """An optional sub table ``name = {sub = value, ...}`` of keys with their own units (e.g. a
    model part that is off unless given). ``name = true`` takes every default (when
    ``switch``); ``name = false`` or leaving it out turns it off.

    Attributes:
        keys: sub key -> ``Key`` (a ``grid_*`` key may list values: a grid dimension).
        doc: one-line description.
        switch: whether ``name = true`` / ``false`` is accepted.
        choices: named presets accepted as ``name = "<choice>"`` (interpreted by the setup).
    """

    keys: dict[str, Key]
    doc: str = ""
    switch: bool = True
    choices: tuple[str, ...] = ()


def table_values(value, spec: Table, key: str) -> dict[str, Any] | None:
    """The validated sub table ``key`` = ``value`` of a ``Table`` with defaults filled in;
    None when switched off (``false``); ``{"preset": name}`` for a named preset."""
    if isinstance(value, bool) and spec.switch:
        value = {} if value else None
    if value is None:
        return None
    if isinstance(value, str) and spec.choices:
        if value not in spec.choices:
            raise ConfigError(f"config key '{key}' = {value!r}; choose one of {spec.choices} or give a table")
        return {"preset": value}
    if not isinstance(value, dict):
        alts = (" or true/false" if spec.switch else "") + (
            f" or one of {spec.choices}" if spec.choices else ""
        )
        raise ConfigError(
            f"config key '{key}' must be a table {{{', '.join(spec.keys)}}}{alts}, got {value!r}"
        )
    check_keys(value, spec.keys, key)
    out = {}
    for k, sub in spec.keys.items():
        if k in value:
            out[k] = validate_value(value[k], sub, f"{key}.{k}")
        elif sub.default is not None:
            out[k] = copy.deepcopy(sub.default)
    return out


def suggest(name: str, valid) -> str:
    """A 'Did you mean ...? Valid keys: ...' hint."""
    close = difflib.get_close_matches(name, list(valid), n=1)
    hint = f" Did you mean '{close[0]}'?" if close else ""
    return f"{hint} Valid keys: {', '.join(sorted(valid))}."


def check_keys(table: dict, schema, where: str) -> None:
    """Raise ConfigError on a non-table or a key not in ``schema``."""
    if not isinstance(table, dict):
        raise ConfigError(f"config section '{where}' must be a table, got {type(table).__name__}")
    for k in table:
        if k not in schema:
            raise ConfigError(f"unknown config key '{where}.{k}'.{suggest(k, schema)}")


def number(value, key: str, kind: str):
    """A finite float (kind "float") or an int (kind "int") from a config value."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"config key '{key}' must be a number, got {value!r} ({type(value).__name__})")
    if kind == "int":
        if isinstance(value, float) and not value.is_integer():
            raise ConfigError(f"config key '{key}' must be an integer, got {value!r}")
        return int(value)
    if not math.isfinite(value):
        raise ConfigError(f"config key '{key}' must be finite, got {value!r}")
    return float(value)


def validate_value(value, spec: Key, key: str):
    """The normalized value of ``key`` (a list for grid keys given a list)."""

    def checked(x, where=key):
        if spec.check is not None and not spec.check(x):
            unit = f" {spec.unit}" if spec.unit and spec.unit != "1" else ""
            raise ConfigError(f"config key '{where}' must be {spec.rule}{unit}, got {x!r}")
        return x

    if spec.kind in ("float", "int"):
        return checked(number(value, key, spec.kind))
    if spec.kind == "devices":
        if value == "all" or (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
            return value
        raise ConfigError(f"config key '{key}' must be 'all' or a device count >= 1, got {value!r}")
    if spec.kind == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"config key '{key}' must be true or false, got {value!r}")
        return value
    if spec.kind == "str":
        if not isinstance(value, str):
            raise ConfigError(f"config key '{key}' must be a string, got {value!r}")
        return checked(value)
    if spec.kind == "floats":
        if not isinstance(value, list) or not value:
            raise ConfigError(f"config key '{key}' must be a non-empty list of numbers ({spec.unit})")
        return [checked(number(v, f"{key}[{i}]", "float"), f"{key}[{i}]") for i, v in enumerate(value)]
    if spec.kind == "freqs":
        return parse_freqs(value, key)
    if spec.kind in ("grid_float", "grid_bool"):
        sub = Key("bool" if spec.kind == "grid_bool" else "float", None, spec.unit, spec.check, spec.rule)
        if isinstance(value, list):
            if not value:
                raise ConfigError(f"config key '{key}' is an empty list; give a value or a non-empty list")
            vals = [validate_value(v, sub, f"{key}[{i}]") for i, v in enumerate(value)]
            if len(set(vals)) != len(vals):
                raise ConfigError(f"config key '{key}' lists a value twice; grid coordinates must be unique")
            return vals
        return validate_value(value, sub, key)
    raise AssertionError(spec.kind)


def section(cfg: dict, name: str, schema: dict[str, Key]) -> dict:
    """The validated table ``cfg[name]`` with defaults filled in."""
    table = cfg.get(name, {})
    check_keys(table, schema, name)
    out = {}
    for k, spec in schema.items():
        if k in table:
            out[k] = validate_value(table[k], spec, f"{name}.{k}")
        elif spec.default is not None:
            out[k] = copy.deepcopy(spec.default)
    return out


def group_values(table: dict, name: str, where: str, spec: Group) -> dict[str, Any]:
    """The validated sub table ``table[name]`` of a ``Group`` (defaults filled in)."""
    sub = table.get(name, {})
    if not isinstance(sub, dict):
        raise ConfigError(
            f"config key '{where}.{name}' must be a table {{{', '.join(spec.defaults)}}} ({spec.unit}), "
            f"got {sub!r}"
        )
    check_keys(sub, spec.defaults, f"{where}.{name}")
    key = Key("grid_float", None, spec.unit, spec.check, spec.rule)
    return {k: validate_value(sub.get(k, d), key, f"{where}.{name}.{k}") for k, d in spec.defaults.items()}


def parse_freqs(value, key="sweep.freq_hz") -> list[float]:
    """Frequencies (Hz) from a list or a {start, stop, step} table (stop included when on the grid)."""
    if isinstance(value, dict):
        check_keys(value, {"start": 0, "stop": 0, "step": 0}, key)
        missing = {"start", "stop", "step"} - set(value)
        if missing:
            raise ConfigError(
                f"config key '{key}' needs start, stop and step (Hz); missing {sorted(missing)}"
            )
        start, stop, step = (number(value[k], f"{key}.{k}", "float") for k in ("start", "stop", "step"))
        if step <= 0:
            raise ConfigError(f"config key '{key}.step' must be > 0 Hz, got {step}")
        if stop < start:
            raise ConfigError(f"config key '{key}': stop ({stop}) must be >= start ({start})")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        freqs = [round(start + i * step, 12) for i in range(n)]
    elif isinstance(value, list) and value:
        freqs = [number(v, f"{key}[{i}]", "float") for i, v in enumerate(value)]
    elif isinstance(value, int | float) and not isinstance(value, bool):
        freqs = [float(value)]
    else:
        raise ConfigError(f"config key '{key}' must be a list of Hz or {{start, stop, step}}, got {value!r}")
    bad = [f for f in freqs if not f > 0]
    if bad:
        raise ConfigError(f"config key '{key}': frequencies must be > 0 Hz, got {bad[0]!r}")
    if len(set(freqs)) != len(freqs):
        raise ConfigError(f"config key '{key}' lists a frequency twice")
    return freqs


def resolve_path(path: str, base: Path | None) -> Path:
    """``path`` relative to the config file's folder ``base`` when that file exists there."""
    p = Path(path).expanduser()
    if not p.is_absolute() and base is not None and (base / p).exists():
        return base / p
    return p


def schema_rows(schema: dict) -> list[dict[str, str]]:
    """Reference rows (key, type, unit, default, rule, description) of a section's schema.

    A ``Group`` gives one row per sub key (``name.sub``); any other entry is a free-form
    table whose description is the entry itself (a string) and gives a row of type "table".
    """
    rows = []
    for name, spec in schema.items():
        if isinstance(spec, Group):
            for sub, d in spec.defaults.items():
                rows.append(_row(f"{name}.{sub}", "grid_float", spec.unit, d, spec.rule, spec.doc))
        elif isinstance(spec, Key):
            rows.append(_row(name, spec.kind, spec.unit, spec.default, spec.rule, spec.doc))
        elif isinstance(spec, Table):
            alts = ["true"] * spec.switch + [repr(c) for c in spec.choices]
            rule = "a table" + "".join(f" or {a}" for a in alts)
            rows.append(_row(name, "table", "", None, rule, spec.doc))
            for sub, k in spec.keys.items():
                rows.append(_row(f"{name}.{sub}", k.kind, k.unit, k.default, k.rule, k.doc))
        else:
            rows.append(_row(name, "table", "", None, "", spec if isinstance(spec, str) else ""))
    return rows


def _row(key, kind, unit, default, rule, doc) -> dict[str, str]:
    return {
        "key": key,
        "type": kind,
        "unit": unit,
        "default": "" if default is None else repr(default),
        "rule": rule,
        "description": doc,
    }


def quantity_weights(v, where: str) -> dict[str, float]:
    """A table ``quantity = weight`` (each ≥ 0), e.g. the fit's weights per biodynamic quantity."""
    if not isinstance(v, dict) or not v:
        raise ConfigError(f"config key '{where}' must be a table quantity = weight (>= 0)")
    out = {q: number(w, f"{where}.{q}", "float") for q, w in v.items()}
    bad = [q for q, w in out.items() if w < 0]
    if bad:
        raise ConfigError(f"config key '{where}': the weights of {bad} must be >= 0")
    return out


def check_fit_data(fit: dict, analysis: str) -> None:
    """A [fit] table fits harmonic amplitudes of a frequency response (``data``) or biodynamic
    responses (``targets``), not both."""
    if fit and "targets" in fit and "data" in fit:
        raise ConfigError("config keys 'fit.data' and 'fit.targets' exclude each other: fit one kind of data")
    if fit and "targets" not in fit and analysis != "frequency_response":
        raise ConfigError(
            f"config section 'fit' needs analysis.kind = 'frequency_response', got {analysis!r} "
            "(biodynamic responses are fitted from fit.targets)"
        )


def check_columns(table, columns, required, where: str) -> None:
    """Raise ConfigError naming ``where`` for a column outside ``columns`` or a missing one."""
    unknown = [k for k in table if k not in columns]
    if unknown:
        raise ConfigError(f"{where}: unknown column(s) {unknown}; valid columns are {list(columns)}")
    missing = [k for k in required if k not in table]
    if missing:
        raise ConfigError(f"{where}: missing column(s) {missing}; a row needs {list(required)}")


def keys_of(cls) -> dict[str, Key]:
    """Config keys from a settings class's ``setting`` fields (the engine's settings fields with
    config metadata; the others, e.g. ``harmonics`` set from ``sweep``, are not keys of the
    section): the default, unit, range and doc are the field's, so a new setting is one field."""
    return {
        f.name: Key(
            f.type, f.default, f.metadata["unit"], f.metadata["check"], f.metadata["rule"], f.metadata["doc"]
        )
        for f in dataclasses.fields(cls)
        if "unit" in f.metadata
    }
