"""The handlers of the ``optseek`` subcommands: one function per command, returning the exit status.

Each takes the parsed :class:`argparse.Namespace` of :func:`optseek.cli.build_parser`,
prints results to standard output and messages to standard error, and raises
:class:`~optseek.OptseekError` for bad input (``optseek.cli.main`` turns it
into ``optseek: error: ...`` and exit status 1).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .errors import InputError, OptseekError
from .inverses import METHODS, Inverse
from .jsonio import dumps
from .loops import Loop
from .problem import list_problems, load_problem
from .settle import Band
from .study import sweep
from .systems import System
from .trajectories import bang_bang

__all__ = ["HANDLERS"]

EXIT_OK, EXIT_ERROR = 0, 1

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
        from .hinf_search import hinf_search
        from .inverses.hinf import hinf_design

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
    out: dict[str, Any] = (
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
    print(f"{s.label} on {pb.name} ({args.architecture}): kp={kp}, order={s.order}")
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
    from .programs import min_settle_time, robust_settle_time
    from .studies.spec import load_population
    from .verify_command import verification_options

    pb = load_problem(args.problem, normalize_dc=False if args.raw else None)
    solve: Any = min_settle_time
    pop = load_population(args.population) if args.population is not None else None
    if args.objective == "vibration":
        if pop is None:
            raise InputError(
                "--objective vibration keeps the input quiet over a population's lightly damped modes, and no "
                "--population was given; add --population with a resonance spec "
                "(e.g. problems/studies/hdd-resonance-ffcli.toml) or choose another --objective"
            )
        pop.declared_modes(pb, needed_by=f"--objective vibration (over the members of {args.population})")
    if pop is not None:
        solve = lambda system, **kw: robust_settle_time(  # noqa: E731
            system, pop, nominal=pb, **verification_options(args), **kw
        )
    res = solve(
        pb.system,
        band=_band_of(pb, args.band),
        r_max=args.r_max,
        slew_max=args.slew_max,
        horizon=args.horizon,
        objective=args.objective,
        rest=args.rest,
        solver=args.solver,
        time_limit=args.time_limit,
        incumbent=not args.no_incumbent,
        max_window=args.max_window,
        band_margin=args.band_margin,
        sensitivity_gains=args.sensitivity,
    )
    out = res.to_dict() | {"problem": pb.name, "dt": pb.dt}
    code = EXIT_OK if res.status != "unverified" else EXIT_ERROR
    if code == EXIT_ERROR:
        print(
            f"optseek: error: the bound could not be proved (status unverified): no checked certificate for "
            f"ks = {'-' if res.ks is None else res.ks - 1}; try --solver clarabel, a longer --time-limit, or "
            "another --horizon",
            file=sys.stderr,
        )
    if res.fragile:
        worst = ", ".join(f"{s.gain_change:+.2%}: {s.ks if s.ks is not None else 'never'}" for s in res.sensitivity)
        print(
            f"optseek: warning: the optimum is fragile: ks = {res.ks} nominally, but with the loop gain changed by "
            f"{worst}; try --objective energy --band-margin 0.5",
            file=sys.stderr,
        )
    if res.hint:
        print(f"optseek: hint: {res.hint}", file=sys.stderr)
    v = res.verification
    if v is not None and res.ks is not None and not v.agree:
        print(
            f"optseek: warning: the cutting planes stopped without agreement after {v.rounds} rounds: the input "
            f"settles its design set in {res.ks} but the verification set in "
            f"{'never' if v.worst_ks is None else v.worst_ks} (the best verified round, {v.round}, is returned)",
            file=sys.stderr,
        )
    if args.json:
        print(dumps(out))
        return code
    if res.ks is None:
        print(f"{pb.name}: no input settles within the horizon M = {res.spec.horizon} ({res.status})")
    else:
        print(f"{pb.name}: minimum ks = {res.ks} samples ({1e3 * res.ks * pb.dt:.3f} ms), status {res.status}")
        print(
            f"  input: peak |r| = {res.peak_r:.4g}, r_ss = {res.r_ss:.4g}, objective {res.spec.objective}"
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
    if v is not None and v.verified_on is not None:
        from .verify_command import print_verified

        print(f"  robust: design set of {v.design_size} plants after {v.rounds} round(s), round {v.round} returned")
        print_verified(v.verified_on)
    if res.certificate is not None:
        c = res.certificate
        print(f"  certificate for ks = {c.ks}: {'checked' if c.checked else 'NOT checked'} ({c.kind}); {c.covers}")
    print(
        "  probes: " + ", ".join(f"{p.ks}:{p.verdict}" for p in res.probes) + f"; {1e3 * res.timings['total_s']:.1f} ms"
    )
    return code


def _cmd_robustness(args: argparse.Namespace) -> int:
    from .programs.robustness import robustness_table

    pb = load_problem(args.problem, normalize_dc=False if args.raw else None)
    rows = robustness_table(
        pb.system,
        band=pb.band,
        r_max=args.r_max,
        horizon=args.horizon,
        objectives=args.objectives,
        band_margins=args.band_margins,
        gain_changes=args.sensitivity,
        time_limit=args.time_limit,
        max_window=args.max_window,
    )
    if args.json:
        print(dumps({"problem": pb.name, "r_max": args.r_max, "rows": [r.to_dict() for r in rows]}))
        return EXIT_OK
    gains = [c for c, _ in rows[0].nearby] if rows else []
    bound = f"|r| <= {args.r_max:g}" if args.r_max is not None else "no bound on |r|"
    print(f"{pb.name}: k_s of each min-ks answer on loops with the gain changed by ({bound})")
    print(f"{'objective':<13}{'margin':>7}{'ks':>5}{'peak|r|':>9}" + "".join(f"{c:>+9.2%}" for c in gains) + "   worst")
    for r in rows:
        cells = "".join(f"{'never' if k is None else k:>9}" for _, k in r.nearby)
        peak = "-" if r.peak_r is None else f"{r.peak_r:.3g}"
        ks = "-" if r.ks is None else str(r.ks)
        worst = "never" if r.worst is None else str(r.worst)
        print(f"{r.objective:<13}{r.band_margin:>7.2f}{ks:>5}{peak:>9}{cells}   {worst}")
    return EXIT_OK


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
    for s in tr.skipped:
        print(f"  skipped {s}")
    beyond = tr.beyond()
    print("no method lies beyond the frontier" if not beyond else f"BEYOND THE FRONTIER: {[p.label for p in beyond]}")
    return 0 if not beyond else 1


def _cmd_bench(args: argparse.Namespace) -> int:
    from .bench import batch_rate, machine, robust_case, run_benchmark, startup_time, study_rate, verdict_sweep

    horizons = (100,) if args.quick else (100, 1000)
    results = run_benchmark(horizons, runs=5 if args.quick else 21)
    robust = robust_case()
    rates = [batch_rate(p, check_every=10 if args.quick else 5) for p in ("stw", "ieej_hdd")]
    startup = startup_time()
    sweep_out = verdict_sweep()
    study = study_rate(100 if args.quick else 1000)
    from .fixed_order.bench import nlp_bench

    fixed = nlp_bench(order=4 if args.quick else 8, runs=1 if args.quick else 3)
    from .programs.bench import describe, robust_hdd_bench

    hdd = robust_hdd_bench(50 if args.quick else 200, runs=1 if args.quick else 3)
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
    return 0


def _cmd_study(args: argparse.Namespace) -> int:
    from .studies.commands import run

    return run(args)


def _cmd_design_inverse(args: argparse.Namespace) -> int:
    from .fixed_order.commands import run

    return run(args)


def _cmd_verify(args: argparse.Namespace) -> int:
    from .verify_command import run

    return run(args)


def _cmd_problems(args: argparse.Namespace) -> int:
    for name in list_problems():
        pb = load_problem(name)
        print(f"{name:<12}{pb.title}")
    return 0


#: Command name -> handler.
HANDLERS = {
    "inverse": _cmd_inverse,
    "reproduce": _cmd_reproduce,
    "problems": _cmd_problems,
    "min-ks": _cmd_min_ks,
    "robustness": _cmd_robustness,
    "tradeoff": _cmd_tradeoff,
    "bench": _cmd_bench,
    "study": _cmd_study,
    "design-inverse": _cmd_design_inverse,
    "verify": _cmd_verify,
}
