"""Settings fields that carry their config metadata, so each default is written once.

A solver's or model's settings class declares a field with ``setting(default, unit, rule, check,
doc)``; its ``__check_init__`` calls ``check_settings`` (the same predicates), and the config layer
builds its key table from the fields (``jaxseat.io``), so adding a setting is one field.
"""

from __future__ import annotations

import dataclasses

import equinox as eqx


def setting(default, unit: str, rule: str = "", check=None, doc: str = ""):
    """A static field with its config metadata: ``unit`` ("" none, "1" dimensionless, or a short
    note), its valid range (``check``, a predicate, and ``rule``, the same in words, e.g. "> 0")
    and a one-line ``doc``."""
    return eqx.field(static=True, default=default, metadata=dict(unit=unit, rule=rule, check=check, doc=doc))


def check_settings(obj, prefix: str) -> None:
    """Raise ValueError naming ``prefix.field`` for the first ``setting`` field out of its range."""
    for f in dataclasses.fields(obj):
        check, value = f.metadata.get("check"), getattr(obj, f.name)
        if check is not None and not check(value):
            raise ValueError(f"{prefix}.{f.name} = {value!r} must be {f.metadata['rule']}")


def at_least(n):
    """The predicate x ≥ n."""
    return lambda x: x >= n


def positive(x) -> bool:
    return x > 0


def one_of(choices):
    """(rule, check) of ``setting`` for a value among ``choices``."""
    return f"one of {tuple(choices)}", (lambda s: s in choices)
