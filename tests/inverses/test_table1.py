"""Table I of the paper, recomputed.

Paper values enter only as expected values.  Settle times are integer
multiples of T = 0.068 ms, so the comparison is exact in samples
(tolerance 0 samples, i.e. 1e-9 ms on the printed 3-decimal values).
"""

from __future__ import annotations

import pytest

import optseek
from optseek import inverses as inv

T_MS = 0.068

# method, options, expected (paper) ts_ms, expected kp, expected order
TABLE_I = [
    # Method 2 with gamma folded into the preloaded state gives the paper's 0.680 ms and kp = n + p = 9.
    ("state_transfer", {"gamma": "folded"}, 0.680, 9, 7),
    # Method 5 with gamma as its own sample (eq. 30 literally) gives the paper's 0.408 ms.
    ("x0_zero", {"gamma": "own_sample"}, 0.408, 3, 7),
    ("zpetc", {}, 0.408, 6, 9),
    ("zmetc", {}, 0.340, 2, 7),
    ("zero_order", {}, 0.340, 4, 7),
]

# The other reading of gamma moves each of these by exactly one sample (issue note).
OTHER_GAMMA = [
    ("state_transfer", {"gamma": "own_sample"}, 0.680 + T_MS, 10),
    ("x0_zero", {"gamma": "folded"}, 0.408 - T_MS, 2),
]


@pytest.mark.parametrize(("name", "opts", "ts_ms", "kp", "order"), TABLE_I, ids=[r[0] for r in TABLE_I])
def test_table_i(stw, name, opts, ts_ms, kp, order):
    i = inv.METHODS[name](stw.system, **opts)
    best = optseek.sweep(stw.system, i, stw.trajectories()).best
    assert best.ts_ms == pytest.approx(ts_ms, abs=1e-9)
    assert i.kp == kp and i.order == order


@pytest.mark.parametrize(("name", "opts", "ts_ms", "kp"), OTHER_GAMMA, ids=[r[0] for r in OTHER_GAMMA])
def test_other_gamma_convention_moves_one_sample(stw, name, opts, ts_ms, kp):
    i = inv.METHODS[name](stw.system, **opts)
    best = optseek.sweep(stw.system, i, stw.trajectories()).best
    assert best.ts_ms == pytest.approx(ts_ms, abs=1e-9)
    assert i.kp == kp


def test_raw_model_gives_the_same_settle_times(stw, stw_raw):
    # Scaling H_CL scales r by the inverse gain; y and hence ks are unchanged.
    for name in ("zpetc", "zero_order", "x0_zero"):
        a = optseek.sweep(stw.system, inv.METHODS[name](stw.system), stw.trajectories()[:5]).best
        b = optseek.sweep(stw_raw.system, inv.METHODS[name](stw_raw.system), stw_raw.trajectories()[:5]).best
        assert a.ks == b.ks
        assert b.peak_r == pytest.approx(a.peak_r / stw_raw.system.dc_gain, rel=1e-9)


def test_fig13_trend_shortest_preactuation_is_best(stw):
    fam = stw.trajectories()[:10]  # the minima occur at d <= 2
    trunc = [optseek.sweep(stw.system, inv.preact_truncated(stw.system, k0=k), fam).best.ks for k in range(5)]
    tay = [optseek.sweep(stw.system, inv.taylor(stw.system, order=m), fam).best.ks for m in range(5)]
    assert trunc[0] == min(trunc) and tay[0] == min(tay)
    assert trunc == sorted(trunc) and tay == sorted(tay)


def test_hcl_step_response(stw):
    # Paper: 1.6 ms read off Fig. 11b.  The model settles in 25 samples (1.700 ms): y(24) = 1.055
    # sits just outside the band, within the rounding of the printed 4-digit coefficients.
    H = stw.system
    res = optseek.simulate(H, inv.base.passthrough(H), optseek.Trajectory([0.0, 1.0]))
    assert res.ks == 25
    assert abs(res.ts_ms - 1.6) <= 2 * T_MS


@pytest.mark.parametrize(
    ("ts", "kp", "differs"),
    [(0.340, 4, False), (0.3404, 4, False), (0.408, 4, True), (0.340, 5, True)],
)
def test_a_row_that_differs_from_the_paper_is_marked(ts, kp, differs):
    """The printed table stars a row whose t_s (to the printed 0.001 ms) or kp is not the paper's."""
    from optseek.reproduce import TableRow, _fmt

    row = TableRow("zero_order", "zero_order", ts, 5, 1, kp, 7, 1.2, 0.340, 4)
    assert row.differs is differs
    assert _fmt(row).startswith("zero_order *") is differs
    assert "differs" not in row.to_dict()  # the JSON (and make golden) are unchanged
