"""The safeguard: planted bad updates are reverted, a good one kept, at the issue's noise levels."""

from __future__ import annotations

import numpy as np
import pytest

from optseek.adapt import AdaptLaw, Drive, InputSequence, adapt_drive, own_optimum, start_design
from optseek.adapt.run import REVISIT
from optseek.adapt.safeguard import FALSE_ALARM, Look, no_worse, noise_level, noise_threshold, score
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


def _look(score_: int, raw: int, n: int = 200) -> Look:
    """A seek that leaves the band (by 0.5) until ``raw`` and rests exactly after it: no tail energy."""
    e = np.zeros(n)
    e[:raw] = -0.5
    return Look(score_, raw, e)


@pytest.mark.parametrize("which", ["score", "raw"])
def test_the_accepted_designs_bar_is_its_worst_look(which):
    """Two looks at the accepted design, settling at 5 and 9: an update at 8 clears the bar (9), one at 10 does not.

    A bar taken at the accepted design's best look (5) would revert the update at 8.
    """
    if which == "score":
        accepted = [_look(5, 9), _look(9, 9)]
        ok, bad = _look(8, 9), _look(10, 9)
    else:
        accepted = [_look(9, 5), _look(9, 9)]
        ok, bad = _look(9, 8), _look(9, 10)
    assert no_worse(ok, accepted)
    assert not no_worse(bad, accepted)
    assert no_worse(ok, accepted[::-1])  # the order of the looks does not matter


class _SwappedTruth(Drive):
    """A drive that reports another loop as its truth: its seeks are the real loop's, its evaluation is not."""

    def __init__(self, system, band, other, **kw):
        super().__init__(system, band, **kw)
        self._other = other

    @property
    def truth(self):
        return self._other

    def true_ks(self, ff):
        from optseek.adapt import true_ks

        return true_ks(ff, self._other, self.band)


@pytest.mark.parametrize("law", ["ilc", "inverse", "ident"])
def test_the_safeguard_decides_from_measured_seeks_only(stw, ctx, law):
    """The truth-swap test: the drive reports a different loop as its truth; every decision stays identical.

    Only the evaluation (``ks_by_seek``, the true settle times) may change.  A safeguard or a law that read
    the hidden loop would decide differently on the swapped drive.
    """
    real, other = loop_gain(stw.system, 1.12), loop_gain(stw.system, 0.6)
    kw = {"noise": 0.02, "seed": 11}
    runs = [
        adapt_drive(d, law, ctx, seeks=8, evaluation_seeks=2, optimum=False)
        for d in (Drive(real, stw.band, **kw), _SwappedTruth(real, stw.band, other, **kw))
    ]
    a, b = runs
    assert True in a.accepted_by_seek[1:] and False in a.accepted_by_seek  # updates kept and reverted: decisions
    assert a.accepted_by_seek == b.accepted_by_seek
    assert a.score_by_seek == b.score_by_seek and a.measured_ks_by_seek == b.measured_ks_by_seek
    assert a.measured_before == b.measured_before and a.measured_after == b.measured_after
    assert np.array_equal(a.final.sequence(ctx.window), b.final.sequence(ctx.window))
    assert a.ks_by_seek != b.ks_by_seek  # the swap is seen where it should be: in the evaluation
