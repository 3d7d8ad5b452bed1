"""FixedOrderProblem: design_inverse's options checked once, with one message, also for a study's method."""

from __future__ import annotations

import pytest

import optseek
from optseek.errors import InputError
from optseek.fixed_order.problem import FixedOrderProblem
from optseek.population import LoopGainPopulation
from optseek.studies import StudyError, load_spec

BAD = [
    ({"order": -1}, "order"),
    ({"order": 4, "r_max": 0}, "r_max must be a positive number"),
    ({"order": 4, "method": "qp"}, "method must be one of best, lp, nlp"),
    ({"order": 4, "max_rounds": 0}, "max_rounds must be a positive integer"),
    ({"order": 4, "d": 0}, "d"),
]


@pytest.mark.parametrize(("kw", "message"), BAD, ids=[str(k) for k, _ in BAD])
def test_design_inverse_and_the_problem_say_the_same(stw, kw, message):
    with pytest.raises(InputError, match=message) as direct:
        FixedOrderProblem(**kw)
    with pytest.raises(InputError) as front:
        optseek.design_inverse(stw, LoopGainPopulation(count=4), **kw)
    assert str(front.value) == str(direct.value)


def test_a_study_checks_its_fixed_order_method_with_the_same_object():
    spec = (
        'name = "x"\nproblem = "stw"\n[population]\nkind = "loop_gain"\ncount = 4\n[trajectories]\nd = [1]\n'
        '[[methods]]\nname = "fixed_order"\norder = 4\nmethod = "qp"\n'
    )
    from optseek.studies.rows import prepare

    with pytest.raises(StudyError, match=r"methods\[0\] \(fixed_order\): method must be one of best, lp, nlp"):
        prepare(load_spec(spec))


def test_vibration_rows_need_the_lp():
    from optseek.vibration import ModeRange, VibrationLimit

    lim = VibrationLimit((ModeRange(4000.0, 4200.0),), level=0.2)
    with pytest.raises(InputError, match="use method='lp'"):
        FixedOrderProblem(order=4, method="nlp", vibration=lim)
