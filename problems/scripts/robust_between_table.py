"""One input for the ieej_hdd resonance population, designed for every instant, on the 1000 held-out members.

The design's cutting planes verify on the first ``--verify`` members (``robust_between``, |r| <= 3,
M = 100), and with ``--vertices`` on the uncertainty set's 64 vertices as well, with ``--search`` on
the points an adversarial search between them finds; the input is then proved for every instant and at
the samples on each of the population's 1000 members.  Run:
``python problems/scripts/robust_between_table.py --verify 100`` (a few minutes), or
``python problems/scripts/robust_between_table.py --verify 10 --vertices --search`` (about 5 minutes).
"""

from __future__ import annotations

import argparse

import numpy as np

import optseek
from optseek.errors import SettleNotCertifiedError
from optseek.intersample import settle_between
from optseek.population_kinds import load_population
from optseek.programs.robust_continuous import robust_between

POP = "problems/populations/hdd-resonance-1000.toml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--verify", type=int, default=100, help="members 0 .. N-1 verified each round (default 100)")
    ap.add_argument("--vertices", action="store_true", help="verify on the uncertainty set's vertices too")
    ap.add_argument("--search", action="store_true", help="and search the set between the verified points")
    a_ = ap.parse_args()
    n = a_.verify
    pb = optseek.load_problem("ieej_hdd")
    pop = load_population(POP)
    res = robust_between(pb, pop, r_max=3.0, horizon=100, verify=range(n), vertices=a_.vertices, search=a_.search)
    r = np.concatenate([res.bound.r, [res.bound.r_ss]])
    ks, kss = [], []
    for i in range(pop.count):
        m = pop.member(pb, i)
        try:
            chk = settle_between(m, r)
        except SettleNotCertifiedError:
            ks.append(10**9)
            kss.append(10**9)
            continue
        ks.append(chk.ks)
        kss.append(chk.ks_samples)
    a, b = np.array(ks), np.array(kss)
    print(f"design: k_s {res.ks} for every instant on the nominal loop and {len(res.design)} points (lower bound "
          f"{res.lower_bound}, {res.bound.status}), {res.rounds} rounds, verified on {len(res.verified)} points: worst "
          f"{res.worst_ks} (agree: {res.agree}), the input of round {res.round}, "
          f"{res.timings['total_s']:.0f} s")  # fmt: skip
    print(res.claim)
    print(f"worst member for every instant: {int(np.argmax(a))}")
    print("| verified on | members | worst k_s at the samples | median | worst k_s for every instant | median |")
    print("|---|---|---|---|---|---|")
    on = f"members 0-{n - 1}" + (", the vertices" if a_.vertices else "") + (", a search" if a_.search else "")
    print(f"| {on} | {pop.count} | {b.max()} | {np.median(b):g} | {a.max()} | {np.median(a):g} |")


if __name__ == "__main__":
    main()
