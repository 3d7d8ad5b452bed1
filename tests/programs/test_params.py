"""ProbeParams, the slew rows and the solver-free policy."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import optseek
from optseek.errors import ProgramError
from optseek.programs import ProbeParams, policy
from optseek.programs.rows import increments, slew_limits, slew_matrix
from optseek.programs.spec import BOUND_INACTIVE, ProgramSpec


@pytest.fixture
def spec(stw) -> ProgramSpec:
    return ProgramSpec((stw.system,), 120, optseek.Band.fraction(0.05))


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"ks": -1}, "non-negative integer"),
        ({"ks": 2.5}, "non-negative integer"),
        ({"ks": True}, "non-negative integer"),
        ({"band": 0.05}, "must be a Band"),
        ({"r_max": 0.0}, "r_max must be a positive"),
        ({"r_max": float("nan")}, "r_max must be a positive"),
        ({"slew_max": -1.0}, "slew_max must be a positive"),
        ({"slew_max": "1"}, "slew_max must be a positive"),
    ],
)
def test_bad_probe_params_are_rejected(kw, match):
    args = {"ks": 3, "band": optseek.Band()} | kw
    with pytest.raises(ProgramError, match=match):
        ProbeParams(**args)


def test_spec_probe_drops_bounds_that_cannot_bind(spec):
    p = spec.probe(4, r_max=BOUND_INACTIVE * 2, slew_max=0.5)
    assert p.r_max is None and p.slew_max == 0.5 and p.band == spec.band
    assert spec.probe(4, r_max=2.0).at(7) == ProbeParams(7, spec.band, 2.0, None)


def test_spec_probe_refuses_another_step(spec):
    with pytest.raises(ProgramError, match="compiled for the step 1"):
        spec.probe(4, optseek.Band.fraction(0.05, step=2.0))


@given(st.lists(st.floats(-5, 5), min_size=1, max_size=30), st.floats(-3, 3))
def test_slew_rows_are_the_increments(r, r_ss):
    """D r + offset, as the programs use it, against increments written out by hand."""
    r = np.array(r)
    M = r.size
    by_hand = [r[0]] + [r[k] - r[k - 1] for k in range(1, M)] + [r_ss - r[-1]]
    np.testing.assert_allclose(increments(r, r_ss), by_hand, atol=1e-12)
    offset = np.zeros(M + 1)
    offset[M] = r_ss
    np.testing.assert_allclose(slew_matrix(M) @ r + offset, by_hand, atol=1e-12)
    # |dr| <= s  <=>  lo <= D r <= hi
    s = 0.7
    lo, hi = slew_limits(M, s, r_ss)
    Dr = slew_matrix(M) @ r
    assert np.array_equal((Dr >= lo - 1e-12) & (Dr <= hi + 1e-12), np.abs(np.array(by_hand)) <= s + 1e-12)


def test_policy_routes(stw, spec):
    short = ProgramSpec((stw.system,), 60, spec.band)
    assert policy.use_window(spec, spec.probe(4, r_max=2.0))  # M > 100 with a box
    assert not policy.use_window(spec, spec.probe(4))  # no box: every window is feasible
    assert not policy.use_window(short, short.probe(4, r_max=2.0))
    assert policy.use_short_horizon(spec, spec.probe(4)) and not policy.use_short_horizon(short, short.probe(4))
    assert not policy.use_short_horizon(spec, spec.probe(100))
    # DAQP cannot minimize the peak, so it is never offered for it.
    assert "daqp" not in policy.optimizers("peak", 50, "daqp", "clarabel")
    assert policy.optimizers("peak", 50, "daqp", "clarabel")[0] == "clarabel"
    # The condensed solver keeps its turn on the QPs it takes; warm-started HiGHS gives it to Clarabel
    # (the objective is one cold solve, where an interior point method is faster).
    assert policy.optimizers("energy", 50, "daqp", "clarabel")[0] == "daqp"
    assert policy.optimizers("energy", 400, "highs", "clarabel") == ["clarabel", "highs"]
    assert policy.probe_order("clarabel", "clarabel") == ["clarabel"]
