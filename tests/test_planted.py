"""The planted regressions still apply: each one's original text occurs exactly once in its file.

(``make planted`` plants them and runs the suite, minutes; this check is instant, so that an edit
that moves a regression's text fails here first rather than in CI's last step.)
"""

from __future__ import annotations

import pytest

from tests.mutation.planted import REGRESSIONS, ROOT


@pytest.mark.parametrize("reg", REGRESSIONS, ids=[r.name for r in REGRESSIONS])
def test_each_planted_regression_finds_its_text_once(reg):
    found = (ROOT / reg.path).read_text().count(reg.old)
    assert found == 1, f"{reg.name}: found {found} times; update its text in tests/mutation/planted.py"
    assert reg.old != reg.new


def test_a_regressions_own_tests_run_first():
    """The suite stops at its first failure: the file written to catch a regression runs before the others."""
    from tests.mutation.planted import Regression, tests_for

    reg = Regression(
        "x", "optseek/adapt/probe.py", "", "", "", tests=("tests/test_planted.py", "tests/adapt/test_tail.py")
    )
    got = tests_for(reg)
    assert got[:2] == ["tests/test_planted.py", "tests/adapt/test_tail.py"]
    assert "tests/adapt/test_probe.py" in got[2:] and got[2:] == sorted(got[2:])  # the module's own, after them
    assert len(got) == len(set(got))
    node = "tests/adapt/test_tail.py::test_the_joint_posterior_and_likelihood_are_the_dense_gls_fit"
    got = tests_for(Regression("y", "optseek/adapt/tail.py", "", "", "", tests=(node,)))
    assert got[:2] == [node, "tests/adapt/test_tail.py"]  # pytest runs a whole file where it stands


def test_a_copy_that_does_not_import_is_not_caught():
    """A planted break that stops ``import optseek`` fails every test, but it is not a regression the tests caught."""
    from tests.mutation.planted import Regression, run

    text = (ROOT / "optseek/__init__.py").read_text()
    first = next(line for line in text.splitlines() if line.startswith(("from ", "import ")))
    reg = Regression("no_import", "optseek/__init__.py", first, "raise ImportError('planted')", "", tests=())
    _, caught, _, detail = run(reg, ["tests/test_planted.py"])
    assert not caught and "not imported" in detail and "planted" in detail


@pytest.mark.parametrize("reg", [r for r in REGRESSIONS if any("::" in t for t in r.tests)], ids=lambda r: r.name)
def test_each_named_test_exists(reg):
    """A regression's own tests may name one test (run first, so the suite stops there): it must still exist."""
    for node in reg.tests:
        path, _, name = node.partition("::")
        assert (ROOT / path).is_file(), f"{reg.name}: {path} is gone; update its tests in tests/mutation/planted.py"
        if name:
            func = name.split("[")[0]
            assert f"def {func}(" in (ROOT / path).read_text(), f"{reg.name}: {node} is gone; update its tests"
