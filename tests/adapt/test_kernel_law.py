"""The data-driven law on drives the model does not describe (issue 31, in progress)."""

from __future__ import annotations

import numpy as np
import pytest

from optseek.adapt import AdaptContext, Drive, adapt_drive
from optseek.adapt.feedforward import true_ks
from optseek.population import loop_gain


@pytest.mark.parametrize("gain", [0.75, 1.25])
def test_drives_outside_the_declared_range_reach_their_own_optimum(stw, gain):
    """Gains outside +-15 %: ident stayed at 27 (0.75) and 7 (1.25) against an own optimum of 4 (issue 31)."""
    ctx = AdaptContext(stw, None, stw.band, r_max=2.0, horizon=100)
    true = loop_gain(stw.system, gain)  # kept here: the drive hides it from the law
    drive = Drive(true, stw.band, noise=0.01, seed=1)
    res = adapt_drive(drive, "kernel", ctx, seeks=10)
    assert res.own_optimum is not None
    final = true_ks(res.final, true, stw.band)  # re-simulated from the true loop
    assert final is not None and final - res.own_optimum <= 1
    assert final <= res.ks_by_seek[0]  # no worse than its start
    assert np.max(np.abs(res.final.sequence(ctx.window))) <= 2.0 * (1 + 1e-7)  # r_max kept
