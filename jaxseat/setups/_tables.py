"""Reference tables of every registered model's config schema (for docs and ``jaxseat keys``)."""

from __future__ import annotations

from ..io import GENERIC_SECTIONS, schema_rows
from ._registry import get_setup, setup_names


def schema_tables() -> dict[str, dict[str, list[dict[str, str]]]]:
    """Rows (key, type, unit, default, rule, description) per config section.

    Returns ``{"generic": {section: rows}, <model>: {section: rows}, ...}``: the sections every
    model shares, then each registered model's own and analysis sections, in registration order.
    ``analysis.kind`` lists each model's analyses in its rule (the first is the default).
    """
    out = {"generic": {name: schema_rows(schema) for name, schema in GENERIC_SECTIONS.items()}}
    for name in setup_names():
        setup = get_setup(name)
        own = {
            sec: schema_rows(schema) for sec, schema in {**setup.sections, **setup.analysis_sections}.items()
        }
        own["analysis"] = [
            {
                "key": "kind",
                "type": "str",
                "unit": "",
                "default": repr(setup.analyses[0]),
                "rule": f"one of {setup.analyses}",
                "description": "the analysis",
            }
        ]
        out[name] = own
    return out
