"""Benchmark of one adaptation step per law, beside a cold settle program on the same drive, and its arithmetic.

A step is what a drive's processor does between two seeks: the law's :meth:`propose` from the
seeks so far (``ident``: the estimate and the redesign; ``ilc``: one bounded least-squares step;
``inverse``: one least-squares step on the taps; ``ident(corners)``: the program robust over the
estimate's box corners; ``ident(inverse)``: the estimate and the zero-order series of the estimated
loop; ``ident(fixed)``: the estimate and a fixed-order filter LP; ``kernel``: the kernel estimate of the
drive's response, its marginal-likelihood search, and the held-class settle program on ``H_0 + D``).
It is timed at ``M = 200`` free input samples
on a ``stw`` drive at +10 % loop gain, median of ``runs`` drives: a fresh law steps after each of
three seeks as the loop runs it (each seek runs the step before's proposal, as if kept), and its
third step (warm-started from the first two, as every step after the first is) is ``step_ms``, its
first ``first_step_ms``; beside a cold
:func:`optseek.min_settle_time` on the drive's true loop with the same bounds.  ``ops`` counts
the multiply-adds of the step's linear algebra (dense, as written), ``ops_fixed`` those of a
firmware version that keeps the weight fixed and precomputes the update's gain (one
matrix-vector product per seek) and ``memory_words`` what that version keeps: each law's
:meth:`~optseek.adapt.laws.AdaptLaw.update_cost`.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

from ...adapt import AdaptContext, Drive, make_law, start_design
from ...adapt.laws import SeekRecord
from ...adapt.safeguard import look, noise_level
from ...population import LoopGainPopulation, loop_gain
from ...problem import load_problem
from ...programs import min_settle_time

__all__ = ["adapt_bench", "describe_adapt"]

#: Free input samples of the benchmarked step (the issue's M = 200).
HORIZON = 200
#: Samples per seek (a seek must show the rest after the input).
WINDOW = 400
#: Seeks before the timed step.
HISTORY = 3


def _record(ctx: AdaptContext, drive: Drive, ff: Any, history: list[SeekRecord]) -> SeekRecord:
    """One seek of ``ff`` as the loop records it."""
    y = drive.seek(ff)
    s = look(y, ctx.band, noise_level([h.y for h in history] + [y], ctx.band)).score
    return SeekRecord(ff, ff.sequence(drive.window), y, s, True)


def adapt_bench(runs: int = 7) -> dict[str, Any]:
    """Time one step of each law at ``M = 200`` beside a cold settle program; count its arithmetic.

    Parameters
    ----------
    runs : int
        Steps timed per law (the median is reported).

    Returns
    -------
    dict
        Per law ``step_ms``, ``first_step_ms``, ``ratio_to_cold``, ``ops``, ``ops_fixed`` and
        ``memory_words``; ``cold_ms`` of the program.
    """
    pb = load_problem("stw")
    pop = LoopGainPopulation(low=0.85, high=1.15, count=10, seed=1)
    ctx = AdaptContext(pb, pop, pb.band, r_max=2.0, horizon=HORIZON, window=WINDOW)
    truth = loop_gain(pb.system, 1.1)
    cold = []
    for _ in range(runs):
        t0 = time.perf_counter()
        min_settle_time(truth, band=pb.band, r_max=2.0, horizon=HORIZON, sensitivity_gains=None)
        cold.append(time.perf_counter() - t0)
    cold_s = statistics.median(cold)
    out: dict[str, Any] = {"horizon": HORIZON, "window": WINDOW, "cold_ms": 1e3 * cold_s, "laws": {}}
    for label, name, opts in (
        ("ident", "ident", {}),
        ("ident(corners)", "ident", {"robust": "corners"}),
        ("ident(inverse)", "ident", {"redesign": "inverse"}),
        ("ident(fixed)", "ident", {"redesign": "fixed_order"}),
        ("ilc", "ilc", {}),
        ("inverse", "inverse", {}),
        ("kernel", "kernel", {}),
    ):
        times, first, law = [], [], None
        for k in range(runs):
            drive = Drive(truth, pb.band, noise=0.01, seed=k, window=WINDOW)
            law = make_law(name, ctx, **opts)
            hist: list[SeekRecord] = []
            ff: Any = start_design(pb)
            # The first step (a fresh law), then the law's steps after it as the loop runs them, each
            # after a seek of the last step's proposal (a new design: its products are new to the law):
            # the last one, warm-started from the steps before, is what a drive pays per seek.
            for j in range(1, HISTORY + 1):
                hist.append(_record(ctx, drive, ff, hist))
                t0 = time.perf_counter()
                proposal = law.propose(hist, ff)
                dt = time.perf_counter() - t0
                ff = proposal or ff
                if j == 1:
                    first.append(dt)
                if j == HISTORY:
                    times.append(dt)
        step = statistics.median(times)
        assert law is not None
        cost = law.update_cost()
        out["laws"][label] = {
            "step_ms": 1e3 * step,
            "first_step_ms": 1e3 * statistics.median(first),
            "ratio_to_cold": step / cold_s,
            "ops": cost.multiply_adds,
            "ops_fixed": cost.multiply_adds_fixed,
            "memory_words": cost.memory_words,
        }
    return out


def describe_adapt(b: dict[str, Any]) -> list[str]:
    """The benchmark's lines of text.

    Parameters
    ----------
    b : dict
        :func:`adapt_bench`'s result.

    Returns
    -------
    list of str
    """
    lines = [
        f"adaptation step (stw drive at +10 % gain, M = {b['horizon']}, {b['window']}-sample seeks, 3 seeks "
        f"before; cold min_settle_time on the true loop {b['cold_ms']:.1f} ms):"
    ]
    for name, v in b["laws"].items():
        ops = (
            "not counted (a nonlinear fit and a redesign)"
            if v["ops"] is None
            else f"{v['ops'] / 1e6:.2f} M multiply-adds as written, {v['ops_fixed'] / 1e3:.0f} k with a fixed gain "
            f"({v['memory_words'] / 1e3:.0f} k words)"
            + (" (the estimate; the QP redesign not counted)" if name == "kernel" else "")
        )
        lines.append(
            f"  {name:15s} {v['step_ms']:8.2f} ms ({v['ratio_to_cold']:.2f}x cold; first step "
            f"{v['first_step_ms']:.2f} ms), {ops}"
        )
    return lines
