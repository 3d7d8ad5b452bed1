"""A fixed-order filter's evaluation for every instant (``design_inverse(intersample=)``, ``between_of``)."""

from __future__ import annotations

import numpy as np
import pytest

import optseek
from optseek.designs import load_design
from optseek.errors import InputError
from optseek.fixed_order.checking import between_of
from optseek.fixed_order.design_set import DesignSet
from optseek.hdd_populations import ResonancePopulation
from optseek.intersample import DEFAULT_POINTS
from optseek.members_between import between_points, verify_between
from optseek.population import LoopGainPopulation

FAST = {"d": 4, "order": 12, "method": "lp", "max_rounds": 1, "search": False, "grid": 2, "vertices": False}


@pytest.fixture(scope="module")
def pop2():
    return ResonancePopulation(count=2, seed=3)


def test_design_on_plants_is_proved_for_every_instant_by_default(hdd, pop2):
    fo = optseek.design_inverse(hdd, pop2, compare=False, **FAST)
    assert fo.success and fo.between is not None
    assert fo.between.members == (0, 1) and fo.between.points == DEFAULT_POINTS
    # The proof's own samples or nothing: never a settle time for every instant before the samples'.
    for k, s in zip(fo.between.ks, fo.between.ks_samples, strict=True):
        assert k is None or (s is not None and k >= s)
    assert "between" in fo.to_dict()
    off = optseek.design_inverse(hdd, pop2, compare=False, intersample=False, **FAST)
    assert off.between is None and np.array_equal(off.num, fo.num)  # the design itself stays at the samples


def test_design_without_plants_stays_at_the_samples_and_refuses_every_instant(stw, hdd, pop2):
    pop = LoopGainPopulation(low=0.9, high=1.1, count=6, seed=7)
    opts = {"order": 4, "method": "lp", "max_rounds": 1, "search": False, "grid": 2}
    assert optseek.design_inverse(stw, pop, **opts).between is None
    with pytest.raises(InputError, match="continuous plant"):
        optseek.design_inverse(stw, pop, intersample=True, **opts)
    with pytest.raises(InputError, match="continuous plant"):  # closed loops alone carry no plant
        optseek.design_inverse(hdd, [pop2.member(hdd, 0).system], intersample=True, **FAST)
    with pytest.raises(InputError, match="intersample"):
        optseek.design_inverse(hdd, pop2, intersample=1, **FAST)


@pytest.mark.parametrize(
    ("intersample", "expected"), [(None, DEFAULT_POINTS), (False, None), (True, DEFAULT_POINTS), (8, 8)]
)
def test_between_points_rule(hdd, pop2, intersample, expected):
    assert between_points(hdd, pop2, intersample) == expected
    assert between_points(hdd, None, None) is None  # a list of closed loops: the samples


def test_between_of_proves_the_shipped_filter_as_verify_between_does(hdd, pop2):
    """On a filter whose tail proves (the shipped order-21 design), the evaluation is verify_between's."""
    f = load_design("problems/designs/hdd-resonance-order21.json", hdd)
    inv = f.inverse
    ds = DesignSet((hdd.system,), (4,), 200, hdd.band, None, 0.0)
    got = between_of(hdd, pop2, inv, ds, 8)
    ref = verify_between(hdd, pop2, inv, optseek.bang_bang(4), band=hdd.band, points=8)
    assert got is not None and got.ks == ref.ks and got.ks_samples == ref.ks_samples
    assert all(k is not None and k >= s for k, s in zip(got.ks, got.ks_samples, strict=True))
    assert between_of(hdd, pop2, inv, ds, None) is None
