"""Minimum-energy state transfer, eqs. (46)-(50), and Fig. 17."""

from __future__ import annotations

import numpy as np
import pytest

from optseek.errors import InvalidSystemError
from optseek.transfer import input_to_state_map, min_energy_transfer, observable_canonical


@pytest.mark.parametrize("realization", ["observable", "balanced"])
def test_fig17_ideal_settle_from_l_equal_n(stw, realization):
    H = stw.system
    t7 = min_energy_transfer(H, 7, realization=realization)
    # Paper: 0.476 ms at l = 7 (7 samples; exact because ks is an integer number of T).
    assert t7.exact and t7.ks == 7 and t7.seek.ts_ms == pytest.approx(0.476, abs=1e-9)
    # Paper: overshoot "40 times the size of the set-point"; +/-15% for reading it off the text.
    assert 34 <= t7.peak_y <= 46
    for ell in (8, 9, 12):
        assert min_energy_transfer(H, ell, realization=realization).ks == ell  # ideal: ts = td
    # Paper: "drastic increase in settle time for l < 7".
    t6 = min_energy_transfer(H, 6, realization=realization)
    assert not t6.exact and t6.ks >= 2 * 7


def test_observable_form_is_worse_conditioned(stw):
    a = min_energy_transfer(stw.system, 7, realization="observable")
    b = min_energy_transfer(stw.system, 7, realization="balanced")
    assert a.cond > 50 * b.cond
    np.testing.assert_allclose(a.r, b.r, rtol=1e-6, atol=1e-6)  # l = n: the input is coordinate-free


def test_observable_canonical_realizes_the_system(stw):
    ss = observable_canonical(stw.system)
    z = 0.7 + 0.2j
    h = ss.C[0] @ np.linalg.solve(z * np.eye(ss.order) - ss.A, ss.B[:, 0]) + ss.D
    assert h == pytest.approx(np.polyval(stw.system.num, z) / np.polyval(stw.system.den, z), rel=1e-9)
    assert input_to_state_map(ss, 3).shape == (7, 3)


@pytest.mark.parametrize("ell", [1, 2, 5, 7, 64, 101])
def test_input_to_state_map_is_the_state_recursion(stw, ell):
    """x(l) = L_r r(0..l-1) from rest, against the recursion run step by step and against A^k b."""
    ss = stw.system.realization
    r = np.random.default_rng(ell).normal(size=ell)
    x = np.zeros(ss.order)
    for k in range(ell):
        x = ss.A @ x + ss.B[:, 0] * r[k]
    L = input_to_state_map(ss, ell)
    np.testing.assert_allclose(L @ r, x, rtol=1e-10, atol=1e-12)
    powers = np.column_stack([np.linalg.matrix_power(ss.A, ell - 1 - j) @ ss.B[:, 0] for j in range(ell)])
    np.testing.assert_allclose(L, powers, rtol=1e-10, atol=1e-14)


def test_bad_length(stw):
    with pytest.raises(InvalidSystemError, match="positive integer"):
        min_energy_transfer(stw.system, 0)
