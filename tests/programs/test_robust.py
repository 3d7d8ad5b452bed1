"""Robust programs: a design set, a verification set and the cutting-plane loop between them."""

from __future__ import annotations

import pytest

import optseek
from optseek.errors import ProgramError
from optseek.population import LoopGainPopulation, loop_gain
from optseek.programs import min_settle_time, robust_settle_time

from .test_settle_time import settle_by_filtering

BAND = optseek.Band.fraction(0.05)


@pytest.fixture(scope="module")
def members(stw) -> list[optseek.System]:
    return [m.system for m in LoopGainPopulation(count=120, seed=7).members(stw)]


def test_an_input_robust_at_its_design_set_only_is_caught_and_fixed(stw, members):
    """Robust at the listed plants only (nominal and -15 %): the verification set shows it, cutting planes fix it."""
    design = [loop_gain(stw.system, 0.85)]
    only = min_settle_time(stw.system, plants=design, r_max=2.0, horizon=200, sensitivity_gains=None)
    elsewhere = max(settle_by_filtering(p, only.r, only.r_ss, BAND) for p in members)
    assert elsewhere > only.ks  # brute force: members away from the design set settle later
    res = min_settle_time(
        stw.system, plants=design, verify_plants=members, r_max=2.0, horizon=200, sensitivity_gains=None
    )
    v = res.verification
    assert v.agree and v.worst_ks == res.ks and res.status == "optimal" and v.members == 120
    assert v.design_size == 2 + len(v.added) and v.rounds >= 2 and res.ks > only.ks
    # The verified settle times, recomputed by brute-force filtering on a sample of members.
    for i in range(0, 120, 17):
        assert v.ks[i] == settle_by_filtering(members[i], res.r, res.r_ss, BAND)
    assert res.to_dict()["verification"]["worst_ks"] == res.ks


def test_the_robust_incumbent_is_the_worst_case_over_the_plants(stw):
    plants = [loop_gain(stw.system, k) for k in (0.9, 1.1)]
    res = min_settle_time(stw.system, plants=plants, r_max=2.0, sensitivity_gains=None)
    inc = res.incumbent
    design = optseek.inverses.METHODS[inc["method"]](stw.system)
    yd = optseek.bang_bang(inc["d"])
    worst = max(optseek.simulate(p, design, yd, allow_mismatch=True).ks for p in [stw.system, *plants])
    assert inc["ks"] == worst


def test_bad_cutting_plane_limits(stw, members):
    with pytest.raises(ProgramError, match="max_rounds must be a positive integer"):
        robust_settle_time(stw.system, members, max_rounds=0)
    with pytest.raises(ProgramError, match="verify_plants must be a Population or a non-empty list"):
        robust_settle_time(stw.system, [])
