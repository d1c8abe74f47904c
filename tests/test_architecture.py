"""The package's shape: layers imported one way only, no cycles, public names in scripts.

Every import of every module is read from its syntax tree, including imports inside functions,
so a deferred import cannot hide a cycle or an import against the layer order.
"""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "jaxseat"
# Each layer may import only from itself and from layers before it.
LAYERS = (
    "foam", "comfort", "engine", "models", "io", "setups", "analyses", "identification", "plots",
    "foam_block", "seat", "reproduce", "cli",
)  # fmt: skip
MAX_LINES = 500


def _modules() -> dict[str, Path]:
    out = {}
    for p in sorted(PKG.rglob("*.py")):
        parts = list(p.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES.get(name, Path()).name == "__init__.py"


def _imports(name: str, path: Path) -> list[tuple[str, int]]:
    """Absolute jaxseat modules imported by a module (``from pkg import submodule`` resolves to
    the submodule), with line numbers."""
    tree = ast.parse(path.read_text())
    package = name if _is_package(name) else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names if a.name.split(".")[0] == "jaxseat"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.split(".")[0] != "jaxseat":
                continue
            subs = [f"{mod}.{a.name}" for a in node.names if f"{mod}.{a.name}" in MODULES]
            found += [(s, node.lineno) for s in subs] or [(mod, node.lineno)]
    return found


GRAPH = {m: _imports(m, p) for m, p in MODULES.items()}


def _layer(module: str) -> int | None:
    parts = module.split(".")
    if len(parts) == 1 or parts[1] in ("__init__",):
        return None  # the package facade
    if parts[1] == "__main__":
        return LAYERS.index("cli")
    return LAYERS.index(parts[1]) if parts[1] in LAYERS else -1


def test_every_module_belongs_to_a_layer():
    stray = [m for m in MODULES if _layer(m) == -1]
    assert not stray, f"modules outside the layers {LAYERS}: {stray}"


def test_imports_follow_the_layer_order():
    bad = []
    for mod, imports in GRAPH.items():
        src = _layer(mod)
        if src is None:
            continue
        for target, line in imports:
            dst = _layer(target)
            if dst is None:
                bad.append(f"{MODULES[mod].relative_to(ROOT)}:{line} imports the package facade {target}")
            elif dst > src:
                where = f"{MODULES[mod].relative_to(ROOT)}:{line}"
                bad.append(f"{where} ({LAYERS[src]}) imports {target} ({LAYERS[dst]})")
    assert not bad, "imports against the layer order:\n" + "\n".join(bad)


def _cycles() -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w, _ in GRAPH.get(v, []):
            if w not in MODULES:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in MODULES:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles():
    assert _cycles() == []


def test_cycle_detector_finds_a_cycle():
    GRAPH["jaxseat.foam._law"].append(("jaxseat.foam._cyclic", 0))
    GRAPH["jaxseat.foam._cyclic"].append(("jaxseat.foam._law", 0))
    try:
        assert ["jaxseat.foam._cyclic", "jaxseat.foam._law"] in _cycles()
    finally:
        GRAPH["jaxseat.foam._law"].pop()
        GRAPH["jaxseat.foam._cyclic"].pop()


def test_subpackages_re_export_public_names():
    for p in sorted(PKG.rglob("__init__.py")):
        text = p.read_text()
        names = re.findall(r"^from \.\S* import (\w+) as (\w+)$", text, re.M)
        assert names, f"{p.relative_to(ROOT)} exports nothing"
        assert all(a == b for a, b in names), f"{p.relative_to(ROOT)}: re-export as 'X as X'"
        assert not any(b.startswith("_") for _, b in names), (
            f"{p.relative_to(ROOT)} re-exports a private name"
        )


SCRIPT_DIRS = ("experiments", "benchmarks")


def _all_of(text: str) -> list[str] | None:
    """The ``__all__`` list of a module's source (None without one)."""
    for n in ast.parse(text).body:
        if isinstance(n, ast.Assign) and [getattr(t, "id", "") for t in n.targets] == ["__all__"]:
            return list(ast.literal_eval(n.value))
    return None


# Every name in some __init__'s __all__ (the public API).
PUBLIC = {name for p in PKG.rglob("__init__.py") for name in _all_of(p.read_text()) or ()}


@pytest.mark.parametrize("folder", SCRIPT_DIRS)
def test_scripts_import_public_names_only(folder):
    bad = []
    for p in sorted((ROOT / folder).rglob("*.py")):
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("jaxseat"):
                private = [s for s in node.module.split(".") if s.startswith("_")]
                private += [a.name for a in node.names if a.name.startswith("_")]
                if private:
                    bad.append(f"{p.relative_to(ROOT)}:{node.lineno} {node.module}: {private}")
                internal = [
                    a.name
                    for a in node.names
                    if a.name not in PUBLIC and f"{node.module}.{a.name}" not in MODULES
                ]
                if internal:
                    bad.append(f"{p.relative_to(ROOT)}:{node.lineno} {node.module}: not public: {internal}")
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("jaxseat") and any(s.startswith("_") for s in a.name.split(".")):
                        bad.append(f"{p.relative_to(ROOT)}:{node.lineno} {a.name}")
            elif (
                isinstance(node, ast.Attribute)
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
            ):
                if isinstance(node.value, ast.Name) and node.value.id in ("jaxseat", "js"):
                    bad.append(f"{p.relative_to(ROOT)}:{node.lineno} {node.value.id}.{node.attr}")
    assert not bad, "private jaxseat names in scripts:\n" + "\n".join(bad)


def test_no_model_name_branches_outside_the_setups():
    pattern = re.compile(r"""model\s*[!=]=\s*["']""")
    bad = [
        f"{p.relative_to(ROOT)}:{i}"
        for p in PKG.rglob("*.py")
        if "setups" not in p.relative_to(PKG).parts
        for i, line in enumerate(p.read_text().splitlines(), 1)
        if pattern.search(line)
    ]
    assert not bad, "model-name branches outside jaxseat/setups: " + ", ".join(bad)


def _private_imports_across_packages(graph=None) -> list[str]:
    """Imports of another package's private module (``..io._schema``) instead of its __init__."""
    bad = []
    for name, targets in (GRAPH if graph is None else graph).items():
        package = name if _is_package(name) else name.rpartition(".")[0]
        for target, line in targets:
            owner, _, leaf = target.rpartition(".")
            inside = owner == package or package.startswith(owner + ".")  # its own, or its parent's
            if leaf.startswith("_") and leaf != "__main__" and not inside:
                bad.append(f"{name}:{line} imports {target}")
    return bad


def test_packages_import_each_other_through_their_inits():
    """A package reaches another package only through its __init__ (its public names); its
    private modules are its own (a subpackage's modules may use their parent's)."""
    bad = _private_imports_across_packages()
    assert not bad, "private imports across packages:\n" + "\n".join(bad)


def test_the_private_import_detector_finds_one():
    graph = {"jaxseat.setups._x": [("jaxseat.io._schema", 3), ("jaxseat.io", 4), ("jaxseat.setups._y", 5)]}
    assert _private_imports_across_packages(graph) == ["jaxseat.setups._x:3 imports jaxseat.io._schema"]


METHOD_NAMES = {"transient", "shooting", "harmonic_balance"}
CONFIG_LAYER = ("io", "setups", "cli")  # where a sweep.method string becomes a solver object


def _method_string_tests(tree: ast.AST) -> list[int]:
    """Lines comparing with a method name, or passing one as ``method=`` (an analysis ``kind``
    may be called "transient": a time response, not a solver)."""
    hits = []
    for node in ast.walk(tree):
        operands = [node.left, *node.comparators] if isinstance(node, ast.Compare) else []
        if any(getattr(o, "id", getattr(o, "attr", None)) == "kind" for o in operands):
            continue
        if isinstance(node, ast.Compare):
            consts = [node.left, *node.comparators]
            consts += [
                e for c in node.comparators if isinstance(c, ast.Tuple | ast.Set | ast.List) for e in c.elts
            ]
            if any(isinstance(c, ast.Constant) and c.value in METHOD_NAMES for c in consts):
                hits.append(node.lineno)
        if isinstance(node, ast.keyword) and node.arg in ("method", "hb"):
            if not (isinstance(node.value, ast.Constant) and node.value.value not in METHOD_NAMES):
                hits.append(node.value.lineno)
    return hits


def test_no_method_strings_below_the_config_layer():
    """Solvers are objects (``Transient``, ``Shooting``, ``HarmonicBalance``): below the config
    layer no code tests a method name or passes ``method=`` / ``hb=`` to pick one."""
    bad = [
        f"{p.relative_to(ROOT)}:{line}"
        for p in PKG.rglob("*.py")
        if p.relative_to(PKG).parts[0] not in CONFIG_LAYER
        for line in _method_string_tests(ast.parse(p.read_text()))
    ]
    assert not bad, "method-string tests below the config layer: " + ", ".join(bad)


def test_the_method_string_detector_finds_one():
    src = 'if spec.method in ("shooting", "x"):\n    pass\n'
    src += 'sweep(m, method=spec.method)\nsel(f, method="nearest")\nif kind == "transient": pass\n'
    assert _method_string_tests(ast.parse(src)) == [1, 3]


def test_modules_hold_one_concept():
    big = {
        str(p.relative_to(ROOT)): n
        for p in PKG.rglob("*.py")
        if (n := len(p.read_text().splitlines())) > MAX_LINES
    }
    assert not big, f"modules over {MAX_LINES} lines: {big}"


def test_no_file_cites_the_unshipped_model_notes():
    hits = [
        str(p.relative_to(ROOT))
        for folder in ("jaxseat", "tests", "experiments", "benchmarks", "docs", "configs")
        for p in (ROOT / folder).rglob("*")
        if p.is_file()
        and p.suffix in (".py", ".md", ".toml")
        and p.name != Path(__file__).name
        and ("MODEL" + ".md" in p.read_text() or "shared/" + "seed" in p.read_text())
    ]
    hits += ["README.md"] if "MODEL" + ".md" in (ROOT / "README.md").read_text() else []
    assert not hits, f"files citing the model notes outside the repository: {hits}"


FAMILIES = ("foam_block", "seat")


def _family(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in FAMILIES else None


def test_model_families_do_not_import_each_other():
    bad = [
        f"{MODULES[m].relative_to(ROOT)}:{line} imports {t}"
        for m, imports in GRAPH.items()
        for t, line in imports
        if _family(m) and _family(t) and _family(m) != _family(t)
    ]
    assert not bad, "model families importing each other:\n" + "\n".join(bad)


def _public_api(inits: dict[str, str]) -> list[str]:
    """Problems with the public names of some ``__init__`` sources (package -> text): each has an
    ``__all__`` of names it binds; a subpackage re-exports only its own modules; no name is in
    two ``__all__``s (the top level's names leave their subpackage's)."""
    bad, owner = [], {}
    for pkg, text in inits.items():
        tree = ast.parse(text)
        bound = {a.asname or a.name for n in tree.body if isinstance(n, ast.ImportFrom) for a in n.names}
        names = _all_of(text)
        if names is None:
            bad.append(f"{pkg}: no __all__")
            continue
        bad += [f"{pkg}: __all__ names {n!r}, which it does not import" for n in names if n not in bound]
        if pkg != "jaxseat":
            bad += [
                f"{pkg}: re-exports {'.' * n.level}{n.module} (another package's names)"
                for n in tree.body
                if isinstance(n, ast.ImportFrom)
                and n.level != 1
                and any(not a.name.startswith("_") for a in n.names)
                and any((a.asname or a.name) in names for a in n.names)
            ]
        for n in names:
            if n in owner:
                bad.append(f"{n!r} is public in both {owner[n]} and {pkg}")
            owner[n] = pkg
    return bad


def _inits() -> dict[str, str]:
    return {
        ".".join(p.parent.relative_to(ROOT).parts): p.read_text() for p in sorted(PKG.rglob("__init__.py"))
    }


def test_each_public_name_is_exported_once():
    bad = _public_api(_inits())
    assert not bad, "public API:\n" + "\n".join(bad)
    total = sum(len(_all_of(t)) for t in _inits().values())
    assert total <= 150, f"{total} public names: the count only goes down (issue target 150)"


def test_the_public_api_check_finds_a_name_exported_twice():
    a = "from ._x import f as f\n__all__ = ['f']\n"
    assert _public_api({"jaxseat.a": a, "jaxseat.b": a}) == ["'f' is public in both jaxseat.a and jaxseat.b"]
    assert _public_api({"jaxseat.a": "from ._x import f as f\n"}) == ["jaxseat.a: no __all__"]
    assert _public_api({"jaxseat.a": "from ..b import g as g\n__all__ = ['g']\n"}) == [
        "jaxseat.a: re-exports ..b (another package's names)"
    ]
