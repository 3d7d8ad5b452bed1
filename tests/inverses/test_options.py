"""Inverse options and their errors."""

from __future__ import annotations

import numpy as np
import pytest

import optseek
from optseek import inverses as inv
from optseek.errors import InverseError, UnboundedInputWarning


def test_exact_warns_that_r_is_unbounded(stw):
    with pytest.warns(UnboundedInputWarning, match="grows without bound"):
        i = inv.exact(stw.system)
    assert not i.bounded
    res = optseek.simulate(stw.system, i, optseek.bang_bang(5))
    # r grows like |z_nmp|^k = 1.2547^k.
    tail = np.abs(res.r[-10:])
    assert tail[-1] > tail[0] * 1.2**8


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda H: inv.preact_truncated(H, k0=-1), "k0"),
        (lambda H: inv.taylor(H, order=-2), "order"),
        (lambda H: inv.x0_zero(H, gamma="middle"), "gamma"),
        (lambda H: inv.state_transfer(H, gamma=""), "gamma"),
    ],
)
def test_bad_options(stw, call, match):
    with pytest.raises(InverseError, match=match):
        call(stw.system)


def test_repeated_nmp_zeros_are_refused_by_exact_methods():
    H = optseek.System(np.poly([1.5, 1.5]), np.poly([0.5, 0.4, 0.3, 0.2]), 1.0).normalized()
    with pytest.raises(InverseError, match="repeated NMP zeros"):
        inv.x0_zero(H)
    inv.zero_order(H)  # the approximate inverses are fine


def test_taylor_zero_is_zero_order(stw):
    a, b = inv.taylor(stw.system, order=0), inv.zero_order(stw.system)
    np.testing.assert_allclose(a.num / a.den[0], b.num / b.den[0])
    assert a.kp == b.kp


def test_preact_truncated_brackets_x0_zero(stw):
    yd = optseek.bang_bang(2)
    H = stw.system
    for k0, gamma in ((0, "folded"), (1, "own_sample")):
        a = optseek.simulate(H, inv.preact_truncated(H, k0=k0), yd)
        b = optseek.simulate(H, inv.x0_zero(H, gamma=gamma), yd)
        assert a.ks == b.ks
        np.testing.assert_allclose(a.y[-50:], b.y[-50:], atol=1e-12)
