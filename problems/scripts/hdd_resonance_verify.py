"""The honest worst case of the closed-form inverses on the ieej_hdd resonance population, over its set.

Each design (zero-order, ZPETC, ZMETC, Taylor(2), x0_zero, designed on the nominal loop) is run at its
best d of the study spec (``hdd-resonance-ffcli.toml``) on the members, the 64 vertices, a Halton grid and
the adversarial search (:func:`optseek.verification.verify_design`).  Run::

    python problems/scripts/hdd_resonance_verify.py [--count 200] [--grid 64] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import optseek
from optseek import inverses
from optseek.hdd_populations import ResonancePopulation
from optseek.verification import verify_design

METHODS = (("zero_order", {}), ("zpetc", {}), ("zmetc", {}), ("taylor", {"order": 2}), ("x0_zero", {}))
D = (2, 4, 6, 8, 10, 14, 20)


def closed_forms(pb, pop, grid: int):
    """``(design, d, members_worst, v)`` per method: its best ``d`` on the members, then that ``d`` over the set."""
    for name, opts in METHODS:
        inv = inverses.METHODS[name](pb.system, **opts)
        best = None
        for d in D:
            v = verify_design(pb, pop, inv, optseek.bang_bang(d), grid=0, vertices=False, search=False)
            if v.worst_ks is not None and (best is None or v.worst_ks < best[1]):
                best = (d, v.worst_ks)
        assert best is not None
        yield inv, best[0], best[1], verify_design(pb, pop, inv, optseek.bang_bang(best[0]), grid=grid)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=200)
    ap.add_argument("--grid", type=int, default=64)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    pb = optseek.load_problem("ieej_hdd")
    pop = ResonancePopulation(count=args.count, seed=11)
    out = []
    t0 = time.perf_counter()
    for inv, d, members_worst, v in closed_forms(pb, pop, args.grid):
        row = {"method": inv.label, "d": d, "members_worst": members_worst, "seconds": time.perf_counter() - t0}
        t0 = time.perf_counter()
        row |= {k: getattr(v, k).worst_ks for k in ("vertices", "grid", "searched")}
        row |= {"worst_ks": v.worst_ks, "guarantee": v.guarantee, "worst_point": v.worst_point.get("origin")}
        out.append(row)
        if not args.json:
            print(
                f"{row['method']:<18} d={row['d']:<3} members {row['members_worst']}, vertices {row['vertices']}, "
                f"grid {row['grid']}, searched {row['searched']} -> worst {row['worst_ks']} ({row['guarantee']}, "
                f"at a {row['worst_point']} point; {row['seconds']:.0f} s)",
                flush=True,
            )
    if args.json:
        print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
