"""Parameter addresses of a fit: look-up of (possibly bare) names among a model's addresses.

Each setup lists its model's addresses (``jaxseat.setups.Setup.addresses``; e.g. the foam
block's ``foam_block.damping``, the seat's ``seat.foam_thickness_bottom``, the foam law's
``foam.k_scale``); an ``Address`` sets a value in a model (traceable) and
in a resolved config. The bare name is accepted where it is unique (``damping``).
"""

from __future__ import annotations

import re
from typing import Any

from ..setups import Address, get_setup

__all__ = ["Address", "addresses", "apply", "resolve"]


def addresses(model_kind: str, n_k: int, n_prony: int) -> dict[str, Address]:
    """All parameter addresses of a registered model (``n_k`` elastic, ``n_prony`` Prony terms)."""
    return get_setup(model_kind).addresses(n_k, n_prony)


def resolve(name: str, table: dict[str, Address]) -> Address:
    """The address of a (possibly bare) parameter name; raises KeyError with a hint."""
    if name in table:
        return table[name]
    matches = [k for k in table if k.split(".", 1)[1] == name]
    if len(matches) == 1:
        return table[matches[0]]
    if len(matches) > 1:
        raise KeyError(f"fit parameter '{name}' is ambiguous; write one of {matches}")
    pattern = re.sub(r"\d+$", "<i>", name)
    known = sorted({re.sub(r"\d+$", "<i>", k) for k in table})
    raise KeyError(f"fit parameter '{name}' ({pattern}) is not a field of this model. Known names: {known}")


def apply(model: Any, addrs: tuple[Address, ...], values) -> Any:
    """Copy of ``model`` with each address set to ``values[i]`` (traceable)."""
    for i, a in enumerate(addrs):
        model = a.set_model(model, values[i])
    return model
