"""Hypothesis strategies for random stable discrete systems with NMP zeros."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

import optseek


@st.composite
def stable_nmp_systems(draw: st.DrawFn, *, max_order: int = 6) -> optseek.System:
    """A stable SISO system with 1-2 distinct NMP zeros, unity DC gain, relative degree 1-2."""
    p = draw(st.integers(1, 2))
    n = draw(st.integers(max(3, p + 1), max_order))
    poles: list[complex] = []
    while len(poles) < n:
        r = draw(st.floats(0.05, 0.9))
        if n - len(poles) >= 2 and draw(st.booleans()):
            th = draw(st.floats(0.2, 2.9))
            poles += [r * np.exp(1j * th), r * np.exp(-1j * th)]
        else:
            poles.append(draw(st.sampled_from([1.0, -1.0])) * r)
    nz = n - p
    zeros: list[complex] = []
    # One real NMP zero or one complex NMP pair.
    rz = draw(st.floats(1.15, 3.0))
    if nz >= 2 and draw(st.booleans()):
        th = draw(st.floats(0.3, 2.8))
        zeros += [rz * np.exp(1j * th), rz * np.exp(-1j * th)]
    else:
        zeros.append(draw(st.sampled_from([1.0, -1.0])) * rz)
    while len(zeros) < nz:
        zeros.append(draw(st.floats(-0.8, 0.8)))
    num = np.real(np.poly(zeros)) if zeros else np.ones(1)
    den = np.real(np.poly(poles))
    return optseek.System(num, den, 1e-3).normalized()
