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

#: The only packages a function may import (every optseek module and every other package is imported at
#: module level): optional extras, and the heavy dependencies that only some calls need, kept out of
#: ``import optseek`` and the CLI's start-up.  Each with why.
LAZY_IMPORTS = {
    "matplotlib": "the plots only (and the Agg backend chosen before pyplot is imported)",
    "pandas": "to_pandas() only",
    "control": "python-control's objects are converted on input only (as_system, Loop)",
    "scipy": "scipy.signal / scipy.linalg routines of a few calls (the rest import numpy only)",
    "casadi": "the fixed-order NLP only",
    "cvxpy": "the cvxpy backend and the H-infinity design only",
    "dask": "optional extra [study]: the Dask executors",
    "distributed": "optional extra [study]: the Dask executors",
    "tqdm": "optional extra [study]: the progress bar",
    "slycot": "optional extra [slicot]: the classical H-infinity reference",
    "highspy": "optional extra [solvers]",
    "daqp": "optional extra [solvers]",
    "pyarrow": "optional extra [study]: Parquet export",
}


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
                    # Importing a.b.c runs a/b/__init__.py first: an edge to each package on the way, but
                    # those the importer is inside (a package's own modules do not re-run its __init__).
                    pkg = name
                    while "." in pkg:
                        pkg = pkg.rsplit(".", 1)[0]
                        if pkg in MODULES and pkg != mod and not mod.startswith(pkg + "."):
                            out.append((mod, pkg, local))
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


def test_no_import_cycle():
    assert cycles(IMPORTS) == set()


def local_imports() -> list[tuple[str, int, str]]:
    """``(module, line, imported)`` for every import inside a function, of any package."""
    out = []
    for mod, path in MODULES.items():
        for fn in ast.walk(ast.parse(path.read_text())):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if isinstance(node, ast.Import):
                    out += [(mod, node.lineno, a.name) for a in node.names]
                elif isinstance(node, ast.ImportFrom):
                    out.append((mod, node.lineno, "." * node.level + (node.module or "")))
    return out


def test_no_function_imports_an_optseek_module():
    assert [(a, b) for a, b, local in IMPORTS if local] == []


def test_function_local_imports_are_only_the_listed_lazy_packages():
    bad = [f"{m}:{line} imports {name}" for m, line, name in local_imports()
           if name.startswith(".") or name.split(".")[0] not in LAZY_IMPORTS]  # fmt: skip
    assert bad == []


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


def test_a_planted_function_local_import_is_found(tmp_path, monkeypatch):
    """A stdlib import inside a function is flagged; a listed lazy package is not."""
    pkg = tmp_path / "p"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    import json\n    import matplotlib\n    from . import b\n")
    (pkg / "b.py").write_text("")
    monkeypatch.setattr(f"{__name__}.ROOT", tmp_path)
    monkeypatch.setattr(f"{__name__}.PACKAGE", pkg)
    monkeypatch.setattr(f"{__name__}.MODULES", _modules())
    flagged = {name for _, _, name in local_imports() if name.startswith(".") or name.split(".")[0] not in LAZY_IMPORTS}
    assert flagged == {"json", "."}


def test_importing_a_submodule_counts_as_importing_its_package(tmp_path, monkeypatch):
    """``from .q.m import y`` runs ``q/__init__.py``: a cycle through a package's ``__init__`` is found."""
    pkg = tmp_path / "p"
    (pkg / "q").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .q.m import y\n")
    (pkg / "q" / "__init__.py").write_text("from ..a import x\n")
    (pkg / "q" / "m.py").write_text("y = 1\n")
    monkeypatch.setattr(f"{__name__}.ROOT", tmp_path)
    monkeypatch.setattr(f"{__name__}.PACKAGE", pkg)
    monkeypatch.setattr(f"{__name__}.MODULES", _modules())
    assert cycles(imports()) == {frozenset({"p.a", "p.q"})}
