"""optseek.hinfnorm: the H-infinity norm by Hamiltonian bisection, against a dense frequency sweep."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

import optseek
from optseek.hinfnorm import hinf_norm


@pytest.fixture
def no_slicot(monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda n, *a: None if n == "slycot" else real(n, *a))


@pytest.mark.parametrize(
    ("zeros", "poles"),
    [
        ([1.5, 0.3], [0.9 * np.exp(0.4j), 0.9 * np.exp(-0.4j), 0.2, 0.0]),  # a pole at z = 0 (FIR part)
        ([-2.0], [0.99 * np.exp(1.2j), 0.99 * np.exp(-1.2j)]),  # a sharp resonance
        ([], [0.5, -0.5, 0.0]),
    ],
)
def test_bisection_matches_a_dense_sweep(no_slicot, zeros, poles):
    H = optseek.System(np.real(np.poly(zeros)) if zeros else [1.0], np.real(np.poly(poles)), 1.0)
    ss = H.realization
    got = hinf_norm(ss.A, ss.B, ss.C, np.array([[ss.D]]))
    w = np.linspace(0.0, np.pi, 400_001)
    z = np.exp(1j * w)
    sweep = float(np.max(np.abs(np.polyval(H.num, z) / np.polyval(H.den, z))))
    # The sweep is a lower bound that a 400k-point grid gets within 1e-8 of on these peaks.
    assert sweep <= got * (1 + 1e-9)
    assert got == pytest.approx(sweep, rel=1e-6)
