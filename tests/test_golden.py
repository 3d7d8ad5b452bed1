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
