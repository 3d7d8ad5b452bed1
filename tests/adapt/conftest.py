"""Fixtures of the adaptation tests: the paper's STW loop and its +-15 % loop-gain population."""

from __future__ import annotations

import pytest

from optseek.adapt import AdaptContext
from optseek.population import LoopGainPopulation


@pytest.fixture(scope="session")
def gain_pop() -> LoopGainPopulation:
    """The issue's population: loop gain uniform in [0.85, 1.15]."""
    return LoopGainPopulation(low=0.85, high=1.15, count=1000, seed=1)


@pytest.fixture(scope="session")
def ctx(stw, gain_pop) -> AdaptContext:
    """What a law knows on STW with |r| <= 2 (the issue's bound)."""
    return AdaptContext(stw, gain_pop, stw.band, r_max=2.0)
