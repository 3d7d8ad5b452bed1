"""The settle programs in continuous time, against an LP and a simulation written in the tests.

The LP here is built from the brute-force simulation of :mod:`tests.test_intersample` alone (its
impulse response at ``T/8`` instants, the input held after ``M``), with band rows at every one of
those instants over a finite window: each row is a necessary condition of settling in continuous
time, so its minimum ``k_s`` is a lower bound on the continuous optimum, found without optseek's
lifting, instant systems or certificates.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

import optseek
from optseek.errors import ProgramError
from optseek.population_kinds import load_population
from tests.test_intersample import brute_force

#: Instants per sample period of the test's LP, and its window of band rows (samples).
LP_FINE, LP_WINDOW = 8, 400
R_MAX, M = 3.0, 100


def _lp_rows(loop) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The T/8 instants, and the response at each to the M free inputs and to the input held at 1 after M."""
    _, h = brute_force(loop, np.array([1.0, 0.0]), LP_WINDOW, fine=LP_FINE)  # the response to r = delta
    n = np.arange(LP_WINDOW * LP_FINE)
    shift = n[:, None] - LP_FINE * np.arange(LP_WINDOW)[None, :]  # (instant, input sample)
    H = np.where(shift >= 0, h[np.clip(shift, 0, None)], 0.0)
    return n, H[:, :M], H[:, M:].sum(axis=1)  # r(i) free for i < M, r(i) = 1 after


def lp_settles(rows: tuple[np.ndarray, np.ndarray, np.ndarray], k: int, band: float = 0.05) -> bool:
    """Whether an input |r| <= R_MAX, held at 1 after M, keeps every T/8 instant of [k T, LP_WINDOW T) in the band
    (HiGHS's answer: found, or infeasible proved; anything else fails the test)."""
    n, G, held = rows
    keep = n >= k * LP_FINE
    A = np.vstack([G[keep], -G[keep]])
    b = np.concatenate([1 + band - held[keep], -(1 - band - held[keep])])
    lp = linprog(np.zeros(M), A_ub=A, b_ub=b, bounds=[(-R_MAX, R_MAX)] * M, method="highs")
    assert lp.status in (0, 2), lp.message
    return bool(lp.status == 0)


def lp_min_ks(loop, band: float = 0.05) -> int:
    """The smallest k at which :func:`lp_settles`."""
    rows = _lp_rows(loop)
    for k in range(1, 60):
        if lp_settles(rows, k, band):
            return k
    raise AssertionError("the LP found no settle time below 60")


def check_on_brute_force(loop, res) -> float:
    """The largest |y - 1| at T/64 instants from k_s T on, for the input returned."""
    r = np.concatenate([res.r, [res.r_ss]])
    t, y = brute_force(loop, r, res.between.tail_start)
    return float(np.max(np.abs(y[t >= res.ks * loop.dt - 1e-15] - 1.0)))


@pytest.fixture(scope="module")
def nominal(hdd):
    return optseek.min_settle_time(hdd, r_max=R_MAX, horizon=M, sensitivity_gains=None)


def test_nominal_is_optimal_in_continuous_time(hdd, nominal):
    """The issue's outside LP settles ieej_hdd in 5 in continuous time; optseek's answer must be that optimum,
    with its certificate for 4, and hold on the brute force between samples."""
    res = nominal
    assert res.instants == "continuous" and res.status == "optimal"
    assert res.ks == 5 and res.lower_bound == 5 and res.bound_certificate.checked
    assert res.between.ks == 5 and res.ks_samples == 5
    assert check_on_brute_force(hdd.sampled, res) <= 0.05
    assert "continuous time" in res.note and "continuous time" in res.covers
    assert lp_min_ks(hdd.sampled) <= res.ks <= lp_min_ks(hdd.sampled) + 1


def test_a_problem_band_margin_still_leaves_room_to_tighten_the_rows_between_samples(hdd):
    """An adaptive redesign asks for a band margin of 0.5 and more: the rows between samples are still tightened
    for the proved gaps (the limit is on the tightening, not the total), so a margin of 0.3 keeps the optimum 5 for
    every instant (the rows stopped at round 1 settled at 15 when measured), on the real band's brute force."""
    res = optseek.min_settle_time(hdd, r_max=R_MAX, horizon=M, band_margin=0.3, sensitivity_gains=None)
    assert res.instants == "continuous" and res.status == "optimal" and res.ks == 5
    assert check_on_brute_force(hdd.sampled, res) <= 0.05


def test_a_compiled_program_on_a_problem_with_a_plant_claims_for_every_instant(hdd, nominal):
    """SettleProgram on ieej_hdd: round 1 from the compiled program, the rounds between samples after it, the
    same answer as min_settle_time; intersample=False claims at the samples and says so; a closed loop alone has
    nothing to say and refuses an explicit intersample."""
    prog = optseek.SettleProgram(hdd, horizon=M)
    res = prog.min_ks(r_max=R_MAX, sensitivity_gains=None)
    assert res.instants == "continuous" and (res.ks, res.lower_bound, res.status) == (5, 5, "optimal")
    assert res.between.ks == 5 and check_on_brute_force(hdd.sampled, res) <= 0.05
    np.testing.assert_allclose(res.r, nominal.r, atol=1e-6)  # the least-energy input: min_settle_time's
    at = prog.min_ks(r_max=R_MAX, sensitivity_gains=None, intersample=False)
    assert at.instants == "samples" and "claims at the samples" in at.note and "min_ks()" in at.note
    bare = optseek.SettleProgram(hdd.system, horizon=M)
    b = bare.min_ks(r_max=R_MAX, sensitivity_gains=None)
    assert "claims at the samples" not in b.note and b.ks == at.ks and b.instants == "samples"
    with pytest.raises(ProgramError, match="continuous plant"):
        bare.min_ks(r_max=R_MAX, intersample=True)
    with pytest.raises(ProgramError, match="intersample must be"):
        prog.min_ks(r_max=R_MAX, intersample=1)
    member = load_population("problems/populations/hdd-resonance-12.toml").member(hdd, 0)
    loops = optseek.SettleProgram(hdd, plants=[member.system], horizon=M).min_ks(r_max=R_MAX, sensitivity_gains=None)
    assert loops.instants == "samples" and "plants [0] carry no continuous plant" in loops.note


def test_samples_only_is_still_available(hdd):
    res = optseek.min_settle_time(hdd, r_max=R_MAX, horizon=M, intersample=False, sensitivity_gains=None)
    assert res.instants == "samples" and res.between is None and res.ks == 5
    bare = optseek.min_settle_time(hdd.system, r_max=R_MAX, horizon=M, sensitivity_gains=None)
    assert bare.instants == "samples"  # a closed loop alone has no plant to go between samples with


#: Members of the HDD resonance population the nominal design was not tuned on (the issue asks for 30).
MEMBERS = 30


@pytest.mark.parametrize("i", range(MEMBERS))
def test_members_match_an_independent_lp(hdd, i):
    """Members the design was not tuned on: each continuous k_s within 1 of the test's LP, and proved on the brute
    force.  The LP's rows are necessary conditions, so it must settle by optseek's k_s; and it must not settle by
    k_s - 2, or optseek's answer would be more than 1 above it."""
    pop = load_population("problems/populations/hdd-resonance-1000.toml")
    m = pop.member(hdd, i)
    res = optseek.min_settle_time(m, r_max=R_MAX, horizon=M, sensitivity_gains=None)
    assert res.instants == "continuous" and res.between is not None and res.ks is not None
    rows = _lp_rows(m.sampled)
    assert lp_settles(rows, res.ks), "the LP finds no input settling by optseek's k_s: optseek's proof is wrong"
    assert not lp_settles(rows, res.ks - 2), "the LP settles 2 sooner than optseek's k_s"
    assert res.lower_bound is not None and res.lower_bound <= res.ks
    assert check_on_brute_force(m.sampled, res) <= 0.05


def test_intersample_needs_a_plant(stw, hdd):
    with pytest.raises(ProgramError, match="continuous plant"):
        optseek.min_settle_time(stw, r_max=2, intersample=True)
    with pytest.raises(ProgramError, match="intersample must be"):
        optseek.min_settle_time(hdd, r_max=3, horizon=M, intersample=1)
    with pytest.raises(ProgramError, match="carry none"):
        optseek.min_settle_time(hdd, r_max=3, horizon=M, intersample=True, plants=[hdd.system])
    with pytest.raises(ProgramError, match="not available yet"):
        optseek.min_settle_time(hdd, r_max=3, horizon=M, intersample=True, verify_plants=[hdd.system])


def test_a_certificate_wrong_on_the_rows_between_samples_is_refused(hdd):
    """Member 2 settles its samples in 5 but no input settles every instant in 5: the certificate for 5 rests on
    the rows between samples.  Its multipliers checked against other rows (the samples' own, where 5 is feasible,
    so no certificate can exist; instants at half the offsets) must be refused by the checker."""
    from optseek.programs.certificates import check_multipliers
    from optseek.programs.params import ProbeParams

    pop = load_population("problems/populations/hdd-resonance-1000.toml")
    m = pop.member(hdd, 2)
    at_samples = optseek.min_settle_time(m, r_max=R_MAX, horizon=M, intersample=False, sensitivity_gains=None)
    res = optseek.min_settle_time(m, r_max=R_MAX, horizon=M, sensitivity_gains=None)
    assert at_samples.ks == 5 and res.ks == res.lower_bound == 6 and res.status == "optimal"
    cert, spec = res.bound_certificate, res.spec
    assert cert.ks == 5 and cert.checked and cert.plants == len(spec.plants) > 1
    p = ProbeParams(ks=cert.ks, band=cert.band, r_max=R_MAX, slew_max=None)
    mu = list(cert.band_multipliers)
    assert check_multipliers(spec, p, mu, None).checked
    samples_only = spec.with_(plants=(spec.plants[0],) * len(spec.plants))
    assert not check_multipliers(samples_only, p, mu, None).checked
    half = m.sampled.instant_systems([s / 2 for s in res.intersample_offsets])
    assert not check_multipliers(spec.with_(plants=(spec.plants[0], *half)), p, mu, None).checked


def test_rows_at_instants_on_the_loops_state_are_the_rows_of_their_own_states(hdd):
    """Sharing the closed loop's states changes the program's size, not its answer (each read the same output)."""
    from optseek.programs.formulation import SparseProgram, owners

    loop = hdd.sampled
    offs = tuple(loop.grid(16)[1:9])
    shared = loop.instant_systems(offs, like=hdd.system)
    own = loop.instant_systems(offs)
    assert all(s.realization.A is hdd.system.realization.A for s in shared)
    runs = [
        optseek.min_settle_time(hdd, plants=list(p), r_max=3, horizon=100, intersample=False) for p in (shared, own)
    ]
    assert [(r.ks, r.lower_bound, r.status) for r in runs] == [(runs[1].ks, runs[1].lower_bound, "optimal")] * 2
    np.testing.assert_allclose(runs[0].r, runs[1].r, atol=1e-6)  # the least-energy input is unique
    assert owners(runs[0].spec) == (0,) * 9 and owners(runs[1].spec) == tuple(range(9))
    big, small = (SparseProgram(r.spec).layout for r in runs[::-1])
    assert small.ncol < big.ncol / 5 and small.nrow < big.nrow / 3
    # Only the hold rest shares: other rests keep their rest rows per plant.
    exact = runs[0].spec.with_(rest="exact", horizon=200)
    assert owners(exact) == tuple(range(9))


def test_the_peak_objective_is_solved_for_every_instant(hdd):
    """With the rows at instants on the loop's states the peak LP solves (it hit a 30 s limit on 17 state blocks);
    its peak is no lower than the smallest an independent LP allows at T/8 instants (necessary conditions)."""
    res = optseek.min_settle_time(hdd, r_max=R_MAX, horizon=M, objective="peak")
    assert res.instants == "continuous" and res.status == "optimal" and res.objective_status == "optimal"
    assert res.ks == 5 and res.between.ks == res.ks
    assert check_on_brute_force(hdd.sampled, res) <= 0.05
    n, G, held = _lp_rows(hdd.sampled)
    keep = n >= res.ks * LP_FINE
    A = np.vstack([np.hstack([G[keep], np.zeros((keep.sum(), 1))]), np.hstack([-G[keep], np.zeros((keep.sum(), 1))])])
    b = np.concatenate([1.05 - held[keep], -(0.95 - held[keep])])
    eye = np.eye(M)
    A = np.vstack([A, np.hstack([eye, -np.ones((M, 1))]), np.hstack([-eye, -np.ones((M, 1))])])
    b = np.concatenate([b, np.zeros(2 * M)])
    lp = linprog(np.r_[np.zeros(M), 1.0], A_ub=A, b_ub=b, bounds=[(-R_MAX, R_MAX)] * M + [(1.0, R_MAX)], method="highs")
    assert lp.status == 0, lp.message
    peak = float(np.max(np.abs(res.r)))
    # No lower than the relaxation, and near it: optseek's rows at instants are tightened to leave room for the
    # proved gaps (about 6 % of the band here), which costs a little peak (0.6 % when written).
    assert lp.fun - 1e-6 <= peak <= 1.03 * lp.fun


def _states_for(program, r):
    """The variable vector of ``program`` for the input ``r``: each state block simulated from its own plant."""
    from optseek.programs.formulation import owners

    spec, L = program.spec, program.layout
    M = spec.horizon
    z = np.zeros(L.ncol)
    z[:M] = r
    for i, p in enumerate(spec.plants):
        if owners(spec)[i] != i:
            continue
        ss = p.realization
        x = np.zeros(ss.order)
        for k in range(M):
            x = ss.A @ x + ss.B[:, 0] * r[k]
            z[L.xcols[i] + k * ss.order : L.xcols[i] + (k + 1) * ss.order] = x
    return z


def test_a_members_instants_read_the_members_states(hdd):
    """In a design set, each loop's instants share that loop's plant, not the nominal's (formulation.owners): the
    sparse rows of the shared program give every plant's band rows the values a state block of its own gives."""
    from optseek.programs.formulation import SparseProgram, owners

    member = load_population("problems/populations/hdd-resonance-12.toml").member(hdd, 2)
    offs = tuple(member.sampled.grid(16)[1:9])
    shared = (hdd.system, member.system, *member.sampled.instant_systems(offs, like=member.system))
    own = (hdd.system, member.system, *member.sampled.instant_systems(offs))
    spec = optseek.min_settle_time(hdd, plants=[member.system], r_max=3, horizon=100, intersample=False).spec
    progs = [SparseProgram(spec.with_(plants=p)) for p in (shared, own)]
    assert owners(progs[0].spec) == (0, 1, *(1,) * 8) and owners(progs[1].spec) == tuple(range(10))
    r = np.random.default_rng(3).uniform(-3, 3, spec.horizon)
    rows = []
    for prog in progs:
        L = prog.layout
        v = prog.matrix @ _states_for(prog, r)
        n0 = spec.plants[0].realization.order
        assert np.allclose(v[L.dyn[0] : L.dyn[0] + n0 * spec.horizon], 0.0, atol=1e-9)  # the dynamics hold
        rows.append(np.concatenate([v[b : b + spec.band_rows] for b in L.band]))
    assert np.max(np.abs(rows[0] - rows[1])) <= 1e-9 * np.max(np.abs(rows[1]))
