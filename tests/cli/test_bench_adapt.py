"""The adaptation benchmark runs and reports every law (its times are read in BENCH.md, never asserted)."""

from __future__ import annotations

from optseek.cli.bench.adapt import adapt_bench, describe_adapt


def test_the_adaptation_benchmark_reports_every_law():
    b = adapt_bench(runs=1)
    assert set(b["laws"]) == {"ident", "ident(corners)", "ident(inverse)", "ident(fixed)", "ilc", "inverse", "kernel"}
    assert all(v["step_ms"] > 0 and v["first_step_ms"] > 0 and v["ratio_to_cold"] > 0 for v in b["laws"].values())
    assert b["laws"]["ilc"]["ops"] > b["laws"]["ilc"]["ops_fixed"] > 0  # precomputing the gain saves work
    assert b["laws"]["kernel"]["ops"] > b["laws"]["kernel"]["ops_fixed"] > 0  # the search is most of the estimate
    assert len(describe_adapt(b)) == 8
