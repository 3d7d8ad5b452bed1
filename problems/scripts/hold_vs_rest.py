"""The end conditions compared at M = 100: exact rest, the tail polytope and the held input, with an independent LP.

For STW (``|r| <= 2``), the nominal ``ieej_hdd`` and members 0-29 of
``problems/populations/hdd-resonance-1000.toml`` (``|r| <= 3``): the certified minimum of each end
condition, the independent LP of the test suite (``tests/programs/test_hold.py``: the input free for
M samples then held, the band over 3000 samples past M, re-simulated by ``scipy.signal.lfilter``),
and the time of a held call.  Run from the repository root::

    python problems/scripts/hold_vs_rest.py [--members 30] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root: tests.programs.test_hold

import optseek
from optseek.population_kinds import load_population
from tests.programs.test_hold import independent_min_ks

RESTS = ("exact", "polytope", "hold")


def row(H: optseek.System, r_max: float) -> dict:
    out: dict = {}
    for rest in RESTS:
        t0 = time.perf_counter()
        res = optseek.min_settle_time(H, r_max=r_max, horizon=100, rest=rest, sensitivity_gains=None)
        out[rest] = res.ks if res.status == "optimal" else f"{res.ks} ({res.status})"
        out[f"{rest}_ms"] = 1e3 * (time.perf_counter() - t0)
    out["lp"] = independent_min_ks(H, 100, r_max)[0]
    return out


def span(values: list) -> str:
    nums = [v for v in values if isinstance(v, int)]
    text = f"{min(nums)}–{max(nums)}" if nums and min(nums) != max(nums) else str(nums[0]) if nums else "–"
    other = len(values) - len(nums)
    return text + (f" ({other} unverified)" if other else "")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--members", type=int, default=30)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    hdd = optseek.load_problem("ieej_hdd")
    pop = load_population("problems/populations/hdd-resonance-1000.toml")
    out = {"stw": row(optseek.load_problem("stw").system, 2.0), "ieej_hdd": row(hdd.system, 3.0)}
    members = [row(m.system, 3.0) for m in pop.members(hdd, range(args.members))]
    if args.json:
        print(json.dumps(out | {"members": members}, indent=2))
        return
    for name, r in out.items():
        print(f"{name}: " + ", ".join(f"{k} {r[k]}" for k in (*RESTS, "lp")) + f"; hold {r['hold_ms']:.1f} ms")
    ms = [m["hold_ms"] for m in members]
    print(
        f"members 0-{args.members - 1}: "
        + ", ".join(f"{k} {span([m[k] for m in members])}" for k in (*RESTS, "lp"))
        + f"; hold {statistics.median(ms):.1f} ms median, {max(ms):.1f} ms worst; "
        f"|hold - lp| <= {max(abs(m['hold'] - m['lp']) for m in members)}"
    )


if __name__ == "__main__":
    main()
