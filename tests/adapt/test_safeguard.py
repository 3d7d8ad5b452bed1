"""The safeguard: planted bad updates are reverted, a good one kept, at the issue's noise levels."""

from __future__ import annotations

import numpy as np
import pytest

from optseek.adapt import AdaptLaw, Drive, InputSequence, adapt_drive, own_optimum, start_design
from optseek.adapt.safeguard import (
    BRACKET_MISS,
    FALSE_ALARM,
    LOOK_SIZES,
    LOOKS,
    MAX_LOOKS,
    SIGMA_MISS,
    Evidence,
    Spread,
    decide,
    look_at_least,
    look_at_most,
    noise_level,
    noise_threshold,
    score,
    sigma_bound,
    tied,
)
from optseek.population import loop_gain
from optseek.programs import min_settle_time
from optseek.settle import Band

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
    res = adapt_drive(drive, Planted(ctx, bad), ctx, seeks=6, evaluation_seeks=0, optimum=False)
    assert res.reverted == 5 and res.accepted_by_seek == (True,) + (False,) * 5
    assert set(res.ks_by_seek) == {res.start_ks}
    # Every seek is counted: one per step, the repeats, and nothing the report does not show.
    assert drive.count == res.seeks_total == 6 + sum(res.repeats_by_seek)
    assert all(0 <= n <= 2 * MAX_LOOKS for n in res.repeats_by_seek)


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


def _seeks(stw, ks_true, sigma, n, seed=0):
    """``n`` seeks of an output that leaves the band by 0.3 until ``ks_true`` and rests exactly after it."""
    y = np.ones(200)
    y[:ks_true] = 0.7
    rng = np.random.default_rng(seed)
    return Evidence.of([y + sigma * rng.standard_normal(200) for _ in range(n)])


def test_an_evidence_averages_the_look_sizes_up_to_max_looks(stw):
    # round(2^(k/3)): three sizes per doubling, written out here
    assert LOOK_SIZES[:12] == (1, 2, 3, 4, 5, 6, 8, 10, 13, 16, 20, 25) and LOOK_SIZES[-1] == MAX_LOOKS
    assert LOOKS == len(LOOK_SIZES) == len(set(LOOK_SIZES)) == 28
    for n, used in ((5, 5), (7, 6), (9, 8), (12, 10)):
        ev = _seeks(stw, 5, 0.01, n)
        assert (ev.n, ev.used, ev.full) == (n, used, False)
        # the average read is the first `used` seeks' (what the Bonferroni count covers), not all n
        first = _seeks(stw, 5, 0.01, used)
        np.testing.assert_array_equal(ev.snapshot, first.total / used)
    full = _seeks(stw, 5, 0.01, MAX_LOOKS)
    assert full.full and full.add(np.ones(200)) is full and full.used == MAX_LOOKS
    with pytest.raises(ValueError):
        Evidence().bounds(stw.band, 0.01)


def test_look_at_least_and_at_most_bracket_every_need():
    for x in (0.0, 0.5, 1.0, 1.2, 4.0, 4.01, 7.0, 99.5, 1000.0, 1024.0):
        up = look_at_least(np.array([x]))[0]
        assert up in LOOK_SIZES and up >= x and not any(x <= s < up for s in LOOK_SIZES)
    assert look_at_least(np.array([1024.5, np.inf]))[0] == np.inf and look_at_least(np.array([np.inf]))[0] == np.inf
    for n in range(0, 1100, 7):
        low = look_at_most(n)
        assert (low == 0) if n == 0 else (low in LOOK_SIZES and low <= n and not any(low < s <= n for s in LOOK_SIZES))


def test_noise_free_brackets_are_the_settle_itself(stw):
    assert _seeks(stw, 7, 0.0, 1).bounds(stw.band, 0.0) == (7, 7)


@pytest.mark.parametrize("sigma", NOISES)
def test_the_bracket_holds_the_true_settle_and_narrows_with_seeks(stw, sigma):
    """Over 200 noise draws the bracket never misses (its miss rate is at most BRACKET_MISS); it narrows with n."""
    widths = {}
    for n in (1, 4, 16, 64):
        out = [_seeks(stw, 9, sigma, n, seed=s).bounds(stw.band, sigma) for s in range(200)]
        assert all(lo <= 9 <= hi for lo, hi in out)
        widths[n] = np.mean([hi - lo for lo, hi in out])
    assert widths[64] <= widths[1] and widths[64] <= 1.0  # at 64 seeks the 0.3 excursion is told from the band
    assert BRACKET_MISS < FALSE_ALARM


@pytest.mark.parametrize(
    ("trial", "accepted", "verdict"),
    [(4, 5, "keep"), (5, 5, "keep"), (6, 5, "revert"), (9, 5, "revert")],
)
def test_noise_free_decisions_follow_the_true_settles(stw, trial, accepted, verdict):
    assert decide(_seeks(stw, trial, 0.0, 1), _seeks(stw, accepted, 0.0, 1), stw.band, 0.0) == verdict


def test_a_tie_at_the_samples_is_sought_again_only_when_asked_and_kept_only_when_proved(stw):
    """An update whose lower bound is the accepted design's upper bound cannot be better at the samples: reverted,
    unless the law's model prefers it for every instant (``refine_ties``), which buys seeks, never a keep."""
    sigma = 0.002  # one seek's slack 0.01, wider than the 0.005 between sample 5 and the band's edge
    near = np.ones(200)
    near[:5] = 0.7
    near[5] = 1.045  # inside the band, within the slack of one seek of its edge: bracket (5, 6)
    trial, accepted = Evidence.of([near]), _seeks(stw, 5, 0.0, 1)
    assert trial.bounds(stw.band, sigma) == (5, 6) and accepted.bounds(stw.band, sigma) == (5, 5)
    assert tied(trial, accepted, stw.band, sigma)
    assert decide(trial, accepted, stw.band, sigma) == "revert"
    assert decide(trial, accepted, stw.band, sigma, refine_ties=True) == "repeat_trial"
    # A clearly worse update is reverted whatever the model says; a tie with every seek spent is reverted.
    worse = _seeks(stw, 7, sigma, 1)
    assert not tied(worse, accepted, stw.band, sigma)
    assert decide(worse, accepted, stw.band, sigma, refine_ties=True) == "revert"
    # Sought again, the update's bracket narrows to (5, 5): kept by the samples' proof, as any other.
    many = Evidence.of([near] * 16)
    assert many.bounds(stw.band, sigma) == (5, 5) and not tied(many, accepted, stw.band, sigma)
    assert decide(many, accepted, stw.band, sigma) == "keep"


def test_the_loop_asks_the_law_once_a_step_on_a_tie_and_passes_its_answer_to_the_safeguard(stw, ctx, monkeypatch):
    """The wiring of the tie-break: on a tie the loop asks ``law.prefers`` (once a step), hands its answer to
    ``decide`` as ``refine_ties`` and reports the step in ``refined_by_seek``; a law that never prefers changes
    nothing."""
    from optseek.adapt import make_law, run

    seen: list[bool] = []
    real = run.decide

    def recording(trial, accepted, band, sigma, *, refine_ties=False):
        seen.append(refine_ties)
        return real(trial, accepted, band, sigma, refine_ties=refine_ties)

    monkeypatch.setattr(run, "tied", lambda *a: True)  # every look a tie
    monkeypatch.setattr(run, "decide", recording)
    drive = Drive(loop_gain(stw.system, 1.1), stw.band, noise=0.01, seed=3)
    asked: list[int] = []
    law = make_law("inverse", ctx)
    monkeypatch.setattr(law, "prefers", lambda t, a: asked.append(1) or True)
    out = adapt_drive(drive, law, ctx, seeks=4, evaluation_seeks=0, optimum=False)
    assert seen and all(seen) and len(asked) == sum(out.refined_by_seek) >= 1
    assert len(out.refined_by_seek) == 4 and not out.refined_by_seek[0]  # the first seek runs the start
    seen.clear()
    plain = make_law("inverse", ctx)  # the default prefers: False
    out = adapt_drive(Drive(loop_gain(stw.system, 1.1), stw.band, noise=0.01, seed=3), plain, ctx, seeks=4,
                      evaluation_seeks=0, optimum=False)  # fmt: skip
    assert seen and not any(seen) and not any(out.refined_by_seek)


def test_an_ambiguous_look_is_repeated_on_the_design_with_fewer_seeks_then_reverted(stw):
    sigma = 0.2  # the slack covers the excursion: nothing is proved from few seeks
    t, a = _seeks(stw, 4, sigma, 1, seed=1), _seeks(stw, 5, sigma, 1, seed=2)
    assert decide(t, a, stw.band, sigma) == "repeat_trial"
    assert decide(_seeks(stw, 4, sigma, 2, seed=1), a, stw.band, sigma) == "repeat_accepted"
    full_t, full_a = _seeks(stw, 4, 1.0, MAX_LOOKS, seed=1), _seeks(stw, 5, 1.0, MAX_LOOKS, seed=2)
    assert decide(full_t, a, stw.band, 1.0) == "repeat_accepted"
    assert decide(full_t, full_a, stw.band, 1.0) == "revert"  # never proved: the update is not kept


def test_the_noise_limit_covers_the_estimate_and_tightens_with_data(stw):
    rng = np.random.default_rng(3)
    few = [1.0 + 0.01 * rng.standard_normal(200) for _ in range(2)]
    many = few + [1.0 + 0.01 * rng.standard_normal(200) for _ in range(98)]
    for ys in (few, many):
        assert sigma_bound(ys, stw.band) > noise_level(ys, stw.band)
    assert sigma_bound(many, stw.band) / noise_level(many, stw.band) < sigma_bound(few, stw.band) / noise_level(
        few, stw.band
    )
    assert sigma_bound([], stw.band) == 0.0


def test_an_evidence_keeps_the_running_mean_and_scatter_of_its_seeks():
    rng = np.random.default_rng(4)
    Y = rng.standard_normal((37, 50)) + np.linspace(0, 1, 50)
    ev = Evidence.of(Y)
    assert ev.n == 37 and ev.window == 50 and ev.used == 32
    np.testing.assert_allclose(ev.snapshot, Y[:32].mean(axis=0), rtol=0, atol=1e-12)  # the power-of-two average
    np.testing.assert_allclose(ev.ss, np.sum((Y - Y.mean(axis=0)) ** 2), rtol=1e-12)  # Welford = the batch sum
    assert ev.spread == Spread(ev.ss, 36 * 50)
    with pytest.raises(ValueError, match="samples"):
        ev.add(np.zeros(49))


def test_repeats_read_the_noise_where_a_ringing_tail_fools_the_tails():
    """A lightly damped output still rings in its last quarter: the tails' MAD reads it as noise, the repeats do not."""
    band_sigma, k = 0.01, np.arange(200)
    true = 1.0 + 0.05 * np.exp(-k / 400.0) * np.sin(0.7 * k)  # still ringing at 4 % at the end
    rng = np.random.default_rng(6)
    ys = [true + band_sigma * rng.standard_normal(200) for _ in range(8)]
    band = Band(1.0, 0.05, 0.05)
    spread = Evidence.of(ys).spread
    assert noise_level(ys, band) > 2 * band_sigma  # the ringing counted as noise
    assert noise_level(ys, band, spread) == pytest.approx(band_sigma, rel=0.1)  # 1400 dof: 2 % sd
    assert band_sigma < sigma_bound(ys, band, spread) < 1.15 * band_sigma
    assert noise_level(ys, band, Spread()) == noise_level(ys, band)  # no repeats: the tails


def test_the_repeats_noise_limit_misses_at_its_stated_rate():
    """The chi-square limit falls below the true sigma in SIGMA_MISS of draws (here: 2 repeats of 200 samples)."""
    rng = np.random.default_rng(7)
    draws, dof = 20_000, 200
    ss = np.sum(rng.standard_normal((draws, dof)) ** 2, axis=1)
    below = sum(sigma_bound([], None, Spread(float(v), dof)) < 1.0 for v in ss)
    expected = draws * SIGMA_MISS
    assert abs(below - expected) < 4 * np.sqrt(expected) + 1  # binomial: 4 standard deviations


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


@pytest.mark.parametrize("law", ["ilc", "inverse", "ident", "kernel"])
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
    assert a.repeats_by_seek == b.repeats_by_seek
    assert a.measured_before == b.measured_before and a.measured_after == b.measured_after
    assert np.array_equal(a.final.sequence(ctx.window), b.final.sequence(ctx.window))
    assert a.ks_by_seek != b.ks_by_seek  # the swap is seen where it should be: in the evaluation


def test_the_documented_bracket_z_is_the_bonferroni_quantile():
    """The guide's z = 5.22 (200 samples, 28 sizes) and the 5.04 of the 11 powers of two it replaced."""
    assert noise_threshold(200, LOOKS, BRACKET_MISS) == pytest.approx(5.22, abs=0.005)
    assert noise_threshold(200, 11, BRACKET_MISS) == pytest.approx(5.04, abs=0.005)
