"""``optseek bench``: benchmarks of what users call, kept out of the library.

:mod:`.calls` times the settle programs, the batch evaluation, the study executors and the
start-up; :mod:`.nlp` the fixed-order NLP's simulation routes and starts; :mod:`.robust_hdd`
where the robust program's time goes on the lightly damped HDD loop; :mod:`.adapt` one
adaptation step per law.  Speed is measured
here and written to ``BENCH.md``, never asserted in a test.
"""

from __future__ import annotations

import argparse

from ...jsonio import dumps
from ..args import Subparsers
from .adapt import adapt_bench, describe_adapt
from .calls import batch_rate, machine, robust_case, run_benchmark, startup_time, study_rate, verdict_sweep
from .nlp import nlp_bench
from .robust_hdd import describe, robust_hdd_bench

__all__ = ["add_parser", "run"]


def add_parser(sub: Subparsers) -> None:
    """Add ``bench`` to the top-level subparsers.

    Parameters
    ----------
    sub : Subparsers
        The top-level subparsers.
    """
    b = sub.add_parser("bench", help="benchmark the min-k_s search: fast path against a naive cvxpy rebuild")
    b.add_argument("--quick", action="store_true", help="fewer repetitions and M = 100 only")
    b.add_argument("--json", action="store_true", help="print JSON instead of text")
    b.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """``optseek bench``: time every part, print the text report (or ``--json``); exit status 0.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        The exit status.
    """
    horizons = (100,) if args.quick else (100, 1000)
    results = run_benchmark(horizons, runs=5 if args.quick else 21)
    robust = robust_case()
    rates = [batch_rate(p, check_every=10 if args.quick else 5) for p in ("stw", "ieej_hdd")]
    startup = startup_time()
    sweep_out = verdict_sweep()
    study = study_rate(100 if args.quick else 1000)
    fixed = nlp_bench(order=4 if args.quick else 8, runs=1 if args.quick else 3)
    hdd = robust_hdd_bench(50 if args.quick else 200, runs=1 if args.quick else 3)
    adapt = adapt_bench(runs=3 if args.quick else 11)
    if args.json:
        print(
            dumps(
                {
                    "machine": machine(),
                    "results": [r.to_dict() for r in results],
                    "robust": robust,
                    "batch": rates,
                    "startup_s": startup,
                    "verdicts": sweep_out,
                    "study": study,
                    "fixed_order": fixed,
                    "robust_hdd": hdd,
                    "adapt": adapt,
                }
            )
        )
        return 0
    print(f"min_settle_time(H, r_max=2, horizon=M), STW model ({machine()})")
    print("cold: public call on a new plant each time; warm: SettleProgram.min_ks, new bounds/band;")
    print("naive: cvxpy+Clarabel rebuilt per probe on a new plant, unverified; floor: one cold Clarabel solve at M")
    print(
        f"{'M':>6}{'ks':>4}{'cold':>11}{'warm':>11}{'naive step':>14}{'ratio':>8}{'naive matrix':>15}{'ratio':>8}"
        f"{'warm ratio':>11}{'floor':>11}  status"
    )
    for r in results:
        print(
            f"{r.horizon:>6}{r.ks:>4}{1e3 * r.cold_median_s:>8.2f} ms{1e3 * r.warm_median_s:>8.2f} ms"
            f"{1e3 * r.naive_median_s:>11.1f} ms{r.ratio:>8.1f}"
            f"{1e3 * r.matrix_median_s:>12.1f} ms{r.matrix_ratio:>8.1f}"
            f"{r.warm_ratio:>11.1f}{1e3 * r.floor_s:>8.1f} ms  {r.status}"
        )
    print(
        "sensitivity (4 loop-gain changes, one batch evaluation, run when SettleBound.sensitivity is first read): "
        + ", ".join(f"{1e3 * r.sensitivity_s:.2f} ms at M = {r.horizon}" for r in results)
    )
    if len(results) > 1:
        print(
            f"cold M = {results[-1].horizon} / cold M = {results[0].horizon}: "
            f"{results[-1].cold_median_s / results[0].cold_median_s:.1f}x"
        )
    print(
        f"robust: {robust['plants']} plants (+-15 % loop gain), M = {robust['horizon']}: "
        f"{robust['seconds']:.2f} s cold, ks = {robust['ks']}, {robust['status']}"
    )
    print("\n".join(describe(hdd)))
    for b in rates:
        print(
            f"batch evaluation {b['problem']} ({b['plants']} plants, {b['cases']} cases): "
            f"{b['batch_per_s']:.0f} cases/s batch, {b['scalar_per_s']:.0f} cases/s "
            f"one simulate per case ({b['speedup']:.1f}x); {b['fallback_cases']} of {b['cases']} cases by the scalar "
            f"route; {b['disagreements']} disagreements in {b['checked']} checked"
        )
    print(f"start-up: optseek min-ks --problem stw --json takes {startup:.2f} s (new process, median of 3)")
    print(
        f"verdict sweep: {sweep_out['wrong']} wrong of {sweep_out['probes']} probes "
        f"(ks 3-12 x 10 band widths; {sweep_out['fast_undecided']} left to the fallback)"
    )
    runs = ", ".join(
        f"{name} {study[name]['rows_per_s']:.0f} rows/s ({study[name]['seconds']:.1f} s)"
        for name in ("serial", "workers=2", "local_cluster=2")
        if name in study
    )
    print(
        f"study: {study['members']} STW members x {study['methods']} closed-form methods x {study['d']} d: {runs}; "
        f"workers=2 / serial {study['speedup_workers_2']:.2f}x; tables identical: {study['identical']}"
    )
    f = fixed
    print(
        f"fixed-order NLP (STW, order {f['order']}, {f['plants']} plants, M = {f['horizon']}, target {f['k_target']}): "
        + "; ".join(
            f"{k} build {v['build_s']:.2f} s, solve {v['solve_s']:.2f} s ({v['iterations']} it, "
            f"{v['per_iteration_ms']:.1f} ms/it)"
            for k, v in f["simulations"].items()
        )
    )
    print(
        f"fixed-order starts (target {f['start_target']}): "
        + "; ".join(
            f"{k} {v['iterations']} it {v['time_s']:.2f} s {'met' if v['meets'] else 'not met'}"
            for k, v in f["starts"].items()
        )
    )
    print("\n".join(describe_adapt(adapt)))
    return 0
