"""The adaptation surfaces on genuinely varied systems: no crash, no silently wrong answer, the bounds kept."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from optseek.adapt import AdaptContext, Drive, adapt_drive
from optseek.adapt.laws import R_MAX_RTOL
from optseek.errors import InputError
from optseek.population import LoopGainPopulation, loop_gain
from optseek.problem import Problem
from optseek.settle import Band

from ..strategies import stable_nmp_systems

R_MAX = 3.0


def _problem(H):
    return Problem(name="fuzz", title="", system=H, raw_system=H, band=Band(1.0, 0.05, 0.05), d_range=(1, 10))


@settings(max_examples=30)
@given(
    H=stable_nmp_systems(max_order=8, max_relative_degree=3, nmp_range=(1.1, 4.0), unity_dc=True),
    gain=st.floats(0.9, 1.1),
    law=st.sampled_from(["ident", "ilc", "inverse", "kernel"]),
    noise=st.sampled_from([0.0, 0.01, 0.03]),
)
def test_every_law_keeps_its_promises_on_random_loops(H, gain, law, noise):
    pb = _problem(H)
    pop = LoopGainPopulation(low=0.85, high=1.15, count=2, seed=0)
    ctx = AdaptContext(pb, pop, pb.band, r_max=R_MAX, horizon=60)
    truth = loop_gain(H, gain)
    if not truth.is_stable:
        return
    try:
        ctx.start()
    except InputError as e:  # no zero-order start within the bound: said so, before any seek
        assert "r_max" in str(e)
        return
    drive = Drive(truth, pb.band, noise=noise, seed=1)
    res = adapt_drive(drive, law, ctx, seeks=5, evaluation_seeks=1, optimum=False, max_seeks=300)
    # Every step asked for is made unless the budget ran out, and the drive never seeks beyond it.
    assert len(res.ks_by_seek) == res.steps + 1 and (res.steps == 5 or res.seeks_total == 300 - 2)
    assert drive.count == res.physical_seeks == res.seeks_total + 2 <= 300
    # What the drive keeps is what its true loop gives (re-simulated here by the core metric).
    assert res.final_ks == drive.true_ks(res.final)
    r = res.final.sequence(ctx.window)
    assert np.all(np.isfinite(r))
    assert np.max(np.abs(r)) <= R_MAX * (1 + R_MAX_RTOL)  # the start and every law's input keep the bound
    if noise == 0.0 and res.start_ks is not None:
        # Without noise the brackets are the settles themselves: a kept update is never worse in true k_s.
        assert res.final_ks is not None and res.final_ks <= res.start_ks
