"""The robust open-loop input on an ieej_hdd population against the closed-form inverses, over the same set.

The input is designed with the robust program's defaults (``robust_settle_time(hdd, pop, horizon=200)``:
the nominal loop and the vertices as the first design set, the tail polytope at ``M``, the automatic
band margin) on a population of ``--design-count`` members,
then it and each closed-form inverse (at its best ``d`` on the members) are verified on ``--count``
members (the design members among them), the vertices, a Halton grid and the adversarial search.
``--bound`` also proves a lower bound for any input over the vertices (``|r| <= 400``).
``--members-only`` designs as the issue's independent check did (peak objective, 1 % margin, cutting
planes from the members only) and verifies the same way.  Run::

    python problems/scripts/hdd_robust.py [--population resonance|spread] [--count 1000] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from hdd_resonance_verify import closed_forms  # the sibling script (run from problems/scripts)

import optseek
from optseek.hdd_populations import ResonancePopulation, SpreadPopulation
from optseek.inverses.base import sequence_input
from optseek.programs import min_settle_time, robust_settle_time
from optseek.verification import verify_design

POPULATIONS = {"resonance": ResonancePopulation, "spread": SpreadPopulation}
#: The input bound of the lower-bound certificate (the robust inputs peak near 5 to 7).
BOUND_R_MAX = 400.0


def _row(name: str, d: int | None, v, seconds: float) -> dict:
    row = {"method": name, "d": d, "seconds": round(seconds, 1)}
    row |= {k: getattr(v, k).worst_ks for k in ("members", "vertices", "grid", "searched")}
    row |= {"worst_ks": v.worst_ks, "median_members": float(np.median(v.member_ks)), "guarantee": v.guarantee}
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--population", choices=sorted(POPULATIONS), default="resonance")
    ap.add_argument("--count", type=int, default=1000, help="members the designs are verified on (default 1000)")
    ap.add_argument("--design-count", type=int, default=200, help="members the robust design sees (default 200)")
    ap.add_argument("--grid", type=int, default=64)
    ap.add_argument("--bound", action="store_true", help="also certify a lower bound over the vertices")
    ap.add_argument(
        "--members-only",
        action="store_true",
        help="design as the issue's independent check did: the nominal loop and the vertices first, cutting "
        "planes from the design members only, objective peak, band margin 0.01, up to 10 rounds",
    )
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    pb = optseek.load_problem("ieej_hdd")
    cls = POPULATIONS[args.population]
    check = cls(count=args.count, seed=11)
    step = optseek.Trajectory(np.array([0.0, 1.0]))
    out = []

    def show(row: dict) -> None:
        out.append(row)
        if not args.json:
            print(
                f"{row['method']:<22} d={row['d']!s:<4} members {row['members']} (median {row['median_members']:g}), "
                f"vertices {row['vertices']}, grid {row['grid']}, searched {row['searched']} -> worst "
                f"{row['worst_ks']} ({row['seconds']:.0f} s)",
                flush=True,
            )

    t0 = time.perf_counter()
    design = cls(count=args.design_count, seed=11)
    if args.members_only:
        corners = [m.system for m in design.vertices(pb) if m.system.is_stable]
        members = [m.system for m in design.members(pb)]
        res = robust_settle_time(
            pb, members, plants=corners, horizon=200, objective="peak", band_margin=0.01, max_rounds=10,
            sensitivity_gains=None,
        )  # fmt: skip
    else:
        res = robust_settle_time(pb, design, horizon=200, sensitivity_gains=None)
    design_s = time.perf_counter() - t0
    ver = res.verification
    if res.r is None:  # no input settles the design set within the horizon: say so, compare the rest
        out.append({"method": "robust input", "status": res.status, "note": res.note, "hint": res.hint,
                    "design_s": round(design_s, 1), "design_plants": ver.design_size})  # fmt: skip
        if not args.json:
            print(f"robust input: no input found ({res.status}; {res.hint or res.note}; {design_s:.0f} s)", flush=True)
    else:
        _robust_row(args, pb, check, step, res, design_s, show)
    _closed_forms(args, pb, check, show)
    if args.bound:
        _bound(args, pb, check, out)
    if args.json:
        print(json.dumps(out, indent=2))


def _robust_row(args, pb, check, step, res, design_s, show) -> None:
    ver = res.verification
    inp = sequence_input(pb.system, res.r, r_final=res.r_ss)
    t1 = time.perf_counter()
    v = verify_design(pb, check, inp, step, grid=args.grid)
    show(_row("robust input", None, v, time.perf_counter() - t1) | {
        "design_s": round(design_s, 1), "design_ks": res.ks, "target": ver.target, "band_margin": ver.band_margin,
        "objective": res.spec.objective, "design_plants": ver.design_size, "rounds": ver.rounds,
        "peak_r": round(res.peak_r, 3),
    })  # fmt: skip
    if not args.json:
        print(
            f"  designed in {design_s:.0f} s: {ver.design_size} design plants, {ver.rounds} round(s), objective "
            f"{res.spec.objective}, band margin {ver.band_margin:g}, k_s {res.ks} on the design set "
            f"(target {ver.target}), peak |r| {res.peak_r:.3g}, agree {ver.agree}",
            flush=True,
        )


def _closed_forms(args, pb, check, show) -> None:
    t1 = time.perf_counter()
    for inv, d, _, v in closed_forms(pb, check, args.grid):
        show(_row(inv.label, d, v, time.perf_counter() - t1))
        t1 = time.perf_counter()


def _bound(args, pb, check, out) -> None:
    vertices = [m.system for m in check.vertices(pb)]
    t1 = time.perf_counter()
    lb = min_settle_time(
        pb.system, plants=vertices, horizon=200, r_max=BOUND_R_MAX, incumbent=False, sensitivity_gains=None
    )
    proved = max((p.ks for p in lb.probes if p.verdict == "infeasible" and p.proof == "certificate"), default=None)
    row = {"method": "bound over the vertices", "feasible_ks": lb.ks, "certified_infeasible_ks": proved}
    row |= {"r_max": BOUND_R_MAX, "seconds": round(time.perf_counter() - t1, 1)}
    out.append(row)
    if not args.json:
        print(
            f"no input with |r| <= {BOUND_R_MAX:g} settles the nominal loop and the {len(vertices)} vertices in "
            f"{proved} samples (checked certificate); the least k_s found over them is {lb.ks} "
            f"({row['seconds']:.0f} s)",
            flush=True,
        )


if __name__ == "__main__":
    main()
