"""Drives the model does not describe (issue 31's tables, a few rows each): every law that claims them reaches them.

Each drive is re-simulated from its true loop (``Drive.true_ks``, the core metric with the tail
proved); its own optimum is the certified held-class minimum on that loop.  The full tables are in
docs/guide/adaptation.md; these rows are the edges: gains 0.7 and 1.3 (the model declares
0.85 .. 1.15), an unmodelled pole, and 3 % noise.
"""

from __future__ import annotations

import statistics

import numpy as np
import pytest

from optseek.adapt import Drive, adapt_drive
from optseek.adapt.laws import R_MAX_RTOL
from optseek.extra_pole import extra_pole
from optseek.population import loop_gain

DRIVES = {
    "gain 0.7": (lambda H: loop_gain(H, 0.7), 0.01),
    "gain 1.3": (lambda H: loop_gain(H, 1.3), 0.01),
    "pole 0.4, gain 1.1": (lambda H: extra_pole(loop_gain(H, 1.1), 0.4), 0.01),
    "gain 1.1, 3 % noise": (lambda H: loop_gain(H, 1.1), 0.03),
    # Just past the edge at 3 % noise: the model still fits, and the estimate's spread leaves no input within
    # the sized margin (ident once proposed nothing here and stayed at 23 against an own optimum of 4).
    "gain 0.83, 3 % noise": (lambda H: loop_gain(H, 0.83), 0.03),
}


@pytest.fixture(scope="module", params=["kernel", "ident"])
def runs(request, stw, ctx):
    out = {}
    for name, (make, noise) in DRIVES.items():
        drive = Drive(make(stw.system), stw.band, noise=noise, seed=7)
        out[name] = (drive, adapt_drive(drive, request.param, ctx, seeks=10, evaluation_seeks=0))
    return out


def test_each_drive_ends_within_one_of_its_own_optimum_and_none_worse(runs):
    gaps = []
    for name, (drive, res) in runs.items():
        assert res.final_ks == drive.true_ks(res.final), name  # re-simulated from the true loop
        assert res.own_optimum is not None and res.final_ks <= res.start_ks, name
        assert res.gap <= 1, (name, res.ks_by_seek, res.own_optimum)
        gaps.append(res.gap)
    assert statistics.median(gaps) == 0


def test_every_seek_kept_r_max(runs, ctx):
    for drive, res in runs.values():
        r = res.final.sequence(ctx.window)
        assert np.max(np.abs(r)) <= ctx.r_max * (1 + R_MAX_RTOL)
        assert drive.count == res.seeks_total  # the repeats are counted
