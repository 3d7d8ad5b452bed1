"""Every backend is bounded in time, and repeated plants are compiled once."""

from __future__ import annotations

import time

import numpy as np
import pytest

from optseek.programs import ProgramSpec, SettleProgram, min_settle_time
from optseek.programs.backends import BACKENDS, available_solvers, get_backend
from optseek.programs.formulation import SparseProgram
from optseek.settle import Band


def test_every_backend_declares_a_clock():
    # A solver without a clock of its own could run for minutes (daqp's phase 1 did under 0.11.0).
    assert all(info.can.clock for info in BACKENDS.values())


@pytest.mark.skipif("daqp" not in available_solvers(), reason="daqp not installed")
def test_daqp_stops_at_its_time_limit(stw, monkeypatch):
    import optseek.programs.backends.daqp_dense as dd

    monkeypatch.setattr(dd, "PHASE1_MAX_ROWS", 10**9)  # run the phase 1 that once ran away
    # Twenty copies of one plant (ProgramSpec keeps them; SettleProgram would not): the degenerate case.
    spec = ProgramSpec((stw.system,) * 20, 100, Band.coerce(None), rest="tail")
    backend = get_backend("daqp")(SparseProgram(spec), time_limit=0.5)
    backend.warm_plants = set(range(20))  # start from all twenty (plant generation would start from one)
    t0 = time.perf_counter()
    answer = backend.solve(spec.probe(2))
    # Infeasible at 2 samples: the phase 1 for its certificate is what ran away; it must stop.
    assert time.perf_counter() - t0 < 5.0
    assert answer.verdict in ("unknown", "infeasible")
    if answer.verdict == "unknown":
        assert "time limit" in answer.status


@pytest.mark.skipif("daqp" not in available_solvers(), reason="daqp not installed")
@pytest.mark.parametrize("rest", ["polytope", "tail"])
def test_daqp_generates_the_plants_it_needs_and_its_answer_holds_for_all(stw, rest, monkeypatch):
    """A probe over 20 loop gains solved from a subset of them: every plant's band rows hold by filtering.

    The probe is at the least k_s HiGHS finds over all of them at M = 40, where the rest rows bind (as in
    test_rest), so the subset's answer violates the plants left out until they join; without the check
    (no plant may join) the same probe's answer leaves some plant outside the band.
    """
    import optseek.programs.backends.daqp_dense as dd
    from optseek.population import loop_gain

    from .test_settle_time import settle_by_filtering

    plants = tuple(loop_gain(stw.system, float(k)) for k in np.linspace(0.85, 1.15, 20))
    spec = ProgramSpec(plants, 40, Band.coerce(None), rest=rest)
    ref = min_settle_time(plants[0], plants=plants[1:], r_max=2.0, horizon=40, rest=rest, solver="highs",
                          sensitivity_gains=None)  # fmt: skip
    assert ref.status == "optimal"
    ks = ref.ks

    def answer():
        backend = get_backend("daqp")(SparseProgram(spec), time_limit=30)
        out = backend.solve(spec.probe(ks, r_max=2.0))
        assert out.verdict == "feasible", out.status
        return backend, max(settle_by_filtering(p, out.r, spec.r_ss, spec.band) for p in plants)

    backend, worst = answer()
    assert worst <= ks
    assert 1 < len(backend.warm_plants) < len(plants)  # a subset sufficed, and more than the nominal plant
    monkeypatch.setattr(dd, "LAZY_ADD", 0)
    assert answer()[1] > ks


def test_repeated_plants_are_compiled_once(stw):
    prog = SettleProgram(stw.system, plants=[stw.system] * 20, horizon=100)
    assert len(prog.spec.plants) == 1
    t0 = time.perf_counter()
    res = min_settle_time(stw.system, plants=[stw.system] * 20, horizon=100)
    assert res.ks == 3 and res.status == "optimal"  # the nominal loop's answer (KNOWN in test_search)
    assert time.perf_counter() - t0 < 30.0


@pytest.mark.parametrize("solver", [s for s in ("highs", "clarabel", "daqp") if s in available_solvers()])
def test_each_backend_answers_a_plain_probe(stw, solver):
    """Each backend on its own (no fallback, no short horizon) finds the input a feasible probe has.

    HiGHS 1.16's dual simplex ended such probes with no status ("excessive primal values"), which
    the fallback then hid; the backend now retries with primal simplex and IPM.
    """
    spec = ProgramSpec((stw.system,), 200 if solver != "daqp" else 100, Band.coerce(None))
    answer = get_backend(solver)(SparseProgram(spec), time_limit=30).solve(spec.probe(8))
    assert answer.verdict == "feasible", answer.status
    assert answer.r is not None and answer.r.shape == (spec.horizon,)


@pytest.mark.skipif("daqp" not in available_solvers(), reason="daqp not installed")
@pytest.mark.parametrize("certify", [True, False])
def test_daqp_certifies_an_infeasible_verdict_only_when_asked(stw, certify):
    """The short-horizon attempt only uses feasible answers: without ``certify`` no phase 1 is solved."""
    from optseek.population import loop_gain

    plants = tuple(loop_gain(stw.system, g) for g in (0.9, 1.0, 1.1))
    spec = ProgramSpec(plants, 100, Band.coerce(None))
    answer = get_backend("daqp")(SparseProgram(spec), time_limit=30, certify=certify).solve(spec.probe(2, r_max=2.0))
    assert answer.verdict == "infeasible"
    assert (answer.multipliers is not None) is certify


def test_a_sibling_program_shares_the_condensed_rows_only_when_they_are_the_same(stw):
    from optseek.population import loop_gain

    spec = ProgramSpec((stw.system, loop_gain(stw.system, 1.1)), 60, Band.coerce(None))
    prog = SparseProgram(spec)
    energy = prog.sibling(spec.with_(objective="energy"))
    assert "condensed" not in energy.__dict__  # nothing to share before it is built
    rows = prog.condensed
    energy = prog.sibling(spec.with_(objective="energy"))
    assert energy.condensed is rows and energy.spec.objective == "energy"
    other_target = Band(target=2.0, below=0.1, above=0.1)
    for other in (spec.with_(horizon=50), spec.with_(band=other_target), spec.with_(plants=spec.plants[:1])):
        sib = prog.sibling(other)
        assert sib.condensed is not rows
        fresh = SparseProgram(other).condensed
        assert all(np.array_equal(a, b) for a, b in zip(sib.condensed[0], fresh[0], strict=True))


def test_a_derived_spec_keeps_what_depends_on_its_plants_alone(stw):
    spec = ProgramSpec((stw.system,), 60, Band.coerce(None))
    weights, x_ss = spec.rest_weights, spec.x_ss
    same = spec.with_(objective="energy", horizon=80)
    assert same.rest_weights is weights and same.x_ss is x_ss
    moved = spec.with_(band=Band(target=2.0, below=0.1, above=0.1))  # another target: another rest state
    assert moved.rest_weights is weights and moved.x_ss is not x_ss
    assert np.allclose(moved.x_ss[0], 2.0 * x_ss[0])


@pytest.mark.skipif("daqp" not in available_solvers(), reason="daqp not installed")
def test_daqp_answers_a_probe_over_many_nearly_equal_plants(stw):
    """Twenty loop gains at k_s = 8 (the bench's robust case): daqp 0.11 cycles there at its default
    cycle_tol, and the probe once fell to Clarabel at ten times the cost; the retry solves it."""
    from optseek.population import loop_gain

    plants = tuple(loop_gain(stw.system, float(k)) for k in np.linspace(0.85, 1.15, 20))
    spec = ProgramSpec(plants, 200, Band.coerce(None))
    answer = get_backend("daqp")(SparseProgram(spec), time_limit=30).solve(spec.probe(8, r_max=2.0))
    assert answer.verdict == "feasible", answer.status


@pytest.mark.skipif("daqp" not in available_solvers(), reason="daqp not installed")
def test_daqp_adds_a_plant_whose_only_violation_is_at_the_settle_sample(stw):
    """Plant generation reads every band row from k_s on, the settle sample itself included.

    The nominal plant's input runs on the +15 % gain loop; at the probe ``k_s = k*`` (that loop's last sample
    outside the tightened band) its only violation is row ``k*``: it must join; at ``k* + 1`` nothing joins.
    """
    import optseek.programs.backends.daqp_dense as dd
    from optseek.population import loop_gain

    plants = (stw.system, loop_gain(stw.system, 1.15))
    spec = ProgramSpec(plants, 100, Band.coerce(None), rest="tail")
    r = min_settle_time(stw.system, r_max=2.0, horizon=100, sensitivity_gains=None).r
    backend = get_backend("daqp")(SparseProgram(spec), time_limit=30)
    band = spec.band
    eps = dd.BAND_SHRINK * (band.below + band.above)
    y = backend.S[1] @ r
    out = np.nonzero((y > band.target + band.above - eps) | (y < band.target - band.below + eps))[0]
    k_star = int(out[-1])
    assert 0 < k_star < 50  # a violation well before the horizon, so the rest rows (at M = 100) do not decide
    assert backend._violators(r, spec.probe(k_star, r_max=2.0), [0]) == [1]
    assert backend._violators(r, spec.probe(k_star + 1, r_max=2.0), [0]) == []


@pytest.mark.skipif("daqp" not in available_solvers(), reason="daqp not installed")
@pytest.mark.parametrize("rest", ["exact", "tail", "hold"])
@pytest.mark.parametrize("ks", [2, 5, 40])
@pytest.mark.parametrize("r_max", [2.0, None])
def test_daqp_single_plant_rows_are_the_general_rows(stw, rest, ks, r_max):
    """The stacked single-plant rows (a view from ks on) are the rows the general path builds, in order."""
    from optseek.programs.backends.daqp_dense import BAND_SHRINK, DaqpBackend

    spec = ProgramSpec((stw.system,), 60, Band.fraction(0.05), rest=rest)
    be = DaqpBackend(SparseProgram(spec))
    p = spec.probe(ks, r_max=r_max)
    fast, general = be._rows(p, BAND_SHRINK, [0]), be._rows(p, BAND_SHRINK, [0], stacked=False)
    for a, b in zip(fast, general, strict=True):
        assert a.shape == b.shape
        np.testing.assert_array_equal(a, b)


@pytest.mark.skipif("daqp" not in available_solvers(), reason="daqp not installed")
def test_daqp_solve_leaves_its_arguments_as_they_were(stw):
    """The backend passes one cached Hessian and row stack to every probe: daqp must not write to them."""
    from optseek.programs.backends.daqp_dense import BAND_SHRINK, DaqpBackend

    spec = ProgramSpec((stw.system,), 60, Band.fraction(0.05), rest="exact")
    be = DaqpBackend(SparseProgram(spec))
    for ks in (3, 4, 8):  # infeasible and feasible probes
        qp = be._rows(spec.probe(ks, r_max=2.0), BAND_SHRINK, [0])
        before = [np.array(a, copy=True) for a in qp]
        be._daqp(time.perf_counter() + 5.0, *qp)
        for a, b in zip(qp, before, strict=True):
            np.testing.assert_array_equal(a, b)
