"""Batch evaluation against the two-route verifier (expected values from optseek.simulate, a second algorithm)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import optseek
from optseek import inverses as inv
from optseek.batch import evaluate
from optseek.errors import InverseError, OptseekError
from optseek.inverses.base import passthrough, sequence_input
from optseek.population import loop_gain

from .strategies import stable_nmp_systems


def _scalar(plant, design, traj, band=None):
    try:
        return optseek.simulate(plant, design, traj, band=band, allow_mismatch=True).ks
    except OptseekError:
        return -1


@pytest.mark.parametrize("problem", ["stw", "ieej_hdd"])
def test_batch_ks_equal_the_two_route_verifier_on_perturbed_plants(problem):
    pb = optseek.load_problem(problem)
    H = pb.system
    designs = [inv.zero_order(H), inv.zmetc(H), inv.zpetc(H), inv.taylor(H, order=2), inv.x0_zero(H)]
    plants = [loop_gain(H, k) for k in (0.95, 1.0, 1.04)]
    trajs = pb.trajectories()[::9]
    res = evaluate(plants, designs, trajs)
    assert res.ks.shape == (3, 5, len(trajs))
    for i, p in enumerate(plants):
        for j, d in enumerate(designs):
            for k, t in enumerate(trajs):
                assert res.ks[i, j, k] == _scalar(p, d, t), (i, d.label, t.d, bool(res.fallback[i, j, k]))
    if problem == "stw":  # the fast route, not the fallback, must carry the paper's model
        assert not res.fallback.any()


def test_random_inputs_on_random_plants_match_the_verifier():
    rng = np.random.default_rng(7)
    H = optseek.load_problem("stw").system
    band = optseek.Band.fraction(0.05)
    step = optseek.Trajectory(np.array([0.0, 1.0]))
    r_ss = 1.0 / H.dc_gain
    for _ in range(20):
        r = r_ss + rng.normal(scale=0.3, size=int(rng.integers(5, 40))) * np.exp(-0.1 * np.arange(1))
        plants = [loop_gain(H, float(k)) for k in rng.uniform(0.9, 1.1, size=3)]
        res = evaluate(plants, [sequence_input(H, r, r_final=r_ss)], [step], band=band)
        for i, p in enumerate(plants):
            assert res.ks[i, 0, 0] == _scalar(p, sequence_input(p, r, r_final=r_ss), step, band)


def test_a_late_excursion_beyond_the_window_is_found():
    # Poles at 0.995 exp(+-0.05j): the step response rings for hundreds of samples, long past
    # the first window, so the settle sample must come from the tail bound.
    rho, th = 0.995, 0.05
    den = np.array([1.0, -2 * rho * np.cos(th), rho**2])
    H = optseek.System([den.sum()], den, 1e-4)
    traj = optseek.bang_bang(1)
    res = evaluate([H], [passthrough(H)], [traj])
    expected = _scalar(H, passthrough(H), traj)
    assert expected > 200  # brute force agrees: see tests/test_tail.py for the lfilter check
    assert res.ks[0, 0, 0] == expected and not res.fallback.any()


@pytest.mark.parametrize(
    "den",
    [
        [1.0, -1.0, 0.25],  # a double pole at 0.5: no partial-fraction form
        np.poly([0.9, 0.9 + 1e-9, 0.3]),  # two poles a hair apart: partial fractions would cancel catastrophically
    ],
)
def test_repeated_and_nearly_repeated_poles_stay_on_the_fast_route(den):
    den = np.asarray(den, dtype=float)
    H = optseek.System([den.sum()], den, 1e-4)
    trajs = [optseek.bang_bang(d) for d in (1, 3, 7)]
    res = evaluate([H, loop_gain(H, 1.05)], [passthrough(H)], trajs)
    assert not res.fallback.any()
    for i, p in enumerate([H, loop_gain(H, 1.05)]):
        for k, t in enumerate(trajs):
            assert res.ks[i, 0, k] == _scalar(p, passthrough(H), t)


def test_bad_arguments_are_clear_errors():
    H = optseek.load_problem("stw").system
    with pytest.raises(InverseError, match="sequence of closed loops"):
        evaluate(H, [inv.zpetc(H)], [optseek.bang_bang(1)])
    with pytest.raises(InverseError, match="Inverse objects"):
        evaluate([H], ["zpetc"], [optseek.bang_bang(1)])


def test_to_pandas_has_one_row_per_case():
    H = optseek.load_problem("stw").system
    res = evaluate([H], [inv.zpetc(H), inv.zmetc(H)], [optseek.bang_bang(d) for d in (1, 2, 3)])
    df = res.to_pandas()
    assert len(df) == 6 and set(df.columns) >= {"plant", "method", "d", "ks", "ts_ms"}
    assert res.to_dict()["ks"] == res.ks.tolist()


@given(stable_nmp_systems(unity_dc=True), st.floats(0.9, 1.1))
def test_batch_matches_the_verifier_on_random_systems(H, gain):
    """Every closed-form family (filter, generator, given sequence) on a random NMP loop and a perturbed copy."""
    Hk = loop_gain(H, gain)
    plants = [H, Hk] if Hk.is_stable else [H]  # a gain change can destabilize a random loop
    designs = []
    for make in (inv.zero_order, inv.zpetc, inv.x0_zero, inv.preact_infinite, inv.state_transfer):
        try:
            designs.append(make(H))
        except optseek.OptseekError:
            continue  # a method that does not apply to this draw
    trajs = [optseek.bang_bang(d) for d in (1, 4, 9)]
    res = evaluate(plants, designs, trajs)
    assert res.fallback.mean() <= 0.2  # the fast route is what is being tested, not the scalar one
    for i, p in enumerate(plants):
        for j, d in enumerate(designs):
            for k, t in enumerate(trajs):
                assert res.ks[i, j, k] == _scalar(p, d, t), (i, d.label, t.d)


@pytest.mark.parametrize("architecture", ["ffpi", "ffmpi"])
def test_plant_inverses_in_the_loop_match_the_verifier(hdd, architecture):
    """FFPI/FFMPI: the nominal plant inverse on perturbed plants inside the nominal loop."""
    from optseek.hdd_populations import ResonancePopulation

    members = ResonancePopulation(count=3, seed=5).members(hdd)
    P = hdd.loop.plant
    designs = [inv.zpetc(P), inv.zero_order(P)]
    trajs = [optseek.bang_bang(d) for d in (1, 6, 15)]
    res = evaluate([m.loop for m in members], designs, trajs, architecture=architecture)
    assert not res.fallback.any()
    for i, m in enumerate(members):
        for j, d in enumerate(designs):
            for k, t in enumerate(trajs):
                expected = optseek.simulate(m.loop, d, t, architecture=architecture, allow_mismatch=True).ks
                assert res.ks[i, j, k] == expected


def test_plant_inverses_need_loops(stw):
    with pytest.raises(InverseError, match="FFPI needs Loop plants"):
        evaluate([stw.system], [inv.zpetc(stw.system)], [optseek.bang_bang(1)], architecture="ffpi")
    with pytest.raises(InverseError, match="unknown architecture"):
        evaluate([stw.system], [inv.zpetc(stw.system)], [optseek.bang_bang(1)], architecture="ff")


def test_a_slowly_decaying_filter_on_resonant_members_stays_on_the_fast_route(hdd):
    """Taylor on perturbed HDD modes: the tail is proved far past the window, as simulate proves it."""
    from optseek.hdd_populations import ResonancePopulation

    members = [m.system for m in ResonancePopulation(count=4, seed=11).members(hdd)]
    design = inv.taylor(hdd.system, order=2)
    trajs = [optseek.bang_bang(d) for d in (2, 8, 20)]
    res = evaluate(members, [design], trajs)
    assert not res.fallback.any()
    for i, m in enumerate(members):
        for k, t in enumerate(trajs):
            assert res.ks[i, 0, k] == _scalar(m, design, t)


def test_plants_with_different_sample_times_are_refused(stw):
    other = optseek.System(stw.system.num, stw.system.den, 2 * stw.system.dt)
    with pytest.raises(optseek.errors.InverseError, match="share one sample time"):
        evaluate([stw.system, other], [optseek.inverses.zero_order(stw.system)], [optseek.bang_bang(1)])
