"""Populations as regions: parameters, vertices, grids, points; member i as it always was."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import optseek
from optseek.errors import InputError, LimitError
from optseek.hdd_populations import ResonancePopulation
from optseek.population import (
    MAX_COUNT,
    LoopGainPopulation,
    ModelListPopulation,
    member_rng,
)
from optseek.uncertainty import Parameter, UncertaintySet


def test_loop_gain_members_are_what_they_were():
    pop = LoopGainPopulation(low=0.85, high=1.15, count=50, seed=7)
    for i in (0, 3, 49):  # the documented draw: low + (high - low) U from SeedSequence(seed, spawn_key=(i,))
        k = 0.85 + 0.30 * np.random.default_rng(np.random.SeedSequence(7, spawn_key=(i,))).random()
        assert pop.member(optseek.System([0.5], [1, -0.5], 1.0), i).params == {"gain": k}


def test_loop_gain_set_vertices_and_grid(stw):
    pop = LoopGainPopulation(low=0.85, high=1.15, count=5, seed=1)
    space = pop.uncertainty
    assert space.kind == "box" and space.names == ("gain",) and space.nominal == {"gain": 1.0}
    assert [m.params["gain"] for m in pop.vertices(stw)] == [0.85, 1.15]
    grid = [m.params["gain"] for m in pop.grid(stw, 7)]
    assert grid == pytest.approx(np.linspace(0.85, 1.15, 7).tolist(), abs=1e-15)
    m = pop.member_at(stw, {"gain": 0.9})
    assert m.origin == "point" and m.index == -1
    num, den = stw.system.num, stw.system.den  # H_k by the formula of the module docstring
    assert np.allclose(m.system.num, 0.9 * num)
    assert np.allclose(m.system.den, den + (0.9 - 1) * np.concatenate([np.zeros(len(den) - len(num)), num]))


def test_resonance_vertices_follow_the_documented_rule(hdd):
    pop = ResonancePopulation(count=3, seed=2)
    space = pop.uncertainty
    m = pop.modes
    assert len(space.parameters) == 3 * m
    verts = space.vertices()
    assert len(verts) == 8 * m + 8  # each mode's 8 corners with the rest nominal, plus 8 all-modes corners
    lows = {p.name: p.low for p in space.parameters}
    highs = {p.name: p.high for p in space.parameters}
    for v in verts:
        assert all(lows[n] <= x <= highs[n] for n, x in v.items())
        off = [n for n, x in v.items() if x != 1.0]
        assert all(v[n] in (lows[n], highs[n]) for n in off)
    assert {n: lows[n] for n in lows} in verts and {n: highs[n] for n in highs} in verts
    grid = space.grid(10)  # the vertices, then 10 Halton points inside the box
    assert grid[: len(verts)] == verts and len(grid) == len(verts) + 10
    assert all(lows[n] <= x <= highs[n] for g in grid for n, x in g.items())


def test_resonance_member_i_is_its_documented_draw(hdd):
    pop = ResonancePopulation(count=4, seed=11)
    rng = member_rng(11, 2)
    m = pop.modes
    f = rng.uniform(0.95, 1.05, m)
    member = pop.member(hdd, 2)
    assert [member.params[f"freq_{j}"] for j in range(m)] == f.tolist()
    again = pop.member_at(hdd, member.params)
    assert np.allclose(again.system.den, member.system.den) and np.allclose(again.system.num, member.system.num)


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda s: LoopGainPopulation(count=3).member(s, 1.5), InputError, "member index must be an integer"),
        (lambda s: LoopGainPopulation(count=3).member(s, 3), InputError, "outside the population"),
        (lambda s: LoopGainPopulation(count=MAX_COUNT + 1), LimitError, "exceeds the cap"),
        (lambda s: ModelListPopulation(models=(1, 2)), InputError, "models\\[0\\] is not a closed loop"),
        (lambda s: LoopGainPopulation().member_at(s, {"gain": 2.0}), InputError, "outside its range"),
        (lambda s: LoopGainPopulation().member_at(s, {"k": 1.0}), InputError, "unknown: k"),
        (lambda s: LoopGainPopulation().member_at(s, {"gain": float("nan")}), InputError, "finite"),
        (lambda s: LoopGainPopulation().uncertainty.grid(-1), InputError, "grid size"),
    ],
)
def test_bad_points_and_populations_get_clear_errors(stw, call, error, match):
    with pytest.raises(error, match=match):
        call(stw)


def test_a_model_list_is_a_finite_set(stw):
    pop = ModelListPopulation(models=(stw.system, optseek.population.loop_gain(stw.system, 1.1)))
    assert pop.uncertainty.kind == "finite" and pop.count == 2
    assert [m.params for m in pop.vertices(stw)] == [{"model": 0.0}, {"model": 1.0}]  # every model is a vertex
    assert pop.member(stw, 1).params == {"model": 1.0}


def test_full_corners_for_small_boxes():
    space = UncertaintySet("box", (Parameter("a", 0, 1, 0.5), Parameter("b", 1, 2, 1.5), Parameter("c", 3, 3, 3)))
    assert sorted(tuple(v.values()) for v in space.vertices()) == [(0, 1, 3), (0, 2, 3), (1, 1, 3), (1, 2, 3)]
    u = space.to_unit({"a": 0.25, "b": 1.5, "c": 3})
    assert u.tolist() == [0.25, 0.5, 0.0] and space.from_unit(u) == {"a": 0.25, "b": 1.5, "c": 3.0}


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("a", 2.0, 1.0, 1.5), "low = 2.0 exceeds high = 1.0"),
        (("a", -1.0, 1.0, 0.5, "log"), "a logarithmic range needs low > 0"),
        (("a", 0.0, 1.0, 2.0), r"nominal = 2.0 lies outside \[0.0, 1.0\]"),
        (("a", 0.0, float("inf"), 0.5), "high must be a finite number"),
    ],
)
def test_a_parameter_refuses_a_range_it_cannot_be(args, message):
    with pytest.raises(InputError, match=message):
        Parameter(*args)


@pytest.mark.parametrize("extra", [0, 1])
def test_a_box_at_the_full_corner_limit_gets_every_corner(extra):
    """FULL_VERTICES_MAX parameters: all 2^n corners; one more: the group rule (far fewer, each still a corner)."""
    from optseek.uncertainty import FULL_VERTICES_MAX

    n = FULL_VERTICES_MAX + extra
    space = UncertaintySet("box", tuple(Parameter(f"p{i}", 0.0, 1.0, 0.5) for i in range(n)))
    corners = {tuple(v.values()) for v in space.vertices()}
    if extra == 0:
        assert len(corners) == 2**n
        assert corners == set(itertools.product((0.0, 1.0), repeat=n))
    else:
        assert len(corners) < 2**n  # the group rule: each parameter's two ends with the rest nominal, and the two
        assert (0.0,) * n in corners and (1.0,) * n in corners  # all-low and all-high corners


@pytest.mark.parametrize("scale", ["Log", "logarithmic", "", None])
def test_a_parameter_refuses_an_unknown_scale(scale):
    with pytest.raises(InputError, match="scale must be 'linear' or 'log'"):
        Parameter("a", 1.0, 2.0, 1.5, scale)
