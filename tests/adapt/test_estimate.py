"""Identification: exact without noise, unbiased with it, and as precise as the Cramer-Rao bound says."""

from __future__ import annotations

import numpy as np
import pytest

from optseek.adapt import Drive, estimate, start_design
from optseek.errors import InputError
from optseek.lti import filter_tf
from optseek.population import loop_gain

TRUE_GAIN = 1.1
SIGMA = 0.01
SEEKS = 3
TRIALS = 40


def _seeks(stw, drive, n):
    ff = start_design(stw)
    return [(ff.sequence(drive.window), drive.seek(ff)) for _ in range(n)]


def test_noise_free_seeks_give_the_true_gain(stw, gain_pop):
    drive = Drive(loop_gain(stw.system, TRUE_GAIN), stw.band, noise=0.0)
    est = estimate(gain_pop, stw, _seeks(stw, drive, 1), regularization=0.0)
    assert est.params["gain"] == pytest.approx(TRUE_GAIN, abs=1e-6)  # the solver's tolerance, not the model's
    assert est.success and est.residual < 1e-8


def test_the_estimate_is_unbiased_and_reaches_the_cramer_rao_bound(stw, gain_pop):
    """Monte Carlo over TRIALS drives of one gain: spread against the CRB, reported std against both.

    For ``y = H_k r + n`` with white noise of std ``sigma``, the CRB on ``k`` is
    ``sigma / ||dy/dk||`` over all seeks' samples.  TRIALS = 40 sample standard deviations scatter by
    ``1 / sqrt(2 * 39) = 11 %``; the tolerances are 3.5 such deviations (40 %), and the mean's
    ``4 sigma / sqrt(TRIALS)``.
    """
    H = loop_gain(stw.system, TRUE_GAIN)
    r = start_design(stw).sequence(200)
    h = 1e-6
    dy = (filter_tf(*_nd(loop_gain(stw.system, TRUE_GAIN + h)), r) - filter_tf(*_nd(H), r)) / h
    crb = SIGMA * stw.band.target / np.sqrt(SEEKS * dy @ dy)
    ests, stds = [], []
    for t in range(TRIALS):
        drive = Drive(H, stw.band, noise=SIGMA, seed=100 + t)
        est = estimate(gain_pop, stw, _seeks(stw, drive, SEEKS))
        ests.append(est.params["gain"])
        stds.append(est.std["gain"])
        assert est.noise == pytest.approx(SIGMA, rel=0.15)  # 600 residuals: sigma-hat within 4 / sqrt(1200)
    ests = np.array(ests)
    assert abs(ests.mean() - TRUE_GAIN) < 4 * crb / np.sqrt(TRIALS)
    assert np.std(ests, ddof=1) == pytest.approx(crb, rel=0.4)
    assert np.median(stds) == pytest.approx(crb, rel=0.15)


def test_more_seeks_shrink_the_reported_spread_as_one_over_sqrt_n(stw, gain_pop):
    drive = Drive(loop_gain(stw.system, 0.9), stw.band, noise=SIGMA, seed=7)
    data = _seeks(stw, drive, 16)
    s1 = estimate(gain_pop, stw, data[:1]).std["gain"]
    s16 = estimate(gain_pop, stw, data).std["gain"]
    assert s16 == pytest.approx(s1 / 4, rel=0.25)  # sigma-hat of 200 vs 3200 residuals differ by a few %


def test_the_estimate_stays_in_the_stated_range(stw, gain_pop):
    drive = Drive(loop_gain(stw.system, 1.4), stw.band, noise=0.0)  # outside [0.85, 1.15]
    est = estimate(gain_pop, stw, _seeks(stw, drive, 1))
    assert est.params["gain"] == pytest.approx(1.15)


@pytest.mark.parametrize(
    "seeks",
    [[], [(np.ones(5), np.ones(4))], [(np.ones(5), np.full(5, np.nan))], [(np.zeros(0), np.zeros(0))]],
)
def test_bad_seeks_are_clear_errors(stw, gain_pop, seeks):
    with pytest.raises(InputError):
        estimate(gain_pop, stw, seeks)


def test_a_negative_regularization_is_a_clear_error(stw, gain_pop):
    with pytest.raises(InputError, match="regularization"):
        estimate(gain_pop, stw, [(np.ones(5), np.ones(5))], regularization=-1)


def _nd(system):
    return system.num, system.den


#: Samples of the short seeks: with one parameter the residual has SHORT - 1 degrees of freedom, and dividing the
#: residual sum of squares by SHORT instead would bias sigma-hat^2 by (SHORT - 1) / SHORT = 0.83.
SHORT = 6
#: Monte Carlo trials: sigma-hat^2 / sigma^2 is chi^2(5) / 5, so its mean scatters by sqrt(2 / 5 / MC) = 0.02.
MC = 1000


def test_the_noise_estimate_is_unbiased_for_its_degrees_of_freedom(stw, gain_pop):
    """Monte Carlo at a small n, where the degrees of freedom matter: E[sigma-hat^2] = sigma^2 within 3.5 scatters.

    No regulariser (it adds rows that are not residuals) and the step's first SHORT samples, which excite the gain.
    """
    H = loop_gain(stw.system, TRUE_GAIN)
    r = np.ones(SHORT)
    clean = filter_tf(*_nd(H), r)
    rng = np.random.default_rng(2026)
    ratios = np.empty(MC)
    for t in range(MC):
        y = clean + SIGMA * stw.band.target * rng.standard_normal(SHORT)
        est = estimate(gain_pop, stw, [(r, y)], regularization=0.0)
        ratios[t] = (est.noise / SIGMA) ** 2
    scatter = np.sqrt(2 / (SHORT - 1) / MC)
    assert abs(ratios.mean() - 1.0) < 3.5 * scatter
