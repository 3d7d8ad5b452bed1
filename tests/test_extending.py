"""The recipes of docs/extending.md, followed as written: each module is taken from the page, named in
OPTSEEK_PLUGINS and run through the command line or a study."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import optseek
from optseek import plugins
from optseek.adapt import LAWS
from optseek.cli import main
from optseek.inverses import INVERSE_METHODS, METHODS
from optseek.population import loop_gain
from optseek.population_kinds import POPULATIONS
from optseek.programs.backends import BACKENDS
from optseek.studies import STUDY_METHODS, Study

PAGE = Path(__file__).parents[1] / "docs" / "extending.md"


def recipes() -> dict[str, str]:
    """Module name -> source, for every python block of the page that starts with ``# NAME.py``."""
    out = {}
    for block in re.findall(r"```python\n(.*?)```", PAGE.read_text(), re.S):
        first = block.splitlines()[0]
        m = re.fullmatch(r"# (\w+)\.py", first)
        if m:
            out[m.group(1)] = block
    return out


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    """Write a recipe's module to a temporary directory and name it in OPTSEEK_PLUGINS (registries restored after)."""
    saved = [(r, dict(r)) for r in (INVERSE_METHODS, METHODS, BACKENDS, POPULATIONS, STUDY_METHODS, LAWS)]
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(plugins, "_LOADED", set())
    written = []

    def use(name: str) -> None:
        (tmp_path / f"{name}.py").write_text(recipes()[name])
        written.append(name)
        monkeypatch.setenv(plugins.PLUGINS_ENV, ",".join(written))

    yield use
    for registry, before in saved:
        registry.clear()
        registry.update(before)
    for name in written:
        sys.modules.pop(name, None)


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_the_page_has_the_five_recipes():
    assert set(recipes()) == {"smoothed_inverse", "counting_backend", "even_gain", "step_baseline", "d_search"}


def test_an_inverse_method_reaches_the_cli_with_its_flag(plugin, capsys):
    plugin("smoothed_inverse")
    code, out, err = run(capsys, "inverse", "smoothed", "--problem", "stw", "--width", "3", "--json")
    assert code == 0, err
    got = json.loads(out)
    pb = optseek.load_problem("stw")
    inv = METHODS["smoothed"](pb.system, width=3)
    expect = optseek.sweep(pb.system, inv, pb.trajectories())
    assert got["best"]["ks"] == expect.best.ks and got["options"] == {"width": 3}
    # the flag is the method's own: refused for another method, required for this one
    code, _, err = run(capsys, "inverse", "zpetc", "--problem", "stw", "--width", "3")
    assert code == 1 and "--width applies to smoothed only, not zpetc" in err
    code, _, err = run(capsys, "inverse", "smoothed", "--problem", "stw")
    assert code == 1 and "smoothed needs --width" in err


def test_a_backend_answers_min_ks_through_the_cli(plugin, capsys):
    plugin("counting_backend")
    code, out, err = run(capsys, "min-ks", "--problem", "stw", "--r-max", "2", "--solver", "counting-highs", "--json")
    assert code == 0, err
    got = json.loads(out)
    ref = optseek.min_settle_time(optseek.load_problem("stw").system, r_max=2.0, solver="highs")
    assert got["ks"] == ref.ks and got["status"] == "optimal" and got["certificate_checked"]
    assert sys.modules["counting_backend"].CountingHighs.solves > 0  # it did answer the probes


def _spec(tmp_path: Path, population: str, methods: str) -> Path:
    spec = tmp_path / "spec.toml"
    spec.write_text(f'name = "recipe"\nproblem = "stw"\n{population}\n[trajectories]\nd = [1, 3]\n{methods}')
    return spec


def test_a_population_kind_runs_in_a_study(plugin, capsys, tmp_path):
    plugin("even_gain")
    spec = _spec(
        tmp_path, '[population]\nkind = "even_gain"\nlow = 0.9\nhigh = 1.1\ncount = 5', '[[methods]]\nname = "zpetc"'
    )
    code, _, err = run(capsys, "study", "run", str(spec), "--out", str(tmp_path / "out"), "--no-progress")
    assert code == 0, err
    table = Study(tmp_path / "out", readonly=True).to_pandas()
    assert sorted(table["gain"].unique()) == pytest.approx([0.9, 0.95, 1.0, 1.05, 1.1])
    H = optseek.load_problem("stw").system
    first = table[(table["member"] == 0) & (table["d"] == 1)].iloc[0]
    direct = optseek.simulate(loop_gain(H, 0.9), optseek.inverses.zpetc(H), optseek.bang_bang(1), allow_mismatch=True)
    assert first["ks"] == direct.ks
    # a bad value is refused when the study is created, in the kind's own words
    bad = _spec(
        tmp_path, '[population]\nkind = "even_gain"\nlow = 1.2\nhigh = 1.1\ncount = 5', '[[methods]]\nname = "zpetc"'
    )
    code, _, err = run(capsys, "study", "run", str(bad), "--out", str(tmp_path / "bad"), "--no-progress")
    assert code == 1 and "0 < low <= high" in err


def test_a_study_method_runs_beside_the_inverses(plugin, capsys, tmp_path):
    plugin("step_baseline")
    spec = _spec(
        tmp_path,
        '[population]\nkind = "loop_gain"\nlow = 0.9\nhigh = 1.1\ncount = 4\nseed = 3',
        '[[methods]]\nname = "step_baseline"\n[[methods]]\nname = "zero_order"',
    )
    code, _, err = run(capsys, "study", "run", str(spec), "--out", str(tmp_path / "out"), "--no-progress", "--json")
    assert code == 0, err
    table = Study(tmp_path / "out", readonly=True).to_pandas()
    base = table[table["method"] == "step_baseline"]
    assert len(base) == 4 * 2 and (base["status"] == "ok").all()
    pop = optseek.population.LoopGainPopulation(low=0.9, high=1.1, count=4, seed=3)
    pb = optseek.load_problem("stw")
    m = pop.member(pb, 2)
    step = optseek.inverses.base.passthrough(pb.system)
    direct = optseek.simulate(m.system, step, optseek.bang_bang(3), allow_mismatch=True)
    row = base[(base["member"] == 2) & (base["d"] == 3)].iloc[0]
    assert row["ks"] == direct.ks
    # the unshaped step settles later than the zero-order inverse on the same members: a baseline, not a copy
    zero = table[table["method"] == "zero_order"]
    assert np.median(base["ks"]) > np.median(zero["ks"])
    # an option the method does not declare is refused at create time
    bad = _spec(tmp_path, '[population]\nkind = "loop_gain"\ncount = 4', '[[methods]]\nname = "step_baseline"\nx = 1')
    code, _, err = run(capsys, "study", "run", str(bad), "--out", str(tmp_path / "bad"), "--no-progress")
    assert code == 1 and "unknown option of step_baseline" in err


def test_a_plugin_that_fails_to_import_is_named(monkeypatch, capsys):
    monkeypatch.setattr(plugins, "_LOADED", set())
    monkeypatch.setenv(plugins.PLUGINS_ENV, "no_such_optseek_plugin")
    code, out, err = run(capsys, "problems")
    assert code == 1 and out == "" and "cannot import plugin 'no_such_optseek_plugin' named in OPTSEEK_PLUGINS" in err


def test_entry_points_are_scanned_once_per_process(monkeypatch):
    """A study calls load_plugins once per task: the metadata scan (milliseconds) runs only the first time."""
    calls = []
    monkeypatch.setattr(plugins, "_LOADED", set())
    monkeypatch.setattr(plugins, "_ENTRY_POINTS_SCANNED", False)
    monkeypatch.setattr(plugins.metadata, "entry_points", lambda group: calls.append(group) or [])
    plugins.load_plugins()
    plugins.load_plugins()
    assert calls == [plugins.ENTRY_POINT_GROUP]


def test_the_adaptation_law_recipe_runs_from_the_command_line(plugin, capsys, tmp_path):
    plugin("d_search")
    pop = tmp_path / "pop.toml"
    pop.write_text('[population]\nkind = "loop_gain"\nlow = 0.85\nhigh = 1.15\ncount = 3\nseed = 1\n')
    code, out, err = run(
        capsys,
        "adapt",
        "--problem",
        "stw",
        "--population",
        str(pop),
        "--law",
        "d_search",
        "--seeks",
        "4",
        "--no-optimum",
        "--json",
    )
    assert code == 0, err
    rep = json.loads(out)
    assert rep["law"] == "d_search" and len(rep["drives"]) == 3
    assert all(d["kind"] == "filter" and d["ks_by_seek"][-1] <= d["ks_by_seek"][0] + 2 for d in rep["drives"])


def test_a_plugin_that_calls_sys_exit_on_import_is_named(tmp_path, monkeypatch, capsys):
    (tmp_path / "exits_on_import.py").write_text("import sys\nsys.exit(3)\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(plugins, "_LOADED", set())
    monkeypatch.setenv(plugins.PLUGINS_ENV, "exits_on_import")
    code, out, err = run(capsys, "problems")
    sys.modules.pop("exits_on_import", None)
    assert code == 1 and out == ""
    assert "cannot import plugin 'exits_on_import'" in err and "SystemExit" in err


def test_a_law_whose_propose_returns_the_wrong_type_is_named(stw):
    from optseek.adapt import AdaptContext, AdaptLaw, Drive, adapt_drive
    from optseek.errors import InputError
    from optseek.population import LoopGainPopulation

    class Sloppy(AdaptLaw):
        name = "sloppy"

        def propose(self, history, accepted):
            return np.ones(10)  # an array, not a feedforward

    ctx = AdaptContext(stw, LoopGainPopulation(count=2), stw.band, r_max=2.0)
    with pytest.raises(InputError, match=r"law 'sloppy' \(.*Sloppy\) returned a ndarray from propose\(\)"):
        adapt_drive(Drive(stw.system, stw.band), Sloppy(ctx), ctx, seeks=3, optimum=False)
