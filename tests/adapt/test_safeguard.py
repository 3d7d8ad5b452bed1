"""The safeguard: planted bad updates are reverted, a good one kept, at the issue's noise levels."""

from __future__ import annotations

import numpy as np
import pytest

from optseek.adapt import AdaptLaw, Drive, InputSequence, adapt_drive, own_optimum, start_design
from optseek.adapt.run import REVISIT
from optseek.adapt.safeguard import FALSE_ALARM, noise_level, noise_threshold, score
from optseek.population import loop_gain
from optseek.programs import min_settle_time

NOISES = (0.01, 0.03)


class Planted(AdaptLaw):
    """Proposes one fixed update every time (not registered: a test double)."""

    name = "planted"

    def __init__(self, ctx, update):
        super().__init__(ctx)
        self.update = update

    def propose(self, history, accepted):
        return self.update


def _bad_updates(stw):
    r = start_design(stw).sequence(200)
    overshoot = InputSequence(np.concatenate([1.6 * r[:6], r[6:]]), 1.0)
    drift = r.copy()
    drift[20:150] += 0.07  # the output sits ~7 % off for a hundred samples: true k_s ~ 150
    return {"overshoot": overshoot, "drift": InputSequence(drift, 1.0)}


@pytest.mark.parametrize("noise", NOISES)
@pytest.mark.parametrize("kind", ["overshoot", "drift"])
def test_a_planted_bad_update_is_always_reverted(stw, ctx, noise, kind):
    bad = _bad_updates(stw)[kind]
    H = loop_gain(stw.system, 1.05)
    drive = Drive(H, stw.band, noise=noise, seed=11)
    assert drive.true_ks(bad) > drive.true_ks(start_design(stw)) + 5  # it is bad, by the core metric
    res = adapt_drive(drive, Planted(ctx, bad), ctx, seeks=12, evaluation_seeks=0, optimum=False)
    assert res.reverted == _proposals_when_all_rejected(12)
    assert set(res.ks_by_seek) == {res.start_ks}


def _proposals_when_all_rejected(seeks):
    """Seek 1 is the start; after REVISIT rejections in a row one seek repeats the accepted design."""
    proposals = streak = 0
    for _ in range(seeks - 1):
        if streak >= REVISIT:
            streak = 0
        else:
            proposals, streak = proposals + 1, streak + 1
    return proposals


@pytest.mark.parametrize("noise", NOISES)
def test_a_good_update_is_kept(stw, ctx, noise):
    H = loop_gain(stw.system, 0.9)
    best = min_settle_time(H, band=stw.band, r_max=2.0, horizon=100, band_margin=0.5, sensitivity_gains=None)
    good = InputSequence(best.r, best.r_ss)
    drive = Drive(H, stw.band, noise=noise, seed=2)
    assert drive.true_ks(good) < drive.true_ks(start_design(stw))
    res = adapt_drive(drive, Planted(ctx, good), ctx, seeks=4, evaluation_seeks=0, optimum=False)
    assert res.final is good and res.final_ks == drive.true_ks(good)
    assert own_optimum(ctx, H) <= res.final_ks


@pytest.mark.parametrize("sigma", [0.003, 0.01, 0.03])
def test_the_noise_estimate_recovers_sigma(stw, sigma):
    drive = Drive(stw.system, stw.band, noise=sigma, seed=5)
    ys = [drive.seek(start_design(stw)) for _ in range(5)]
    # 5 tails of 50 samples, MAD estimator (efficiency 37 %): relative sd ~ 1 / sqrt(0.37 * 250) = 10 %.
    assert noise_level(ys, stw.band) == pytest.approx(sigma, rel=0.35)


def test_pure_noise_leaves_z_sigma_at_the_stated_rate():
    """A window of white noise leaves +-z sigma in FALSE_ALARM of the seeks (Bonferroni is tight here)."""
    rng = np.random.default_rng(0)
    seeks, window = 20_000, 200
    z = noise_threshold(window)
    hits = int(np.sum(np.max(np.abs(rng.standard_normal((seeks, window))), axis=1) > z))
    expected = seeks * (1 - (1 - FALSE_ALARM / window) ** window)
    assert abs(hits - expected) < 4 * np.sqrt(expected)  # binomial: 4 standard deviations


def test_the_widened_band_ignores_noise_on_a_resting_output(stw):
    rng = np.random.default_rng(1)
    sigma = 0.03
    assert max(score(1.0 + sigma * rng.standard_normal(200), stw.band, sigma) for _ in range(200)) <= 1
