"""Running studies: the rows against the verifier, every executor the same table, kill and resume, the CLI."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import optseek
from optseek import inverses as inv
from optseek.studies import Executor, Study, StudyError, load_spec

DATA = ["key", "member", "gain", "method", "params", "d", "ks", "ts_ms", "kp", "peak_r", "status"]


def _table(study: Study):
    return study.to_pandas()[DATA].sort_values("key").reset_index(drop=True)


def test_rows_are_the_verifiers_settle_times(small, tmp_path, stw):
    study = Study.create(small, tmp_path / "s")
    out = study.run()
    assert out["computed"] == out["total"] == 12 * 3 * 3 + 12 and out["skipped"] == 0
    df = study.to_pandas()
    spec = load_spec(small)
    designs = {"zero_order": inv.zero_order(stw.system), "taylor(order=2)": inv.taylor(stw.system, order=2)}
    designs["x0_zero(gamma=own_sample)"] = inv.x0_zero(stw.system)
    for i in (0, 5, 11):
        member = spec.population.member(stw, i)
        assert df[df.member == i].gain.iloc[0] == member.params["gain"]
        for label, design in designs.items():
            for d in spec.d:
                row = df[(df.member == i) & (df.method == label) & (df.d == d)]
                expected = optseek.simulate(member.system, design, optseek.bang_bang(d), allow_mismatch=True).ks
                assert len(row) == 1 and row.ks.iloc[0] == expected
        prog = df[(df.member == i) & (df.method == "min_ks")]
        bound = optseek.min_settle_time(member.system, r_max=2.0, horizon=100, sensitivity_gains=None)
        assert prog.ks.iloc[0] == bound.ks and prog.status.iloc[0] == "optimal" and pd.isna(prog.d.iloc[0])


def test_every_executor_gives_the_same_table(small, tmp_path):
    serial = Study.create(small, tmp_path / "serial")
    serial.run()
    pool = Study.create(small, tmp_path / "pool")
    assert pool.run(Executor(workers=2))["executor"] == "processes(2)"
    ref = _table(serial)
    assert _table(pool).equals(ref)
    pytest.importorskip("dask.distributed")
    cluster = Study.create(small, tmp_path / "dask")
    cluster.run(Executor(local_cluster=2))  # a real LocalCluster on loopback
    assert _table(cluster).equals(ref)


def test_a_resumed_study_computes_only_what_is_missing(small, tmp_path):
    study = Study.create(small, tmp_path / "s")
    # Drop some rows as a crash would leave them (whole tasks, and a part of one).
    study.run()
    full = _table(study)
    with sqlite3.connect(study.store.path) as db:
        db.execute("DELETE FROM results WHERE member >= 8 OR key = '1:0:2'")
    again = Study(tmp_path / "s").run()
    assert again["skipped"] == len(full) - 4 * 10 - 1 and again["computed"] == 4 * 10 + 1
    assert _table(Study(tmp_path / "s")).equals(full)
    assert Study(tmp_path / "s").run()["computed"] == 0  # idempotent


def test_a_directory_holding_another_study_is_refused(small, tmp_path):
    Study.create(small, tmp_path / "s")
    small["trajectories"]["d"] = [1, 3]
    with pytest.raises(StudyError, match="holds another study"):
        Study.create(small, tmp_path / "s")
    with pytest.raises(StudyError, match="holds no study"):
        Study(tmp_path / "nothing")


def test_the_robust_program_is_verified_on_every_member(small, tmp_path, stw):
    small["methods"] = [{"name": "zero_order"}, {"name": "min_ks", "r_max": 2.0, "horizon": 200, "robust": True}]
    small["population"]["count"] = 30
    study = Study.create(small, tmp_path / "s")
    out = study.run()
    info = out["robust"]["1"]
    assert info["agree"] and info["worst_verified_ks"] == info["design_ks"] and info["design_size"] >= 4
    df = study.to_pandas()
    robust = df[df.method == "min_ks(robust)"]
    assert len(robust) == 30 and robust.ks.max() == info["design_ks"]
    # Beats every closed-form inverse's worst case over the same members (at its best d).
    report = study.report()
    assert report["robust"]["1"] == info
    rep = {m["method"]: m["best"]["worst"] for m in report["methods"]}
    assert rep["min_ks(robust)"] < rep["zero_order"]


def _cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "optseek.cli", *args], capture_output=True, text=True, **kw)


def test_the_command_line(small, tmp_path):
    spec = tmp_path / "spec.toml"
    lines = [
        'name = "cli"',
        'problem = "stw"',
        "chunk = 4",
        "[population]",
        'kind = "loop_gain"',
        "count = 8",
        "seed = 3",
        "[trajectories]",
        "d = [1, 3]",
        "[[methods]]",
        'name = "zpetc"',
    ]
    spec.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    run = _cli("study", "run", str(spec), "--out", str(out), "--json")
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)["computed"] == 16
    status = json.loads(_cli("study", "status", str(out), "--json").stdout)
    assert (status["total"], status["done"], status["missing"]) == (16, 16, 0)
    resumed = _cli("study", "resume", str(out), "--json")
    assert (json.loads(resumed.stdout)["computed"], json.loads(resumed.stdout)["skipped"]) == (0, 16)
    assert "task/s" not in resumed.stderr  # piped: no progress bar
    (out2 := tmp_path / "out2").mkdir()
    forced = _cli("study", "run", str(spec), "--out", str(out2), "--json", "--progress")
    assert forced.returncode == 0 and ("task/s" in forced.stderr or "/4 [" in forced.stderr), forced.stderr
    for name in ("t.csv", "t.parquet"):
        assert _cli("study", "export", str(out), "--to", str(tmp_path / name)).returncode == 0
    import pandas as pd

    pytest.importorskip("pyarrow")
    assert len(pd.read_parquet(tmp_path / "t.parquet")) == len(pd.read_csv(tmp_path / "t.csv")) == 16
    rep = json.loads(_cli("study", "report", str(out), "--json", "--plots", str(tmp_path / "plots")).stdout)
    (m,) = rep["methods"]
    assert m["method"] == "zpetc" and [r["d"] for r in m["by_d"]] == [1, 3] and len(rep["plots"]) == 4
    spec.write_text("\n".join(lines).replace("count = 8", "count = 0") + "\n")
    bad = _cli("study", "run", str(spec), "--out", str(tmp_path / "bad"))
    assert bad.returncode == 1 and "population.count must be a positive integer" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_a_killed_study_resumes_to_the_uninterrupted_table(small, tmp_path):
    """SIGKILL part-way, then resume: exactly the rows of an uninterrupted run, the missing ones computed."""
    small["population"]["count"] = 160
    small["chunk"] = 2
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(small))
    toml = tmp_path / "spec.toml"
    toml.write_text(_to_toml(small))
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [sys.executable, "-m", "optseek.cli", "study", "run", str(toml), "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    db = Path(out) / "study.sqlite"
    deadline = time.time() + 120
    rows = 0
    while time.time() < deadline and proc.poll() is None:
        if db.exists():
            try:
                with sqlite3.connect(db, timeout=5) as c:
                    rows = c.execute("SELECT COUNT(*) FROM results").fetchone()[0]
            except sqlite3.OperationalError:
                rows = 0
            if rows >= 40:
                break
        time.sleep(0.02)
    assert proc.poll() is None, "the study finished before it could be killed: make it larger"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    with sqlite3.connect(db) as c:
        kept = c.execute("SELECT COUNT(*) FROM results").fetchone()[0]
    total = 160 * 3 * 3 + 160
    assert 0 < kept < total
    resumed = _cli("study", "resume", str(out), "--json")
    assert resumed.returncode == 0, resumed.stderr
    r = json.loads(resumed.stdout)
    assert r["skipped"] == kept and r["computed"] == total - kept
    ref = Study.create(small, tmp_path / "whole")
    ref.run()
    assert _table(Study(out)).equals(_table(ref))


def _to_toml(spec: dict) -> str:
    def val(v):
        return json.dumps(v)

    lines = [f"{k} = {val(v)}" for k, v in spec.items() if not isinstance(v, (dict, list))]
    for table in ("population", "trajectories"):
        lines.append(f"[{table}]")
        lines += [f"{k} = {val(v)}" for k, v in spec[table].items()]
    for m in spec["methods"]:
        lines.append("[[methods]]")
        lines += [f"{k} = {val(v)}" for k, v in m.items()]
    return "\n".join(lines) + "\n"


def test_metadata_and_progress(small, tmp_path, capsys):
    from optseek.studies.executors import progress

    study = Study.create(small, tmp_path / "s")
    meta = study.store.meta()
    assert meta["versions"]["optseek"] == optseek.__version__ and meta["spec"] == load_spec(small).to_dict()
    assert progress(3, enabled=False)(1) is None  # silent when piped
    pytest.importorskip("tqdm")
    tick = progress(2, enabled=True)
    tick(1)
    tick(1)
    assert "/2 [" in capsys.readouterr().err  # the bar was drawn (and cleared when done)
    with pytest.raises(StudyError, match="choose one executor"):
        Executor(workers=2, local_cluster=2)


@pytest.mark.parametrize("architecture", ["ffcli", "ffmpi"])
def test_a_resonance_study_matches_the_verifier(tmp_path, hdd, architecture):
    """Twelve perturbed HDD drives, both plant- and loop-inverse architectures, every row against simulate."""
    spec = {
        "name": f"hdd-{architecture}",
        "problem": "ieej_hdd",
        "architecture": architecture,
        "chunk": 5,
        "population": {"kind": "resonance", "count": 12, "seed": 11},
        "trajectories": {"d": [4, 10]},
        "methods": [{"name": "zpetc"}, {"name": "taylor", "order": 2}],
    }
    study = Study.create(spec, tmp_path / "s")
    assert study.run()["computed"] == 12 * 2 * 2
    df = study.to_pandas()
    target = hdd.loop.plant if architecture == "ffmpi" else hdd.system
    designs = {"zpetc": inv.zpetc(target), "taylor(order=2)": inv.taylor(target, order=2)}
    pop = load_spec(spec).population
    for i in range(12):
        member = pop.member(hdd, i)
        plant = member.loop if architecture == "ffmpi" else member.system
        for label, design in designs.items():
            for d in (4, 10):
                row = df[(df.member == i) & (df.method == label) & (df.d == d)]
                sim = optseek.simulate(
                    plant, design, optseek.bang_bang(d), architecture=architecture, allow_mismatch=True
                )
                assert len(row) == 1 and row.ks.iloc[0] == sim.ks, (i, label, d)
    assert df.ks.nunique() > 1  # the members differ in settle time, not one value copied


def test_a_fixed_order_filter_is_designed_once_and_run_on_every_member(tmp_path, stw):
    from optseek.fixed_order import filter_inverse

    spec = {
        "name": "fixed",
        "problem": "stw",
        "population": {"kind": "loop_gain", "low": 0.85, "high": 1.15, "count": 15, "seed": 4},
        "trajectories": {"d": [1, 3]},
        "methods": [{"name": "zpetc"}, {"name": "fixed_order", "order": 8, "method": "lp"}],
    }
    study = Study.create(spec, tmp_path / "s")
    out = study.run()
    assert out["computed"] == 15 * 2 * 2
    (info,) = [v for v in out["robust"].values() if v.get("kind") == "fixed_order"]
    Q = filter_inverse(stw.system, np.array(info["num"]), np.array(info["den"]), kp=5, options={})
    df = study.to_pandas()
    rows = df[df.method.str.startswith("fixed_order")]
    assert len(rows) == 30 and set(rows.d) == {1, 3}
    pop = load_spec(spec).population
    for _, row in rows.iterrows():
        member = pop.member(stw, int(row.member)).system
        assert row.ks == optseek.simulate(member, Q, optseek.bang_bang(int(row.d)), allow_mismatch=True).ks
    assert rows[rows.d == 1].ks.max() == info["worst_verified_ks"]
    assert study.run()["computed"] == 0  # resumed: nothing to redo


def test_intersample_adds_each_rows_settle_time_for_every_instant(tmp_path, hdd):
    """On HDD members, ks_between is each row's settle time for every instant, as settle_between proves it (and
    the brute force of the intersample tests holds the band from there); a spec without it keeps its rows."""
    from optseek.intersample import settle_between
    from tests.test_intersample import brute_force

    spec = {
        "name": "hdd-between",
        "problem": "ieej_hdd",
        "population": {"kind": "resonance", "count": 3, "seed": 11},
        "trajectories": {"d": [4, 8]},
        "methods": [{"name": "zpetc"}],
        "intersample": 16,
    }
    study = Study.create(spec, tmp_path / "s")
    study.run()
    df = study.to_pandas()
    assert len(df) == 6 and df.ks_between.notna().all() and (df.ks_between >= df.ks).all()
    design = inv.zpetc(hdd.system)
    pop = load_spec(spec).population
    row = df[(df.member == 1) & (df.d == 8)].iloc[0]
    m = pop.member(hdd, 1)
    inp = design.apply(optseek.bang_bang(8), 8 + design.min_length + 64)
    assert row.ks_between == settle_between(m, inp.r, inp.u_ff, tail=inp.tail).ks
    assert load_spec({k: v for k, v in spec.items() if k != "intersample"}).to_dict().get("intersample") is None
    with pytest.raises(StudyError, match="intersample must be"):
        load_spec(spec | {"intersample": 1})
    n = inp.r.size + 200  # ZPETC is a finite filter: its input is held after the window, as the brute force holds it
    t, y = brute_force(m.sampled, inp.r, n)
    k0 = int(np.nonzero(np.abs(inp.r) > 0)[0][0])  # k_s counts from the first change of the input
    assert np.max(np.abs(y[t >= (k0 + row.ks_between) * hdd.dt - 1e-15] - 1.0)) <= 0.05


def test_min_ks_rows_carry_each_members_own_minimum_for_every_instant(tmp_path, hdd):
    """With ``intersample``, a min_ks row's ks_between is the member's own minimum for every instant: the program on
    the member's continuous plant, at least the samples' minimum (the samples are instants), its input on the brute
    force in the band from there."""
    from tests.test_intersample import brute_force

    spec = {
        "name": "hdd-min-between",
        "problem": "ieej_hdd",
        "population": {"kind": "resonance", "count": 3, "seed": 11},
        "trajectories": {"d": [4]},
        "methods": [{"name": "min_ks", "r_max": 3.0, "horizon": 100}],
        "intersample": 16,
    }
    study = Study.create(spec, tmp_path / "s")
    study.run()
    df = study.to_pandas()
    rows = df[df.method == "min_ks"]
    assert len(rows) == 3 and rows.ks_between.notna().all() and (rows.ks_between >= rows.ks).all()
    assert (rows.ks_between > rows.ks).any()  # member 2: 5 at the samples, 6 for every instant
    pop = load_spec(spec).population
    for _, row in rows.iterrows():
        m = pop.member(hdd, int(row.member))
        res = optseek.min_settle_time(m, r_max=3.0, horizon=100, sensitivity_gains=None)
        assert res.instants == "continuous" and res.ks == row.ks_between
        r = np.concatenate([res.r, [res.r_ss]])
        t, y = brute_force(m.sampled, r, r.size + 200)
        assert np.max(np.abs(y[t >= res.ks * hdd.dt - 1e-15] - 1.0)) <= 0.05
    plain = Study.create({k: v for k, v in spec.items() if k != "intersample"} | {"name": "p"}, tmp_path / "p")
    plain.run()
    assert "ks_between" not in plain.to_pandas() or plain.to_pandas().ks_between.isna().all()
