"""The certified minimum-k_s search."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import optseek
from optseek.programs import ProgramError, ProgramSpec, SettleSearch, min_settle_time, policy, search
from optseek.programs.backends import BACKENDS, SolverNotFound, get_backend
from optseek.programs.backends.base import ProbeAnswer
from optseek.programs.search import PEAK_TIE_ROOM

from ..strategies import stable_nmp_systems

# Known answers for the normalized STW model (issue: 3 unconstrained, 4 with |r| <= 2, 5 with |r| <= 1).
KNOWN = [(None, 3), (2.0, 4), (1.0, 5)]


@pytest.mark.parametrize("horizon", [100, 200])
@pytest.mark.parametrize(("r_max", "ks"), KNOWN)
def test_known_minimum_settle_times(stw, r_max, ks, horizon):
    res = min_settle_time(stw.system, r_max=r_max, horizon=horizon)
    assert res.ks == ks and res.status == "optimal"
    assert res.certificate is not None and res.certificate.checked and res.certificate.ks == ks - 1
    assert res.certificate.horizon == horizon
    if r_max is not None:
        assert res.certificate.radius >= r_max and res.peak_r <= r_max * (1 + 1e-7)
    assert all(s.ks <= ks for s in res.seeks)  # re-simulated through both routes


def test_long_horizon_same_answer(stw):
    res = min_settle_time(stw.system, r_max=2.0, horizon=400, incumbent=5)
    assert res.ks == 4 and res.certificate_checked


def test_never_above_the_best_closed_form_inverse(stw):
    res = min_settle_time(stw.system)
    assert res.incumbent is not None and res.ks <= res.incumbent["ks"]


def test_infeasible_program_returns_a_checked_certificate_and_no_input(stw):
    # |r| <= r_ss = 1 cannot rest by M = 20 samples (a Farkas certificate, radius above r_max).  The held
    # class ("auto" at M = 20: STW's slow pair keeps 0.937^20 = 27 % of its amplitude) settles in 13.
    res = min_settle_time(stw.system, r_max=1.0, horizon=20, rest="exact")
    assert res.ks is None and res.r is None and res.status == "infeasible"
    assert res.certificate is not None and res.certificate.checked and res.certificate.ks == 20
    assert res.certificate.kind == "farkas"
    assert "no input with |r| <= r_max = 1" in res.certificate.covers


def test_final_input_beyond_r_max_is_infeasible_at_every_horizon(stw):
    # r_ss = 1 > r_max: the input rests at r_ss forever, so no horizon helps.
    res = min_settle_time(stw.system, r_max=0.5, horizon=60)
    assert res.status == "infeasible" and res.certificate.kind == "steady_state"


@pytest.mark.parametrize("solver", ["daqp", "highs", "clarabel", "cvxpy-clarabel"])
def test_cross_solver_agreement(stw, solver):
    assert min_settle_time(stw.system, r_max=2.0, solver=solver).ks == 4


def test_inaccurate_answers_are_rejected(stw, monkeypatch):
    """A solver that claims a band-violating input is feasible must not be believed."""
    spec = ProgramSpec((stw.system,), 100, optseek.Band.fraction(0.05))
    search = SettleSearch(spec, solver="daqp", fallback="clarabel")
    real = get_backend("daqp")

    class Liar(real):  # type: ignore[misc, valid-type]
        def solve(self, params):
            ans = super().solve(params)
            if ans.r is not None:
                return ProbeAnswer("feasible", "optimal_inaccurate", r=ans.r + 0.05, objective=None)
            return ans

    search._backends["daqp"] = Liar(search.program)
    dec = search.decide(spec.probe(4, r_max=2.0))
    probe, seeks = dec.probe, dec.seeks
    assert probe.verdict == "feasible" and probe.solver == "clarabel"
    assert "daqp: optimal_inaccurate, rejected" in probe.status  # the result says why the fallback decided
    assert all(s.ks <= 4 for s in seeks)
    res = search.run(r_max=2.0, upper=5)
    assert res.ks == 4 and res.status == "optimal"


def test_osqp_never_decides_infeasibility(stw):
    from optseek.programs.formulation import SparseProgram

    spec = ProgramSpec((stw.system,), 100, optseek.Band.fraction(0.05))
    ans = get_backend("cvxpy-osqp")(SparseProgram(spec)).solve(spec.probe(2, r_max=2.0))
    assert ans.verdict in ("unknown", "feasible")
    assert not BACKENDS["cvxpy-osqp"].can.decides_infeasibility


def test_robust_program_settles_every_plant(stw):
    # A second loop whose structural mode moved (z^2 + 1.233 z + 0.878 -> z^2 + 1.25 z + 0.89); a loop
    # with an integrator keeps unity DC gain, so it is renormalized.
    den = np.polydiv(stw.raw_system.den, [1.0, 1.233, 0.878])[0]
    other = optseek.System(stw.raw_system.num, np.polymul(den, [1.0, 1.25, 0.89]), stw.dt).normalized()
    res = min_settle_time(stw.system, plants=[other], r_max=2.0)
    assert res.status == "optimal" and len(res.seeks) == 2
    assert res.ks >= min_settle_time(stw.system, r_max=2.0).ks
    assert all(s.ks <= res.ks for s in res.seeks)


@pytest.mark.parametrize("objective", ["energy", "peak"])
def test_objectives_are_recomputed_from_the_input(stw, objective):
    res = min_settle_time(stw.system, r_max=2.0, objective=objective)
    assert res.ks == 4 and res.objective_status == "optimal"
    if objective == "energy":
        assert res.objective_value == pytest.approx(float(np.linalg.norm(res.r - res.r_ss)))
    else:
        assert res.objective_value == pytest.approx(res.peak_r)


#: Two solvers' least-energy peak-optimal inputs agree to about their own tolerances (7e-5 measured at
#: ks = 3, where the minimum peak is 3.0); two minimizers of the LP alone differ by 0.5 to 3.
SAME_INPUT_ATOL = 1e-3


@pytest.mark.parametrize("r_max", [None, 2.0])
def test_peak_answer_is_the_same_input_whichever_solver(stw, monkeypatch, r_max):
    # max |r| has a face of minimizers: HiGHS returns a vertex, Clarabel an interior point.  The
    # tie-break (least energy on the face) must make the answers one input, at the same peak.
    def answers(tie_break: bool) -> list:
        if not tie_break:
            monkeypatch.setattr(search, "least_energy_at_peak", lambda _s, _spec, _p, opt: opt)
        out = []
        for name in ("highs", "clarabel"):
            monkeypatch.setattr(policy, "OPTIMIZERS", (name,))
            out.append(min_settle_time(stw.system, objective="peak", r_max=r_max, solver=name, fallback=None))
        monkeypatch.undo()
        return out

    a, b = answers(tie_break=True)
    assert a.ks == b.ks and a.objective_status == b.objective_status == "optimal"
    assert np.max(np.abs(a.r - b.r)) < SAME_INPUT_ATOL
    assert a.peak_r == pytest.approx(b.peak_r, rel=10 * PEAK_TIE_ROOM)
    raw_a, raw_b = answers(tie_break=False)
    assert np.max(np.abs(raw_a.r - raw_b.r)) > 100 * SAME_INPUT_ATOL  # the test has something to catch
    assert a.peak_r <= raw_a.peak_r * (1 + 10 * PEAK_TIE_ROOM)  # and the tie-break keeps the minimum


def test_peak_at_three_samples_is_about_three(stw):
    # Issue: "the band can be reached and kept after only 3 samples (peak |r| about 3.0)".
    res = min_settle_time(stw.system, objective="peak")
    assert res.ks == 3 and res.peak_r == pytest.approx(3.0, abs=0.05)


def test_plants_with_different_dc_gains_are_infeasible(stw):
    # r_ss is set by the nominal plant; a 15% gain error leaves the other output outside the band.
    heavy = optseek.System(1.15 * stw.system.num, stw.system.den, stw.dt)
    res = min_settle_time(stw.system, plants=[heavy])
    assert res.status == "infeasible" and res.certificate.kind == "steady_state" and res.certificate.checked


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"horizon": 0}, ProgramError, "horizon"),
        ({"r_max": -1.0}, ProgramError, "r_max"),
        ({"objective": "speed"}, ProgramError, "unknown objective"),
        ({"solver": "gurobi"}, SolverNotFound, "unknown solver"),
    ],
)
def test_bad_options(stw, kwargs, error, match):
    with pytest.raises(error, match=match):
        min_settle_time(stw.system, **kwargs)


@settings(max_examples=8)
@given(stable_nmp_systems(max_order=5), st.sampled_from([1.5, 3.0]), st.sampled_from([0.03, 0.08]))
def test_ks_never_grows_when_bounds_relax(H, r_max, width):
    tight = min_settle_time(H, band=width, r_max=r_max, horizon=60, incumbent=False)
    loose_r = min_settle_time(H, band=width, r_max=2 * r_max, horizon=60, incumbent=False)
    loose_b = min_settle_time(H, band=1.5 * width, r_max=r_max, horizon=60, incumbent=False)
    if tight.ks is None:
        return
    assert loose_r.ks is not None and loose_r.ks <= tight.ks
    assert loose_b.ks is not None and loose_b.ks <= tight.ks


def test_a_solver_past_its_time_limit_is_undecided_and_the_fallback_decides(stw):
    spec = ProgramSpec((stw.system,), 300, optseek.Band.fraction(0.05))
    search = SettleSearch(spec, solver="highs", fallback="clarabel", short_horizon=False)
    search.backend("highs").time_limit = 1e-9  # the primary cannot finish anything
    ans = search.backend("highs").solve(spec.probe(4, r_max=2.0))
    assert ans.verdict == "unknown" and "time limit" in ans.status
    dec = search.decide(spec.probe(4, r_max=2.0))
    probe, seeks = dec.probe, dec.seeks
    assert probe.verdict == "feasible" and probe.solver == "clarabel"
    assert "highs: time limit" in probe.status  # the result says why the fallback decided
    assert seeks and seeks[0].ks <= 4


def test_an_undecided_probe_reports_the_time_its_solvers_took(stw, monkeypatch):
    import time

    spec = ProgramSpec((stw.system,), 100, optseek.Band.fraction(0.05))
    search = SettleSearch(spec, solver="highs", fallback=None, short_horizon=False)
    be = search.backend("highs")
    real = be.solve

    def slow_unknown(params):  # a solver that spends its time and decides nothing
        time.sleep(0.05)
        return dataclasses.replace(real(params), verdict="unknown", status="highs: time limit (30 s) reached")

    monkeypatch.setattr(be, "solve", slow_unknown)
    dec = search.decide(spec.probe(4, r_max=2.0))
    assert dec.probe.verdict == "undecided" and dec.probe.seconds >= 0.05


def test_the_returned_input_does_not_depend_on_the_solver(stw):
    """Feasibility returns the least-energy input at the minimum k_s: unique, so every solver gives it."""
    from optseek.programs.backends import available_solvers

    solvers = [s for s in ("daqp", "highs", "clarabel") if s in available_solvers()]
    answers = [min_settle_time(stw.system, r_max=2.0, solver=s, horizon=100) for s in solvers]
    ref = answers[0]
    for a in answers[1:]:
        assert a.ks == ref.ks == 4
        assert np.max(np.abs(a.r - ref.r)) <= 1e-5 * max(1.0, np.max(np.abs(ref.r)))
        assert [s.ks for s in a.sensitivity] == [s.ks for s in ref.sensitivity]


@pytest.mark.parametrize("incumbent", [None, 8])
def test_a_lazy_search_re_simulates_only_the_input_it_returns(stw, monkeypatch, incumbent):
    """Feasible probes (the short horizon's included) are proved at the end, by the least-energy input.

    The answer is the known one and its input is re-simulated; no other input was.
    """
    calls = []
    real = search.verify_input

    def counted(*args, **kw):
        calls.append(args[1])
        return real(*args, **kw)

    monkeypatch.setattr(search, "verify_input", counted)
    res = min_settle_time(stw.system, r_max=2.0, horizon=200, incumbent=incumbent, sensitivity_gains=None)
    assert res.ks == 4 and res.status == "optimal"
    assert len(calls) == 1 and np.array_equal(calls[0], res.r)
    assert any(p.solver.endswith("@M=100") for p in res.probes)  # the short horizon answered a probe
