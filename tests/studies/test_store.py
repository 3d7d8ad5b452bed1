"""Store faults: every one a clear error naming the file, and nothing changed in a store that cannot be read."""

from __future__ import annotations

import hashlib
import sqlite3

import pytest

from optseek.cli import main
from optseek.studies import Study
from optseek.studies.spec import StudyError
from optseek.studies.store import DB_NAME


@pytest.fixture
def done(small, tmp_path):
    small["population"]["count"] = 3
    small["methods"] = [{"name": "zero_order"}]
    study = Study.create(small, tmp_path / "s")
    study.run()
    return tmp_path / "s"


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _cli(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("fault", ["garbage", "truncated", "meta_not_json", "missing_columns"])
def test_a_damaged_store_is_refused_unchanged(capsys, done, fault):
    db = done / DB_NAME
    con = sqlite3.connect(db)
    con.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    con.close()
    if fault == "garbage":
        db.write_bytes(b"not a database at all" * 100)
    elif fault == "truncated":
        db.write_bytes(db.read_bytes()[:3000])
    elif fault == "meta_not_json":
        con = sqlite3.connect(db)
        with con:
            con.execute("UPDATE meta SET value = '{not json' WHERE key = 'spec'")
        con.close()
    else:
        con = sqlite3.connect(db)
        with con:
            con.execute("ALTER TABLE results DROP COLUMN ks")
        con.close()
    con = None if fault in ("garbage", "truncated") else sqlite3.connect(db)
    if con is not None:  # fold the WAL into the file, so that bytes on disk are the whole store
        con.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        con.close()
    for side in ("-wal", "-shm"):
        (done / (DB_NAME + side)).unlink(missing_ok=True)
    before = _digest(db)
    for cmd in ("status", "report", "resume"):
        code, _, err = _cli(capsys, "study", cmd, str(done))
        assert code == 1 and "optseek: error:" in err and str(db) in err, (cmd, err)
        assert "internal error" not in err
    assert _digest(db) == before


def test_out_naming_a_file_and_bad_export_targets(capsys, small, done, tmp_path):
    f = tmp_path / "a-file"
    f.write_text("x")
    with pytest.raises(StudyError, match="is a file, not a study directory"):
        Study.create(small, f)
    code, _, err = _cli(capsys, "study", "export", str(done), "--to", str(tmp_path / "missing" / "x.csv"))
    assert code == 1 and "does not exist" in err
    code, _, err = _cli(capsys, "study", "export", str(done), "--to", str(tmp_path))
    assert code == 1 and "names a directory" in err


def test_report_and_export_of_an_unfinished_study_warn(capsys, small, tmp_path):
    Study.create(small, tmp_path / "empty")
    code, _, err = _cli(capsys, "study", "report", str(tmp_path / "empty"))
    assert code == 0 and "warning: the study is not finished (0 of" in err
    code, _, err = _cli(capsys, "study", "export", str(tmp_path / "empty"), "--to", str(tmp_path / "e.csv"))
    assert code == 0 and "not finished" in err


def test_readonly_commands_do_not_write(done):
    study = Study(done, readonly=True)
    assert study.status()["complete"]
    with pytest.raises(sqlite3.OperationalError):
        study.store.set_meta(x=1)  # a read-only connection: status, report and export cannot change a store


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"name": "min_ks", "objective": "fastest"}, "unknown objective"),
        ({"name": "min_ks", "horizon": -5}, "horizon M must be a positive integer"),
        ({"name": "fixed_order", "order": 200}, "order must be an integer in"),
    ],
)
def test_method_options_are_checked_before_any_work(small, tmp_path, change, match):
    small["methods"] = [change]
    with pytest.raises(StudyError, match=match):
        Study.create(small, tmp_path / "s")
    assert not (tmp_path / "s").exists()


def test_a_model_list_study_runs_and_reopens(stw, small, tmp_path):
    models = tmp_path / "models.toml"
    models.write_text(
        "[[models]]\nnum = [0.5]\nden = [1.0, -0.5]\ndt = 1.0\n[[models]]\nnum = [0.6]\nden = [1.0, -0.4]\ndt = 1.0\n"
    )
    small["population"] = {"kind": "models", "path": str(models)}
    small["methods"] = [{"name": "zero_order"}]
    study = Study.create(small, tmp_path / "s")
    study.run()
    again = Study(tmp_path / "s")
    assert again.status()["complete"] and again.status()["total"] == 2 * 3


def test_executor_and_scheduler_errors(small, tmp_path):
    from optseek.studies import Executor

    with pytest.raises(StudyError, match=r"executor must be an optseek\.studies\.Executor"):
        Study.create(small, tmp_path / "s").run("serial")
    for bad in ("", "tcp://host:port", "not an address"):
        with pytest.raises(StudyError, match="scheduler must be a Dask scheduler address"):
            Executor(scheduler=bad)


def test_sigterm_stops_a_study_with_a_message_and_it_resumes(small, tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    small["population"]["count"] = 400
    small["chunk"] = 1
    code = "import sys; from optseek.cli import main; sys.exit(main(['study', 'run', *sys.argv[1:], '--no-progress']))"
    toml = tmp_path / "spec.toml"
    toml.write_text(_to_toml(small))
    proc = subprocess.Popen(
        [sys.executable, "-c", code, str(toml), "--out", str(tmp_path / "s")], stderr=subprocess.PIPE, text=True
    )
    deadline = time.time() + 60
    while time.time() < deadline and not (tmp_path / "s" / DB_NAME).exists():
        time.sleep(0.1)
    time.sleep(1.0)
    os.kill(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143 and "optseek: terminated (SIGTERM)" in err, (proc.returncode, err)
    study = Study(tmp_path / "s")
    assert 0 < study.status()["done"] < study.status()["total"]
    study.run()
    assert study.status()["complete"]


def _to_toml(d: dict) -> str:
    lines = []
    for k, v in d.items():
        if not isinstance(v, (dict, list)):
            lines.append(f"{k} = {v!r}".replace("'", '"'))
    for k, v in d.items():
        if isinstance(v, dict):
            lines.append(f"[{k}]")
            lines += [f"{a} = {b!r}".replace("'", '"') for a, b in v.items()]
    for m in d["methods"]:
        lines.append("[[methods]]")
        lines += [f"{a} = {str(b).lower() if isinstance(b, bool) else repr(b)}".replace("'", '"') for a, b in m.items()]
    return "\n".join(lines) + "\n"


def test_a_dask_executor_without_dask_creates_nothing(capsys, small, tmp_path, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda n, *a: None if n == "distributed" else real(n, *a))
    toml = tmp_path / "spec.toml"
    toml.write_text(_to_toml(small))
    code, _, err = _cli(capsys, "study", "run", str(toml), "--out", str(tmp_path / "s"), "--local-cluster", "2")
    assert code == 1 and "pip install 'optseek[study]'" in err
    assert not (tmp_path / "s").exists()
