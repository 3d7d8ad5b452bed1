"""The robust program for every instant over members (:func:`robust_between`), checked apart from its own proofs.

Each verified member's settle time is re-checked on the brute-force simulation of
:mod:`tests.test_intersample` (``T/64`` sub-steps, the loop closed by the compensator's difference
equation), and the design set's lower bound by its checked certificate.
"""

from __future__ import annotations

import numpy as np
import pytest

import optseek
from optseek.errors import InputError
from optseek.population_kinds import load_population
from optseek.programs.robust_continuous import robust_between
from tests.test_intersample import brute_force

POP = "problems/populations/hdd-resonance-1000.toml"
VERIFY = range(6)


@pytest.fixture(scope="module")
def robust(hdd):
    return robust_between(hdd, load_population(POP), r_max=3, horizon=100, verify=VERIFY)


def test_every_verified_member_settles_as_claimed_on_the_brute_force(hdd, robust):
    pop = load_population(POP)
    r = np.concatenate([robust.bound.r, [robust.bound.r_ss]])
    assert robust.worst_ks is not None and len(robust.ks_members) == len(VERIFY)
    for i, k in zip(robust.verified, robust.ks_members, strict=True):
        m = pop.member(hdd, i)
        t, y = brute_force(m.sampled, r, k + 200)
        assert np.max(np.abs(y[t >= k * hdd.dt - 1e-15] - 1.0)) <= 0.05, f"member {i} leaves the band after {k}"


def test_the_design_set_is_settled_and_its_bound_certified(hdd, robust):
    res = robust
    assert res.bound.instants == "continuous" and res.ks is not None
    assert res.lower_bound is not None and res.lower_bound <= res.ks
    cert = res.bound.bound_certificate
    assert cert is not None and cert.checked and cert.ks == res.lower_bound - 1
    assert cert.plants >= 1 + len(res.design)  # the design set's loops, and rows between samples on top
    # On these six members the cutting planes converge (three rounds): the worst verified member is the program's k_s.
    assert res.agree and res.worst_ks == res.ks and res.rounds > 1 and res.design
    by_member = dict(zip(res.verified, res.ks_members, strict=True))
    assert all(by_member[j] <= res.ks for j in res.design if j in by_member)  # design members are settled
    assert "every instant" in res.claim and "not a bound over it" in res.claim


def test_the_uncertainty_sets_vertices_and_grid_are_verified_and_may_join_the_design_set(hdd):
    """``vertices`` and ``grid`` put the set's points, each with its own plant, in the verification set: every
    one is proved (and re-checked here on the brute force where it is worst), the worst may join the design set,
    and the claim names them; the grid's inside points are Halton points past the vertices."""
    import optseek.programs.robust_continuous as rc

    pop = load_population(POP)
    verts = pop.vertices(hdd)
    alone = rc._set_points(hdd, pop, True, 0)  # vertices without a grid
    assert list(alone) == [f"vertex {k}" for k in range(len(verts))] and not rc._set_points(hdd, pop, False, 0)
    res = robust_between(hdd, pop, r_max=3, horizon=100, verify=[0], vertices=True, grid=2, max_rounds=2)
    labels = [k for k in res.verified if isinstance(k, str)]
    assert labels == [f"vertex {k}" for k in range(len(verts))] + ["grid 0", "grid 1"]
    assert len(res.ks_members) == 1 + len(labels) and all(k is not None for k in res.ks_members)
    assert any(isinstance(k, str) for k in res.design)  # a vertex or grid point was worst: it joined
    assert f"{len(verts)} vertices of the uncertainty set" in res.claim and "2 grid points" in res.claim
    pts = {f"vertex {k}": m for k, m in enumerate(verts)} | {
        f"grid {k}": m for k, m in enumerate(pop.grid(hdd, 2)[len(verts) :])
    }
    worst = max(range(1, len(res.verified)), key=lambda a: res.ks_members[a])
    m, k = pts[res.verified[worst]], res.ks_members[worst]
    assert m.params == pop.grid(hdd, 2)[worst - 1].params  # the labels follow the grid's order
    r = np.concatenate([res.bound.r, [res.bound.r_ss]])
    t, y = brute_force(m.sampled, r, k + 200)
    assert np.max(np.abs(y[t >= k * hdd.dt - 1e-15] - 1.0)) <= 0.05


@pytest.mark.parametrize("member", [0, 7])
def test_the_violation_for_every_instant_bounds_the_brute_force(hdd, member):
    """``violation_between`` is an upper bound on the band excursion the T/64 brute force shows from ``K`` on, and
    ``v <= 0`` exactly when the proof settles by ``K``: the search's measure is what the proof says."""
    from optseek.inverses.base import sequence_input
    from optseek.members_between import design_inputs, violation_between
    from optseek.trajectories import Trajectory

    pop = load_population(POP)
    m = pop.member(hdd, member)
    base = optseek.min_settle_time(hdd, r_max=3, horizon=100, intersample=False, sensitivity_gains=None)
    held = sequence_input(hdd.system, base.r, r_final=base.r_ss, name="t")
    inputs = design_inputs(held, [Trajectory(np.array([0.0, hdd.band.target]))])
    r = np.concatenate([base.r, [base.r_ss]])
    t, y = brute_force(m.sampled, r, r.size + 200)
    k0 = int(np.nonzero(np.abs(r) > 0)[0][0])
    b = hdd.band
    for K in (3, 5, 12, 40):
        ks, v = violation_between(m, inputs, [b], 16, K)
        after = y[t >= (k0 + K) * hdd.dt - 1e-15]
        seen = float(np.max(np.maximum((after - b.target - b.above) / b.above, (b.target - b.below - after) / b.below)))
        assert v >= seen - 1e-9, (K, v, seen)
        assert (v <= 0) == (ks <= K), (K, ks, v)


def test_the_search_between_points_finds_where_the_input_settles_later(hdd):
    """One round from one member: the search's points are proved, labelled, each later than the program's k_s (that
    is what it keeps), and the latest settles as claimed on the brute force."""
    pop = load_population(POP)
    res = robust_between(hdd, pop, r_max=3, horizon=100, verify=[0], search=True, max_rounds=1)
    found = [(k, ks) for k, ks in zip(res.verified, res.ks_members, strict=True) if isinstance(k, str)]
    assert res.search and found and all(k.startswith("search ") for k, _ in found)
    assert all(ks is None or ks > res.ks for _, ks in found)
    assert "search between them" in res.claim and "searched points" in res.claim
    label, k = max(found, key=lambda f: -1 if f[1] is None else f[1])
    m = pop.member_at(hdd, res.set_points[label])
    r = np.concatenate([res.bound.r, [res.bound.r_ss]])
    t, y = brute_force(m.sampled, r, k + 200)
    assert np.max(np.abs(y[t >= k * hdd.dt - 1e-15] - 1.0)) <= 0.05
    assert (
        np.max(np.abs(y[t >= res.ks * hdd.dt - 1e-15] - 1.0)) > 0.05
    )  # later than the design set: the brute force too


@pytest.mark.parametrize(("again", "returned"), [((9, 12, 9), 2), ((40, 12, 9), 3)])
def test_without_agreement_the_best_verified_round_is_returned_once_checked_again(hdd, monkeypatch, again, returned):
    """Scripted proofs (the programs are real): round 2's input is the best verified (worst 12 against 20 and 30);
    it is returned when, proved again on every point, it stays better than the last round (30), else the last is."""
    import optseek.programs.robust_continuous as rc

    script = iter([(20, 9, 9), (9, 12, 9), (9, 9, 30), again])
    calls = []

    def scripted(members, inputs, bands, points):
        ks = list(next(script))
        calls.append(inputs[0].r.copy())
        return ks, ks

    monkeypatch.setattr(rc, "between_on_members", scripted)
    res = robust_between(
        hdd, load_population(POP), r_max=3, horizon=100, verify=[0, 1, 2], max_rounds=3, add_per_round=1
    )
    assert res.rounds == 3 and not res.agree and res.round == returned
    assert res.ks_members == (again if returned == 2 else (9, 9, 30))
    assert res.design == ((0,) if returned == 2 else (0, 1))  # the design set of the round returned
    assert np.array_equal(calls[3], calls[1])  # the check again is round 2's input
    held = np.concatenate([res.bound.r, [res.bound.r_ss]])
    assert np.allclose(held[: calls[returned - 1].size], calls[returned - 1][: held.size])


def test_robust_between_needs_continuous_plants(stw, hdd):
    with pytest.raises(InputError, match="continuous plant"):
        robust_between(stw, load_population("problems/populations/stw-gain.toml"), r_max=2)
    with pytest.raises(InputError, match="max_rounds"):
        robust_between(hdd, load_population(POP), r_max=3, max_rounds=0)
    with pytest.raises(InputError, match="grid must be"):
        robust_between(hdd, load_population(POP), r_max=3, grid=-1)
    with pytest.raises(InputError, match="vertices must be"):
        robust_between(hdd, load_population(POP), r_max=3, vertices="yes")


def test_min_settle_time_with_members_as_plants_claims_every_instant(hdd):
    pop = load_population(POP)
    ms = [pop.member(hdd, i) for i in (2, 9)]
    res = optseek.min_settle_time(hdd, plants=ms, r_max=3, horizon=100, sensitivity_gains=None)
    assert res.instants == "continuous" and res.status == "optimal"
    r = np.concatenate([res.r, [res.r_ss]])
    for loop in (hdd.sampled, *(m.sampled for m in ms)):
        t, y = brute_force(loop, r, res.ks + 200)
        assert np.max(np.abs(y[t >= res.ks * hdd.dt - 1e-15] - 1.0)) <= 0.05
    bare = optseek.min_settle_time(hdd, plants=[m.system for m in ms], r_max=3, horizon=100, sensitivity_gains=None)
    assert bare.instants == "samples"  # closed loops alone: at the samples, as before
    with pytest.raises(optseek.OptseekError, match="carry none"):
        optseek.min_settle_time(hdd, plants=[ms[0].system], r_max=3, horizon=100, intersample=True)
