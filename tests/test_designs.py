"""Design files: save and load round trips, and the files load_design refuses (with the reason)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import optseek
from optseek.designs import MAX_DESIGN_BYTES, load_design, save_design
from optseek.errors import InputError


@pytest.fixture(scope="module")
def zo(stw):
    return optseek.inverses.zero_order(stw.system)


def test_a_filter_round_trips(stw, zo, tmp_path):
    path = tmp_path / "zo.json"
    save_design(path, zo, problem=stw, d=2)
    f = load_design(path, stw)
    assert f.kind == "filter" and f.d == 2 and f.problem == "stw" and f.dt == stw.dt
    assert np.array_equal(f.inverse.num, zo.num) and np.array_equal(f.inverse.den, zo.den) and f.inverse.kp == zo.kp
    a = optseek.simulate(stw.system, zo, optseek.bang_bang(2))
    b = optseek.simulate(stw.system, f.inverse, optseek.bang_bang(2))
    assert a.ks == b.ks and np.allclose(a.r, b.r, rtol=0, atol=1e-12)


def test_a_program_answer_round_trips_and_reads_the_cli_file(stw, tmp_path, capsys):
    res = optseek.min_settle_time(stw.system, r_max=2.0, horizon=100, sensitivity_gains=None)
    path = tmp_path / "in.json"
    save_design(path, res, problem=stw)
    f = load_design(path, stw)
    assert f.kind == "input" and f.d is None and np.array_equal(f.inverse.r, res.r)
    assert optseek.simulate(stw.system, f.inverse, optseek.Trajectory(np.array([0.0, 1.0]))).ks == res.ks
    from optseek.cli import main

    assert main(["min-ks", "--problem", "stw", "--r-max", "2", "--json", "--sensitivity", "off"]) == 0
    path.write_text(capsys.readouterr().out)
    assert load_design(path, stw).kind == "input"  # what the CLI writes is a design file


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"num": [True, False], "den": [1.0, 0.0]}, "num must be a non-empty list of finite numbers"),
        ({"r": [1.0, True], "r_ss": 1.0}, "r must be a non-empty list of finite numbers"),
        ({"r": [1.0], "r_ss": True}, "needs r_ss, a finite number"),
        ({"num": [1.0], "den": [1.0], "kp": True}, "kp must be an integer"),
        ({"num": [1.0], "den": [1.0], "d": [1, False]}, "d must be a positive integer"),
        ({"num": [1.0], "den": [1.0], "problem": "ieej_hdd"}, "made for problem 'ieej_hdd', not 'stw'"),
        ({"num": [1.0], "den": [1.0], "dt": 1e-3}, "sample time of 0.001 s"),
        ({"num": [1.0], "den": [1.0], "dt": "fast"}, "dt must be a finite number"),
        ({"num": [1.0], "den": [1.0], "problem": 3}, "problem must be a problem's name"),
        ({"gain": 1.0}, "holds neither num/den"),
    ],
)
def test_bad_design_files_are_refused_with_the_reason(stw, tmp_path, data, match):
    path = tmp_path / "d.json"
    path.write_text(json.dumps(data))
    with pytest.raises(InputError, match=match):
        load_design(path, stw)


def test_a_deeply_nested_or_huge_file_is_a_clean_error(stw, tmp_path, monkeypatch):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(InputError, match="nested too deeply"):
        load_design(deep, stw)
    from optseek import designs

    monkeypatch.setattr(designs, "MAX_DESIGN_BYTES", 64)
    big = tmp_path / "big.json"
    big.write_text(json.dumps({"r": [1.0] * 100, "r_ss": 1.0}))
    with pytest.raises(InputError, match="more than the 64 a design file may have"):
        load_design(big, stw)
    assert MAX_DESIGN_BYTES >= 16 * 2**20  # the shipped robust inputs fit with room to spare


def test_save_design_refuses_what_is_not_a_design(tmp_path):
    with pytest.raises(InputError, match="save_design takes a filter"):
        save_design(tmp_path / "x.json", 3.0)
    with pytest.raises(InputError, match="cannot write the design"):
        save_design(tmp_path / "missing" / "x.json", optseek.inverses.zero_order(optseek.load_problem("stw").system))
