"""The ILC's convergence condition, brute-forced; and the safeguard holding a drive where it fails."""

from __future__ import annotations

import numpy as np
import pytest

from optseek.adapt import AdaptContext, Drive, adapt_drive
from optseek.adapt.ilc import REST_PENALTY, STEP_PENALTY, contraction, lifted, settle_weight, spectral_radius
from optseek.population import LoopGainPopulation, loop_gain

WINDOW, INPUTS, TARGET = 200, 30, 4
# Loop gains where the norm condition holds, where only the spectral radius does, and where both fail.
HOLDS, RADIUS_ONLY, FAILS = 1.15, 1.5, 2.0
ITERATIONS = 400


def _update(G0, w, s, rho, r_ss):
    """The unconstrained norm-optimal update as a map ``r -> r + D(r)`` on a drive with lifted model ``G``."""
    sw = np.sqrt(w)
    M = G0.shape[1]
    A = np.vstack([sw[:, None] * G0, np.sqrt(s) * np.eye(M), np.sqrt(rho) * np.eye(M)])

    def step(G, r):
        e = 1.0 - G @ r
        b = np.concatenate([sw * e, np.zeros(M), -np.sqrt(rho) * (r - r_ss)])
        return r + np.linalg.lstsq(A, b, rcond=None)[0]

    return step


@pytest.mark.parametrize(
    ("gain", "norm_below_one", "converges"),
    [(1.0, True, True), (HOLDS, True, True), (RADIUS_ONLY, False, True), (FAILS, False, False)],
)
def test_the_conditions_predict_what_brute_force_iteration_does(stw, gain, norm_below_one, converges):
    """Iterate the update from two inputs: their distance shrinks iff the spectral radius is below 1.

    The Q-norm condition is sufficient: below 1, the iteration converges; above it, it may still.
    """
    G0 = lifted(stw.system, WINDOW, INPUTS)
    G = lifted(loop_gain(stw.system, gain), WINDOW, INPUTS)
    w = settle_weight(np.zeros(WINDOW), TARGET, 0.05)
    assert (contraction(G0, G, w, s=STEP_PENALTY, rho=REST_PENALTY) < 1) is norm_below_one
    assert (spectral_radius(G0, G, w, s=STEP_PENALTY, rho=REST_PENALTY) < 1) is converges
    step = _update(G0, w, STEP_PENALTY, REST_PENALTY, 1.0)
    rng = np.random.default_rng(0)
    a, b = rng.normal(1, 0.3, INPUTS), rng.normal(1, 0.3, INPUTS)
    d0 = np.linalg.norm(a - b)
    for _ in range(ITERATIONS):
        a, b = step(G, a), step(G, b)
    ratio = np.linalg.norm(a - b) / d0
    if converges:
        assert ratio < 1.0
    else:
        assert ratio > 1e6  # radius 1.9: grows by orders of magnitude in 400 steps


def test_the_safeguard_holds_a_drive_where_the_ilc_diverges(stw):
    """On the FAILS drive the raw ILC diverges (above); under the safeguard the drive never gets worse."""
    pop = LoopGainPopulation(low=0.85, high=2.1, count=4, seed=2)
    ctx = AdaptContext(stw, pop, stw.band, r_max=2.0)
    drive = Drive(loop_gain(stw.system, FAILS), stw.band, noise=0.002, seed=3)
    res = adapt_drive(drive, "ilc", ctx, seeks=12, evaluation_seeks=0, optimum=False)
    assert all(k is not None and k <= res.start_ks for k in res.ks_by_seek)
    assert res.final_ks <= res.start_ks
    assert res.reverted > 0  # it did propose updates, and the safeguard turned them down


def test_bad_ilc_options_are_clear_errors(ctx):
    from optseek.adapt import make_law
    from optseek.errors import InputError

    for kw in ({"s": -1.0}, {"rho": float("nan")}, {"s": 0.0, "rho": 0.0}, {"gain": 2}):
        with pytest.raises(InputError):
            make_law("ilc", ctx, **kw)


@pytest.mark.parametrize("law", ["ilc", "inverse"])
def test_the_ilc_learns_from_the_average_of_the_repeats(stw, ctx, gain_pop, law):
    """At 3 % noise one seek's error is mostly noise; the accepted design's averaged seeks are not.

    Member 16 (the README table's noise seed 5) starts at 14 against an own optimum of 4.  Learning
    from the last seek alone, ``ilc`` ends 3 above the optimum and ``inverse`` 2; from the average
    both end within 1 in 10 seeks.
    """
    drive = Drive.of(gain_pop, stw, 16, band=stw.band, noise=0.03, seed=5)
    res = adapt_drive(drive, law, ctx, seeks=10, evaluation_seeks=0)
    assert res.start_ks >= 10 and res.gap is not None and res.gap <= 1
