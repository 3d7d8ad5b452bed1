"""The ``optseek`` command line.

``optseek inverse METHOD --problem NAME|PATH`` evaluates one inversion method
over a problem's trajectory family; ``optseek reproduce`` prints the paper's
Table I and writes its figures; ``optseek problems`` lists shipped problems.
Results go to standard output (``--json`` for machines, strict JSON);
messages go to standard error.  Exit status: 0 success, 1 an optseek error
(bad input, verification failure, an unproved bound), 2 a usage error,
3 an internal error (a bug: please report it).
"""

from __future__ import annotations

import argparse
import sys
import traceback
import warnings
from collections.abc import Sequence
from typing import Any

from . import __version__
from .errors import OptseekError, UnboundedInputWarning
from .inverses import METHODS, Inverse
from .inverses.exact import DEFAULT_GAMMA
from .jsonio import dumps
from .loops import Loop
from .problem import list_problems, load_problem
from .programs.backends import BACKENDS, DEFAULT_TIME_LIMIT
from .programs.spec import OBJECTIVES
from .settle import Band
from .simulation import MAX_WINDOW
from .study import sweep
from .systems import System
from .trajectories import bang_bang

__all__ = ["EXIT_ERROR", "EXIT_INTERNAL", "EXIT_OK", "EXIT_USAGE", "build_parser", "main"]

EXIT_OK, EXIT_ERROR, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3
#: Where to report an internal error.
REPORT = "please report it with the command line and this message to the optseek maintainers"


def _nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {v}")
    return v


def _pos_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def _pos_int(text: str) -> int:
    v = _nonneg_int(text)
    if v < 1:
        raise argparse.ArgumentTypeError("expected a positive integer")
    return v


def _gain_list(text: str) -> list[float]:
    if text.strip().lower() in ("", "none", "off"):
        return []
    try:
        vals = [float(t) for t in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers like 0.001,0.01, got {text!r}") from None
    if not all(-1 < v < float("inf") for v in vals):
        raise argparse.ArgumentTypeError(f"gain changes must be finite and > -1, got {text!r}")
    out = []
    for v in vals:  # each magnitude is tried both ways
        out += [-abs(v), abs(v)] if v != 0 else [0.0]
    return sorted(set(out))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    p = argparse.ArgumentParser(prog="optseek", description="Settle-time-optimal seeks: dynamic inverses and bounds.")
    p.add_argument("--version", action="version", version=f"optseek {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common(q: argparse.ArgumentParser, default_problem: str | None) -> None:
        q.add_argument(
            "--problem",
            default=default_problem,
            required=default_problem is None,
            metavar="NAME|PATH",
            help="a shipped problem name or a .toml file"
            + (f" (default: {default_problem})" if default_problem else ""),
        )
        q.add_argument("--raw", action="store_true", help="use the model as printed, without DC normalization")
        q.add_argument("--json", action="store_true", help="print JSON instead of text")

    q = sub.add_parser(
        "inverse",
        help="evaluate one inversion method over a problem's y_d family",
        description="Evaluate one inversion method over the problem's d family (or one d).",
    )
    q.add_argument("method", choices=sorted(METHODS), metavar="METHOD", help=", ".join(sorted(METHODS)))
    common(q, None)
    q.add_argument("--d", type=_pos_int, help="evaluate a single bang-bang trajectory of this d")
    q.add_argument("--k0", type=_nonneg_int, help="preactuation samples (preact_truncated)")
    q.add_argument("--order", type=_nonneg_int, help="series order mT (taylor) or filter order (hinf, default 13)")
    q.add_argument("--delta", type=_nonneg_int, help="target delay (hinf; without it a settle-aware search picks it)")
    q.add_argument("--normalize-dc", action="store_true", help="scale the hinf design to unity DC gain")
    q.add_argument(
        "--gamma",
        choices=("own_sample", "folded"),
        help=f"gamma convention (state_transfer, x0_zero; default {DEFAULT_GAMMA})",
    )
    q.add_argument(
        "--architecture",
        choices=("ffcli", "ffpi", "ffmpi"),
        default="ffcli",
        help="feedforward architecture (ffpi/ffmpi need a problem with a [loop])",
    )
    q.add_argument(
        "--max-window",
        type=_pos_int,
        default=MAX_WINDOW,
        metavar="SAMPLES",
        help=f"longest window for proving a tail (default {MAX_WINDOW})",
    )

    r = sub.add_parser(
        "reproduce",
        help="reproduce the paper's Table I and figures",
        description="Print Table I (computed, beside the paper's values) and write figures.",
    )
    common(r, "stw")
    r.add_argument(
        "--gamma",
        choices=("own_sample", "folded"),
        default=DEFAULT_GAMMA,
        help=f"gamma convention for Table I (default {DEFAULT_GAMMA}); both are shown",
    )
    r.add_argument("--plots", metavar="DIR", help="write PNG figures (Figs. 9, 13-16) into DIR")
    r.add_argument("--no-architectures", action="store_true", help="skip the FFPI/FFCLI/FFMPI comparison (Fig. 9)")

    m = sub.add_parser(
        "min-ks",
        help="certified minimum settle time of any input (QP/LP programs)",
        description="Search the minimum k_s of any input, re-simulate it and certify k_s - 1.",
    )
    common(m, None)
    m.add_argument("--r-max", type=_pos_float, help="bound on |r|")
    m.add_argument("--slew-max", type=_pos_float, help="bound on |r(k) - r(k-1)|")
    m.add_argument("--band", type=_pos_float, help="band half-width as a fraction of the step (default: the problem's)")
    m.add_argument(
        "--objective",
        choices=sorted(OBJECTIVES),
        default="feasibility",
        help="what to minimize at the minimum k_s (default feasibility)",
    )
    m.add_argument("--horizon", type=_pos_int, help="free input samples M (default 100, doubled up to 400 if needed)")
    m.add_argument(
        "--solver",
        choices=sorted(BACKENDS),
        help="primary solver (default: daqp for M <= 200, else highs, else clarabel)",
    )
    m.add_argument(
        "--time-limit",
        type=_pos_float,
        default=DEFAULT_TIME_LIMIT,
        metavar="SECONDS",
        help=f"limit of each solver call; past it the fallback decides (default {DEFAULT_TIME_LIMIT:g})",
    )
    m.add_argument("--no-incumbent", action="store_true", help="do not seed the search with the closed-form inverses")
    m.add_argument(
        "--max-window",
        type=_pos_int,
        default=MAX_WINDOW,
        metavar="SAMPLES",
        help=f"longest window for proving a tail (default {MAX_WINDOW})",
    )
    m.add_argument(
        "--band-margin",
        type=float,
        default=0.0,
        metavar="FRACTION",
        help="solve with each band half-width tightened by this fraction, verify on the real band (default 0)",
    )
    m.add_argument(
        "--sensitivity",
        type=_gain_list,
        default="0.001,0.01",
        metavar="GAINS",
        help="relative loop-gain changes to re-simulate the input at, each both ways (default 0.001,0.01; off)",
    )

    t = sub.add_parser(
        "tradeoff",
        help="settle time against peak |r| and ||r - r_ss||: the Pareto frontier",
        description="Frontiers of k_s against effort, with the closed-form inverses as points.",
    )
    common(t, None)
    t.add_argument("--horizon", type=_pos_int, default=100, help="program horizon M (default 100)")
    t.add_argument("--ks-max", type=_pos_int, help="last k_s of the frontier (default: the methods' largest, <= 24)")
    t.add_argument("--plot", metavar="FILE", help="write the trade-off plot (PNG)")

    b = sub.add_parser("bench", help="benchmark the min-k_s search: fast path against a naive cvxpy rebuild")
    b.add_argument("--quick", action="store_true", help="fewer repetitions and M = 100 only")
    b.add_argument("--json", action="store_true", help="print JSON instead of text")

    sub.add_parser("problems", help="list the shipped problems")
    return p


_OPTION_OF = {"k0": "preact_truncated", "order": "taylor"}


def _method_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    kw: dict[str, Any] = {}
    if args.method == "hinf":
        if args.k0 is not None or args.gamma is not None:
            raise OptseekError("hinf takes --delta, --order and --normalize-dc only")
        return {
            "order": 13 if args.order is None else args.order,
            "delta": args.delta,
            "normalize_dc": args.normalize_dc,
        }
    if args.delta is not None or args.normalize_dc:
        raise OptseekError(f"--delta and --normalize-dc apply to hinf only, not {args.method}")
    for opt, method in _OPTION_OF.items():
        val = getattr(args, opt)
        if val is not None and args.method != method:
            raise OptseekError(f"--{opt} applies to {method} only, not {args.method}")
        if val is None and args.method == method:
            raise OptseekError(f"{method} needs --{opt}")
        if val is not None:
            kw[opt] = val
    if args.gamma is not None:
        if args.method not in ("state_transfer", "x0_zero"):
            raise OptseekError(f"--gamma applies to state_transfer and x0_zero only, not {args.method}")
        kw["gamma"] = args.gamma
    return kw


def _cmd_inverse(args: argparse.Namespace) -> int:
    pb = load_problem(args.problem, normalize_dc=False if args.raw else None)
    kw = _method_kwargs(args)
    target: System | Loop
    if args.architecture == "ffcli":
        target, inverted = pb.system, pb.system
    else:
        if pb.loop is None:
            raise OptseekError(
                f"--architecture {args.architecture} needs a problem with a [loop] (plant and "
                f"compensator); {pb.name} defines only H_CL"
            )
        target, inverted = pb.loop, pb.loop.plant
    fam = [bang_bang(args.d, final=pb.band.target)] if args.d else pb.trajectories()
    extra: dict[str, Any] = {}
    inv: Inverse
    if args.method == "hinf":
        from .inverses.hinf import hinf_design, hinf_search

        if kw["delta"] is None:
            found = hinf_search(inverted, fam, order=kw["order"], normalize_dc=kw["normalize_dc"], band=pb.band)
            design = found.design
            extra["hinf_search"] = list(found.tried)
        else:
            design = hinf_design(inverted, delta=kw["delta"], order=kw["order"], normalize_dc=kw["normalize_dc"])
        inv = design.inverse
        extra["hinf"] = design.to_dict()
    else:
        inv = METHODS[args.method](inverted, **kw)
    s = sweep(target, inv, fam, band=pb.band, architecture=args.architecture, max_window=args.max_window)
    out = (
        s.to_dict()
        | {
            "problem": pb.name,
            "architecture": args.architecture,
            "options": dict(inv.options),
            "dt": pb.dt,
        }
        | extra
    )
    if args.json:
        print(dumps(out))
        return 0
    b = out["best"]
    kp = "inf" if s.kp is None else s.kp
    print(f"{s.method} on {pb.name} ({args.architecture}): kp={kp}, order={s.order}")
    if "hinf" in extra:
        h = extra["hinf"]
        print(
            f"H-inf error norm: grid {h['grid_norm']:.6g}, exact {h['exact_norm']:.6g}; minimal order "
            f"{h['minimal_order']}; DC gain as designed {h['dc_gain']:.4f}"
        )
    print(f"best: d={b['d']}  ks={b['ks']}  ts={b['ts_ms']:.3f} ms  peak|r|={b['peak_r']:.4g}")
    if len(fam) > 1:
        print(f"{'d':>4}{'td':>5}{'ks':>5}{'ts [ms]':>9}{'peak|r|':>10}")
        for row in out["by_d"]:
            print(f"{row['d']:>4}{row['td']:>5}{row['ks']:>5}{row['ts_ms']:>9.3f}{row['peak_r']:>10.4g}")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from .reproduce import reproduce, write_figures

    pb = load_problem(args.problem, normalize_dc=False if args.raw else None)
    rep = reproduce(pb, gamma=args.gamma, architectures=not args.no_architectures)
    if args.json:
        print(dumps(rep.to_dict()))
    else:
        print(rep.format_table())
    if args.plots:
        paths = write_figures(rep, args.plots)
        print(f"optseek: wrote {len(paths)} figures to {args.plots}", file=sys.stderr)
    return 0


def _band_of(pb: Any, width: float | None) -> Band:
    return pb.band if width is None else Band.fraction(width, step=pb.band.target)


def _cmd_min_ks(args: argparse.Namespace) -> int:
    from .programs import min_settle_time

    pb = load_problem(args.problem, normalize_dc=False if args.raw else None)
    res = min_settle_time(
        pb.system,
        band=_band_of(pb, args.band),
        r_max=args.r_max,
        slew_max=args.slew_max,
        horizon=args.horizon,
        objective=args.objective,
        solver=args.solver,
        time_limit=args.time_limit,
        incumbent=not args.no_incumbent,
        max_window=args.max_window,
        band_margin=args.band_margin,
        sensitivity_gains=args.sensitivity,
    )
    out = res.to_dict() | {"problem": pb.name, "dt": pb.dt}
    code = EXIT_OK if res.status != "unverified" else EXIT_ERROR
    if res.fragile:
        worst = ", ".join(f"{s.gain_change:+.2%}: {s.ks if s.ks is not None else 'never'}" for s in res.sensitivity)
        print(
            f"optseek: warning: the optimum is fragile: ks = {res.ks} nominally, but with the loop gain changed by "
            f"{worst}; try --objective energy or --band-margin 0.2",
            file=sys.stderr,
        )
    if res.hint:
        print(f"optseek: hint: {res.hint}", file=sys.stderr)
    if args.json:
        print(dumps(out))
        return code
    if res.ks is None:
        print(f"{pb.name}: no input settles within the horizon M = {res.spec.horizon} ({res.status})")
    else:
        print(f"{pb.name}: minimum ks = {res.ks} samples ({1e3 * res.ks * pb.dt:.3f} ms), status {res.status}")
        print(
            f"  input: peak |r| = {res.peak_r:.4g}, r_ss = {res.r_final:.4g}, objective {args.objective}"
            + (f" = {res.objective_value:.6g}" if res.objective_value is not None else "")
            + ("" if res.objective_status in ("none", "optimal") else f" ({res.objective_status})")
        )
        print(f"  re-simulated (two routes): ks = {max(s.ks for s in res.seeks)}")
        if res.sensitivity:
            print(
                "  nearby loop gains: "
                + ", ".join(f"{s.gain_change:+.2%} -> {s.ks if s.ks is not None else 'never'}" for s in res.sensitivity)
            )
    if res.note:
        print(f"  note: {res.note}")
    if res.certificate is not None:
        c = res.certificate
        print(f"  certificate for ks = {c.ks}: {'checked' if c.checked else 'NOT checked'} ({c.kind}); {c.covers}")
    print(
        "  probes: " + ", ".join(f"{p.ks}:{p.verdict}" for p in res.probes) + f"; {1e3 * res.timings['total_s']:.1f} ms"
    )
    return code


def _cmd_tradeoff(args: argparse.Namespace) -> int:
    from .tradeoff import settle_tradeoff

    pb = load_problem(args.problem, normalize_dc=False if args.raw else None)
    tr = settle_tradeoff(pb.system, band=pb.band, horizon=args.horizon, ks_max=args.ks_max)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        axes = tr.plot()
        axes[0].figure.tight_layout()
        axes[0].figure.savefig(args.plot, dpi=110)
        plt.close(axes[0].figure)
        print(f"optseek: wrote {args.plot}", file=sys.stderr)
    if args.json:
        print(dumps(tr.to_dict()))
        return 0
    print(f"{pb.name}: frontier from ks = {tr.min_ks} (horizon M = {tr.horizon})")
    print(f"{'ks':>4}{'ts [ms]':>9}{'min peak|r|':>13}{'min ||r-r_ss||':>16}")
    for k, p, e in zip(tr.ks, tr.peak_frontier, tr.energy_frontier, strict=True):
        print(f"{k:>4}{1e3 * k * pb.dt:>9.3f}{p:>13.4g}{e:>16.4g}")
    print("methods:")
    for pt in tr.points:
        print(f"  {pt.label:<34} ks={pt.ks:<4} peak|r|={pt.peak_r:<10.4g} ||r-r_ss||={pt.energy:.4g}")
    beyond = tr.beyond()
    print("no method lies beyond the frontier" if not beyond else f"BEYOND THE FRONTIER: {[p.label for p in beyond]}")
    return 0 if not beyond else 1


def _cmd_bench(args: argparse.Namespace) -> int:
    from .bench import machine, run_benchmark, verdict_sweep

    horizons = (100,) if args.quick else (100, 1000)
    results = run_benchmark(horizons, runs=5 if args.quick else 21)
    sweep_out = verdict_sweep()
    if args.json:
        print(dumps({"machine": machine(), "results": [r.to_dict() for r in results], "verdicts": sweep_out}))
        return 0
    print(f"min-ks search, STW model, |r| <= 2 ({machine()})")
    print("fast: compiled once, verified, certified; naive: cvxpy+Clarabel rebuilt per probe, unverified")
    print(f"{'M':>6}{'ks':>4}{'fast':>11}{'naive step':>14}{'ratio':>8}{'naive matrix':>15}{'ratio':>8}  fast status")
    for r in results:
        print(
            f"{r.horizon:>6}{r.ks:>4}{1e3 * r.fast_median_s:>8.2f} ms{1e3 * r.naive_median_s:>11.1f} ms"
            f"{r.ratio:>8.1f}{1e3 * r.matrix_median_s:>12.1f} ms{r.matrix_ratio:>8.1f}  {r.fast_status}"
        )
    print(
        f"verdict sweep: {sweep_out['wrong']} wrong of {sweep_out['probes']} probes "
        f"(ks 3-12 x 10 band widths; {sweep_out['fast_undecided']} left to the fallback)"
    )
    return 0


def _cmd_problems(args: argparse.Namespace) -> int:
    for name in list_problems():
        pb = load_problem(name)
        print(f"{name:<12}{pb.title}")
    return 0


def _warn(
    message: Any, category: type[Warning], filename: str, lineno: int, file: Any = None, line: str | None = None
) -> None:
    print(f"optseek: warning: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``optseek`` console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    handlers = {
        "inverse": _cmd_inverse,
        "reproduce": _cmd_reproduce,
        "problems": _cmd_problems,
        "min-ks": _cmd_min_ks,
        "tradeoff": _cmd_tradeoff,
        "bench": _cmd_bench,
    }
    with warnings.catch_warnings():
        warnings.simplefilter("default", UnboundedInputWarning)
        warnings.showwarning = _warn
        try:
            return handlers[args.command](args)
        except OptseekError as e:
            print(f"optseek: error: {e}", file=sys.stderr)
            return EXIT_ERROR
        except BrokenPipeError:  # e.g. `optseek ... | head`
            return EXIT_OK
        except KeyboardInterrupt:
            print("optseek: interrupted", file=sys.stderr)
            return 130
        except MemoryError:
            print("optseek: error: out of memory; lower --horizon, --max-window or the problem size", file=sys.stderr)
            return EXIT_ERROR
        except Exception as e:  # a bug: no traceback for the user, but everything needed to report it
            where = traceback.extract_tb(e.__traceback__)[-1]
            print(
                f"optseek: internal error: {type(e).__name__}: {e} (at {where.filename}:{where.lineno}); {REPORT}",
                file=sys.stderr,
            )
            return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
