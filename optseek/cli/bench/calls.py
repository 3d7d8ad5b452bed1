"""Benchmark of what users call (run by ``optseek bench``).

In one process, on the STW model with ``|r| <= 2``:

* **cold**: the public call ``min_settle_time(H_k, r_max=2, horizon=M)`` on
  a *new* plant every time (STW with its loop gain changed by a different
  millionth each time), so no per-system cache helps; every answer
  verified, ``k_s - 1`` certified (the sensitivity to the loop gain is
  computed when first read, and timed on its own: **sensitivity**);
* **warm**: ``SettleProgram.min_ks`` on one compiled program with new bounds
  and bands each time;
* **naive**: cvxpy + Clarabel rebuilt for every probe with answers
  unverified, on a new plant every time, from the same bracket: the program
  modelled step by step as a user first writes it, and handed to cvxpy as
  optseek's pre-assembled sparse matrix (the faster, more conservative one);
* **floor**: one cold Clarabel solve of the full sparse program at ``M``;
* the robust program over 20 members of the +-15 % loop-gain population
  at ``M = 200``; the batch evaluation rate of the closed-form inverses
  (:func:`optseek.batch.evaluate`) against one :func:`optseek.simulate` per
  case, with the number of cases where the two disagree; and the CLI's
  start-up (``optseek min-ks --problem stw --json`` in a new process).

Medians are printed with their ratios; absolute times on a shared machine
mean little.  A verdict sweep (``k_s`` 3-12 x 10 band widths) counts the
fast path's raw verdicts that disagree with verified ground truth.
"""

from __future__ import annotations

import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from ... import inverses as inv
from ...batch import evaluate
from ...errors import OptseekError
from ...inverses import METHODS
from ...population import loop_gain
from ...problem import load_problem
from ...programs import SettleProgram
from ...programs.backends import get_backend
from ...programs.formulation import SparseProgram
from ...programs.search import SettleSearch
from ...programs.settle_time import min_settle_time
from ...programs.spec import ProgramSpec
from ...settle import Band
from ...simulation import simulate
from ...studies import Executor, Study

__all__ = [
    "BenchResult",
    "batch_rate",
    "machine",
    "robust_case",
    "run_benchmark",
    "startup_time",
    "study_rate",
    "verdict_sweep",
]


@dataclass(frozen=True)
class BenchResult:
    """Medians (seconds) of the public cold call, the warm call, the naive rebuilds and the solver floor.

    Attributes
    ----------
    horizon, ks : int
        The program's ``M`` and its minimum ``k_s``.
    cold_median_s, warm_median_s, naive_median_s, matrix_median_s, floor_s, sensitivity_s : float
        Medians of the public cold call, the warm call, the two naive rebuilds, one Clarabel solve,
        and the sensitivity's re-simulations.
    runs, naive_runs : int
        Repetitions.
    status : str
        The answer's status.
    """

    horizon: int
    ks: int | None
    cold_median_s: float
    warm_median_s: float
    naive_median_s: float
    matrix_median_s: float
    floor_s: float
    sensitivity_s: float
    runs: int
    naive_runs: int
    status: str

    @property
    def ratio(self) -> float:
        """Step-by-step naive median over the cold median."""
        return self.naive_median_s / self.cold_median_s

    @property
    def matrix_ratio(self) -> float:
        """Matrix-form naive median over the cold median."""
        return self.matrix_median_s / self.cold_median_s

    @property
    def warm_ratio(self) -> float:
        """Matrix-form naive median over the warm median."""
        return self.matrix_median_s / self.warm_median_s

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (times in ms)."""
        return {
            "horizon": self.horizon,
            "ks": self.ks,
            "cold_median_ms": 1e3 * self.cold_median_s,
            "warm_median_ms": 1e3 * self.warm_median_s,
            "naive_median_ms": 1e3 * self.naive_median_s,
            "ratio": self.ratio,
            "naive_matrix_median_ms": 1e3 * self.matrix_median_s,
            "matrix_ratio": self.matrix_ratio,
            "warm_ratio": self.warm_ratio,
            "floor_ms": 1e3 * self.floor_s,
            "sensitivity_ms": 1e3 * self.sensitivity_s,
            "runs": self.runs,
            "naive_runs": self.naive_runs,
            "status": self.status,
        }


def _median(fns: list[Callable[[], Any]]) -> tuple[float, Any]:
    times, out = [], None
    for fn in fns:
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def _solve_once(cls: Any, prog: SparseProgram, ks: int, r_max: float) -> Any:
    """Compile a backend for ``prog`` and answer one probe (the solver floor)."""
    return cls(prog).solve(prog.spec.probe(ks, r_max=r_max))


def _new_plants(n: int, start: int = 0) -> list:
    """STW with its loop gain changed by 1e-6 (start + 1), 1e-6 (start + 2), ...: a new system every time."""
    H = load_problem("stw").system
    return [loop_gain(H, 1.0 + 1e-6 * (start + i + 1)) for i in range(n)]


def run_benchmark(
    horizons: tuple[int, ...] = (100, 1000),
    *,
    r_max: float = 2.0,
    runs: int = 21,
    naive_runs: int | None = None,
    upper: int = 5,
) -> list[BenchResult]:
    """Time cold, warm, naive and floor at each horizon (see the module docstring).

    Parameters
    ----------
    horizons : tuple of int
        The ``M`` timed.
    r_max : float
        The bound on ``|r|``.
    runs, naive_runs : int
        Repetitions.
    upper : int
        The naive search's bracket.

    Returns
    -------
    list of BenchResult
    """
    H = load_problem("stw").system
    out = []
    min_settle_time(_new_plants(1, 10_000)[0], r_max=r_max, horizon=100)  # imports and first-use costs
    for M in horizons:
        plants = _new_plants(runs, M)
        tc, res = _median([partial(min_settle_time, h, r_max=r_max, horizon=M) for h in plants])
        fresh = [min_settle_time(h, r_max=r_max, horizon=M) for h in _new_plants(5, 3 * M)]
        ts, _ = _median([partial(getattr, b, "sensitivity") for b in fresh])
        prog = SettleProgram(H, horizon=M)
        prog.min_ks(r_max=r_max)
        bounds = [(r_max * (1 - 0.002 * i), Band.fraction(0.05 - 0.0005 * (i % 3))) for i in range(runs)]
        tw, _ = _median([partial(prog.min_ks, r_max=b[0], band=b[1]) for b in bounds])
        nr = naive_runs if naive_runs is not None else (5 if M <= 200 else 1)
        naive = _new_plants(nr, 5 * M)

        def rebuild(h: Any, solver: str, M: int = M) -> Any:
            spec = ProgramSpec((h,), M, Band.fraction(0.05))
            s = SettleSearch(spec, solver=solver, fallback=None, verify=False, short_horizon=False, window=False)
            return s.run(r_max=r_max, upper=upper)

        tn, _ = _median([partial(rebuild, h, "cvxpy-clarabel") for h in naive])
        tm, _ = _median([partial(rebuild, h, "cvxpy-clarabel-matrix") for h in naive])
        floor_prog = SparseProgram(ProgramSpec((plants[0],), M, Band.fraction(0.05)))
        cls = get_backend("clarabel")
        tf, _ = _median([partial(_solve_once, cls, floor_prog, upper, r_max) for _ in range(3)])
        out.append(BenchResult(M, res.ks, tc, tw, tn, tm, tf, ts, runs, nr, res.status))
    return out


def robust_case(n_plants: int = 20, horizon: int = 200, spread: float = 0.15, r_max: float = 2.0) -> dict[str, Any]:
    """One cold robust call over ``n_plants`` members of the +-``spread`` loop-gain population of STW.

    Parameters
    ----------
    n_plants, horizon : int
        The population's size and ``M``.
    spread, r_max : float
        The loop-gain spread and the bound on ``|r|``.

    Returns
    -------
    dict
    """
    H = load_problem("stw").system
    plants = [loop_gain(H, float(k)) for k in np.linspace(1 - spread, 1 + spread, n_plants)]
    t0 = time.perf_counter()
    try:
        res = min_settle_time(plants[0], plants=plants[1:], r_max=r_max, horizon=horizon, sensitivity_gains=None)
        ks, status = res.ks, res.status
    except OptseekError as e:
        ks, status = None, f"error: {e}"
    return {"plants": n_plants, "horizon": horizon, "seconds": time.perf_counter() - t0, "ks": ks, "status": status}


def batch_rate(problem: str, n_plants: int = 20, check_every: int = 10) -> dict[str, Any]:
    """Cases per second of :func:`optseek.batch.evaluate` and of one ``simulate`` per case, and disagreements.

    ``n_plants`` members of a +-3 % loop-gain population (a study runs hundreds: the inverses'
    windows are computed once and shared by every plant); ``simulate`` runs on every
    ``check_every``-th trajectory of every (plant, inverse) pair, and each of those cases is compared.

    Parameters
    ----------
    problem : str
        A shipped problem.
    n_plants : int
        Members of a +-3 % loop-gain population.
    check_every : int
        ``simulate`` runs on every ``check_every``-th trajectory.

    Returns
    -------
    dict
    """
    pb = load_problem(problem)
    H = pb.system
    designs = [inv.METHODS[n](H) for n in ("zero_order", "zmetc", "zpetc", "x0_zero", "preact_infinite")]
    designs += [inv.taylor(H, order=2), inv.preact_truncated(H, k0=3), inv.state_transfer(H)]
    plants = [loop_gain(H, float(k)) for k in np.linspace(0.97, 1.03, n_plants)]
    trajs = pb.trajectories()
    res = evaluate(plants, designs, trajs)
    tb = res.seconds
    n, wrong, t_scalar = 0, 0, 0.0
    for i, h in enumerate(plants):
        for j, m in enumerate(designs):
            for k in range(0, len(trajs), check_every):
                t1 = time.perf_counter()
                try:
                    ks = simulate(h, m, trajs[k], allow_mismatch=True).ks
                except OptseekError:
                    ks = -1
                t_scalar += time.perf_counter() - t1
                n += 1
                wrong += int(ks != res.ks[i, j, k])
    return {
        "problem": problem,
        "plants": n_plants,
        "cases": res.cases,
        "batch_per_s": res.cases / tb,
        "scalar_per_s": n / t_scalar,
        "speedup": (res.cases / tb) / (n / t_scalar),
        "fallback_cases": int(res.fallback.sum()),
        "checked": n,
        "disagreements": wrong,
    }


#: Options the closed-form methods need (the study uses each method once).
REQUIRED_OPTIONS: dict[str, dict[str, int]] = {"preact_truncated": {"k0": 3}, "taylor": {"order": 2}}


def study_rate(count: int = 1000, d: tuple[int, ...] = (1, 2, 3, 5, 8, 13, 21, 34, 50, 70)) -> dict[str, Any]:
    """A study of ``count`` STW loop-gain members x every closed-form inverse x ``d``: serial, 2 processes, Dask.

    Rows per second of each executor in the same run, and whether their tables are identical.

    Parameters
    ----------
    count : int
        Members.
    d : tuple of int
        Trajectories.

    Returns
    -------
    dict
    """
    spec = {
        "name": "bench",
        "problem": "stw",
        "chunk": 50,
        "population": {"kind": "loop_gain", "low": 0.85, "high": 1.15, "count": count, "seed": 7},
        "trajectories": {"d": list(d)},
        "methods": [{"name": n} | REQUIRED_OPTIONS.get(n, {}) for n in METHODS],
    }
    cols = ["key", "ks", "peak_r", "status"]
    out: dict[str, Any] = {"members": count, "methods": len(METHODS), "d": len(d)}
    tables = {}
    with tempfile.TemporaryDirectory() as tmp:
        executors = {"serial": Executor(), "workers=2": Executor(workers=2)}
        try:
            import dask.distributed  # noqa: F401

            executors["local_cluster=2"] = Executor(local_cluster=2)
        except ImportError:
            pass
        for name, ex in executors.items():
            study = Study.create(spec, f"{tmp}/{name}")
            run = study.run(ex, show_progress=False)
            out[name] = {"seconds": run["seconds"], "rows_per_s": run["rows_per_s"], "rows": run["computed"]}
            tables[name] = study.to_pandas()[cols].sort_values("key").reset_index(drop=True)
    ref = tables["serial"]
    out["identical"] = all(t.equals(ref) for t in tables.values())
    out["speedup_workers_2"] = out["workers=2"]["rows_per_s"] / out["serial"]["rows_per_s"]
    return out


def startup_time(runs: int = 3) -> float:
    """Median wall time of ``optseek min-ks --problem stw --json`` in a new process.

    Parameters
    ----------
    runs : int
        New processes timed.

    Returns
    -------
    float
        The median, seconds.
    """
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "optseek", "min-ks", "--problem", "stw", "--json"],
            check=True,
            capture_output=True,
        )
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def verdict_sweep(
    horizon: int = 100, ks_values: range = range(3, 13), widths: tuple[float, ...] = tuple(np.linspace(0.01, 0.10, 10))
) -> dict[str, Any]:
    """Raw fast-path verdicts against verified ground truth over ``ks x band width`` probes.

    Parameters
    ----------
    horizon : int
        ``M``.
    ks_values : range
        The settle times probed.
    widths : tuple of float
        The band half-widths.

    Returns
    -------
    dict
        Probes, wrong verdicts and those left to the fallback.
    """
    H = load_problem("stw").system
    spec = ProgramSpec((H,), horizon, Band.fraction(0.05))
    fast = SettleSearch(spec, fallback=None, verify=False)
    truth = SettleSearch(spec, solver="clarabel", fallback="highs")
    wrong, undecided, raw_undecided, n = [], 0, 0, 0
    for w in widths:
        band = Band.fraction(float(w))
        for ks in ks_values:
            n += 1
            params = spec.probe(ks, band, 2.0)
            dec = fast.decide(params, verify=False)
            raw, r = dec.probe, dec.r
            ref = truth.decide(params, verify=True).probe
            if ref.verdict == "undecided":
                undecided += 1
                continue
            if raw.verdict == "feasible" and r is not None:
                ok, _, _ = truth.check_input(r, params)
                if not ok or ref.verdict != "feasible":
                    wrong.append((ks, float(w), raw.verdict, ref.verdict))
            elif raw.verdict == "undecided":
                raw_undecided += 1  # the fallback would take it; not a wrong verdict
            elif raw.verdict != ref.verdict:
                wrong.append((ks, float(w), raw.verdict, ref.verdict))
    return {
        "probes": n,
        "wrong": len(wrong),
        "fast_undecided": raw_undecided,
        "undecided_ground_truth": undecided,
        "details": wrong,
    }


def machine() -> str:
    """A one-line description of this machine.

    Returns
    -------
    str
        Processor, cores and Python.
    """
    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
