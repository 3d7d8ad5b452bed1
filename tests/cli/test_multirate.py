"""``optseek multirate``: a row per rate, the claim's instants said, a problem without a plant refused."""

from __future__ import annotations

from optseek.cli import main


def test_multirate_prints_a_row_per_rate(capsys):
    code = main(["multirate", "--problem", "ieej_hdd", "--r-max", "3", "--u-max", "0.03", "--horizon", "30",
                 "--rates", "1,2", "--intersample", "off"])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0
    assert "claimed at the samples" in out and "|u_ff| <= 0.03" in out
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert [r[0] for r in rows] == ["1", "2"] and all(r[3] == "optimal" for r in rows)


def test_a_problem_without_a_continuous_plant_is_refused(capsys):
    assert main(["multirate", "--problem", "stw", "--r-max", "2", "--u-max", "0.1"]) == 1
    assert "no continuous plant" in capsys.readouterr().err
