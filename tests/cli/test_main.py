"""The optseek command line: output contracts, errors and exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from optseek.cli import main

#: A population spec whose members (loop-gain scaled) declare no lightly damped modes.
SMOKE = str(Path(__file__).parents[2] / "problems/studies/smoke.toml")
#: A filter design asked to keep its output quiet over the population's modes.
QUIET_FILTER = ["design-inverse", "--problem", "stw", "--population", SMOKE, "--order", "4", "--vibration-level", "0.2"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_inverse_json_fields(capsys):
    code, out, _ = run(capsys, "inverse", "zero_order", "--problem", "stw", "--json")
    assert code == 0
    data = json.loads(out)
    assert {"method", "kp", "order", "best", "by_d"} <= set(data)
    assert data["method"] == "zero_order" and data["kp"] == 4 and data["order"] == 7
    assert set(data["best"]) >= {"d", "ks", "ts_ms", "peak_r"}
    assert data["best"]["ks"] == 5 and len(data["by_d"]) == 50
    assert all({"d", "ks", "ts_ms", "peak_r"} <= set(row) for row in data["by_d"])


def test_inverse_single_d_and_options(capsys):
    code, out, _ = run(capsys, "inverse", "preact_truncated", "--problem", "stw", "--k0", "3", "--d", "2", "--json")
    data = json.loads(out)
    assert code == 0 and data["kp"] == 5 and [r["d"] for r in data["by_d"]] == [2]
    code, out, _ = run(capsys, "inverse", "taylor", "--problem", "stw", "--order", "2", "--d", "1", "--json")
    assert json.loads(out)["kp"] == 6


def test_user_problem_file(capsys, tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text("num = [0.3, 0.6]\nden = [1.0, -0.6, 0.1]\ndt = 1e-4\nd_range = [1, 3]\n")
    code, out, _ = run(capsys, "inverse", "zpetc", "--problem", str(p), "--json")
    assert code == 0 and len(json.loads(out)["by_d"]) == 3


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["inverse", "taylor", "--problem", "stw"], "taylor needs --order"),
        (["inverse", "zpetc", "--problem", "stw", "--k0", "2"], "--k0 applies to preact_truncated"),
        (["inverse", "zpetc", "--problem", "stw", "--gamma", "folded"], "--gamma applies"),
        (["inverse", "zpetc", "--problem", "nope"], "no problem named"),
        (["inverse", "zpetc", "--problem", "stw", "--architecture", "ffpi"], "needs a problem with a \\[loop\\]"),
        (["min-ks", "--problem", "ieej_hdd", "--objective", "vibration"], "no --population was given; add"),
        (
            ["min-ks", "--problem", "stw", "--objective", "vibration", "--population", SMOKE],
            "smoke.toml\\).*declares none",
        ),
        (QUIET_FILTER, "add --method lp"),
        ([*QUIET_FILTER, "--method", "lp"], "smoke.toml\\).*declares none"),
    ],
)
def test_errors_exit_1_with_a_message_and_no_traceback(capsys, argv, match):
    import re

    code, out, err = run(capsys, *argv)
    assert code == 1 and out == ""
    assert err.startswith("optseek: error:") and re.search(match, err)
    assert "Traceback" not in err


@pytest.mark.parametrize(
    "argv",
    [
        ["inverse", "bogus", "--problem", "stw"],
        ["inverse", "zpetc"],
        ["frobnicate"],
        ["inverse", "zpetc", "--problem", "stw", "--d", "0"],
        ["robustness", "--problem", "stw", "--objectives", "vibration"],  # no population to take modes from
    ],
)
def test_usage_errors_exit_2(capsys, argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert "Traceback" not in capsys.readouterr().err


def test_exact_warns_on_stderr(capsys):
    code, _out, err = run(capsys, "inverse", "exact", "--problem", "stw", "--d", "2")
    assert code == 0 and "optseek: warning:" in err and "without bound" in err


def test_problems_lists(capsys):
    code, out, _ = run(capsys, "problems")
    assert code == 0 and "stw" in out and "ieej_hdd" in out


def test_reproduce_json_and_plots(capsys, tmp_path):
    code, out, _err = run(capsys, "reproduce", "--json", "--plots", str(tmp_path))
    assert code == 0
    data = json.loads(out)
    rows = {r["method"]: r for r in data["rows"]}
    assert list(rows) == ["state_transfer", "x0_zero", "zpetc", "zmetc", "zero_order", "hinf"]
    h = rows["hinf"]
    assert (h["min_ks"], h["kp"], h["order"], h["paper_ts_ms"]) == (5, 0, 13, 0.340)
    assert data["hinf"]["designed"]["exact_norm"] >= data["hinf"]["designed"]["grid_norm"] * (1 - 1e-6)
    for r in data["rows"]:
        assert {"method", "min_ts_ms", "min_ks", "d", "kp", "order", "paper_ts_ms"} <= set(r)
    assert rows["zero_order"]["min_ts_ms"] == pytest.approx(0.340, abs=1e-9)
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert {
        "fig13_min_ts_vs_tp.png",
        "fig14a_ts_vs_td_exact.png",
        "fig15b_outputs_approx.png",
        "fig16_inputs.png",
        "fig09_architectures.png",
    } <= set(pngs)
    assert all((tmp_path / p).stat().st_size > 5000 for p in pngs)


def test_min_ks_json(capsys):
    code, out, _ = run(capsys, "min-ks", "--problem", "stw", "--r-max", "2", "--json")
    data = json.loads(out)
    assert code == 0
    assert {"ks", "ts", "status", "r", "y", "certificate_checked"} <= set(data)
    assert data["ks"] == 4 and data["status"] == "optimal" and data["certificate_checked"] is True
    assert len(data["r"]) == 100 and data["ts"] == pytest.approx(4 * 68e-6)


def test_min_ks_cli_matches_api_for_a_user_file(capsys, tmp_path):
    import optseek
    from optseek.programs import min_settle_time

    p = tmp_path / "loop.toml"
    p.write_text("num = [0.3, 0.45]\nden = [1.0, -0.6, 0.35]\ndt = 1e-4\n")
    pb = optseek.load_problem(p)
    api = min_settle_time(pb.system, band=pb.band)
    code, out, _ = run(capsys, "min-ks", "--problem", str(p), "--json")
    data = json.loads(out)
    assert code == 0 and data["ks"] == api.ks and data["certificate_checked"]
    best_inverse = min(
        optseek.sweep(pb.system, optseek.inverses.METHODS[m](pb.system), pb.trajectories()[:10]).best.ks
        for m in ("zero_order", "zpetc", "zmetc")
    )
    assert data["ks"] <= best_inverse


def test_tradeoff_json_and_plot(capsys, tmp_path):
    png = tmp_path / "t.png"
    code, out, _ = run(capsys, "tradeoff", "--problem", "stw", "--ks-max", "6", "--plot", str(png), "--json")
    data = json.loads(out)
    assert code == 0 and data["min_ks"] == 3 and data["beyond_frontier"] == []
    assert [f["ks"] for f in data["frontier"]] == [3, 4, 5, 6]
    assert png.stat().st_size > 5000


def test_min_ks_text(capsys):
    code, out, _ = run(capsys, "min-ks", "--problem", "stw", "--r-max", "1")
    assert code == 0 and "minimum ks = 5" in out and "checked" in out


def test_inverse_hinf_json(capsys):
    code, out, _ = run(capsys, "inverse", "hinf", "--problem", "stw", "--delta", "3", "--order", "13", "--json")
    data = json.loads(out)
    assert code == 0 and data["kp"] == 0 and data["order"] == 13 and data["best"]["ks"] == 5
    assert {"grid_norm", "exact_norm", "minimal_order", "dc_gain"} <= set(data["hinf"])


def test_hinf_options_only_for_hinf(capsys):
    code, _, err = run(capsys, "inverse", "zpetc", "--problem", "stw", "--delta", "2")
    assert code == 1 and "--delta" in err


def test_robustness_table_json(capsys):
    code, out, _ = run(
        capsys,
        "robustness",
        "--problem",
        "stw",
        "--r-max",
        "2",
        "--objectives",
        "peak",
        "--band-margins",
        "0,0.5",
        "--json",
    )
    assert code == 0
    rows = json.loads(out)["rows"]
    assert [(r["objective"], r["band_margin"]) for r in rows] == [("peak", 0.0), ("peak", 0.5)]
    for r in rows:
        ks = [r["ks"]] + [n["ks"] for n in r["nearby"]]
        assert r["worst"] == max(ks)
        assert [n["gain_change"] for n in r["nearby"]] == [-0.01, -0.001, 0.001, 0.01]


def test_an_unexpected_exception_is_an_internal_error_with_exit_3(capsys, monkeypatch):
    from optseek.cli import inverse

    def broken(args):
        raise ZeroDivisionError("planted")

    monkeypatch.setattr(inverse, "_cmd_problems", broken)  # the parser is built per call, with this handler
    code, out, err = run(capsys, "problems")
    assert code == 3 and out == ""
    assert err.startswith("optseek: internal error: ZeroDivisionError: planted") and "report" in err
    assert "Traceback" not in err


def test_verify_rechecks_a_min_ks_input_and_a_filter(capsys, tmp_path):
    pop = tmp_path / "pop.toml"
    pop.write_text('[population]\nkind = "loop_gain"\nlow = 0.9\nhigh = 1.1\ncount = 20\nseed = 3\n')
    code, out, _ = run(capsys, "min-ks", "--problem", "stw", "--r-max", "2", "--json", "--sensitivity", "off")
    assert code == 0
    design = tmp_path / "input.json"
    design.write_text(out)
    code, out, _ = run(
        capsys, "verify", "--problem", "stw", "--population", str(pop), "--design", str(design), "--json"
    )
    v = json.loads(out)
    assert code == 0 and v["design"] == "input" and v["members"]["count"] == 20 and v["vertices"]["count"] == 2
    assert v["worst_ks"] >= json.loads(design.read_text())["ks"]  # the nominal optimum does not hold everywhere
    assert v["guarantee"] in ("certified", "sampled")
    filt = tmp_path / "filter.json"
    zo = __import__("optseek").inverses.zero_order(__import__("optseek").load_problem("stw").system)
    filt.write_text(json.dumps({"num": zo.num.tolist(), "den": zo.den.tolist(), "kp": zo.kp, "d": 1}))
    code, out, _ = run(capsys, "verify", "--problem", "stw", "--population", str(pop), "--design", str(filt))
    assert code == 0 and "guarantee: certified" in out


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("not json", "is not JSON"),
        ('{"num": [1]}', "den must be a non-empty list"),
        ('{"r": [1, 2]}', "needs r_ss"),
        ('{"num": [1], "den": [1, -2]}', "inside the unit circle"),
        ("[1, 2]", "must hold a JSON object"),
    ],
)
def test_verify_refuses_bad_design_files(capsys, tmp_path, content, match):
    pop = tmp_path / "pop.toml"
    pop.write_text('[population]\nkind = "loop_gain"\ncount = 3\n')
    design = tmp_path / "d.json"
    design.write_text(content)
    code, _, err = run(capsys, "verify", "--problem", "stw", "--population", str(pop), "--design", str(design))
    assert code == 1 and match in err and "internal error" not in err


def test_min_ks_population_reports_where_it_was_verified(capsys, tmp_path):
    pop = tmp_path / "pop.toml"
    pop.write_text('[population]\nkind = "loop_gain"\nlow = 0.85\nhigh = 1.15\ncount = 30\nseed = 5\n')
    argv = ["min-ks", "--problem", "stw", "--population", str(pop), "--r-max", "2", "--horizon", "200", "--json"]
    code, out, _ = run(capsys, *argv, "--grid", "16", "--sensitivity", "off")
    v = json.loads(out)["verification"]
    assert code == 0 and v["guarantee"] == "certified" and v["verified_on"]["grid"]["count"] == 16
    assert v["worst_ks"] == json.loads(out)["ks"] and v["agree"]
