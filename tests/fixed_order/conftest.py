"""Shared pieces of the fixed-order tests: a small STW gain grid and a brute-force settle time."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as sig

from optseek.population import loop_gain

#: Samples of the brute-force settle time: every filter here has poles inside 0.95 and every plant
#: decays faster, so after 3000 samples their transients are below 1e-60 (nothing can leave the band later).
BRUTE_SAMPLES = 3000


def brute_ks(plant, num, den, yd: np.ndarray, band: float = 0.05, target: float = 1.0) -> int:
    """k_s by plain lfilter on a long horizon: the last sample outside the band + 1, from r's first change."""
    u = np.r_[yd, np.full(BRUTE_SAMPLES - yd.size, yd[-1])]
    r = sig.lfilter(num, den, u)
    pn = np.r_[np.zeros(len(plant.den) - len(plant.num)), plant.num]
    y = sig.lfilter(pn, plant.den, r)
    first = int(np.flatnonzero(np.abs(r) > 0)[0])
    outside = np.flatnonzero(np.abs(y - target) > band * target)
    return int(outside[-1] + 1 - first) if outside.size else 0


@pytest.fixture(scope="session")
def stw_gains(stw):
    """STW closed loops at 9 loop gains across +-15 % (a design or verification grid)."""
    return [loop_gain(stw.system, g) for g in np.linspace(0.85, 1.15, 9)]
