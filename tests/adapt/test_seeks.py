"""Issue 42's rows, a few drives each: gaps at the end of the default budget, counted in physical seeks.

Each drive is off the model the law is told (loop gain +-15 %).  Its own optimum is an LP built in the
tests (``independent_min_ks``: inputs free for M samples then held, band over 3000 samples past M), its
final design is re-simulated by ``lfilter`` on its true loop, and its physical seeks are counted by the
drive.  The full tables: problems/scripts/adapt_seeks_table.py, in docs/guide/adaptation.md.
"""

from __future__ import annotations

import numpy as np
import pytest

from optseek.adapt import Drive, adapt_drive
from optseek.adapt.budget import DEFAULT_MAX_SEEKS
from optseek.extra_pole import added_resonance, extra_pole, series_pole
from optseek.population import loop_gain

from ..programs.test_hold import independent_min_ks, lfilter_ks

#: The issue's bound on the physical seeks of any drive at 1 % noise on STW, and at 3 %.
WORST_SEEKS = {0.01: 200, 0.03: 1000}
DRIVES = {
    "gain 0.65": (lambda H: loop_gain(H, 0.65), 0.01),
    "open-loop pole 0.45": (lambda H: extra_pole(H, 0.45), 0.01),
    # A trial that rides the band's edge on this drive: without a budget its proof takes 640 repeats.
    "series pole 0.45": (lambda H: series_pole(H, 0.45), 0.01),
    "mode 2 kHz": (lambda H: added_resonance(H, 2000.0, 0.02), 0.01),
    # Without a budget its first update took about 2000 seeks to prove (with averages read at powers of two
    # only); cut at 1000, it once ended 3 above.
    "gain 1.1, 3 % noise": (lambda H: loop_gain(H, 1.1), 0.03),
}


@pytest.fixture(scope="module")
def runs(stw, ctx):
    out = {}
    for name, (make, noise) in DRIVES.items():
        H = make(stw.system)
        drive = Drive(H, stw.band, noise=noise, seed=101)
        res = adapt_drive(drive, "kernel", ctx, steps=10, evaluation_seeks=0, optimum=False)
        out[name] = (H, noise, drive, res)
    return out


def test_each_drive_ends_within_one_of_its_own_optimum_within_its_seeks(runs, ctx):
    gaps = []
    for name, (H, noise, drive, res) in runs.items():
        own = independent_min_ks(H, ctx.horizon, ctx.r_max)[0]
        r = res.final.sequence(ctx.window)
        final = lfilter_ks(H, r, r[-1])
        assert final == res.final_ks, name  # the loop's true k_s, by a second route
        start = res.start_ks
        assert final <= start, name  # none worse than its start
        assert final - own <= (1 if noise == 0.01 else 2), (name, res.ks_by_seek, own)
        assert drive.count == res.physical_seeks <= min(WORST_SEEKS[noise], DEFAULT_MAX_SEEKS), name
        gaps.append(final - own)
    assert np.median(gaps) == 0


def test_a_step_cut_at_its_cap_is_proposed_again_and_proved(stw, ctx, runs):
    """budget.step_cap's docstring: on the series pole of 0.45 a proof that costs hundreds of repeats without
    a budget is cut at the step's cap, reverted, and the next proposal, with those seeks as data, is proved."""
    from optseek.adapt.budget import step_cap
    from optseek.adapt.laws import ADAPT_BAND_MARGIN

    H, _, _, within = runs["series pole 0.45"]
    free = adapt_drive(Drive(H, stw.band, noise=0.01, seed=101), "kernel", ctx, steps=10, evaluation_seeks=0,
                       max_seeks=None, optimum=False)  # fmt: skip
    cap = step_cap(stw.band, 0.01, ctx.window, ADAPT_BAND_MARGIN)
    assert max(free.repeats_by_seek) > 4 * cap  # without a budget one step rides the band's edge
    assert within.budget_reverts >= 1 and max(within.repeats_by_seek) <= cap  # cut at its cap
    assert within.final_ks == free.final_ks  # and the drive ends where it ends without a budget
    assert within.physical_seeks < free.physical_seeks / 4
