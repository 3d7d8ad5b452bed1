"""A small study spec on the paper's STW model, shared by the study tests."""

from __future__ import annotations

import copy
from typing import Any

import pytest

SMALL: dict[str, Any] = {
    "name": "stw-small",
    "problem": "stw",
    "design": "nominal",
    "chunk": 4,
    "population": {"kind": "loop_gain", "low": 0.85, "high": 1.15, "count": 12, "seed": 7},
    "trajectories": {"d": [1, 2, 5]},
    "methods": [
        {"name": "zero_order"},
        {"name": "taylor", "order": 2},
        {"name": "x0_zero"},
        {"name": "min_ks", "r_max": 2.0, "horizon": 100},
    ],
}


@pytest.fixture
def small() -> dict[str, Any]:
    """A fresh copy of the small spec (tests may edit it)."""
    return copy.deepcopy(SMALL)
