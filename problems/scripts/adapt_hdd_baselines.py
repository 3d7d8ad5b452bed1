"""The shipped robust designs of ieej_hdd on the members an adaptation run used: the README's comparison.

Reads an ``optseek adapt --json`` run on the ``ieej_hdd`` resonance population and re-simulates, on
the same members (core metric, tail proof), the shipped robust open-loop input
(``problems/designs/hdd-resonance-robust-input.json``), the shipped order-21 LP filter
(``problems/designs/hdd-resonance-order21.json``, at its ``d``) and the nominal zero-order inverse at
its best ``d``.  Run from the repository root::

    python problems/scripts/adapt_hdd_baselines.py runs/adapt-hdd/ilc-n1.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

import optseek
from optseek.adapt import FilterInput, InputSequence, ks_statistic, start_design, true_ks
from optseek.fixed_order import filter_inverse
from optseek.population_kinds import load_population

ROOT = Path(__file__).resolve().parents[2]


def main(path: str) -> int:
    run = json.loads(Path(path).read_text())
    hdd = optseek.load_problem("ieej_hdd")
    pop = load_population(ROOT / "problems/populations/hdd-resonance-1000.toml")
    members = [d["member"] for d in run["drives"]]
    inp = json.loads((ROOT / "problems/designs/hdd-resonance-robust-input.json").read_text())
    filt = json.loads((ROOT / "problems/designs/hdd-resonance-order21.json").read_text())
    Q = filter_inverse(hdd.system, np.array(filt["num"]), np.array(filt["den"]), kp=filt["kp"], options={})
    designs = {
        "nominal zero-order (the start)": start_design(hdd),
        "robust input (shipped)": InputSequence(np.array(inp["r"]), inp["r_ss"]),
        f"order-21 LP filter (shipped, d = {filt['d']})": FilterInput(Q, int(filt["d"])),
    }
    print(f"{len(members)} members of {pop.count}")
    for name, ff in designs.items():
        ks = [true_ks(ff, pop.member(hdd, i).system, hdd.band) for i in members]
        print(f"{name}: median {ks_statistic(ks, 'median')}, worst {ks_statistic(ks, 'worst')}")
    finals = [d["ks_by_seek"][-1] for d in run["drives"]]
    print(
        f"{run['law']} after {run['seeks']} seeks: median {ks_statistic(finals, 'median')}, "
        f"worst {ks_statistic(finals, 'worst')}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1]))
