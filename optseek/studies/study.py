"""A design study on disk: create, run, resume, inspect, export and report.

::

    study = Study.create("stw-gain.toml", "runs/stw-gain")
    study.run(Executor(workers=2))       # or Executor(local_cluster=2), Executor(client=client)
    study.status()                       # {"total": ..., "done": ..., ...}
    study.to_pandas()                    # one tidy row per (member, method, d)
    study.report()                       # median, 90th percentile and worst k_s per method and d

A study directory holds ``study.sqlite`` (rows and metadata: the spec, the
versions of optseek and its solvers, the robust programs' cutting-plane
record) and ``study.toml`` (the spec as given).
"""

from __future__ import annotations

import json
import platform
import time
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from .adapt_method import adapt_summary
from .executors import Executor, progress, results
from .spec import MethodSpec, StudyError, StudySpec, load_spec
from .store import DB_NAME, Store
from .tasks import Task, prepare, tasks_of

__all__ = ["Study"]

_PACKAGES = ("optseek", "numpy", "scipy", "control", "cvxpy", "clarabel", "osqp", "highspy", "daqp", "casadi")


def _versions() -> dict[str, str | None]:
    out: dict[str, str | None] = {"python": platform.python_version()}
    for p in _PACKAGES:
        try:
            out[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            out[p] = None
    return out


class Study:
    """One study directory (see the module docstring).

    Parameters
    ----------
    directory : str or Path
        The study directory (made by :meth:`Study.create`, which checks the spec first).
    readonly : bool
        Open without writing (``status``, ``export``, ``report``).

    Raises
    ------
    StudyError
        For a directory that is not a study, or a damaged store.
    """

    def __init__(self, directory: str | Path, *, readonly: bool = False) -> None:
        self.store = Store(directory, readonly=readonly)
        meta = self.store.meta()
        if "spec" not in meta:
            raise StudyError(f"{directory} is not a complete study (no spec in its metadata)")
        self.spec = StudySpec.from_dict(meta["spec"])
        self.dir = Path(directory)

    @classmethod
    def create(cls, spec: str | Path | dict[str, Any] | StudySpec, directory: str | Path) -> Study:
        """Check ``spec`` (designs included) and create its directory; an existing, identical study is reopened.

        Raises
        ------
        StudyError
            For a malformed spec, or a directory that holds another study.
        """
        s = spec if isinstance(spec, StudySpec) else load_spec(spec)
        prepare(s)  # the problem loads and every closed-form design builds, before any work
        d = Path(directory)
        if (d / DB_NAME).exists():
            study = cls(d)
            if study.spec.to_dict() != s.to_dict():
                raise StudyError(
                    f"{d} holds another study ({study.spec.name!r}); use optseek study resume or another --out"
                )
            return study
        store = Store(d, create=True, extra=s.population.columns)
        store.set_meta(spec=s.to_dict(), versions=_versions(), created=time.strftime("%Y-%m-%dT%H:%M:%S%z"))
        store.close()
        if isinstance(spec, (str, Path)) and Path(str(spec)).exists():
            (d / "study.toml").write_text(Path(str(spec)).read_text())
        return cls(d)

    # -- running -------------------------------------------------------------
    def tasks(self) -> list[Task]:
        """Every task of the study."""
        return tasks_of(self.spec)

    def missing(self) -> list[Task]:
        """Tasks with at least one row not stored yet."""
        done = self.store.keys()
        return [t for t in self.tasks() if not set(t.keys(self.spec)) <= done]

    def run(self, executor: Executor | None = None, *, show_progress: bool | None = None) -> dict[str, Any]:
        """Compute every missing task; returns ``computed`` (rows written), ``skipped`` (rows already stored) ..."""
        if executor is None:
            executor = Executor()
        elif not isinstance(executor, Executor):
            raise StudyError(
                f"executor must be an optseek.studies.Executor (e.g. Executor(workers=2)), got {executor!r}; "
                "the default runs serially"
            )
        t0 = time.perf_counter()
        before = self.store.count()
        todo = self.missing()
        tick = progress(len(todo), show_progress)
        written = 0
        robust = dict(self.store.meta().get("robust", {}))
        inputs = dict(self.store.meta().get("inputs", {}))
        for _task, rows, info in results(executor, self.spec.to_dict(), todo):
            written += self.store.write(rows)
            if info:
                # A designed input (the robust program's r) is kept for the figures, not the report.
                inp = info.pop("input", None)
                if inp is not None:
                    inputs[str(info["method"])] = inp
                    self.store.set_meta(inputs=inputs)
                robust[str(info["method"])] = info
                self.store.set_meta(robust=robust)
            tick(1)
        seconds = time.perf_counter() - t0
        total = self.total()
        return {
            "dir": str(self.dir),
            "executor": executor.name,
            "total": total,
            "computed": written,
            "skipped": before,
            "tasks": len(todo),
            "seconds": seconds,
            "rows_per_s": written / seconds if seconds > 0 else None,
            "robust": robust,
        }

    # -- inspecting ----------------------------------------------------------
    def total(self) -> int:
        """Rows the finished study holds."""
        return sum(len(t.keys(self.spec)) for t in self.tasks())

    def status(self) -> dict[str, Any]:
        """``total``, ``done``, ``missing``, ``members``, ``methods``, ``d`` and the spec's name."""
        done = self.store.count()
        total = self.total()
        return {
            "name": self.spec.name,
            "total": total,
            "done": done,
            "missing": total - done,
            "members": self.spec.population.count,
            "methods": [m.name for m in self.spec.methods],
            "method_labels": [m.label for m in self.spec.methods],
            "d": list(self.spec.d),
            "complete": done == total,
        }

    def to_pandas(self) -> Any:
        """The results table (one row per member, method and ``d``), with ``label`` (method and options)
        beside ``method``, and ``d`` as an integer column (empty for programs, whose ``d`` is null)."""
        df = self.store.to_pandas()
        labels = {
            (a, b): MethodSpec(str(a), json.loads(b) if isinstance(b, str) else {}).label
            for a, b in set(zip(df["method"], df["params"], strict=True))
        }
        df.insert(
            df.columns.get_loc("method") + 1, "label", [labels[k] for k in zip(df["method"], df["params"], strict=True)]
        )
        df["d"] = df["d"].astype("Int64")
        return df

    def export(self, path: str | Path) -> Path:
        """Write the results table to ``FILE.parquet`` (pyarrow) or ``FILE.csv``."""
        p = Path(path)
        if p.is_dir():
            raise StudyError(f"--to names a directory ({p}); give a file name ending in .parquet or .csv")
        if not p.parent.is_dir():
            raise StudyError(f"--to: the directory {p.parent} does not exist; create it first")
        df = self.to_pandas()
        if p.suffix == ".csv":
            df.to_csv(p, index=False)
        elif p.suffix == ".parquet":
            try:
                df.to_parquet(p, index=False)
            except ImportError:
                raise StudyError("Parquet needs pyarrow: pip install 'optseek[study]' (or pyarrow)") from None
        else:
            raise StudyError(f"--to must name a .parquet or .csv file, got {str(p)!r}")
        return p

    def report(self) -> dict[str, Any]:
        """Per method: median, 90th percentile and worst ``k_s`` over the members at each ``d``, and at the best ``d``.

        A member whose input never settles makes the worst case ``null`` (``failed`` counts them).
        The best ``d`` has the smallest worst case (ties: smaller median).  ``robust`` is the
        cutting-plane record of each robust program (design set size, rounds, design and verified ``k_s``).
        ``adapt`` has, per ``adapt`` method, the median and worst true ``k_s`` over the members after
        each seek (:func:`adapt_summary`).
        """
        df = self.to_pandas()
        out = []
        for (method, params), g in df.groupby(["method", "params"], sort=False, dropna=False):
            by_d = []
            for d, gd in g.groupby(g["d"].fillna(-1), sort=True):
                ks = gd["ks"].to_numpy(dtype=float)
                ok = ks[np.isfinite(ks)]
                failed = int(np.sum(~np.isfinite(ks)))
                by_d.append(
                    {
                        "d": None if d == -1 else int(d),
                        "members": int(ks.size),
                        "median": float(np.median(ok)) if ok.size else None,
                        "p90": float(np.percentile(ok, 90)) if ok.size else None,
                        "worst": int(ok.max()) if ok.size and not failed else None,
                        "failed": failed,
                    }
                )
            ranked = sorted(
                by_d,
                key=lambda r: (r["worst"] is None, r["worst"] or 0, r["median"] if r["median"] is not None else 0),
            )
            out.append({"method": method, "params": json.loads(params), "by_d": by_d, "best": ranked[0]})
        robust = self.store.meta().get("robust", {})
        return {
            "name": self.spec.name,
            "members": self.spec.population.count,
            "methods": out,
            "robust": robust,
            "adapt": adapt_summary(df),
        }
