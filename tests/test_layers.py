"""The package's layers (docs/architecture.md): no upward import, no cycle, every module placed.

Imports are read with ``ast`` from every module, function-local and ``TYPE_CHECKING`` ones included
(a lazy import still ties two modules together).
"""

from __future__ import annotations

import ast
import fnmatch
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "optseek"

#: Cycles that issue 18 removes, each with where it comes from.  A cycle not listed fails, and so does a
#: listed one that is gone (the list only shrinks).
KNOWN_CYCLES = {
    # population's module __getattr__ re-exports ResonancePopulation / SpreadPopulation from hdd_populations
    frozenset({"optseek.population", "optseek.hdd_populations"}),
    # the sub-commands take the shared argument types from cli, which dispatches to them
    frozenset({
        "optseek.cli", "optseek.commands", "optseek.fixed_order.commands", "optseek.studies.commands",
        "optseek.verify_command",
    }),
}  # fmt: skip
#: Function-local imports of optseek modules today (lazy imports for the CLI's start-up, and to dodge the
#: cycles above); issue 18 keeps them only for optional dependencies.  More fails: the count only falls.
LOCAL_IMPORTS_NOW = 102


def _modules() -> dict[str, Path]:
    out = {}
    for p in PACKAGE.rglob("*.py"):
        parts = list(p.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _layers() -> list[tuple[int, str, list[str]]]:
    text = (ROOT / "docs" / "architecture.md").read_text()
    block = re.search(r"```layers\n(.*?)```", text, re.S)
    assert block, "docs/architecture.md has no ```layers block"
    out = []
    for line in block.group(1).strip().splitlines():
        head, patterns = line.split(":", 1)
        level, name = head.split()
        out.append((int(level), name, [p.strip() for p in patterns.split(",")]))
    return out


LAYERS = _layers()


def layer_of(module: str) -> int | None:
    """The level of the first layer (top-down) with a pattern matching ``module``."""
    for level, _, patterns in LAYERS:
        if any(fnmatch.fnmatchcase(module, p) for p in patterns):
            return level
    return None


def _target(module: str, node: ast.ImportFrom, is_package: bool) -> str:
    if node.level == 0:
        return node.module or ""
    parts = module.split(".") if is_package else module.split(".")[:-1]
    parts = parts[: len(parts) - (node.level - 1)]
    return ".".join(parts + ([node.module] if node.module else []))


def imports() -> list[tuple[str, str, bool]]:
    """``(importer, imported, local)`` for every import of an optseek module by an optseek module."""
    out = []
    for mod, path in MODULES.items():
        tree = ast.parse(path.read_text())
        parent = {c: n for n in ast.walk(tree) for c in ast.iter_child_nodes(n)}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                base = _target(mod, node, path.name == "__init__.py")
                names = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            q, local = node, False
            while q in parent and not local:
                q = parent[q]
                local = isinstance(q, (ast.FunctionDef, ast.AsyncFunctionDef))
            for name in names:
                while name not in MODULES and "." in name:
                    name = name.rsplit(".", 1)[0]
                if name in MODULES and name != mod:
                    out.append((mod, name, local))
    return out


IMPORTS = imports()


def cycles(edges: list[tuple[str, str, bool]]) -> set[frozenset[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for a, b, _ in edges:
        graph[a].add(b)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: set[frozenset[str]] = set()

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.add(frozenset(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_every_module_is_in_a_layer():
    assert [m for m in MODULES if layer_of(m) is None] == []


def test_no_module_imports_a_higher_layer():
    up = [f"{a} (layer {layer_of(a)}) imports {b} (layer {layer_of(b)})" for a, b, _ in IMPORTS
          if (layer_of(b) or 0) > (layer_of(a) or 0)]  # fmt: skip
    assert up == []


def test_no_cycle_but_the_known_ones_and_those_still_there():
    found = cycles(IMPORTS)
    assert found - KNOWN_CYCLES == set(), "new import cycle(s)"
    assert KNOWN_CYCLES - found == set(), "a known cycle is gone: remove it from KNOWN_CYCLES"


def test_function_local_imports_do_not_grow():
    assert sum(local for *_, local in IMPORTS) <= LOCAL_IMPORTS_NOW


@pytest.mark.parametrize(
    ("source", "expect"),
    [
        ("from .b import x\n", {("p.a", "p.b")}),
        ("def f():\n    from .b import x\n", {("p.a", "p.b")}),
        ("from . import b\n", {("p.a", "p.b")}),
    ],
)
def test_the_walker_sees_module_level_local_and_package_imports(source, expect, tmp_path, monkeypatch):
    """The checks above can fail: a planted import is found, at module level and inside a function."""
    pkg = tmp_path / "p"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text(source)
    (pkg / "b.py").write_text("from .a import y\n")  # and back: a cycle
    monkeypatch.setattr(f"{__name__}.ROOT", tmp_path)
    monkeypatch.setattr(f"{__name__}.PACKAGE", pkg)
    monkeypatch.setattr(f"{__name__}.MODULES", _modules())
    edges = imports()
    assert expect <= {(a, b) for a, b, _ in edges}
    assert cycles(edges) == {frozenset({"p.a", "p.b"})}
