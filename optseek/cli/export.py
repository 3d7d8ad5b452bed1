"""``optseek export``: a design as fixed-point C for the drive's DSP, with its settle time after quantization.

The design is a file (``--design``: a filter with ``num``/``den``/``kp``/``d`` or an input with
``r``/``r_ss``) or a closed-form method designed on the problem's nominal loop (``--method`` at
``--d``, by default the ``d`` in 1 .. 10 (within the problem's ``d_range``) that settles the nominal
loop soonest).  It is quantized (:func:`optseek.embedded.quantize`), its C is written to
``--out`` with a JSON report, its
``k_s`` is verified on the nominal loop and over ``--population`` beside float64's, and
``--check`` compiles the C and compares it with the Python model bit for bit.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

from ..designs import load_design
from ..embedded import (
    FORMATS,
    PAIRINGS,
    SCALINGS,
    STRUCTURES,
    check_quantized,
    compile_check,
    compiler,
    emit_c,
    implementation_cost,
    quantize,
)
from ..errors import InputError, SettleError
from ..inverses import METHODS
from ..jsonio import dumps
from ..population_kinds import load_population
from ..problem import load_problem
from ..simulation import simulate
from ..trajectories import bang_bang
from .args import Subparsers, check_d, pos_int, refuse_verification_flags, verification_flags, verification_options
from .output import document
from .progress import step

__all__ = ["D_SEARCH", "add_parser", "run"]

#: ``d`` searched for a method when ``--d`` is not given.
D_SEARCH = range(1, 11)


def add_parser(sub: Subparsers) -> None:
    """Add ``export`` to the top-level subparsers.

    Parameters
    ----------
    sub : Subparsers
        The top-level subparsers.
    """
    q = sub.add_parser(
        "export",
        help="write a design as fixed-point C (Q15, Q31, float32) with its settle time after quantization",
        description="Quantize a design for a DSP (CMSIS-DSP's DF1 biquads or an FIR table), write self-contained "
        "C99 and a JSON report, verify its k_s after quantization on the nominal loop and over a population "
        "beside float64, and with --check compile the C and compare it with the Python model bit for bit.",
    )
    q.add_argument("--problem", required=True, metavar="NAME|PATH", help="a shipped problem name or a .toml file")
    src = q.add_mutually_exclusive_group(required=True)
    src.add_argument("--design", metavar="FILE.json", help="a design file: num/den (filter) or r/r_ss (input)")
    src.add_argument("--method", choices=sorted(METHODS), help="a closed-form inverse of the nominal loop")
    q.add_argument("--d", type=pos_int, metavar="D", help="the trajectory's d (default: the file's, or the best)")
    q.add_argument("--format", default="q31", choices=sorted(FORMATS), help="the number format (default q31)")
    q.add_argument(
        "--structure", default="sos", choices=sorted(STRUCTURES), help="biquads (sos, sos32x64) or a table (fir)"
    )
    q.add_argument("--scaling", default="l1", choices=SCALINGS, help="the sections' overflow scaling (default l1)")
    q.add_argument("--pairing", default="nearest", choices=PAIRINGS, help="zpk2sos's pole-zero pairing")
    q.add_argument("--population", metavar="FILE", help="verify k_s over this population (TOML) too")
    q.add_argument(
        "--intersample",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="with --population, also prove k_s for every instant on each member, float64 and quantized (about "
        "0.2 s a member); default: on when the problem and the members carry continuous plants (ieej_hdd and an "
        "HDD population); the nominal loop is proved for every instant whenever the problem has a plant",
    )
    q.add_argument("--out", default=".", metavar="DIR", help="where the C files and the report go (default .)")
    q.add_argument("--name", default="optseek_ff", metavar="C_NAME", help="the C prefix (default optseek_ff)")
    q.add_argument("--check", action="store_true", help="compile the C (cc) and compare it with the Python model")
    verification_flags(q)
    q.add_argument("--json", action="store_true", help="print the JSON report instead of text")
    q.set_defaults(handler=run)


def _design(args: argparse.Namespace, pb: Any) -> tuple[Any, int | None, str]:
    """The float64 design, its ``d`` (within the problem's ``d_range``) and a label."""
    if args.design:
        f = load_design(args.design, pb, what="--design")
        if f.kind == "input":
            if args.d is not None:
                raise InputError("--d applies to a filter design; an input sequence runs as it is: drop --d")
            return f.inverse, None, args.design
        d = args.d if args.d is not None else f.d
        if isinstance(d, list):
            raise InputError(f"{args.design} lists several d ({d}): choose one with --d")
        if d is None:
            d = 1
        return f.inverse, check_d(pb, int(d), "--d" if args.d is not None else f"{args.design}'s d"), args.design
    inv = METHODS[args.method](pb.system)
    if args.d is not None:
        return inv, check_d(pb, int(args.d), "--d"), args.method
    lo, hi = max(pb.d_range[0], D_SEARCH[0]), min(pb.d_range[1], D_SEARCH[-1])
    best, best_ks = None, None
    for d in range(lo, hi + 1):  # the d that settles the nominal loop soonest (the first on a tie)
        try:
            ks = simulate(pb.system, inv, bang_bang(d, final=pb.band.target), band=pb.band).ks
        except SettleError:
            continue
        if best_ks is None or ks < best_ks:
            best, best_ks = d, ks
    if best is None:
        raise InputError(f"{args.method} settles the nominal loop at no d in {lo} .. {hi}: give --d")
    return inv, best, args.method


def _publish(files: dict[str, str], out: Path) -> None:
    """Write ``files`` into ``out`` all or nothing: into a temporary folder beside it, then renamed.

    A new ``out`` is the temporary folder renamed (one atomic step); into an existing one each file is
    moved with :func:`os.replace`, after every file has been written in full.
    """
    parent = out.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=parent))
    try:
        for fname, text in files.items():
            (tmp / fname).write_text(text)
        if not out.exists():
            os.replace(tmp, out)
            return
        for fname in files:
            os.replace(tmp / fname, out / fname)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def run(args: argparse.Namespace) -> int:
    """``optseek export``: exit 0 with the report; 1 when the quantized design loses its ``k_s`` or the check fails.

    Nothing is written until every check has run, and then all the files at once (:func:`_publish`):
    a refused name, a design that never settles or a failed quantization leaves no file behind.
    ``--check`` compiles in a temporary folder that is removed afterwards.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        The exit status.
    """
    pb = load_problem(args.problem)
    pop = load_population(args.population) if args.population else None
    if pop is None:
        refuse_verification_flags(args)
        if args.intersample is not None:
            raise InputError(
                "--intersample applies to the check over --population (the nominal loop is proved for every "
                "instant whenever the problem has a plant): add --population or drop it"
            )
    if args.check and compiler() is None:
        raise InputError("--check compiles the C, and no C compiler (cc, gcc or clang) is on PATH: install one")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {args.out} is a file; give a directory")
    design, d, label = _design(args, pb)
    fixed = quantize(
        design, format=args.format, structure=args.structure, d=d, scaling=args.scaling, pairing=args.pairing
    )
    sources = emit_c(fixed, args.name)  # a bad --name is refused here, before anything is written
    what = "the nominal loop" + ("" if pop is None else f" and {pop.count} members, the vertices, a grid, a search")
    with step(f"verifying k_s after quantization on {what}"):
        opts = {} if pop is None else verification_options(args) | {"intersample": args.intersample}
        chk = check_quantized(pb, design, fixed, pop, d=d, **opts)
    if chk.ks_float is None:
        raise InputError(
            f"{label} never settles on {pb.name}'s nominal loop even in float64 (within the simulation window): "
            "there is no k_s for the fixed-point code to keep, so nothing is exported; check the design and --d"
        )
    ccheck = None
    if args.check:
        with step("compiling the C and comparing it with the Python model"), tempfile.TemporaryDirectory() as tmp:
            ccheck = compile_check(fixed, Path(tmp) / "check", name=args.name)
    report = {
        "problem": pb.name,
        "design": label,
        "d": d,
        **fixed.to_dict(),
        "ks_float": chk.ks_float,
        "ks_nominal": chk.ks_nominal,
        "ks_float_worst": chk.worst_float,
        "ks_worst": chk.worst,
        "ks_float_between": chk.ks_float_between,
        "ks_nominal_between": chk.ks_nominal_between,
        "ks_float_worst_between": chk.worst_float_between,
        "ks_worst_between": chk.worst_between,
        "members_between": None if chk.between is None else len(chk.between.members),
        "keeps_ks": chk.keeps,
        "keeps_ks_between": chk.keeps_between,
        "overflows": chk.overflows,
        "population": args.population,
        "guarantee": None if chk.verified is None else chk.verified.guarantee,
        "cost": implementation_cost(fixed).to_dict(),
        "files": sorted(sources),
        "check": None if ccheck is None else ccheck.to_dict() | {"passed": ccheck.passed},
    }
    report = document("export", report)  # the file and the --json output are the same document
    _publish(sources | {f"{args.name}.json": dumps(report) + "\n"}, out)
    if args.json:
        print(dumps(report), flush=True)
    else:
        _print(report, out)
    lost_between = chk.keeps_between is False
    failed = not chk.keeps or lost_between or (ccheck is not None and not ccheck.passed)
    if failed:
        if not chk.keeps:
            why = "the quantized design loses k_s against float64 at the samples"
        elif lost_between:
            why = "the quantized design loses k_s against float64 between samples (for every instant)"
        else:
            why = "the C differs from the model"
        print(f"optseek: error: {why}", file=sys.stderr)
    return 1 if failed else 0


def _print(r: dict[str, Any], out: Path) -> None:
    def ks(v: Any) -> str:
        return "never" if v is None else str(v)

    def prove(v: Any) -> str:  # a worst over members proved for every instant: None is a member not proved
        return "not proved" if v is None else str(v)

    at = "" if r["d"] is None else f" at d = {r['d']}"
    print(f"{r['problem']}: {r['design']}{at} as {r['format']} {r['structure']} ({r['bits']} bits)")
    scaling = "" if r["scaling"] is None else f", scaling {r['scaling']}"
    print(
        f"  sections {r['sections']}, post_shift {r['post_shift']}{scaling}, "
        f"out_shift {r['out_shift']}, hold at {r['hold_at']}, overflows {r['overflows']}"
    )
    line = f"  k_s nominal {ks(r['ks_nominal'])} (float64 {ks(r['ks_float'])}) at the samples"
    if r["ks_nominal_between"] is not None or r["ks_float_between"] is not None:
        line += f"; for every instant {ks(r['ks_nominal_between'])} (float64 {ks(r['ks_float_between'])})"
        if r["keeps_ks_between"] is False:
            line += "  -- LOSES k_s between samples"
    if r["population"]:
        line += (
            f"; worst over the population at the samples {ks(r['ks_worst'])} (float64 {ks(r['ks_float_worst'])}), "
            f"{r['guarantee']}"
        )
        if r["members_between"] is not None:
            line += (
                f"; over its {r['members_between']} members for every instant {prove(r['ks_worst_between'])} "
                f"(float64 {prove(r['ks_float_worst_between'])})"
            )
    print(line + ("" if r["keeps_ks"] else "  -- LOSES k_s"))
    c = r["cost"]
    print(
        f"  cost per sample {c['multiplies']} multiplies, {c['adds']} adds; {c['state_words']} state, "
        f"{c['coefficient_words']} coefficient, {c['table_words']} table words; preactuation {c['preactuation']}"
    )
    if r["check"] is not None:
        k = r["check"]
        print(
            f"  C check: seek {k['seek_samples']} samples {'match' if k['seek_match'] else 'DIFFER'}, "
            f"random {k['random_samples']} {'match' if k['random_match'] else 'DIFFER'}"
        )
    print(
        f"  wrote {', '.join(str(out / f) for f in r['files'])} and {out / (r['files'][0].rsplit('.', 1)[0] + '.json')}"
    )
