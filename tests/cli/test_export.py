"""``optseek export``: the C files, the JSON report, the settle times after quantization, bad input."""

from __future__ import annotations

import json

import pytest

import optseek
from optseek.cli import main
from optseek.embedded import compiler

POP = '[population]\nkind = "loop_gain"\nlow = 0.85\nhigh = 1.15\ncount = 20\nseed = 3\n'


def _run(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as e:  # argparse's usage errors exit 2 with the message on stderr
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def pop(tmp_path):
    p = tmp_path / "pop.toml"
    p.write_text(POP)
    return p


@pytest.mark.skipif(compiler() is None, reason="no C compiler (cc, gcc or clang) on PATH: install one")
def test_method_9_exports_checks_and_reports(capsys, tmp_path, pop):
    out = tmp_path / "c"
    code, text, _ = _run(
        capsys, "export", "--problem", "stw", "--method", "zero_order", "--format", "q31", "--population", str(pop),
        "--out", str(out), "--check", "--json",
    )  # fmt: skip
    assert code == 0
    r = json.loads(text)
    assert r == json.loads((out / "optseek_ff.json").read_text())
    for key in ("format", "structure", "bits", "post_shift", "scaling", "ks_nominal", "ks_worst", "ks_float", "cost"):
        assert key in r
    assert (r["format"], r["structure"], r["bits"], r["d"]) == ("q31", "sos", 32, 1)
    assert r["keeps_ks"] and r["ks_nominal"] <= r["ks_float"] and r["ks_worst"] <= r["ks_float_worst"]
    assert r["check"]["passed"] and r["check"]["random_samples"] == 10_000
    assert r["cost"]["multiplies"] == 5 * r["sections"]
    assert (out / "optseek_ff.h").is_file() and (out / "optseek_ff.c").is_file()


def test_a_design_file_exports_as_text(capsys, tmp_path, stw):
    design = tmp_path / "f.json"
    optseek.save_design(design, optseek.inverses.zero_order(stw.system), problem=stw, d=2)
    code, text, _ = _run(capsys, "export", "--problem", "stw", "--design", str(design), "--format", "f32",
                         "--out", str(tmp_path / "o"), "--name", "servo_ff")  # fmt: skip
    assert code == 0 and "at d = 2 as f32 sos" in text and "k_s nominal" in text
    assert (tmp_path / "o" / "servo_ff.h").read_text().count("servo_ff_step") == 1


def test_a_quantization_that_loses_ks_exits_1_and_says_so(capsys, tmp_path):
    code, text, err = _run(capsys, "export", "--problem", "stw", "--method", "zero_order", "--structure", "fir",
                           "--format", "q15", "--out", str(tmp_path))  # fmt: skip
    r = json.loads((tmp_path / "optseek_ff.json").read_text())
    assert (code == 0) == r["keeps_ks"]
    if not r["keeps_ks"]:
        assert "LOSES" in text and "loses k_s" in err


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--method", "zero_order", "--format", "q7"], "invalid choice"),
        (["--method", "zero_order", "--structure", "lattice"], "invalid choice"),
        (["--method", "zero_order", "--format", "q15", "--structure", "sos32x64"], "runs in q31"),
        (["--method", "zero_order", "--name", "9x"], "C name"),
        (["--method", "zero_order", "--d", "0"], "positive"),
    ],
)
def test_bad_input_gets_a_clear_error(capsys, tmp_path, extra, match):
    code, _, err = _run(capsys, "export", "--problem", "stw", "--out", str(tmp_path / "o"), *extra)
    assert code != 0 and match in err and "Traceback" not in err


def test_design_and_method_are_exclusive(capsys, tmp_path):
    code, _, err = _run(capsys, "export", "--problem", "stw", "--method", "zero_order", "--design", "x.json")
    assert code != 0 and "not allowed with" in err


def test_out_that_is_a_file_is_refused(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("")
    code, _, err = _run(capsys, "export", "--problem", "stw", "--method", "zero_order", "--out", str(f))
    assert code != 0 and "is a file" in err
