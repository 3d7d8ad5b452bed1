"""The study method ``adapt``: rows equal to a direct adaptation, any executor, resume, report, bad options."""

from __future__ import annotations

import json
import sqlite3

import pytest

from optseek.adapt import ADAPT_BAND_MARGIN, AdaptContext, Drive, adapt_drive
from optseek.errors import OptseekError
from optseek.studies import Executor, Study, load_spec

SPEC = {
    "name": "adapt-small",
    "problem": "stw",
    "population": {"kind": "loop_gain", "low": 0.85, "high": 1.15, "count": 10, "seed": 3},
    "trajectories": {"d": [1, 2]},
    "methods": [
        {"name": "zero_order"},
        {"name": "adapt", "law": "ilc", "seeks": 4, "r_max": 2.0, "noise": 0.01, "seed": 2, "evaluation_seeks": 2},
    ],
}
DATA = ["key", "member", "method", "ks", "peak_r", "status", "series"]


def _table(study):
    return study.to_pandas()[DATA].sort_values("key").reset_index(drop=True)


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    study = Study.create(SPEC, tmp_path_factory.mktemp("adapt") / "s")
    study.run()
    return study


def test_rows_are_a_direct_adaptation_of_each_member(done, stw):
    spec = load_spec(SPEC)
    ctx = AdaptContext(stw, spec.population, stw.band, r_max=2.0, band_margin=ADAPT_BAND_MARGIN)
    df = done.to_pandas()
    rows = df[df.method == "adapt"]
    assert len(rows) == 10 and rows.d.isna().all()
    for i in (0, 7):
        drive = Drive.of(spec.population, stw, i, band=stw.band, noise=0.01, seed=2)
        res = adapt_drive(drive, "ilc", ctx, seeks=4, evaluation_seeks=2)
        row = rows[rows.member == i].iloc[0]
        series = json.loads(row.series)
        assert row.ks == res.final_ks and series["ks_by_seek"] == list(res.ks_by_seek)
        assert series["own_optimum"] == res.own_optimum and series["measured_after"] == res.measured_after


def test_the_report_has_the_convergence(done):
    (a,) = done.report()["adapt"]
    rows = [json.loads(s) for s in done.to_pandas().query("method == 'adapt'").series]
    assert a["members"] == 10 and len(a["worst_ks_by_seek"]) == 5
    assert a["worst_ks_by_seek"][0] == max(r["ks_by_seek"][0] for r in rows)
    assert a["worst_ks_by_seek"][-1] == max(r["ks_by_seek"][-1] for r in rows)


def test_workers_and_resume_give_the_same_rows(done, tmp_path):
    pool = Study.create(SPEC, tmp_path / "pool")
    pool.run(Executor(workers=2))
    assert _table(pool).equals(_table(done))
    with sqlite3.connect(pool.store.path) as db:
        db.execute("DELETE FROM results WHERE method = 'adapt' AND member >= 5")
    again = Study(tmp_path / "pool").run()
    assert again["computed"] == 5
    assert _table(Study(tmp_path / "pool")).equals(_table(done))
    pytest.importorskip("dask.distributed")
    cluster = Study.create(SPEC, tmp_path / "dask")
    cluster.run(Executor(local_cluster=2))
    assert _table(cluster).equals(_table(done))


def test_the_figure(done, tmp_path):
    from optseek.studies.plots import write_plots

    paths = write_plots(done, tmp_path / "plots")
    assert (tmp_path / "plots" / "adapt.png") in paths


def test_methods_at_several_start_d_are_one_fig_18_curve(tmp_path):
    """Two adapt methods that differ only in start_d: one curve of two t_d points, before and after."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from optseek.studies.plots import _adapt_by_td

    base = {"name": "adapt", "law": "ilc", "seeks": 2, "r_max": 2.0, "seed": 2, "evaluation_seeks": 2}
    spec = SPEC | {"methods": [base | {"start_d": 1}, base | {"start_d": 3}]}
    spec["population"] = SPEC["population"] | {"count": 3}
    study = Study.create(spec, tmp_path / "s")
    study.run()
    df = study.to_pandas()
    rows = df[(df["method"] == "adapt") & df["series"].notna()]
    assert sorted({json.loads(x)["start_d"] for x in rows.series}) == [1, 3]
    _, ax = plt.subplots()
    _adapt_by_td(ax, rows, 1.0)
    assert len(ax.containers) == 2  # before and after
    assert len(ax.containers[0].lines[0].get_xdata()) == 2
    plt.close("all")


@pytest.mark.parametrize(
    "bad",
    [
        {"law": "nope"},
        {"seeks": 0},
        {"noise": 2.0},
        {"r_max": -1.0},
        {"horizon": 500},
        {"redesign": "x"},
        {"law": "ilc", "redesign": "inverse"},
        {"robust": "box"},
        {"window": 50},
        {"band_margin": 1.5},
        {"seed": -1},
        {"max_seeks": 0},
        {"max_seeks": 20, "evaluation_seeks": 10},
        {"seeks": 3, "steps": 3},
    ],
)
def test_bad_options_are_refused_before_any_work(tmp_path, bad):
    spec = json.loads(json.dumps(SPEC))
    spec["methods"][1] |= bad
    with pytest.raises(OptseekError):
        Study.create(spec, tmp_path / "s")
    assert not (tmp_path / "s" / "study.sqlite").exists()


def test_an_older_store_without_the_series_column_opens(done, tmp_path):
    """A store made before the series column gains it on a writable open and reads without it read-only."""
    import shutil

    from optseek.studies.store import Store

    d = tmp_path / "old"
    shutil.copytree(done.store.dir, d)
    with sqlite3.connect(d / "study.sqlite") as db:
        db.execute("ALTER TABLE results DROP COLUMN series")
    ro = Store(d, readonly=True)
    assert "series" not in ro.columns and len(ro.to_pandas()) == done.store.count()
    ro.close()
    rw = Store(d)
    assert "series" in rw.columns
    rw.close()


def test_the_measured_series_are_the_start_and_the_final_design(done):
    """``measured_before`` is the start design's average measured settle, ``measured_after`` the final design's.

    At 1 % noise a measured settle is within a few samples of the true one, so on the members whose update moved
    the true settle by several samples the two series differ, each nearer its own design's true k_s than the other's.
    """
    rows = [json.loads(s) for s in done.to_pandas().query("method == 'adapt'").series]
    moved = [r for r in rows if r["ks_by_seek"][0] - r["ks_by_seek"][-1] >= 4]
    assert moved, "no member improved by 4 samples or more: the test would check nothing"
    for r in moved:
        before, after = r["ks_by_seek"][0], r["ks_by_seek"][-1]
        assert abs(r["measured_before"] - before) < abs(r["measured_before"] - after)
        assert abs(r["measured_after"] - after) < abs(r["measured_after"] - before)
        assert r["measured_after"] < r["measured_before"]
