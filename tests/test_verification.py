"""Designs verified over the stated range: the search finds cliffs between members; results hold at the edges."""

from __future__ import annotations

import numpy as np
import pytest

import optseek
from optseek.errors import InputError
from optseek.inverses.base import sequence_input
from optseek.population import LoopGainPopulation
from optseek.verification import verify_design

from .test_gain_certificate import GAINS, brute_force_ks

STEP = optseek.Trajectory(np.array([0.0, 1.0]))


@pytest.fixture(scope="module")
def stw_pop():
    return LoopGainPopulation(low=0.85, high=1.15, count=200, seed=5)


def _as_filter(stw, design):
    """The planted input as an FIR filter of the step: taps = the input's increments, den = z^(taps - 1)."""
    from optseek.fixed_order.result import filter_inverse

    r = np.r_[design.r, design.r_final]
    taps = np.diff(np.r_[0.0, r])
    taps = taps[: int(np.nonzero(np.abs(taps) > 1e-8)[0][-1]) + 1]  # the increments that matter: a shorter filter
    den = np.r_[1.0, np.zeros(taps.size - 1)]
    return filter_inverse(stw.system, taps, den, kp=taps.size - 1, options={})


@pytest.mark.parametrize("kind", ["input", "filter"])
def test_the_search_finds_a_cliff_between_two_members(stw, planted, kind):
    design = planted[0] if kind == "input" else _as_filter(stw, planted[0])
    # One member and the two vertices all settle in 6; a gain near 1.096 does not (see test_gain_certificate).
    pop = LoopGainPopulation(low=1.05, high=1.15, count=1, seed=9)  # its member: gain 1.0766
    sampled = verify_design(stw, pop, design, STEP, grid=0, search=False, certify=False)
    assert sampled.worst_ks == 6
    found = verify_design(stw, pop, design, STEP, grid=0, search=True, certify=False)
    assert found.searched.worst_ks > 6 and found.worst_ks == found.searched.worst_ks
    g = found.worst_point["gain"]
    r = design.apply(STEP, 2000, route="tf").r
    assert brute_force_ks(stw.system, r, np.array([g]), stw.band)[0] == found.worst_ks
    proved = verify_design(stw, pop, design, STEP, grid=0, search=False, certify=True)
    assert proved.worst_ks > 6  # the certificate's counterexample joins the checked points
    assert proved.guarantee in ("certified", "sampled")


def _brute_worst(stw, design, yd, low=0.85, high=1.15):
    r = design.apply(yd, 2000, route="tf").r
    return int(brute_force_ks(stw.system, r, np.linspace(low, high, GAINS), stw.band).max())


@pytest.fixture(scope="module")
def filters(stw, stw_pop):
    """The order-8 LP filter over the STW population, without and with |r| <= 2."""
    return {r: optseek.design_inverse(stw, stw_pop, order=8, method="lp", r_max=r) for r in (None, 2.0)}


@pytest.mark.parametrize(("r_max", "target"), [(None, 7), (2.0, 10)])
def test_the_order_8_filter_holds_on_every_gain(stw, filters, r_max, target):
    fo = filters[r_max]
    assert fo.success and fo.guarantee == "certified"
    assert fo.worst_ks <= target  # issue: <= 7 for every gain of [0.85, 1.15], <= 10 with |r| <= 2
    assert fo.verified_on.certificate.proved and fo.verified_on.certificate.ks == fo.worst_ks
    # The reported worst case is the whole set's, not the design set's: brute force on 10,000 gains.
    assert _brute_worst(stw, fo.inverse, optseek.bang_bang(1)) == fo.worst_ks
    assert fo.worst_ks >= fo.design_ks
    # The verified worst case meets the target exactly: the design set and the verification set agree.
    assert fo.worst_ks == fo.k_target and fo.agree and fo.note == ""
    d = fo.to_dict()
    assert d["verified_on"]["vertices"]["count"] == 2 and d["guarantee"] == "certified"
    # The closed-form inverses over the same certified interval.
    zo = _brute_worst(stw, optseek.inverses.zero_order(stw.system), optseek.bang_bang(1))
    assert fo.closed_form_worst["zero_order"] == zo


def test_the_robust_program_is_certified_over_the_interval(stw, stw_pop):
    from optseek.programs import robust_settle_time

    res = robust_settle_time(stw, stw_pop, r_max=2.0, horizon=200, sensitivity_gains=None)
    v = res.verification
    assert v.guarantee == "certified" and v.worst_ks <= 8  # issue: an honest certified worst case <= 8
    assert _brute_worst(stw, sequence_input(stw.system, res.r, r_final=res.r_ss), STEP) == v.worst_ks
    assert v.verified_on.members.count == 200 and v.verified_on.vertices.count == 2


def test_bad_arguments(stw, stw_pop):
    inv = optseek.inverses.zero_order(stw.system)
    with pytest.raises(InputError, match="population must be a Population"):
        verify_design(stw, [stw.system], inv, STEP)
    with pytest.raises(InputError, match="grid must be a non-negative integer"):
        verify_design(stw, stw_pop, inv, STEP, grid=-2)
    with pytest.raises(InputError, match="design must be an optseek Inverse"):
        verify_design(stw, stw_pop, np.ones(3), STEP)


def test_an_unconverged_design_reports_the_whole_sets_worst_case(stw, stw_pop):
    """One round on the nominal model and one member: the design set says little; the report must say more."""
    fo = optseek.design_inverse(
        stw, stw_pop, order=8, method="lp", vertices=False, design_members=1, max_rounds=1, search=False
    )
    assert fo.success and not fo.agree
    assert fo.worst_ks > fo.design_ks  # the design set's value is never reported in the set's place
    assert fo.guarantee == "certified"
    assert fo.worst_ks == _brute_worst(stw, fo.inverse, optseek.bang_bang(1))


def _readme_table() -> dict[str, str]:
    from .guide import text as guide_text

    text = guide_text()
    start = text.index("| design | worst `k_s` over [0.85, 1.15] | guarantee |")
    rows = text[start:].split("\n\n")[0].splitlines()[2:]
    return {r.split("|")[1].strip(): r.split("|")[2].strip() for r in rows}


def test_the_readme_table_of_certified_worst_cases(stw, stw_pop, filters):
    """Every cell of the README's STW table, computed, certified, and equal to a 10,000-gain brute force."""
    from optseek.programs import min_settle_time, robust_settle_time

    table = _readme_table()
    got: dict[str, str] = {}
    for label, r_max in (("`design-inverse --order 8 --method lp`", None), ("the same with `--r-max 2`", 2.0)):
        fo = filters[r_max]
        assert fo.guarantee == "certified"
        assert _brute_worst(stw, fo.inverse, optseek.bang_bang(1)) == fo.worst_ks
        got[label] = str(fo.worst_ks)
    rows = (
        ("`min-ks --population ... --r-max 2 --horizon 200` (one input)", {"r_max": 2.0, "horizon": 200}),
        ("`min-ks --population ...` (no `r_max`, defaults)", {}),
    )
    for label, kw in rows:
        res = robust_settle_time(stw, stw_pop, sensitivity_gains=None, **kw)
        v = res.verification
        assert v.guarantee == "certified" and v.agree
        assert _brute_worst(stw, sequence_input(stw.system, res.r, r_final=res.r_ss), STEP) == v.worst_ks
        got[label] = str(v.worst_ks)
    nominal = min_settle_time(stw.system, r_max=2.0, sensitivity_gains=None)
    inp = sequence_input(stw.system, nominal.r, r_final=nominal.r_ss)
    von = verify_design(stw, stw_pop, inp, STEP)
    assert von.guarantee == "certified" and _brute_worst(stw, inp, STEP) == von.worst_ks
    got["the nominal `min-ks --r-max 2` optimum (4 samples nominally)"] = str(von.worst_ks)
    closed = filters[None].closed_form_worst
    got["zero-order, ZPETC, ZMETC, Taylor(1), H∞ (nominal closed forms)"] = ", ".join(str(v) for v in closed.values())
    assert {k: table[k] for k in got} == got


def test_the_search_starts_from_the_tied_points_closest_to_the_band_edge(stw, planted):
    """Members tied at the worst k_s are ranked by their band margin after it, not taken in the order drawn."""
    from optseek.adversarial import _starts, violation

    pop = LoopGainPopulation(low=0.85, high=1.15, count=30, seed=6)
    members = pop.members(stw)
    ks = [violation(m, planted[0], [STEP], [stw.band], 0)[0] for m in members]
    K = max(ks)
    tied = [i for i, k in enumerate(ks) if k == K]
    margins = {i: violation(members[i], planted[0], [STEP], [stw.band], K)[1] for i in tied}
    best = max(tied, key=margins.__getitem__)
    assert len(tied) > 1 and best != tied[0]  # drawn order would start elsewhere

    def score(m, k):
        return violation(m, planted[0], [STEP], [stw.band], k)

    picked = _starts(list(zip(members, ks, strict=True)), ks, K, 1, score)
    assert list(picked) == [best]


def test_an_undecided_proof_is_never_reported_as_certified(stw, monkeypatch):
    """The loop-gain proof with one interval to spend cannot decide [0.7, 1.3]: the guarantee stays "sampled".

    An "undecided" proof is not a refutation either; reporting it as certified (anything but "refuted" taken as
    proved) is the defect this guards against.
    """
    import functools

    from optseek import verification

    inv = optseek.inverses.zero_order(stw.system)
    wide = LoopGainPopulation(low=0.7, high=1.3, count=20, seed=5)  # its proof splits the interval (3 examined)
    full = verify_design(stw, wide, inv, optseek.bang_bang(1), grid=8, search=False)
    assert full.guarantee == "certified" and full.certificate.proved and full.certificate.intervals > 1
    monkeypatch.setattr(
        verification, "certify_gain_interval", functools.partial(verification.certify_gain_interval, max_intervals=1)
    )
    short = verify_design(stw, wide, inv, optseek.bang_bang(1), grid=8, search=False)
    assert short.certificate.status == "undecided" and not short.certificate.proved
    assert short.guarantee == "sampled"
    assert "proved" not in short.checked
    assert short.to_dict()["guarantee"] == "sampled"
