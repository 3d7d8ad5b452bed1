"""Every output path is checked before the work; the result reaches stdout when a plot fails; OS errors are clean."""

from __future__ import annotations

import importlib
import json
import os
import signal
from pathlib import Path

import pytest

from optseek.cli import main

main_module = importlib.import_module("optseek.cli.main")  # the module: optseek.cli.main is also the function

SMOKE = str(Path(__file__).parents[2] / "problems/studies/smoke.toml")
ADAPT = ["adapt", "--problem", "stw", "--population", SMOKE, "--law", "ilc", "--seeks", "1", "--count", "1",
         "--evaluation-seeks", "0", "--no-optimum"]  # fmt: skip


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def places(tmp_path, monkeypatch):
    """Targets that cannot be written. The read-only directory is also denied to os.access, since CI runs as root
    (who writes anywhere) and the check must still be exercised there."""
    import optseek.cli.args as cli_args

    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    real = os.access
    monkeypatch.setattr(cli_args.os, "access", lambda p, mode: False if Path(p) == ro else real(p, mode))
    a_file = tmp_path / "f.txt"
    a_file.write_text("x")
    yield {"missing": tmp_path / "no" / "such" / "x.png", "readonly": ro / "x.png", "file": a_file, "dir": tmp_path}
    ro.chmod(0o700)


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "s"
    assert main(["study", "run", SMOKE, "--out", str(out), "--json"]) == 0
    return out


@pytest.mark.parametrize("kind", ["missing", "readonly", "dir"])
def test_a_file_output_is_checked_before_the_work(capsys, places, kind, monkeypatch):
    import optseek.cli.adapt as cli_adapt

    monkeypatch.setattr(cli_adapt, "adapt_population", lambda *a, **k: pytest.fail("the work ran first"))
    code, out, err = _run(capsys, *ADAPT, "--plot", str(places[kind]))
    assert code == 1 and out == "" and err.startswith("optseek: error: --plot")


@pytest.mark.parametrize("kind", ["missing", "readonly", "file"])
def test_a_directory_output_is_checked_before_the_work(capsys, places, kind, study_dir, monkeypatch):
    # a missing directory is made; below a file it cannot be; the read-only place itself as the directory
    target = {"missing": places["file"] / "sub", "readonly": places["readonly"].parent, "file": places["file"]}[kind]
    import optseek.cli.inverse as cli_inverse

    monkeypatch.setattr(cli_inverse, "reproduce", lambda *a, **k: pytest.fail("the work ran first"))
    code, out, err = _run(capsys, "reproduce", "--plots", str(target))
    assert code == 1 and out == "" and err.startswith("optseek: error: --plots")
    code, out, err = _run(capsys, "study", "report", str(study_dir), "--plots", str(target))
    assert code == 1 and out == "" and err.startswith("optseek: error: --plots")


def test_study_export_checks_its_target_first(capsys, places, study_dir):
    code, out, err = _run(capsys, "study", "export", str(study_dir), "--to", str(places["dir"]))
    assert code == 1 and out == "" and "--to" in err and "names a directory" in err and "results.csv" in err
    code, out, err = _run(capsys, "study", "export", str(study_dir), "--to", str(places["missing"]))
    assert code == 1 and out == "" and "does not exist" in err


def test_the_json_reaches_stdout_when_the_plot_fails(capsys, tmp_path, monkeypatch):
    import optseek.cli.adapt as cli_adapt

    def broken(rep, path):
        raise OSError(28, "No space left on device", path)

    monkeypatch.setattr(cli_adapt, "_save", broken)
    code, out, err = _run(capsys, *ADAPT, "--json", "--plot", str(tmp_path / "a.png"))
    assert code == 1 and len(json.loads(out)["drives"]) == 1
    assert "No space left on device" in err and "internal error" not in err


def test_an_os_error_on_stdout_is_a_clean_error(monkeypatch, capsys):
    import sys

    class Full:
        def write(self, s):
            raise OSError(28, "No space left on device")

        def flush(self):
            pass

    monkeypatch.setattr(sys, "stdout", Full())
    code = main(["problems"])
    err = capsys.readouterr().err
    assert code == 1 and err.startswith("optseek: error: No space left on device") and "internal" not in err


@pytest.mark.parametrize(("argv", "study"), [(["problems"], False), (["study", "status", "x"], True)])
def test_the_sigterm_message_fits_the_command(capsys, monkeypatch, argv, study):
    def term(args):
        os.kill(os.getpid(), signal.SIGTERM)
        return 0

    parser = main_module.build_parser()
    real = parser.parse_args

    def parse(a):
        ns = real(a)
        ns.handler = term
        if study:
            ns.study_command = "resume"
        return ns

    monkeypatch.setattr(parser, "parse_args", parse)
    monkeypatch.setattr(main_module, "build_parser", lambda: parser)
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 143 and err.startswith("optseek: terminated (SIGTERM)")
    assert ("study resume" in err) is study


@pytest.mark.parametrize(
    "argv",
    [
        ["min-ks", "--problem", "stw", "--r-max", "2", "--sensitivity", "off", "--json"],
        ["inverse", "zero_order", "--problem", "stw", "--json"],
        [
            "verify",
            "--problem",
            "stw",
            "--population",
            SMOKE,
            "--design",
            "DESIGN",
            "--grid",
            "4",
            "--no-search",
            "--json",
        ],
    ],
    ids=["min-ks", "inverse", "verify"],
)
def test_plot_writes_a_figure_after_the_result(capsys, tmp_path, stw, argv):
    import optseek

    design = tmp_path / "zo.json"
    optseek.save_design(design, optseek.inverses.zero_order(stw.system), problem=stw, d=1)
    png = tmp_path / "f.png"
    code, out, err = _run(capsys, *[str(design) if a == "DESIGN" else a for a in argv], "--plot", str(png))
    assert code == 0, err
    json.loads(out)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_the_study_report_reaches_stdout_when_its_plots_fail(capsys, tmp_path, study_dir, monkeypatch):
    import optseek.cli.study as cli_study

    def broken(study, directory):
        raise OSError(28, "No space left on device", str(directory))

    monkeypatch.setattr(cli_study, "write_plots", broken)
    code, out, err = _run(capsys, "study", "report", str(study_dir), "--plots", str(tmp_path / "figs"), "--json")
    assert code == 1 and json.loads(out)["members"] > 0
    assert "No space left on device" in err and "internal error" not in err
