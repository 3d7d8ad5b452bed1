"""Flags that do not apply are refused, not ignored; repeated list values are refused; pools fit the work."""

from __future__ import annotations

from pathlib import Path

import pytest

from optseek.cli import main

SMOKE = str(Path(__file__).parents[2] / "problems/studies/smoke.toml")


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("flag", [["--grid", "4"], ["--no-search"], ["--search"], ["--no-vertices"]])
def test_verification_flags_without_a_population_are_refused(capsys, flag):
    code, out, err = _run(capsys, "min-ks", "--problem", "stw", *flag)
    assert code == 1 and out == ""
    assert flag[0] in err and "add --population" in err


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--method", "lp", "--worst-case"], "--worst-case: NLP options"),
        (["--method", "lp", "--simulation", "recursion"], "--simulation: NLP options"),
        (["--method", "lp", "--compare-starts"], "--compare-starts: NLP options"),
        (["--method", "nlp", "--vibration-level", "0.2"], "--vibration-level bounds rows linear in the taps"),
    ],
)
def test_design_inverse_refuses_options_of_the_other_method(capsys, extra, match):
    code, out, err = _run(capsys, "design-inverse", "--problem", "stw", "--population", SMOKE, "--order", "3", *extra)
    assert code == 1 and out == "" and match in err


@pytest.mark.parametrize(
    "argv",
    [
        ["design-inverse", "--problem", "stw", "--population", SMOKE, "--orders", "3,3"],
        ["adapt", "--problem", "stw", "--population", SMOKE, "--members", "0,0"],
    ],
)
def test_a_value_given_twice_is_refused(capsys, argv):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    assert "given more than once" in capsys.readouterr().err


def test_workers_far_above_the_work_start_no_idle_processes(stw, monkeypatch):
    """Two members and 64 workers: the pool has two processes (each a Python with numpy and the solvers)."""
    from optseek.adapt import report
    from optseek.population import LoopGainPopulation

    sizes = []
    real = report.ProcessPoolExecutor

    def spy(max_workers=None, **kw):
        sizes.append(max_workers)
        return real(max_workers=max_workers, **kw)

    monkeypatch.setattr(report, "ProcessPoolExecutor", spy)
    pop = LoopGainPopulation(count=10, seed=1)
    out = report.adapt_population(
        stw, pop, "ilc", seeks=1, members=[0, 1], evaluation_seeks=0, optimum=False, workers=64, r_max=2.0
    )
    assert len(out.drives) == 2 and sizes == [2]


HDD12 = "problems/populations/hdd-resonance-12.toml"


@pytest.mark.parametrize(
    ("flags", "expected"),
    [
        ([], (False, 0, False)),
        (["--vertices"], (True, 0, False)),
        (["--grid", "5"], (False, 5, False)),
        (["--no-vertices"], (False, 0, False)),
        (["--search"], (False, 0, True)),
    ],
)
def test_every_instant_cutting_planes_take_the_vertices_and_grid_flags(capsys, monkeypatch, flags, expected):
    """``min-ks --population --intersample POINTS`` hands --vertices, --grid and --search to robust_between (they
    were ignored before); none is on unless given."""
    import optseek.cli.programs as cp
    from optseek.errors import InputError

    seen = {}

    def fake(*a, **kw):  # records what it was asked, then stops the command with an optseek error
        seen.update(kw)
        raise InputError("stopped by the test")

    monkeypatch.setattr(cp, "robust_between", fake)
    code, _, err = _run(capsys, "min-ks", "--problem", "ieej_hdd", "--population", HDD12, "--r-max", "3",
                        "--intersample", "16", *flags)  # fmt: skip
    assert code == 1 and "stopped by the test" in err
    assert (seen["vertices"], seen["grid"], seen["search"]) == expected
