"""optseek.settle: the band rule and the infinite-horizon certificate."""

from __future__ import annotations

import numpy as np
import pytest

import optseek
from optseek.errors import BandError, SettleError
from optseek.inverses.base import passthrough
from optseek.settle import Band, certify_tail, settle_sample

STEP = optseek.Trajectory(np.array([0.0, 1.0]))


def first_order_ks(a: float, width: float) -> int:
    """Known answer: H = (1-a)/(z-a) driven by a step at k=1 gives y(k) = 1 - a^(k-1) for k >= 1."""
    # y enters the band when a^(k-1) <= width; counted from the input's first change (k = 1).
    return int(np.ceil(np.log(width) / np.log(a)))


@pytest.mark.parametrize(("a", "width"), [(0.5, 0.05), (0.8, 0.05), (0.9, 0.02), (0.95, 0.1), (0.99, 0.05)])
def test_known_answers_first_order(a, width):
    H = optseek.System([1 - a], [1, -a], 1.0)
    res = optseek.simulate(H, passthrough(H), STEP, band=Band.fraction(width))
    assert res.ks == first_order_ks(a, width)
    assert res.certificate.holds


def test_exit_after_the_window_is_found():
    # A lightly damped mode re-crosses the band long after a naive window would end:
    # y = 1 - 0.9^k + 0.049 * 0.999^k cos(...) hovers near the edge for hundreds of samples.
    poles = [0.9, 0.9995 * np.exp(0.3j), 0.9995 * np.exp(-0.3j)]
    den = np.real(np.poly(poles))
    num = np.polymul([1.0], [1.0, -0.2])  # any zero; normalize DC
    H = optseek.System(num, den, 1.0).normalized()
    res = optseek.simulate(H, passthrough(H), STEP)
    y = res.y
    inside = Band.fraction(0.05).inside(y)
    # Everything after the settle sample is inside, and the sample before is outside.
    i = res.k_settle - res.k[0]
    assert inside[i:].all() and not inside[i - 1]
    assert res.k_settle > 500  # far beyond the first window of 64 samples


def test_settle_sample_edges():
    band = Band.fraction(0.05)
    assert settle_sample(np.array([0.0, 0.96, 1.04, 1.0]), band) == 1
    assert settle_sample(np.array([0.0, 0.96, 1.06]), band) == 3
    assert settle_sample(np.array([1.0, 1.0]), band) == 0


def test_steady_state_outside_band_never_settles():
    A = np.array([[0.5]])
    with pytest.raises(SettleError, match="outside the band"):
        certify_tail(A, np.array([[1.0]]), np.array([1.0]), np.array([0.0]), 0.9, Band.fraction(0.05), 0)


def test_certificate_bound_really_bounds_the_future():
    rng = np.random.default_rng(0)
    A = np.diag([0.9, -0.5, 0.95])
    A[0, 1] = 3.0  # non-normal: transient growth
    C = rng.normal(size=(1, 3))
    e = rng.normal(size=3) * 1e-3
    cert = certify_tail(A, C, e, np.zeros(3), 1.0, Band.fraction(0.05), 0)
    x = np.linalg.matrix_power(A, cert.horizon) @ e
    worst = max(abs(float(C[0] @ np.linalg.matrix_power(A, j) @ x)) for j in range(2000))
    assert worst <= cert.bound
    assert cert.holds


def test_band_validation():
    with pytest.raises(ValueError, match="positive"):
        Band.fraction(0.0)
    with pytest.raises(ValueError, match="non-negative"):
        Band(1.0, -0.1, 0.1)


@pytest.mark.parametrize(
    ("band", "y", "inside"),
    [
        # Asymmetric band [0.98, 1.1]: hand-computed edges.
        (Band(1.0, 0.02, 0.1), 1.08, True),
        (Band(1.0, 0.02, 0.1), 1.1, True),
        (Band(1.0, 0.02, 0.1), 1.1001, False),
        (Band(1.0, 0.02, 0.1), 0.98, True),
        (Band(1.0, 0.02, 0.1), 0.9799, False),
        (Band(1.0, 0.1, 0.02), 1.05, False),
        (Band(1.0, 0.1, 0.02), 0.91, True),
        # Exact edges count as inside, and so does a sample within BAND_ATOL of one.
        (Band.fraction(0.05), 0.95, True),
        (Band.fraction(0.05), 1.05, True),
        (Band.fraction(0.05), 1.05 + 5e-13, True),
        (Band.fraction(0.05), 0.95 - 5e-13, True),
        (Band.fraction(0.05), 1.05 + 1e-9, False),
        (Band.fraction(0.05), 0.95 - 1e-9, False),
        (Band(-2.0, 0.1, 0.3), -1.7, True),
        (Band(-2.0, 0.1, 0.3), -2.1, True),
        (Band(-2.0, 0.1, 0.3), -2.2, False),
    ],
)
def test_band_edges(band, y, inside):
    assert bool(band.inside(np.array([y]))[0]) is inside


def test_band_margin_uses_each_side():
    band = Band(1.0, 0.02, 0.1)
    assert band.margin(1.08) == pytest.approx(0.02)  # 1.1 - 1.08
    assert band.margin(0.99) == pytest.approx(0.01)  # 0.99 - 0.98
    np.testing.assert_allclose(band.margin_array(np.array([1.08, 0.99, 1.2])), [0.02, 0.01, -0.1])


def test_settle_sample_on_an_asymmetric_band():
    band = Band(1.0, 0.02, 0.1)
    y = np.array([0.0, 1.09, 0.97, 1.095, 1.0])
    assert settle_sample(y, band) == 3  # 0.97 < 0.98 is the last sample outside


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"below": -1.0}, "non-negative"),
        ({"below": 0.0, "above": 0.0}, "zero width"),
        ({"below": 1.0}, "contains the start"),
        ({"below": 1.5}, "contains the start"),
        ({"target": 0.0}, "non-zero step"),
        ({"target": float("nan")}, "finite"),
        ({"above": "wide"}, "real number"),
        ({"target": -1.0, "above": 1.2}, "contains the start"),
    ],
)
def test_bad_bands_are_clear_errors(kwargs, match):
    with pytest.raises(BandError, match=match):
        Band(**kwargs)


@pytest.mark.parametrize("width", [1.0, 1.5, 0.0, -0.1, float("inf"), float("nan")])
def test_band_fraction_must_be_below_the_step(width):
    with pytest.raises(BandError):
        Band.fraction(width)


def test_simulate_takes_a_half_width(stw):
    res = optseek.simulate(stw.system, passthrough(stw.system), STEP, band=0.05)
    assert res.band == Band.fraction(0.05)
