"""optseek.trajectories: the bang-bang family of eqs. (1)-(4)."""

from __future__ import annotations

import numpy as np
import pytest

import optseek
from optseek.errors import TrajectoryError


def test_d1_is_a_two_sample_move():
    np.testing.assert_allclose(optseek.bang_bang(1).samples, [0.0, 0.5, 1.0])


@pytest.mark.parametrize("d", [1, 2, 5, 17, 50])
def test_duration_final_value_and_monotonicity(d):
    yd = optseek.bang_bang(d)
    assert yd.samples.size == 2 * d + 1  # 2d samples of motion after the rest sample
    assert yd.last_change == 2 * d
    assert yd.final == 1.0
    assert np.all(np.diff(yd.samples) >= 0)
    # Eq. (3): the second difference of y_d is the bang-bang acceleration (sign change at d).
    acc = np.diff(np.concatenate([[0.0], yd.samples, [1.0]]), 2)
    assert np.all(acc[:d] >= -1e-15) and np.all(acc[d + 1 :] <= 1e-15)


def test_matches_the_z_transform_of_eq_4():
    d = 3
    # Y_D(z) = (z+1)(sum z^i)^2 / (2 d^2 (z-1) z^(2d-1)): impulse response by polynomial division.
    num = np.convolve([1, 1], np.convolve(np.ones(d), np.ones(d))) / (2 * d * d)
    den = np.convolve([1, -1], np.concatenate([[1.0], np.zeros(2 * d - 1)]))
    imp = np.zeros(2 * d + 1)
    imp[0] = 1.0
    import scipy.signal as sig

    y = sig.lfilter(np.concatenate([np.zeros(len(den) - len(num)), num]), den, imp)
    np.testing.assert_allclose(y, optseek.bang_bang(d).samples, atol=1e-14)


@pytest.mark.parametrize(("d", "td"), [(1, 1), (2, 3), (3, 5)])
def test_trajectory_settle_counts_from_first_change(d, td):
    # d=1: y_d = [0, .5, 1] first moves at k=1 and is in the band from k=2: 1 sample.
    assert optseek.trajectory_settle(optseek.bang_bang(d), optseek.Band.fraction(0.05)) == td


@pytest.mark.parametrize("bad", [0, -1, 1.5, True])
def test_bad_d(bad):
    with pytest.raises(TrajectoryError, match="positive integer"):
        optseek.bang_bang(bad)


def test_must_start_at_rest():
    with pytest.raises(TrajectoryError, match="y_d\\(0\\) must be 0"):
        optseek.Trajectory([0.2, 1.0])
