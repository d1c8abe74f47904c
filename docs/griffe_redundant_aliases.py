"""Griffe extensions for the docs build: a package's API page lists exactly the names of its
``__all__`` (the names it imports for its sibling packages stay off the page; a name the top level
promotes is documented there only); without an ``__all__`` a name re-exported as
``from .x import Name as Name`` is public. A grouped docstring entry (``a, b: what``) becomes one
row per name."""

from __future__ import annotations

import ast
import re
from typing import Any

import griffe


def _redundant(name: ast.alias, target: str) -> bool:
    return name.asname is not None and name.asname == name.name.rsplit(".", 1)[-1] == target


class RedundantAliasesArePublic(griffe.Extension):
    def on_alias_instance(self, *, node: Any, alias: griffe.Alias, **kwargs: Any) -> None:
        if isinstance(node, ast.Import | ast.ImportFrom):
            if any(_redundant(n, alias.name) for n in node.names):
                alias.public = True

    def on_module_members(self, *, mod: griffe.Module, **kwargs: Any) -> None:
        if mod.exports is None:
            return
        listed = {str(getattr(e, "name", e)) for e in mod.exports}
        for name, member in mod.members.items():
            if not name.startswith("_") and (member.is_alias or not member.is_module):
                member.public = name in listed


_SECTION = re.compile(r"^(\s*)(Args|Arguments|Attributes|Parameters|Returns|Raises|Yields):\s*$")
_GROUPED = re.compile(r"^(\s+)([A-Za-z_]\w*(?:\s*,\s*[A-Za-z_]\w*)+):\s(.*)$")


def split_grouped_entries(text: str) -> str:
    """Docstring text with each grouped entry of an Args/Attributes section (``a, b: what``, which
    the Google parser reads as one name ``a,`` of type ``b``) written once per name, its
    continuation lines repeated, so every name gets its own row on the API pages."""
    lines, out, i, in_section = text.splitlines(), [], 0, None
    while i < len(lines):
        line = lines[i]
        head = _SECTION.match(line)
        if head:
            in_section = len(head.group(1))
        elif line.strip() and in_section is not None and len(line) - len(line.lstrip()) <= in_section:
            in_section = None
        m = _GROUPED.match(line) if in_section is not None else None
        if not m:
            out.append(line)
            i += 1
            continue
        indent, first = m.group(1), m.group(3)
        names = [n.strip() for n in m.group(2).split(",")]
        j = i + 1
        while j < len(lines) and (
            not lines[j].strip() or len(lines[j]) - len(lines[j].lstrip()) > len(indent)
        ):
            j += 1
        rest = lines[i + 1 : j]
        while rest and not rest[-1].strip():
            rest.pop()
        for name in names:
            out.append(f"{indent}{name}: {first}")
            out.extend(rest)
        out.extend(lines[i + 1 + len(rest) : j])
        i = j
    return "\n".join(out)


class GroupedEntriesSplit(griffe.Extension):
    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None and "," in obj.docstring.value:
            obj.docstring.value = split_grouped_entries(obj.docstring.value)
