"""Inverses against independent answers: closed-form series and a frequency-domain two-sided inverse.

* Taylor coefficients (Method 8) of ``1/B_n`` against partial fractions.
* The bounded noncausal input of eq. (36) (Methods 3-5) against the inverse
  FFT of ``Y_d(e^jw) A(e^jw) / (e^{jwp} B(e^jw))`` on a long circular
  window: a second algorithm that shares nothing with the H_s / H_u split.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as sig

import optseek
from optseek import inverses as inv
from optseek.inverses.series import taylor_coefficients

#: Circular window of the FFT route; the two-sided inverse decays like |z|^-|k| on both sides.
NFFT = 1 << 14


def series_two_real_zeros(a: float, b: float, order: int) -> np.ndarray:
    """``1/((z-a)(z-b)) = sum alpha_i z^i``: ``alpha_i = (b^-(i+1) - a^-(i+1)) / (a - b)`` (partial fractions)."""
    i = np.arange(order + 1)
    return (b ** -(i + 1.0) - a ** -(i + 1.0)) / (a - b)


@pytest.mark.parametrize(("a", "b"), [(1.5, 3.0), (-2.0, 1.3), (1.25, -4.0), (10.0, 1.02)])
def test_taylor_coefficients_match_partial_fractions(a, b):
    got = taylor_coefficients(np.poly([a, b]), 12)
    np.testing.assert_allclose(got, series_two_real_zeros(a, b, 12), rtol=1e-12, atol=0)


@pytest.mark.parametrize("c", [1.3, -2.5, 7.0])
def test_taylor_coefficients_single_real_zero(c):
    # 1/(z - c) = -sum z^i / c^(i+1)
    got = taylor_coefficients(np.poly([c]), 8)
    np.testing.assert_allclose(got, -(c ** -(np.arange(9) + 1.0)), rtol=1e-13)


def test_taylor_coefficients_complex_pair():
    z = 1.6 * np.exp(0.7j)
    # 1/((x - z)(x - z*)) = 2 Re[ 1/(z - z*) * (-z^-(i+1)) ] summed: partial fractions over the conjugate pair.
    i = np.arange(10)
    expected = np.real(-(z ** -(i + 1.0)) / (z - np.conj(z)) - (np.conj(z) ** -(i + 1.0)) / (np.conj(z) - z))
    np.testing.assert_allclose(taylor_coefficients(np.real(np.poly([z, np.conj(z)])), 9), expected, rtol=1e-12)


def two_sided_inverse(H: optseek.System, yd: optseek.Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """``r(k)`` of the bounded inverse ``z^-p H^-1 y_d`` on ``k in [-NFFT/2, NFFT/2)``, by FFT.

    The increments ``dy_d`` have finite support, so ``dr = z^-p H^-1 dy_d`` decays
    both ways and its circular convolution is exact to rounding; ``r`` is its
    running sum from the far left.
    """
    p = H.relative_degree
    dyd = np.zeros(NFFT)
    s = yd.samples
    dyd[: s.size - 1] = np.diff(s)  # dy_d(k) at k = 1 .. K stored at index k - 1
    z = np.exp(2j * np.pi * np.fft.fftfreq(NFFT))
    Q = np.polyval(H.den, z) / (z**p * np.polyval(H.num, z))
    dr = np.real(np.fft.ifft(np.fft.fft(dyd) * Q))  # index j <-> k = j + 1 (circular)
    k = np.arange(NFFT) + 1
    k = np.where(k > NFFT // 2, k - NFFT, k)
    order = np.argsort(k)
    return k[order], np.cumsum(dr[order])


@pytest.fixture(scope="module", params=[1, 4])
def fft_ref(request, stw):
    yd = optseek.bang_bang(request.param)
    return yd, *two_sided_inverse(stw.system, yd)


def _on(k_ref: np.ndarray, r_ref: np.ndarray, k: np.ndarray) -> np.ndarray:
    return r_ref[np.searchsorted(k_ref, k)]


@pytest.mark.parametrize("k0", [0, 1, 2, 5])
def test_preact_truncated_keeps_the_k0_samples_before_the_seek(stw, fft_ref, k0):
    yd, k_ref, r_ref = fft_ref
    res = optseek.simulate(stw.system, inv.preact_truncated(stw.system, k0=k0), yd)
    assert res.k[0] == min(1 - k0, 0)
    want = np.where(res.k >= 1 - k0, _on(k_ref, r_ref, res.k), 0.0)
    np.testing.assert_allclose(res.r, want, atol=1e-9)
    # Settle time of that very input by brute-force filtering, counted from its first change.
    expected = brute_ks(stw.system, res.r, res.k)
    assert res.ks == expected


def test_x0_zero_applies_gamma_at_k0(stw, fft_ref):
    yd, k_ref, r_ref = fft_ref
    res = optseek.simulate(stw.system, inv.x0_zero(stw.system, gamma="own_sample"), yd)
    assert res.k_first == 0  # gamma = r(0) of the two-sided inverse is the first change
    np.testing.assert_allclose(res.r, np.where(res.k >= 0, _on(k_ref, r_ref, res.k), 0.0), atol=1e-9)


def test_preact_infinite_is_the_two_sided_inverse(stw, fft_ref):
    yd, k_ref, r_ref = fft_ref
    res = optseek.simulate(stw.system, inv.preact_infinite(stw.system), yd)
    np.testing.assert_allclose(res.r, _on(k_ref, r_ref, res.k), atol=1e-9)


def brute_ks(H: optseek.System, r: np.ndarray, k: np.ndarray, extra: int = 5000) -> int:
    """``k_s`` of the loop input ``r`` on window ``k`` (held after), by ``scipy.signal.lfilter``."""
    b = np.concatenate([np.zeros(len(H.den) - len(H.num)), H.num])
    y = sig.lfilter(b, H.den, np.concatenate([r, np.full(extra, r[-1])]))
    band = optseek.Band.fraction(0.05)
    out = np.nonzero(~band.inside(y))[0]
    first = int(np.nonzero(np.abs(r) > 1e-14)[0][0])
    return int(out[-1] + 1 - first)


@pytest.mark.parametrize("p", [0, 1, 3])
@pytest.mark.parametrize("d", [1, 3])
def test_exact_inverse_settles_p_samples_after_the_trajectory(p, d):
    """Method 1 makes y(k) = y_d(k - p) (eq. 23), so k_s = p + t_d, with t_d read off the samples of y_d."""
    num = np.real(np.poly([1.3, 0.2]))
    den = np.real(np.poly([0.5, -0.3, *([0.1] * 0), *np.linspace(0.05, 0.15, p)]))
    H = optseek.System(num, den, 1.0).normalized()
    assert H.relative_degree == p
    yd = optseek.bang_bang(d)
    s = yd.samples
    outside = np.nonzero(np.abs(s - 1.0) > 0.05)[0]
    t_d = int(outside[-1] + 1) - 1  # y_d first moves at k = 1
    res = optseek.simulate(H, inv.exact(H, warn=False), yd)
    assert res.k_first == 1 and res.ks == p + t_d
