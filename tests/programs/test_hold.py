"""Rest "hold": the input free for M samples and then held at r_ss, the band for ever (issue 30).

The bound of this class is the drive's for M free samples, so it is checked against an
independent formulation built here: a dense LP (scipy's HiGHS) over the impulse response,
the band enforced over a long window past M, and every answer re-simulated by ``lfilter``.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.optimize as so
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import optseek
from optseek.errors import ProgramError
from optseek.population_kinds import load_population
from optseek.programs import SettleProgram, min_settle_time
from optseek.programs.backends import get_backend
from optseek.programs.certificates import best_of_signs, certificate_from_ray, check_multipliers
from optseek.programs.formulation import SparseProgram
from optseek.programs.rows import condensed_offsets, condensed_rows
from optseek.programs.spec import AUTO_HOLD_DECAY, HOLD_WINDOW, ProgramSpec
from optseek.programs.verify import verify_input

from ..strategies import stable_nmp_systems
from .test_settle_time import lfilter_z

BAND = optseek.Band.fraction(0.05)
#: The independent LP's band window past M: 3000 samples, 4 decay times of ieej_hdd's slowest mode
#: (radius 0.99859: 0.99859^3000 = 0.014) -- long enough that no answer of it leaves the band later.
LP_WINDOW = 3000
#: Its band is shrunk by this fraction of the width (1e-4 absolute), and HiGHS' primal feasibility
#: tolerance tightened to LP_FEAS_TOL: HiGHS applies it to scaled rows, and its vertex still overshot a
#: row by up to 2e-5 (at a shrink of 1e-5 of the width, member 0 left the band at k = 97).
LP_SHRINK = 1e-3
LP_FEAS_TOL = 1e-10


def independent_min_ks(H: optseek.System, M: int, r_max: float, band: optseek.Band = BAND) -> tuple[int, np.ndarray]:
    """The minimum k_s of inputs free for M samples and then held, by a dense LP; and its input."""
    imp = np.zeros(M + LP_WINDOW)
    imp[0] = 1.0
    h = lfilter_z(H, imp)
    r_ss = band.target / H.dc_gain
    T = sla.toeplitz(h, np.zeros(M))
    off = np.concatenate([np.zeros(M), np.cumsum(h)[:LP_WINDOW] * r_ss])  # the held r_ss from k = M on
    eps = LP_SHRINK * (band.below + band.above)
    lo, hi = band.target - band.below + eps, band.target + band.above - eps

    def feasible(ks: int) -> np.ndarray | None:
        """A vertex that keeps the rows (checked here: HiGHS called member 29's vertex at k_s = 5 optimal
        with a row 2.9e-3 outside, so an answer that fails its own rows counts as not found)."""
        A = np.vstack([T[ks:], -T[ks:]])
        b = np.concatenate([hi - off[ks:], off[ks:] - lo])
        res = so.linprog(
            np.zeros(M),
            A_ub=A,
            b_ub=b,
            bounds=[(-r_max, r_max)] * M,
            method="highs",
            options={"primal_feasibility_tolerance": LP_FEAS_TOL},
        )
        if res.status != 0 or np.max(A @ res.x - b) > eps:
            return None
        return res.x

    ks = 0
    while (x := feasible(ks)) is None:
        ks += 1
    return ks, x


def lfilter_ks(H: optseek.System, r: np.ndarray, r_ss: float, band: optseek.Band = BAND) -> int:
    """k_s of r then r_ss, re-simulated for 40,000 samples by lfilter (k = 0 is the first sample)."""
    y = lfilter_z(H, np.concatenate([r, np.full(40_000, r_ss)]))
    out = np.nonzero(~band.inside(y))[0]
    return int(out[-1] + 1) if out.size else 0


@pytest.fixture(scope="module")
def resonance(hdd):
    pop = load_population("problems/populations/hdd-resonance-1000.toml")
    return [m.system for m in pop.members(hdd, range(30))]


def test_auto_holds_where_a_mode_rings_past_the_horizon(stw, hdd):
    # The rule is |pole|^M against AUTO_HOLD_DECAY, computed here from the poles.
    for H, M in ((stw.system, 50), (stw.system, 100), (hdd.system, 100), (hdd.system, 1000)):
        rings = float(np.max(np.abs(np.roots(H.den)))) ** M > AUTO_HOLD_DECAY
        assert ProgramSpec((H,), M, BAND).rest == ("hold" if rings else "exact")
    assert ProgramSpec((hdd.system,), 100, BAND).rest == "hold"  # 0.9986^100 = 0.87
    assert ProgramSpec((stw.system,), 100, BAND).rest == "exact"  # 0.937^100 = 0.0015
    assert ProgramSpec((hdd.system,), 100, BAND).hold_window == HOLD_WINDOW
    assert ProgramSpec((stw.system,), 100, BAND, rest="exact", hold_window=5).hold_window == 0


@pytest.mark.parametrize("bad", [-1, 1.5, "64", 10**6])
def test_a_bad_hold_window_is_refused(stw, bad):
    with pytest.raises(ProgramError, match="hold_window"):
        ProgramSpec((stw.system,), 100, BAND, rest="hold", hold_window=bad)


def test_the_hdd_population_settles_as_fast_as_the_independent_lp(resonance):
    """Members 0-29, |r| <= 3, M = 100: optseek's certified k_s equals the LP's within 1, each under 1 s."""
    for i, H in enumerate(resonance):
        t0 = time.perf_counter()
        res = min_settle_time(H, r_max=3.0, horizon=100, sensitivity_gains=None)
        seconds = time.perf_counter() - t0
        assert res.spec.rest == "hold"  # the default
        assert res.status == "optimal", (i, res.status)
        ks_lp, x = independent_min_ks(H, 100, 3.0)
        assert abs(res.ks - ks_lp) <= 1, (i, res.ks, ks_lp)
        assert res.ks <= ks_lp, "a certified minimum above an input that settles sooner is no minimum"
        # both inputs re-simulated by lfilter: optseek's settles by its k_s, the LP's by its own
        assert lfilter_ks(H, res.r, res.r_ss) <= res.ks
        assert lfilter_ks(H, x, res.r_ss) <= ks_lp
        assert np.max(np.abs(res.r)) <= 3.0 * (1 + 1e-7)
        # a generous ceiling for a loaded CI machine: the measured time is 20-50 ms (optseek bench)
        assert seconds < 5.0, (i, seconds)


def test_rest_at_m_binds_on_the_hdd_population(resonance):
    """The reason for the class: resting by M = 100 costs ~50 samples on a drive that settles in 5."""
    H = resonance[1]
    held = min_settle_time(H, r_max=3.0, horizon=100, sensitivity_gains=None)
    rested = min_settle_time(H, r_max=3.0, horizon=100, rest="exact", sensitivity_gains=None)
    assert rested.ks is not None and held.ks is not None
    assert rested.ks >= held.ks + 20
    assert "held at r_ss" in held.covers and "held" not in rested.covers


@pytest.mark.parametrize(("name", "r_max", "auto_ks"), [("stw", 2.0, 4), ("ieej_hdd", 3.0, 5)])
def test_the_nominal_optimum_is_found_at_m_100_without_doubling(name, r_max, auto_ks):
    """Today's automatic horizon (doubling up to 400) gave 4 and 5; the held class finds them at M = 100."""
    H = optseek.load_problem(name).system
    res = min_settle_time(H, r_max=r_max, horizon=100, rest="hold", sensitivity_gains=None)
    assert res.status == "optimal" and res.horizons_tried == (100,)
    assert res.ks == auto_ks
    assert res.ks == independent_min_ks(H, 100, r_max)[0]
    auto = min_settle_time(H, r_max=r_max, sensitivity_gains=None)
    assert auto.horizons_tried == (100,) and auto.ks == auto_ks


def test_a_planted_certificate_wrong_on_the_window_is_refused(hdd):
    """Multipliers valid without the held input's offsets (rows past M) are not a proof for the class."""
    spec = ProgramSpec((hdd.system,), 100, BAND, rest="hold")
    res = min_settle_time(hdd.system, r_max=3.0, horizon=100, sensitivity_gains=None)
    cert = res.certificate
    assert cert is not None and cert.checked and cert.ks == res.ks - 1
    params = spec.probe(res.ks - 1, r_max=3.0)
    data = condensed_rows(spec)
    assert check_multipliers(spec, params, list(cert.band_multipliers), None, None, data).checked
    # The same multipliers moved onto the rows past M (where the held input's offset is ~1) prove nothing.
    mu = [np.zeros(spec.band_rows)]
    mu[0][100:] = cert.band_multipliers[0][: spec.hold_window] + 1.0
    assert not check_multipliers(spec, params, mu, None, None, data).checked
    # and a feasible probe cannot be certified infeasible by the multipliers of another
    feasible = spec.probe(res.ks, r_max=3.0)
    assert not check_multipliers(spec, feasible, list(cert.band_multipliers), None, None, data).checked


def test_the_condensed_offsets_are_the_held_inputs_response(hdd):
    """Two routes: the transfer function (certificates) and the balanced realization (sparse rows)."""
    spec = ProgramSpec((hdd.system,), 100, BAND, rest="hold")
    tf = condensed_offsets(spec)[0]
    u = np.concatenate([np.zeros(100), np.full(spec.hold_window, spec.r_ss)])
    np.testing.assert_allclose(tf, lfilter_z(hdd.system, u), atol=1e-10)
    np.testing.assert_allclose(spec.hold_offsets[0], tf, atol=1e-9)


def test_a_planted_tail_that_leaves_the_band_after_the_window_is_caught(stw):
    """A solver's input that keeps the band over a 1-sample window past M and leaves it later is refused.

    STW, M = 20, |r| <= 2: the window program's least-energy input at k_s = 7 is in the band from 7 to
    M + 1 (lfilter) and leaves it afterwards; the re-simulation's tail proof must refuse it.
    """
    spec = ProgramSpec((stw.system,), 20, BAND, rest="hold", hold_window=1, objective="energy")
    params = spec.probe(7, r_max=2.0)
    ans = get_backend("clarabel")(SparseProgram(spec)).solve(params)
    assert ans.verdict == "feasible"
    y = lfilter_z(stw.system, np.concatenate([ans.r, np.full(5000, spec.r_ss)]))
    inside = BAND.inside(y)
    assert np.all(inside[7 : 20 + 1])  # the window's rows hold (the solver kept them) ...
    assert not np.all(inside[7:])  # ... and the output leaves the band after the window
    ok, _, why = verify_input(spec, ans.r, params)
    assert not ok and "settle" in why


def test_the_window_grows_until_the_tail_is_proved(stw):
    """Started on a 1-sample window, the search doubles it until its answer is proved for ever.

    On STW at M = 20, |r| <= 2, the least-energy input of a short window leaves the band after it.
    """
    prog = SettleProgram(stw.system, horizon=20, rest="hold")
    prog.spec = prog.spec.with_(hold_window=1)
    prog.search = prog._compile()
    res = prog.min_ks(r_max=2.0, sensitivity_gains=None)
    assert res.status == "optimal"
    assert res.spec.hold_window > 1
    assert lfilter_ks(stw.system, res.r, res.r_ss) <= res.ks
    assert res.ks == independent_min_ks(stw.system, 20, 2.0)[0]


def test_the_held_class_settles_where_resting_by_m_is_infeasible(stw):
    """STW, |r| <= 1, M = 20: no input rests by 20 (certified), yet a held one settles, as the LP finds."""
    rested = min_settle_time(stw.system, r_max=1.0, horizon=20, rest="exact", sensitivity_gains=None)
    assert rested.status == "infeasible" and rested.certificate.checked
    held = min_settle_time(stw.system, r_max=1.0, horizon=20, sensitivity_gains=None)
    assert held.spec.rest == "hold" and held.status == "optimal"
    assert held.ks == independent_min_ks(stw.system, 20, 1.0)[0]
    assert lfilter_ks(stw.system, held.r, held.r_ss) <= held.ks


def test_the_output_may_settle_after_the_input_stops(stw):
    """In the held class k_s may exceed M (the input stops at M, the output settles later)."""
    res = min_settle_time(stw.system, r_max=2.0, horizon=3, rest="hold", sensitivity_gains=None)
    assert res.status == "optimal" and res.ks is not None and res.ks > 3
    assert res.ks == independent_min_ks(stw.system, 3, 2.0)[0]
    assert lfilter_ks(stw.system, res.r, res.r_ss) <= res.ks


@pytest.mark.parametrize("solver", ["daqp", "highs", "clarabel", "cvxpy-clarabel"])
def test_every_backend_keeps_the_rows_past_m(stw, solver):
    """STW, M = 3, |r| <= 2: the output settles long after the input stops, so the rows past M decide.

    Each backend alone (no fallback, no search): feasible at the independent LP's k_s with an input
    that re-simulates, and infeasible one sample sooner (with a checked certificate where it decides).
    """
    ks, _ = independent_min_ks(stw.system, 3, 2.0)
    assert ks > 3 + 2  # the rows past M matter
    spec = ProgramSpec((stw.system,), 3, BAND, rest="hold")
    program = SparseProgram(spec)
    be = get_backend(solver)(program)
    ans = be.solve(spec.probe(ks, r_max=2.0))
    assert ans.verdict == "feasible", ans.status
    assert verify_input(spec, ans.r, spec.probe(ks, r_max=2.0))[0]
    no = be.solve(spec.probe(ks - 1, r_max=2.0))
    assert no.verdict == "infeasible", no.status
    if no.ray is not None:
        assert certificate_from_ray(program, no.ray, spec.probe(ks - 1, r_max=2.0)).checked
    elif no.multipliers is not None:
        assert best_of_signs(spec, spec.probe(ks - 1, r_max=2.0), no.multipliers).checked


@pytest.mark.parametrize("objective", ["energy", "peak", "slew"])
def test_every_objective_takes_the_held_class(hdd, objective):
    """ieej_hdd, M = 100, |r| <= 3: each objective keeps the class's minimum (5) and is optimized, verified."""
    res = min_settle_time(hdd.system, r_max=3.0, horizon=100, objective=objective, sensitivity_gains=None)
    assert res.spec.rest == "hold" and res.status == "optimal" and res.ks == 5
    assert res.objective_status == "optimal"
    assert lfilter_ks(hdd.system, res.r, res.r_ss) <= 5
    # each minimizes its own objective: no other objective's answer does better on it
    other = min_settle_time(hdd.system, r_max=3.0, horizon=100, objective="feasibility", sensitivity_gains=None)
    assert res.objective_value <= optseek.programs.verify.objective_value(res.spec, other.r) * (1 + 1e-6)


def test_the_vibration_objective_takes_the_held_class(hdd):
    from optseek.hdd_populations import ResonancePopulation
    from optseek.vibration import VibrationLimit

    modes = ResonancePopulation(count=1, seed=11).mode_ranges(hdd)
    res = min_settle_time(
        hdd.system,
        r_max=3.0,
        horizon=100,
        objective="vibration",
        vibration=VibrationLimit(modes, level=None),
        sensitivity_gains=None,
    )
    assert res.spec.rest == "hold" and res.ks is not None and res.objective_status == "optimal"
    assert lfilter_ks(hdd.system, res.r, res.r_ss) <= res.ks


def test_a_compiled_held_program_answers_new_bounds(hdd):
    """SettleProgram compiles the held class once; new bounds and bands reuse it, each answer the LP's."""
    prog = SettleProgram(hdd.system, horizon=100)
    assert prog.spec.rest == "hold"
    for r_max in (3.0, 2.0):
        res = prog.min_ks(r_max=r_max, sensitivity_gains=None)
        assert res.status == "optimal"
        assert res.ks == independent_min_ks(hdd.system, 100, r_max)[0]
    assert prog.feasible(res.ks - 1, r_max=2.0).verdict == "infeasible"


def test_the_robust_held_program_settles_every_design_plant(hdd, resonance):
    """DAQP's plant generation over 12 HDD members in the held class: one input, each member by lfilter."""
    res = min_settle_time(hdd.system, plants=resonance[:12], r_max=3.0, horizon=100, sensitivity_gains=None)
    assert res.spec.rest == "hold" and res.status == "optimal"
    assert max(lfilter_ks(H, res.r, res.r_ss) for H in (hdd.system, *resonance[:12])) <= res.ks
    # a lower bound for the set: no member alone needs more than the set does
    assert res.ks >= max(independent_min_ks(H, 100, 3.0)[0] for H in resonance[:3]) - 1


def test_the_study_method_takes_the_held_class(tmp_path, hdd):
    from optseek.studies import Study, load_spec

    spec = {
        "name": "hdd-hold",
        "problem": "ieej_hdd",
        "chunk": 3,
        "population": {"kind": "resonance", "count": 3, "seed": 11},
        "trajectories": {"d": [4]},
        "methods": [{"name": "min_ks", "r_max": 3.0, "horizon": 100, "rest": "hold"}],
    }
    study = Study.create(spec, tmp_path / "s")
    study.run()
    df = study.to_pandas()
    pop = load_spec(spec).population
    for i in range(3):
        row = df[df.member == i]
        H = pop.member(hdd, i).system
        assert row.status.iloc[0] == "optimal"
        assert row.ks.iloc[0] == min_settle_time(H, r_max=3.0, horizon=100, sensitivity_gains=None).ks
        assert abs(row.ks.iloc[0] - independent_min_ks(H, 100, 3.0)[0]) <= 1


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stable_nmp_systems(max_order=6, max_pole_radius=0.995), st.sampled_from([1.5, 3.0]))
def test_the_held_class_contains_the_others(H, r_max):
    """hold <= polytope and hold <= exact on random stable NMP loops (the classes nest), certified."""
    r_max = r_max * max(1.0, 1.0 / abs(H.dc_gain))  # |r_ss| within the bound
    held = min_settle_time(H, r_max=r_max, horizon=40, rest="hold", incumbent=False, sensitivity_gains=None)
    for rest in ("exact", "polytope"):
        other = min_settle_time(H, r_max=r_max, horizon=40, rest=rest, incumbent=False, sensitivity_gains=None)
        if other.ks is not None and other.status == "optimal":
            assert held.ks is not None and held.ks <= other.ks, (rest, held.ks, other.ks)
            if held.status == "optimal":
                assert lfilter_ks(H, held.r, held.r_ss, BAND) <= held.ks


def test_without_r_max_the_bound_is_proved_through_a_boxed_probe(hdd):
    """ieej_hdd, no bound on r: DAQP's phase 1 reaches radius 2.5e4 at k_s = 4 and Clarabel ends in a
    numerical error; the probe boxed at MIN_RADIUS |r_ss| is certified, and its multipliers again without the box."""
    from optseek.programs.certificates import MIN_RADIUS

    res = min_settle_time(hdd.system, horizon=100, sensitivity_gains=None)
    assert res.spec.rest == "hold" and res.status == "optimal" and res.ks == 5
    cert = res.certificate
    assert cert.checked and cert.r_max is None and cert.ks == 4
    assert cert.radius >= MIN_RADIUS * max(1.0, abs(res.r_ss))
    assert "no input with |r| <=" in cert.covers and "held at r_ss" in cert.covers
