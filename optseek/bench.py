"""Benchmark of the minimum-``k_s`` search (run by ``optseek bench``).

In one process, on the STW model with ``|r| <= 2``:

* the fast path: a :class:`~optseek.programs.search.SettleSearch` compiled
  once (DAQP on the condensed form for ``M <= 200``, warm-started HiGHS on
  the sparse form beyond), every answer verified and ``k_s - 1`` certified;
* two naive baselines, cvxpy + Clarabel rebuilt for every probe with answers
  unverified (so they do strictly less work): the program modelled step by
  step, as a user first writes it, and the same program handed to cvxpy as
  optseek's pre-assembled sparse matrix (the faster, more conservative one).

Both start from the same bracket (the closed-form incumbent).  Medians over
repeated searches are printed with their ratio; absolute times on a shared
machine mean little.  A verdict sweep (``k_s`` 3-12 x 10 band widths)
counts the fast path's raw verdicts that disagree with verified ground truth.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from .problem import load_problem
from .programs.search import SettleSearch
from .programs.spec import ProgramSpec
from .settle import Band

__all__ = ["BenchResult", "run_benchmark", "verdict_sweep"]


@dataclass(frozen=True)
class BenchResult:
    """Medians (seconds) of the fast search and the two naive ones for one horizon."""

    horizon: int
    ks: int | None
    fast_median_s: float
    naive_median_s: float
    matrix_median_s: float
    fast_runs: int
    naive_runs: int
    fast_status: str

    @property
    def ratio(self) -> float:
        """Step-by-step naive median over fast median."""
        return self.naive_median_s / self.fast_median_s

    @property
    def matrix_ratio(self) -> float:
        """Matrix-form naive median over fast median."""
        return self.matrix_median_s / self.fast_median_s

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "horizon": self.horizon,
            "ks": self.ks,
            "fast_median_ms": 1e3 * self.fast_median_s,
            "naive_median_ms": 1e3 * self.naive_median_s,
            "ratio": self.ratio,
            "naive_matrix_median_ms": 1e3 * self.matrix_median_s,
            "matrix_ratio": self.matrix_ratio,
            "fast_runs": self.fast_runs,
            "naive_runs": self.naive_runs,
            "fast_status": self.fast_status,
        }


def _median_time(fn, runs: int) -> tuple[float, Any]:
    out = fn()  # warm-up (compiles the program)
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def run_benchmark(
    horizons: tuple[int, ...] = (100, 1000),
    *,
    r_max: float = 2.0,
    runs: int = 21,
    naive_runs: int | None = None,
    upper: int = 5,
) -> list[BenchResult]:
    """Time the fast and naive searches at each horizon (see the module docstring)."""
    H = load_problem("stw").system
    out = []
    for M in horizons:
        spec = ProgramSpec((H,), M, Band.fraction(0.05))
        fast = SettleSearch(spec)
        naive = SettleSearch(spec, solver="cvxpy-clarabel", fallback=None, verify=False, short_horizon=False)
        matrix = SettleSearch(spec, solver="cvxpy-clarabel-matrix", fallback=None, verify=False, short_horizon=False)
        tf, res = _median_time(lambda f=fast: f.run(r_max=r_max, upper=upper), runs)
        nr = naive_runs if naive_runs is not None else (5 if M <= 200 else 1)
        tn, _ = _median_time(lambda n=naive: n.run(r_max=r_max, upper=upper), nr)
        tm, _ = _median_time(lambda n=matrix: n.run(r_max=r_max, upper=upper), nr)
        out.append(BenchResult(M, res.ks, tf, tn, tm, runs, nr, res.status))
    return out


def verdict_sweep(
    horizon: int = 100, ks_values: range = range(3, 13), widths: tuple[float, ...] = tuple(np.linspace(0.01, 0.10, 10))
) -> dict[str, Any]:
    """Raw fast-path verdicts against verified ground truth over ``ks x band width`` probes."""
    H = load_problem("stw").system
    spec = ProgramSpec((H,), horizon, Band.fraction(0.05))
    fast = SettleSearch(spec, fallback=None, verify=False)
    truth = SettleSearch(spec, solver="clarabel", fallback="highs")
    wrong, undecided, raw_undecided, n = [], 0, 0, 0
    for w in widths:
        band = Band.fraction(float(w))
        for ks in ks_values:
            n += 1
            raw, r, _, _ = fast.decide(ks, band, 2.0, None, verify=False)
            ref, _, _, _ = truth.decide(ks, band, 2.0, None, verify=True)
            if ref.verdict == "undecided":
                undecided += 1
                continue
            if raw.verdict == "feasible" and r is not None:
                ok, _, _ = truth.check_input(r, ks, band, 2.0, None)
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
    """A one-line description of this machine."""
    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
