"""Packaging: optional solvers are optional, and the problems ship inside the package."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import optseek
from optseek.programs import available_solvers
from optseek.programs.backends import BACKENDS, SolverNotFound, get_backend

#: Run in a fresh interpreter where the optional solver packages cannot be imported.
BLOCKER = textwrap.dedent(
    """
    import importlib.abc, sys
    BLOCKED = {"daqp", "highspy", "slycot"}
    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in BLOCKED:
                raise ModuleNotFoundError(f"No module named {name!r} (blocked by the test)")
            return None
    sys.meta_path.insert(0, Block())
    import importlib.util
    real = importlib.util.find_spec
    importlib.util.find_spec = lambda n, *a: None if n.split(".")[0] in BLOCKED else real(n, *a)
    """
)


def _run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", BLOCKER + textwrap.dedent(code)], capture_output=True, text=True, timeout=300
    )


def test_import_and_solve_without_optional_solvers():
    proc = _run(
        """
        import optseek, optseek.programs
        from optseek.programs import available_solvers, min_settle_time
        from optseek.programs.backends import SolverNotFound, get_backend
        have = available_solvers()
        assert "daqp" not in have and "highs" not in have and "clarabel" in have, have
        res = min_settle_time(optseek.load_problem("stw").system, r_max=2.0, sensitivity_gains=None)
        assert res.ks == 4 and res.status == "optimal", (res.ks, res.status)
        assert {p.solver for p in res.probes} <= {"clarabel", "none"}, res.probes
        for name, pip in (("daqp", "pip install 'daqp>=0.11'"), ("highs", "pip install highspy")):
            try:
                get_backend(name)
            except SolverNotFound as e:
                assert pip in str(e), str(e)
            else:
                raise AssertionError(name + " should be missing")
        from optseek.inverses.hinf import classical_hinf
        try:
            classical_hinf(optseek.load_problem("stw").system, delta=3)
        except SolverNotFound as e:
            assert "pip install slycot" in str(e)
        else:
            raise AssertionError("classical_hinf should need slycot")
        from optseek.inverses.hinf import hinf_design
        d = hinf_design(optseek.load_problem("stw").system, delta=3, order=13)  # exact norm without SLICOT
        assert abs(d.exact_norm - d.grid_norm) <= 1e-2 * d.grid_norm, (d.exact_norm, d.grid_norm)
        print("ok")
        """
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip().endswith("ok")


def test_cli_without_optional_solvers():
    proc = _run(
        """
        import sys
        from optseek.cli import main
        code = main(["min-ks", "--problem", "stw", "--solver", "daqp"])
        sys.exit(code)
        """
    )
    assert proc.returncode == 1
    assert "optseek: error: solver 'daqp' is not installed: pip install 'daqp>=0.11'" in proc.stderr


def test_registry_declares_what_each_backend_needs():
    for name, info in BACKENDS.items():
        assert info.pip and info.requires
        if name in available_solvers():
            cls = get_backend(name)
            assert cls.name == name
        assert info.can.objectives and info.can.objectives <= set(optseek.programs.OBJECTIVES)


def test_the_policy_chooses_without_importing_a_solver():
    """Capabilities live in the registry: choosing and checking solvers imports no solver package."""
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys\n"
            "import optseek\n"
            "from optseek.programs import policy\n"
            "from optseek.programs.spec import ProgramSpec\n"
            "spec = ProgramSpec((optseek.load_problem('stw').system,), 300, optseek.Band())\n"
            "name = policy.default_solver(300)\n"
            "policy.check_solvers(spec, name, 'clarabel')\n"
            "policy.optimizers('peak', 300, name, 'clarabel')\n"
            "bad = [m for m in ('daqp', 'highspy', 'clarabel', 'cvxpy', 'osqp') if m in sys.modules]\n"
            "print(name, bad)\n",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    name, bad = proc.stdout.split(" ", 1)
    assert name in BACKENDS and bad.strip() == "[]", proc.stdout


def test_only_the_backends_package_imports_a_backend_module():
    """Backend modules (and their solver packages) are reached through the registry only."""
    import ast
    from pathlib import Path

    root = Path(optseek.__file__).parent
    backend_modules = {info.module for info in BACKENDS.values()}
    solvers = {"daqp", "highspy", "clarabel", "osqp"}
    offenders = []
    for path in root.rglob("*.py"):
        if "backends" in path.relative_to(root).parts:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            for n in names:
                parts = n.split(".")
                if parts[0] in solvers or ("backends" in parts and set(parts) & backend_modules):
                    offenders.append(f"{path.relative_to(root)}: {n}")
    assert not offenders, offenders


def test_unknown_solver_lists_the_choices():
    with pytest.raises(SolverNotFound, match="choose one of daqp, highs, clarabel"):
        get_backend("gurobi")


def test_problems_ship_inside_the_package_and_the_top_level_links_them():
    pkg = Path(optseek.__file__).parent / "problems"
    shipped = sorted(p.name for p in pkg.glob("*.toml"))
    assert shipped == ["ieej_hdd.toml", "stw.toml"]
    top = Path(__file__).resolve().parents[1] / "problems"
    if top.is_dir():  # in a checkout: one copy of each file, linked from problems/
        for name in shipped:
            assert (top / name).resolve() == (pkg / name).resolve()


def test_the_license_is_an_spdx_expression():
    """setuptools >= 77 reads ``license = "MIT"``; the table form is deprecated (an error after 2027-02-18)."""
    import tomllib

    meta = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert meta["project"]["license"] == "MIT"
    assert any(r.startswith("setuptools>=77") for r in meta["build-system"]["requires"])
