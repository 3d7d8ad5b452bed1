"""One input for the ieej_hdd resonance population, designed for every instant, on the 1000 held-out members.

The design's cutting planes verify on the first ``--verify`` members (``robust_between``, |r| <= 3,
M = 100); the input is then proved for every instant and at the samples on each of the population's
1000 members.  Run: ``python problems/scripts/robust_between_table.py --verify 100`` (a few minutes).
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
    n = ap.parse_args().verify
    pb = optseek.load_problem("ieej_hdd")
    pop = load_population(POP)
    res = robust_between(pb, pop, r_max=3.0, horizon=100, verify=range(n))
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
    print(f"design: k_s {res.ks} for every instant on the nominal loop and {len(res.design)} members (lower bound "
          f"{res.lower_bound}, {res.bound.status}), {res.rounds} rounds, verified on members 0-{n - 1}: worst "
          f"{res.worst_ks} (agree: {res.agree}), {res.timings['total_s']:.0f} s")  # fmt: skip
    print(f"worst member for every instant: {int(np.argmax(a))}")
    print("| verified on | members | worst k_s at the samples | median | worst k_s for every instant | median |")
    print("|---|---|---|---|---|---|")
    print(f"| members 0-{n - 1} | {pop.count} | {b.max()} | {np.median(b):g} | {a.max()} | {np.median(a):g} |")


if __name__ == "__main__":
    main()
