"""SettleProblem: min_settle_time's keywords checked once, each by one check with one message."""

from __future__ import annotations

import time

import pytest

from optseek.errors import ProgramError
from optseek.population import LoopGainPopulation
from optseek.programs import SettleProgram, min_settle_time, robust_settle_time
from optseek.programs.minimum import set_settle_time
from optseek.programs.problem import SettleProblem

BAD = [
    ({"r_max": -1.0}, "r_max must be a positive, finite number"),
    ({"slew_max": float("nan")}, "slew_max must be a positive, finite number"),
    ({"horizon": 0}, "the horizon M must be a positive integer"),
    ({"objective": "fast"}, "unknown objective 'fast'"),
    ({"rest": "loose"}, "unknown rest condition 'loose'"),
    ({"band_margin": 1.5}, "band_margin must be a fraction in"),
    ({"time_limit": -2}, "time_limit must be a positive number of seconds"),
    ({"max_window": 4}, "max_window must be an integer >= 16"),
    ({"incumbent": -3}, "incumbent must be True, False or a non-negative int"),
    ({"sensitivity_gains": [-2.0]}, "a sensitivity gain change must be a finite number > -1"),
]


@pytest.mark.parametrize(("kw", "message"), BAD, ids=[next(iter(k)) for k, _ in BAD])
def test_one_message_per_parameter_wherever_it_is_given(stw, kw, message):
    with pytest.raises(ProgramError, match=message) as direct:
        SettleProblem.create(stw.system, **kw)
    with pytest.raises(ProgramError) as front:
        min_settle_time(stw.system, **kw)
    assert str(front.value) == str(direct.value)


@pytest.mark.parametrize(("kw", "message"), BAD[:4], ids=[next(iter(k)) for k, _ in BAD[:4]])
def test_the_compiled_program_says_the_same(stw, kw, message):
    """The program object checks a probe's bounds and its spec with the same functions."""
    name = next(iter(kw))
    with pytest.raises(ProgramError, match=message):
        if name in ("r_max", "slew_max"):
            SettleProgram(stw.system, horizon=40).probe(3, **kw)
        else:
            SettleProgram(stw.system, **kw)


def test_the_robust_program_refuses_a_bad_option_before_any_round(stw):
    t0 = time.perf_counter()
    with pytest.raises(ProgramError, match="r_max must be a positive"):
        robust_settle_time(stw.system, LoopGainPopulation(count=20), nominal=stw, r_max=-1.0)
    assert time.perf_counter() - t0 < 5  # no round ran (one takes longer); a bound, not a speed test


def test_the_front_and_the_problem_give_one_answer(stw):
    kw = {"r_max": 2.0, "horizon": 60, "sensitivity_gains": None}
    a = min_settle_time(stw.system, **kw)
    b = set_settle_time(SettleProblem.create(stw.system, **kw))
    assert (a.ks, a.status) == (b.ks, b.status) == (4, "optimal")


def test_with_checks_again_and_keeps_the_rest(stw):
    p = SettleProblem.create(stw.system, r_max=2.0, horizon=80)
    assert p.with_(horizon=120).r_max == 2.0
    with pytest.raises(ProgramError, match="the horizon M must be a positive integer"):
        p.with_(horizon=-1)
    with pytest.raises(ProgramError, match="unknown keyword 'rmax'"):
        SettleProblem.create(stw.system, rmax=2.0)
