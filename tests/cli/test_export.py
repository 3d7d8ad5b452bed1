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


def _listing(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_a_refused_name_leaves_no_folder_and_no_file(capsys, tmp_path):
    code, _, err = _run(capsys, "export", "--problem", "stw", "--method", "zero_order", "--name", "bad name",
                        "--out", str(tmp_path / "new"))  # fmt: skip
    assert code == 1 and "C name" in err and _listing(tmp_path) == []


def test_a_failure_while_writing_leaves_no_partial_output(capsys, tmp_path, monkeypatch):
    import optseek.cli.export as ex

    real, calls = ex.os.replace, []

    def fail_second(a, b):  # the first file lands, then the disk fails
        calls.append(b)
        if len(calls) == 2:
            raise OSError("disk full")
        return real(a, b)

    out = tmp_path / "out"
    out.mkdir()
    monkeypatch.setattr(ex.os, "replace", fail_second)
    with pytest.raises(OSError):
        ex.run(ex_args(out))
    # no temporary folder is left beside --out, whatever made it stop
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def ex_args(out, **over):
    import argparse

    base = dict(problem="stw", population=None, check=False, design=None, method="zero_order", d=2, format="q31",
                structure="sos", scaling="l1", pairing="nearest", out=str(out), name="optseek_ff", json=True,
                grid=None, search=None, vertices=None, intersample=None)  # fmt: skip
    return argparse.Namespace(**(base | over))


def test_a_new_out_folder_appears_whole_or_not_at_all(capsys, tmp_path):
    out = tmp_path / "deep" / "new"
    code, _, _ = _run(capsys, "export", "--problem", "stw", "--method", "zero_order", "--out", str(out))
    assert code == 0
    assert _listing(tmp_path) == ["deep", "deep/new", "deep/new/optseek_ff.c", "deep/new/optseek_ff.h",
                                  "deep/new/optseek_ff.json"]  # fmt: skip


def test_a_design_that_never_settles_in_float64_is_refused(capsys, tmp_path):
    design = tmp_path / "never.json"
    design.write_text('{"problem": "stw", "num": [1.0, -1.9], "den": [1.0, -0.5], "kp": 1, "d": 2}')
    code, out, err = _run(capsys, "export", "--problem", "stw", "--design", str(design), "--out", str(tmp_path / "o"))
    assert code == 1 and "never settles" in err and "even in float64" in err and "keeps" not in out
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("d", ["0", "51", "200"])
def test_d_outside_the_problems_range_is_refused(capsys, tmp_path, d):
    code, _, err = _run(capsys, "export", "--problem", "stw", "--method", "zero_order", "--d", d,
                        "--out", str(tmp_path / "o"))  # fmt: skip
    assert code in (1, 2) and ("d_range [1, 50]" in err or "positive" in err) and not (tmp_path / "o").exists()


def test_an_unpairable_filter_is_a_clear_error_not_exit_3(capsys, tmp_path):
    code, _, err = _run(capsys, "export", "--problem", "stw", "--method", "zpetc", "--pairing", "minimal",
                        "--out", str(tmp_path / "o"))  # fmt: skip
    assert code == 1 and "--pairing nearest" in err and "internal error" not in err


def test_huge_coefficients_are_a_clear_error_not_exit_3(capsys, tmp_path):
    design = tmp_path / "huge.json"
    design.write_text('{"problem": "stw", "num": [1e200, 0.5], "den": [1.0, -0.5], "kp": 1, "d": 2}')
    code, _, err = _run(capsys, "export", "--problem", "stw", "--design", str(design), "--out", str(tmp_path / "o"))
    assert code == 1 and "overflows float64" in err and "internal error" not in err


@pytest.mark.skipif(compiler() is None, reason="no C compiler (cc, gcc or clang) on PATH: install one")
def test_check_leaves_nothing_in_the_working_directory(capsys, tmp_path, monkeypatch):
    work = tmp_path / "cwd"
    work.mkdir()
    monkeypatch.chdir(work)
    code, _, _ = _run(capsys, "export", "--problem", "stw", "--method", "zero_order", "--check", "--out", "o")
    assert code == 0 and _listing(work) == ["o", "o/optseek_ff.c", "o/optseek_ff.h", "o/optseek_ff.json"]


HDD3 = '[population]\nkind = "resonance"\ncount = 3\nseed = 11\n'
ORDER21 = "problems/designs/hdd-resonance-order21.json"


def test_the_check_over_an_hdd_population_is_for_every_instant_too(capsys, tmp_path, hdd):
    """On members with plants the export proves both designs for every instant on each (the default)."""
    from optseek.designs import load_design
    from optseek.hdd_populations import ResonancePopulation
    from optseek.members_between import verify_between

    p = tmp_path / "hdd.toml"
    p.write_text(HDD3)
    base = ["export", "--problem", "ieej_hdd", "--design", ORDER21, "--population", str(p), "--no-search", "--grid",
            "2", "--out", str(tmp_path / "c"), "--json"]  # fmt: skip
    code, text, _ = _run(capsys, *base)
    r = json.loads(text)
    assert code == 0 and r["members_between"] == 3 and r["keeps_ks_between"] is True
    f = load_design(ORDER21, hdd)
    ref = verify_between(hdd, ResonancePopulation(count=3, seed=11), f.inverse, optseek.bang_bang(4, final=1.0))
    assert r["ks_float_worst_between"] == ref.worst_ks and ref.worst_ks is not None
    assert r["ks_worst_between"] <= r["ks_float_worst_between"]  # q31 keeps it (keeps_ks_between above)
    code, text, _ = _run(capsys, *base, "--no-intersample")
    r = json.loads(text)
    assert code == 0 and r["members_between"] is None and r["ks_worst_between"] is None
    assert r["ks_nominal_between"] is not None  # the nominal loop is proved for every instant regardless


def test_intersample_needs_a_population_with_plants(capsys, tmp_path, pop):
    code, _, err = _run(capsys, "export", "--problem", "stw", "--method", "zpetc", "--d", "3", "--intersample",
                        "--out", str(tmp_path / "a"))  # fmt: skip
    assert code == 1 and "--population" in err and "Traceback" not in err
    code, _, err = _run(capsys, "export", "--problem", "stw", "--method", "zpetc", "--d", "3", "--intersample",
                        "--population", str(pop), "--out", str(tmp_path / "b"))  # fmt: skip
    assert code == 1 and "continuous plant" in err and "Traceback" not in err


def test_losing_ks_between_samples_on_a_member_fails_the_keep(monkeypatch, hdd):
    """keeps_between weighs the members: a quantized worst later than float64's over them keeps nothing."""
    import optseek.embedded.verify as ev
    from optseek.designs import load_design
    from optseek.embedded import quantize
    from optseek.hdd_populations import ResonancePopulation
    from optseek.members_between import BetweenOnMembers

    calls = []

    def fake(problem, population, design, trajectories, *, band=None, points=16, indices=None):
        calls.append(design)
        k = 21 if len(calls) == 1 else 30  # float64 first, then the quantized design
        return BetweenOnMembers((0,), (k,), (k,), points, hdd.band)

    monkeypatch.setattr(ev, "verify_between", fake)
    f = load_design(ORDER21, hdd)
    fixed = quantize(f.inverse, format="q31", structure="sos", d=4)
    chk = ev.check_quantized(hdd, f.inverse, fixed, ResonancePopulation(count=1, seed=11), d=4, search=False, grid=2)
    assert (chk.worst_float_between, chk.worst_between) == (21, 30) and chk.keeps_between is False
    assert chk.ks_nominal_between <= chk.ks_float_between  # the nominal loop alone would have kept it
