"""The golden comparison (``make golden``) itself: it must see a change, and nothing else."""

from __future__ import annotations

import pytest

from . import golden


def test_every_case_has_its_fixture():
    assert sorted(p.stem for p in golden.FIXTURES.glob("*.json")) == sorted(golden.CASES)


def test_timings_are_dropped_at_any_depth():
    out = golden.reduce({"ks": 5, "timings": {"total_s": 1.0}, "probes": [{"ks": 4, "seconds": 0.2}]})
    assert out == {"ks": 5, "probes": [{"ks": 4}]}


@pytest.mark.parametrize(
    ("new", "found"),
    [
        ({"ks": 5, "r": [1.0, -2.0, 3.0], "label": "zpetc"}, False),
        ({"ks": 5, "r": [1.0, -2.0 + 1e-8, 3.0], "label": "zpetc"}, False),  # within RTOL of the array's scale
        ({"ks": 6, "r": [1.0, -2.0, 3.0], "label": "zpetc"}, True),  # an integer changed
        ({"ks": 5, "r": [1.0, -2.0 + 1e-5, 3.0], "label": "zpetc"}, True),  # a float beyond RTOL
        ({"ks": 5, "r": [1.0, -2.0], "label": "zpetc"}, True),  # an item lost
        ({"ks": 5, "r": [1.0, -2.0, 3.0], "label": "zmetc"}, True),  # a string changed
        ({"ks": 5, "r": [1.0, -2.0, 3.0]}, True),  # a key lost
        ({"ks": 5.0, "r": [1.0, -2.0, 3.0], "label": "zpetc"}, True),  # an int become a float
        ({"ks": None, "r": [1.0, -2.0, 3.0], "label": "zpetc"}, True),
    ],
)
def test_a_change_is_found_and_noise_is_not(new, found):
    ref = {"ks": 5, "r": [1.0, -2.0, 3.0], "label": "zpetc"}
    assert bool(golden.differences(ref, new)) is found


@pytest.mark.parametrize("side", ["ref", "new"])
def test_a_key_added_on_either_side_is_a_difference(side):
    small, big = {"ks": 5}, {"ks": 5, "note": ""}
    ref, new = (big, small) if side == "ref" else (small, big)
    found = golden.differences({"case": ref}, {"case": new})
    assert found == [f".case: key 'note' {'gone' if side == 'ref' else 'new'}"]


@pytest.mark.parametrize(
    ("ref", "new", "found"),
    [
        ([1e-9, 2e-9, -3e-9], [1e-9, 2e-9 + 1e-17, -3e-9], False),  # within RTOL of the array's scale (3e-9)
        ([1e-9, 2e-9, -3e-9], [1e-9, 2.5e-9, -3e-9], True),  # 25 % off: no absolute floor may hide it
        ([1e-9, 2e-9, 3e3], [1e-9, 2.5e-9, 3e3], False),  # the same change, far below this array's scale
        (1e-12, 2e-12, True),  # a lone float: relative to itself
        (1e-12, 1e-12 * (1 + 1e-9), False),
    ],
)
def test_the_float_tolerance_is_relative_to_each_arrays_scale(ref, new, found):
    assert bool(golden.differences(ref, new)) is found
