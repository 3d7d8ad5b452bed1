"""The results of a study in SQLite: one tidy row per task key, committed in batches, resumable.

The database (``study.sqlite`` in the study directory) runs in WAL mode.
Every row has a text primary key ``member:method:d``, and rows are written
with ``INSERT OR IGNORE`` in one transaction per finished task, so a study
killed at any moment (SIGKILL included) loses at most the tasks in flight,
and a resume that recomputes a task is idempotent.  Only the process that
drives the study writes.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from .spec import StudyError

__all__ = ["COLUMNS", "DB_NAME", "OPTIONAL_COLUMNS", "Store", "row_key"]

DB_NAME = "study.sqlite"
#: The fixed columns of the results table (a population adds its parameter columns after ``member``).
COLUMNS = (
    "key",
    "member",
    "member_params",
    "method",
    "params",
    "d",
    "ks",
    "ts_ms",
    "kp",
    "peak_r",
    "status",
    "eval_s",
)
#: Columns added after the first release: a store made before them gains them when opened for
#: writing, and reads without them (``series``: a row's per-seek record as JSON, e.g. ``adapt``'s;
#: ``ks_between``: the row's settle time for every instant, with the spec's ``intersample``).
OPTIONAL_COLUMNS = ("series", "ks_between")
_TYPES = {
    "member": "INTEGER",
    "d": "INTEGER",
    "ks": "INTEGER",
    "ks_between": "INTEGER",
    "kp": "INTEGER",
    "ts_ms": "REAL",
    "peak_r": "REAL",
    "eval_s": "REAL",
}


def row_key(member: int, method_index: int, d: int | None) -> str:
    """The primary key of a row: ``member:method_index:d`` (``-`` for programs, whose ``d`` is null).

    Parameters
    ----------
    member, method_index : int
        The member and the method.
    d : int or None
        The trajectory.

    Returns
    -------
    str
    """
    return f"{member}:{method_index}:{'-' if d is None else d}"


class Store:
    """One study's SQLite database (see the module docstring).

    Parameters
    ----------
    directory : str or Path
        The study directory (its SQLite file lives there).
    create : bool
        Make the store if it does not exist.
    extra : sequence of str
        Further columns of the results table (a population's parameters).
    readonly : bool
        Open without writing.
    """

    def __init__(
        self, directory: str | Path, *, create: bool = False, extra: Sequence[str] = (), readonly: bool = False
    ) -> None:
        self.dir = Path(directory)
        self.path = self.dir / DB_NAME
        if self.dir.exists() and not self.dir.is_dir():
            raise StudyError(f"{self.dir} is a file, not a study directory; give --out a directory")
        if not create and not self.path.is_file():
            raise StudyError(
                f"{self.dir} holds no study (no {DB_NAME}); start one with optseek study run SPEC --out DIR"
            )
        try:
            if create:
                self.dir.mkdir(parents=True, exist_ok=True)
                self.db = sqlite3.connect(self.path, timeout=60.0)
                self.db.execute("PRAGMA journal_mode=WAL")
                self.db.execute("PRAGMA synchronous=NORMAL")
                cols = list(COLUMNS[:2]) + list(extra) + list(COLUMNS[2:]) + list(OPTIONAL_COLUMNS)
                decl = ", ".join(
                    f"{c} TEXT PRIMARY KEY" if c == "key" else f"{c} {_TYPES.get(c, 'REAL' if c in extra else 'TEXT')}"
                    for c in cols
                )
                with self.db:
                    self.db.execute(f"CREATE TABLE IF NOT EXISTS results ({decl})")
                    self.db.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
            else:
                self.db = _open_existing(self.path, readonly)
            tables = {r[0] for r in self.db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            self.columns = [r[1] for r in self.db.execute("PRAGMA table_info(results)")]
            if not readonly and "results" in tables:
                for c in OPTIONAL_COLUMNS:
                    if c not in self.columns:  # an older store: add the column, nothing else changes
                        with self.db:
                            self.db.execute(f"ALTER TABLE results ADD COLUMN {c} TEXT")
                self.columns = [r[1] for r in self.db.execute("PRAGMA table_info(results)")]
        except (sqlite3.Error, OSError) as e:
            raise StudyError(
                f"cannot open the study store {self.path}: {e}; it is damaged or not an optseek study "
                "(nothing was changed): run the study again into a new --out directory"
            ) from None
        missing = [c for c in COLUMNS if c not in self.columns]
        if not {"results", "meta"} <= tables or missing:
            self.db.close()
            raise StudyError(
                f"the study store {self.path} is damaged: "
                + (f"its results table lacks {', '.join(missing)}" if "results" in tables else "no results table")
                + " (nothing was changed); run the study again into a new --out directory"
            )

    def close(self) -> None:
        """Close the connection."""
        self.db.close()

    # -- metadata ------------------------------------------------------------
    def set_meta(self, **items: Any) -> None:
        """Write metadata entries (JSON values)."""
        with self.db:
            self.db.executemany(
                "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)",
                [(k, json.dumps(v, sort_keys=True)) for k, v in items.items()],
            )

    def meta(self) -> dict[str, Any]:
        """All metadata entries.

        Raises
        ------
        StudyError
            When an entry is not JSON (a damaged store).
        """
        out = {}
        for k, v in self.db.execute("SELECT key, value FROM meta"):
            try:
                out[k] = json.loads(v)
            except (TypeError, json.JSONDecodeError):
                raise StudyError(
                    f"the study store {self.path} is damaged: metadata {k!r} is not JSON (nothing was changed); "
                    "run the study again into a new --out directory"
                ) from None
        return out

    # -- rows ----------------------------------------------------------------
    def write(self, rows: Iterable[dict[str, Any]]) -> int:
        """Insert rows in one transaction (existing keys are kept: a resume is idempotent); returns rows new."""
        rows = list(rows)
        if not rows:
            return 0
        cols = self.columns
        sql = f"INSERT OR IGNORE INTO results ({', '.join(cols)}) VALUES ({', '.join('?' * len(cols))})"
        with self.db:
            before = self.db.total_changes
            self.db.executemany(sql, [tuple(r.get(c) for c in cols) for r in rows])
            return self.db.total_changes - before

    def keys(self) -> set[str]:
        """Every row key stored."""
        return {k for (k,) in self.db.execute("SELECT key FROM results")}

    def count(self) -> int:
        """Number of rows stored."""
        return int(self.db.execute("SELECT COUNT(*) FROM results").fetchone()[0])

    def to_pandas(self) -> Any:
        """The results table as a ``pandas.DataFrame`` (ordered by member, method, d)."""
        import pandas as pd

        return pd.read_sql_query("SELECT * FROM results ORDER BY member, key", self.db)


def _open_existing(path: Path, readonly: bool) -> sqlite3.Connection:
    """An existing store, checked to be a database; read-only commands work on a read-only store too."""
    if readonly:
        try:
            db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=60.0)
            db.execute("SELECT name FROM sqlite_master").fetchall()
            return db
        except sqlite3.OperationalError:
            # A read-only directory cannot hold the WAL's shared-memory file: read the file as it is.
            db = sqlite3.connect(f"file:{path}?immutable=1", uri=True)
            db.execute("SELECT name FROM sqlite_master").fetchall()
            return db
    db = sqlite3.connect(path, timeout=60.0)
    db.execute("SELECT name FROM sqlite_master").fetchall()  # "file is not a database" here, before any write
    return db
