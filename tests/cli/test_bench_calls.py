"""The benchmark machinery (structure only: speed is measured by `optseek bench`, never asserted)."""

from __future__ import annotations

from optseek.cli.bench.calls import run_benchmark, verdict_sweep


def test_benchmark_runs_and_agrees():
    (res,) = run_benchmark((100,), runs=1, naive_runs=1)
    assert res.ks == 4 and res.status == "optimal"
    assert res.cold_median_s > 0 and res.warm_median_s > 0 and res.floor_s > 0


def test_small_verdict_sweep_has_no_wrong_verdicts():
    out = verdict_sweep(ks_values=range(3, 6), widths=(0.03, 0.05))
    assert out["probes"] == 6 and out["wrong"] == 0


def test_an_interrupted_bench_says_so_and_nothing_about_studies(monkeypatch, capsys):
    import optseek.cli.bench as bench
    from optseek.cli import main

    def stop(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(bench, "run_benchmark", stop)
    assert main(["bench", "--quick"]) == 130
    err = capsys.readouterr().err
    assert "optseek: interrupted" in err and "study" not in err
