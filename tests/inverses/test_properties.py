"""Properties of the inverses over random stable NMP systems (hypothesis)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

import optseek
from optseek import inverses as inv

from ..strategies import stable_nmp_systems

YD = optseek.bang_bang(3)


def _y_at(res: optseek.SeekResult, k: np.ndarray) -> np.ndarray:
    return res.y[k - res.k[0]]


# Method 1's input grows like |z_nmp|^k; beyond |z| = 2 it loses every digit within the window (by design an error).
@given(stable_nmp_systems(nmp_range=(1.02, 2.0)))
def test_exact_inverse_tracks_yd_delayed_by_p(H):
    res = optseek.simulate(H, inv.exact(H, warn=False), YD)
    p = H.relative_degree
    k = np.arange(0, YD.samples.size + 5)
    np.testing.assert_allclose(_y_at(res, k + p), YD.padded(k.size), atol=1e-7)


@given(stable_nmp_systems())
def test_preloaded_exact_methods_track_exactly(H):
    p = H.relative_degree
    k = np.arange(1, YD.samples.size + 5)
    for i in (inv.preact_infinite(H), inv.state_transfer(H), inv.state_transfer(H, gamma="folded")):
        res = optseek.simulate(H, i, YD)
        np.testing.assert_allclose(_y_at(res, k + p), YD.padded(k.size + 1)[1:], atol=1e-7)


@given(stable_nmp_systems())
def test_zero_order_and_zpetc_are_fir_of_the_predicted_length(H):
    f = H.factor()
    impulse = optseek.Trajectory(np.array([0.0, 1.0]))  # a step: the FIR length shows as the settle index
    for i, delay in ((inv.zero_order(H), f.p + f.mn), (inv.zpetc(H), f.p + 2 * f.mn)):
        _num, den = i.tracking_map()
        # Eqs. (45)/(39): y/y_d = polynomial / z^kp, taps on delays p .. kp.
        assert np.allclose(den, np.concatenate([[1.0], np.zeros(delay)]))
        res = optseek.simulate(H, i, impulse)
        k = np.arange(1 + delay, 1 + delay + 20)
        # Rounding of the balanced recursion, relative to the input's size (structurally these are exact).
        tol = 1e-10 * max(1.0, res.peak_r)
        np.testing.assert_allclose(_y_at(res, k), 1.0, atol=tol)  # exactly at rest after kp samples
        assert np.all(np.abs(_y_at(res, np.arange(0, 1 + f.p))) < tol)  # nothing before the p-sample delay


@given(stable_nmp_systems())
def test_dc_gain_of_approximate_inverses_is_unity(H):
    for i in (inv.zpetc(H), inv.zmetc(H), inv.zero_order(H), inv.taylor(H, order=3)):
        num, den = i.tracking_map()
        assert np.isclose(np.polyval(num, 1.0) / np.polyval(den, 1.0), 1.0, atol=1e-10)


@given(stable_nmp_systems())
def test_two_routes_agree(H):
    res = optseek.simulate(H, inv.zmetc(H), YD)
    assert res.route_gap < 1e-9 * max(1.0, res.peak_r)


@pytest.mark.parametrize("k0", [1, 3, 5])
def test_the_truncated_preactuation_is_the_infinite_one_from_one_minus_k0_on(stw, k0):
    """Methods 4/5 keep the k0 preactuation samples k = 1 - k0 .. 0 of Method 3's input, then its body, unchanged."""
    from optseek.inverses import METHODS

    yd = optseek.bang_bang(2)
    full = METHODS["preact_infinite"](stw.system).apply(yd, 60)
    cut = METHODS["preact_truncated"](stw.system, k0=k0).apply(yd, 60)
    assert cut.k_start == 1 - k0
    at = cut.k_start - full.k_start  # the same time k in Method 3's input
    assert np.array_equal(cut.r[:40], full.r[at : at + 40])
