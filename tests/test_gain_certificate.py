"""The loop-gain interval proof against brute force on 10,000 gains (an lfilter simulation written here)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as sig

import optseek
from optseek.errors import InputError
from optseek.gain_certificate import certify_gain_interval
from optseek.inverses.base import sequence_input

GAINS = 10_000


def brute_force_ks(H: optseek.System, r: np.ndarray, gains: np.ndarray, band: optseek.Band) -> np.ndarray:
    """k_s of the input r (held at its last value) on H_k = k H / (1 + (k - 1) H), by lfilter, for every gain.

    Independent of optseek's simulation: H_k's coefficients from the formula, 4000 samples past r.
    """
    num, den = np.asarray(H.num, float), np.asarray(H.den, float)
    pad = np.concatenate([np.zeros(len(den) - len(num)), num])
    u = np.concatenate([r, np.full(4000, r[-1])])
    first = int(np.nonzero(np.abs(u) > 1e-14)[0][0])
    lo, up = band.target - band.below, band.target + band.above
    out = np.empty(gains.size, dtype=int)
    for i, k in enumerate(gains):
        y = sig.lfilter(k * pad, den + (k - 1) * pad, u)
        bad = np.nonzero((y < lo) | (y > up))[0]
        out[i] = bad[-1] + 1 - first
    return out


def _window_r(design, yd) -> np.ndarray:
    return design.apply(yd, 2000, route="tf").r


@pytest.mark.parametrize("case", ["zero_order", "planted"])
def test_the_proof_agrees_with_brute_force(stw, planted, case):
    H, band = stw.system, stw.band
    if case == "zero_order":
        design, yd = optseek.inverses.zero_order(H), optseek.bang_bang(1)
        low, high = 0.85, 1.15
    else:
        design, yd = planted[0], optseek.Trajectory(np.array([0.0, 1.0]))
        low, high = 0.85, 1.0  # the cliff is above 1.05: this part settles
    gains = np.linspace(low, high, GAINS)
    ks = brute_force_ks(H, _window_r(design, yd), gains, band)
    K = int(ks.max())
    proof = certify_gain_interval(H, design, yd, low=low, high=high, ks=K, band=band)
    assert proof.proved, proof
    below = certify_gain_interval(H, design, yd, low=low, high=high, ks=K - 1, band=band)
    assert below.status == "refuted"  # brute force finds gains that settle in K > K - 1
    assert below.counterexample is not None
    g = below.counterexample
    assert brute_force_ks(H, _window_r(design, yd), np.array([g]), band)[0] > K - 1


def test_the_proof_is_refused_across_a_cliff(stw, planted):
    """Every design gain settles in 6; between 1.05 and 1.15 one settles far later: no proof of 6 there."""
    H, band = stw.system, stw.band
    design, res = planted
    yd = optseek.Trajectory(np.array([0.0, 1.0]))
    gains = np.linspace(1.05, 1.15, GAINS)
    ks = brute_force_ks(H, _window_r(design, yd), gains, band)
    assert res.ks == 6 and ks[0] <= 6 and ks[-1] <= 6 and ks.max() > 6  # the plant: a cliff between two members
    proof = certify_gain_interval(H, design, yd, low=1.05, high=1.15, ks=6, band=band)
    assert not proof.proved and proof.status == "refuted"
    assert brute_force_ks(H, _window_r(design, yd), np.array([proof.counterexample]), band)[0] > 6
    full = certify_gain_interval(H, design, yd, low=1.05, high=1.15, ks=int(ks.max()), band=band)
    assert full.proved  # the brute-force worst case itself is provable


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"low": 1.2, "high": 1.1, "ks": 5}, "exceeds"),
        ({"low": -1.0, "high": 1.1, "ks": 5}, "positive gain"),
        ({"low": 0.9, "high": 1.1, "ks": -1}, "non-negative integer"),
        ({"low": 0.9, "high": 1.1, "ks": 5, "max_intervals": 0}, "max_intervals"),
    ],
)
def test_bad_arguments_are_refused(stw, kw, match):
    with pytest.raises(InputError, match=match):
        certify_gain_interval(stw.system, optseek.inverses.zero_order(stw.system), optseek.bang_bang(1), **kw)


#: A slow, lightly damped loop (poles 0.9995 e^(+-i 2 pi / 1200)): its step response overshoots to 1.74 near
#: sample 600, undershoots to 0.45 near 1200 and overshoots again to 1.41 near 1800.
_RHO, _THETA = 0.9995, 2 * np.pi / 1200


def _ringing_loop() -> optseek.System:
    den = np.array([1.0, -2 * _RHO * np.cos(_THETA), _RHO**2])
    return optseek.as_system((np.array([0.0, den.sum()]), den, 1.0))


@pytest.mark.parametrize(
    ("band", "ks", "edge"),
    [
        # the window [400, 656] lies in the first overshoot, well inside [0.8, 6]; the undershoot after it leaves 0.8
        (optseek.Band(1.0, 0.2, 5.0), 400, "lower"),
        # the window [1000, 1256] lies in the undershoot, inside [0.1, 1.2]; the overshoot after it leaves 1.2
        (optseek.Band(1.0, 0.9, 0.2), 1000, "upper"),
    ],
)
def test_the_tail_bound_guards_each_band_edge(band, ks, edge):
    """A claim whose window is in the band but whose tail leaves one edge is never proved.

    The interval is the single gain 1 (no perturbation), so only the tail bound after the window stands between
    the claim and a proof: with that edge's half of the tail check removed, the claim is "proved".
    """
    H = _ringing_loop()
    step = np.array([0.0, 1.0])
    design = sequence_input(H, step[1:], r_final=1.0)
    truth = int(brute_force_ks(H, step[1:], np.array([1.0]), band)[0])
    assert truth > ks + 256  # the output leaves the band after the certificate's window: a false claim
    num = np.r_[np.zeros(len(H.den) - len(H.num)), H.num]
    y = sig.lfilter(num, H.den, np.ones(truth))
    lo, up = band.target - band.below, band.target + band.above
    assert (y[truth - 1] < lo) if edge == "lower" else (y[truth - 1] > up)  # the edge this case is about
    proof = certify_gain_interval(H, design, optseek.Trajectory(step), low=1.0, high=1.0, ks=ks, band=band)
    assert proof.status == "undecided" and not proof.proved
    # Not a loop the proof can never decide: two periods after the true settle sample the symmetric tail bound fits.
    later = truth + 2400
    assert certify_gain_interval(H, design, optseek.Trajectory(step), low=1.0, high=1.0, ks=later, band=band).proved
