"""The own optimum on ieej_hdd with a feedforward at 1, 2 and 4 changes per period, at the samples and every instant.

The feedforward's bound is not typed in: it is the largest |u_fb| of the r-only optimum for every
instant (min_settle_time, |r| <= 3, M = 100), so the feedforward may add as much as the feedback
already uses.  Run: ``python problems/scripts/multirate_table.py`` (about a minute).
"""

from __future__ import annotations

import numpy as np

import optseek
from optseek.lti import filter_tf

R_MAX, M = 3.0, 100


def main() -> None:
    pb = optseek.load_problem("ieej_hdd")
    base = optseek.min_settle_time(pb, r_max=R_MAX, horizon=M, sensitivity_gains=None)
    r = np.concatenate([base.r, np.full(300, base.r_ss)])
    y = filter_tf(pb.system.num, pb.system.den, r)
    c = pb.sampled.compensator
    u_max = float(np.max(np.abs(filter_tf(c.num, c.den, r - y))))
    print(f"ieej_hdd, |r| <= {R_MAX:g}, |u_ff| <= {u_max:.4g} (the r-only optimum's peak |u_fb|), held after M = {M}")
    print(
        f"r-only (min_settle_time): k_s {base.ks} for every instant, {base.ks_samples} at the samples ({base.status})"
    )
    print("| feedforward changes per period | at the samples: k_s (lower bound, status) | that input, every instant "
          "| for every instant: k_s (lower bound, status) | rows between samples |")  # fmt: skip
    print("|---|---|---|---|---|")
    for rate in (1, 2, 4):
        s = optseek.multirate_settle_time(pb, rate, r_max=R_MAX, u_max=u_max, horizon=M, intersample=False)
        c_ = optseek.multirate_settle_time(pb, rate, r_max=R_MAX, u_max=u_max, horizon=M)
        assert s.between is not None
        print(
            f"| {rate} | {s.ks} ({s.lower_bound}, {s.status}) | {s.between.ks} | {c_.ks} ({c_.lower_bound}, "
            f"{c_.status}) | {len(c_.offsets)} |"
        )


if __name__ == "__main__":
    main()
