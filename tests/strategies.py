"""Hypothesis strategies for random stable discrete systems with NMP zeros.

The draws span what users bring: orders up to 12, poles up to radius 0.99
(lightly damped), real NMP zeros and complex NMP pairs from 1.02 to 10,
relative degrees up to 6 and DC gains other than 1.  The profile in
``conftest.py`` is derandomized, so CI sees the same (varied) examples on
every run.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

import optseek

#: Two NMP zeros closer than this (relative) are pushed apart: the exact methods refuse repeated zeros.
MIN_ZERO_GAP = 0.05


@st.composite
def stable_nmp_systems(
    draw: st.DrawFn,
    *,
    max_order: int = 12,
    max_relative_degree: int = 6,
    nmp_range: tuple[float, float] = (1.02, 10.0),
    max_pole_radius: float = 0.99,
    unity_dc: bool = False,
) -> optseek.System:
    """A stable SISO system with 1-3 distinct NMP zeros (real or complex pairs)."""
    p = draw(st.integers(1, max_relative_degree))
    n = draw(st.integers(max(3, p + 1), max(max_order, p + 1)))
    poles: list[complex] = []
    while len(poles) < n:
        r = draw(st.floats(0.0, max_pole_radius))
        if n - len(poles) >= 2 and draw(st.booleans()):
            th = draw(st.floats(0.05, 3.1))
            poles += [r * np.exp(1j * th), r * np.exp(-1j * th)]
        else:
            poles.append(draw(st.sampled_from([1.0, -1.0])) * r)
    nz = n - p
    zeros: list[complex] = []
    n_nmp = draw(st.integers(1, min(3, nz)))
    nmp: list[complex] = []
    while len(nmp) < n_nmp:
        rz = draw(st.floats(*nmp_range))
        if n_nmp - len(nmp) >= 2 and draw(st.booleans()):
            th = draw(st.floats(0.2, 2.9))
            cand = [rz * np.exp(1j * th), rz * np.exp(-1j * th)]
        else:
            cand = [draw(st.sampled_from([1.0, -1.0])) * rz]
        if all(abs(c - z) > MIN_ZERO_GAP * abs(c) for c in cand for z in nmp):
            nmp += cand
        else:
            nmp += [c * (1 + 2 * MIN_ZERO_GAP * (len(nmp) + 1)) for c in cand]
    zeros += nmp
    while len(zeros) < nz:
        zeros.append(draw(st.floats(-0.95, 0.95)))
    num = np.real(np.poly(zeros)) if zeros else np.ones(1)
    den = np.real(np.poly(poles))
    H = optseek.System(num, den, 1e-3).normalized()
    if unity_dc:
        return H
    g = draw(st.sampled_from([1.0, -1.0])) * draw(st.floats(0.2, 3.0))
    return optseek.System(g * H.num, H.den, H.dt)
