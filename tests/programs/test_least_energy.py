"""The active-set least-energy solve at the answer, against an independent QP (cvxpy's step-by-step model)."""

from __future__ import annotations

import numpy as np
import pytest

import optseek
from optseek.programs import min_settle_time
from optseek.programs.backends import get_backend
from optseek.programs.formulation import SparseProgram
from optseek.programs.least_energy import least_energy_from
from optseek.programs.spec import ProgramSpec
from optseek.programs.verify import verify_input

BAND = optseek.Band.fraction(0.05)
#: The energies agree to this relative amount: the interior point (cvxpy + Clarabel) stops at ~1e-8.
ENERGY_RTOL = 1e-6


def _case(name: str, M: int, rest: str, r_max: float):
    """The search's start: the least-energy input of a 100-sample program, held at r_ss (feasible at M)."""
    H = optseek.load_problem(name).system
    spec = ProgramSpec((H,), M, BAND, objective="energy", rest=rest)
    short = min_settle_time(H, r_max=r_max, horizon=100, rest=rest, sensitivity_gains=None)
    params = spec.probe(short.ks, r_max=r_max)
    return spec, params, np.concatenate([short.r, np.full(M - 100, spec.r_ss)])


@pytest.mark.parametrize(
    ("name", "M", "rest", "r_max"),
    [("stw", 300, "exact", 2.0), ("stw", 1000, "exact", 1.5), ("ieej_hdd", 400, "hold", 3.0)],
)
def test_the_active_set_reaches_the_independent_qp_optimum(name, M, rest, r_max):
    spec, params, r0 = _case(name, M, rest, r_max)
    prog = SparseProgram(spec)
    r = least_energy_from(spec, params, prog.condensed, r0)
    assert r is not None
    assert verify_input(spec, r, params)[0]
    ref = get_backend("cvxpy-clarabel")(prog).solve(params)
    assert ref.verdict == "feasible"
    e, e_ref = np.linalg.norm(r - spec.r_ss), np.linalg.norm(ref.r - spec.r_ss)
    assert e <= e_ref * (1 + ENERGY_RTOL)  # no higher than the QP's optimum ...
    assert e >= e_ref * (1 - ENERGY_RTOL)  # ... and no lower: it keeps the rows
    if rest == "exact":  # resting at M rather than at 100 costs less: the start was no optimum
        assert np.linalg.norm(r0 - spec.r_ss) > e * (1 + 1e-9)


def test_rows_whose_multipliers_have_the_wrong_sign_leave_the_working_set(stw):
    """y = r on 8 samples: a start with three samples on the band's edges is no optimum (r = r_ss is)."""
    spec = ProgramSpec((stw.system,), 8, BAND, objective="energy", rest="exact")
    params = spec.probe(0)
    lo, hi = params.band_limits
    eps = 1e-6 * (hi - lo)  # the shrink every program applies (BAND_SHRINK)
    r0 = np.full(8, spec.r_ss)
    r0[[1, 4, 6]] = [hi - eps, lo + eps, hi - eps]
    data = ([np.eye(8)], [np.zeros((0, 8))], [np.zeros(0)], None)  # no rest rows: the box is the band
    r = least_energy_from(spec, params, data, r0)
    assert r is not None
    np.testing.assert_allclose(r, spec.r_ss, atol=1e-12)


def test_what_it_does_not_take_goes_to_the_solvers(stw):
    spec = ProgramSpec((stw.system,), 300, BAND, objective="energy", rest="polytope")
    prog = SparseProgram(spec)
    r0 = np.full(300, spec.r_ss)
    assert least_energy_from(spec, spec.probe(4, r_max=2.0), prog.condensed, r0) is None  # the polytope
    exact = ProgramSpec((stw.system,), 300, BAND, objective="energy", rest="exact")
    data = SparseProgram(exact).condensed
    assert least_energy_from(exact, exact.probe(4, r_max=2.0, slew_max=1.0), data, r0) is None  # slew rows
    # an infeasible start (a step settles STW in far more than 4 samples) is refused, not repaired
    assert least_energy_from(exact, exact.probe(4, r_max=2.0), data, r0) is None
