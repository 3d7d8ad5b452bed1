"""Long commands say what they are doing on standard error (forced here with OPTSEEK_PROGRESS=1); stdout stays the
result alone, and OPTSEEK_PROGRESS=0 (or a pipe) silences them."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from optseek.cli import main
from optseek.cli.progress import PROGRESS_ENV

SMOKE = str(Path(__file__).parents[2] / "problems/studies/smoke.toml")


@pytest.fixture
def design(tmp_path, stw):
    import optseek

    path = tmp_path / "zo.json"
    optseek.save_design(path, optseek.inverses.zero_order(stw.system), problem=stw, d=1)
    return str(path)


def _argv(name, design):
    return {
        "verify": ["verify", "--problem", "stw", "--population", SMOKE, "--design", design, "--grid", "4"],
        "adapt": [
            "adapt",
            "--problem",
            "stw",
            "--population",
            SMOKE,
            "--law",
            "ilc",
            "--seeks",
            "1",
            "--count",
            "2",
            "--evaluation-seeks",
            "0",
            "--no-optimum",
        ],
        "orders": ["design-inverse", "--problem", "stw", "--population", SMOKE, "--orders", "2,3", "--method", "lp"],
        "robustness": ["robustness", "--problem", "stw", "--objectives", "feasibility", "--band-margins", "0"],
    }[name]


@pytest.mark.parametrize(
    ("name", "lines"),
    [
        ("verify", ["verifying the filter on 20 members, the vertices, 4 grid points, a search and proving"]),
        ("adapt", ["adapting 2 drives with the ilc law, 1 steps each, at most 1000 physical seeks"]),
        (
            "orders",
            ["order 2, lp (1 of 2)", "order 3, lp (2 of 2)", "designing filters of orders 2, 3 over 20 members:"],
        ),
        ("robustness", ["robustness table on stw"]),
    ],
)
def test_long_commands_report_progress_on_stderr(capsys, monkeypatch, design, name, lines):
    monkeypatch.setenv(PROGRESS_ENV, "1")
    code = main([*_argv(name, design), "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    json.loads(out)  # stdout is the result alone
    for line in lines:
        assert f"optseek: {line}" in err
    monkeypatch.setenv(PROGRESS_ENV, "0")
    main([*_argv(name, design), "--json"])
    assert "optseek: " not in capsys.readouterr().err.replace("optseek: warning", "")


def test_reproduce_reports_each_stage(capsys, monkeypatch):
    """The stages of the paper's reproduction, each announced before it runs (the work itself stubbed out)."""
    import optseek.cli.inverse as cli_inverse

    seen = []

    def fake(pb, *, gamma, architectures, progress):
        for stage in ("Table I", "Methods 4/5", "the H-infinity inverse"):
            progress(stage)
            seen.append(stage)
        raise KeyboardInterrupt

    monkeypatch.setenv(PROGRESS_ENV, "1")
    monkeypatch.setattr(cli_inverse, "reproduce", fake)
    assert main(["reproduce", "--json"]) == 130
    err = capsys.readouterr().err
    assert "optseek: reproducing the paper on stw ..." in err
    assert all(f"optseek: {s}" in err for s in seen)
