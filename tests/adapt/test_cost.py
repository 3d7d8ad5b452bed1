"""optseek.adapt.cost: each law's update between seeks, counted from the sizes it works with."""

from __future__ import annotations

import dataclasses

import pytest

from optseek.adapt import AdaptContext, Drive, adapt_drive, make_law
from optseek.adapt.cost import UpdateCost
from optseek.adapt.laws import LAWS
from optseek.population import loop_gain


def _stepped(ctx, name, seeks=3, **options):
    law = make_law(name, ctx, **options)
    drive = Drive(loop_gain(ctx.problem.system, 1.1), ctx.band, noise=0.01, seed=2, window=ctx.window)
    adapt_drive(drive, law, ctx, seeks=seeks, evaluation_seeks=0, optimum=False)
    return law


@pytest.mark.parametrize("name", sorted(LAWS))
def test_every_law_reports_its_update_cost_and_what_it_leaves_out(ctx, name):
    c = _stepped(ctx, name).update_cost()
    assert isinstance(c, UpdateCost)
    counts = (c.multiply_adds, c.multiply_adds_fixed, c.memory_words)
    if None in counts:  # not counted: it says why
        assert counts == (None, None, None) and c.not_counted
    else:
        assert 0 < c.multiply_adds_fixed < c.multiply_adds  # a frozen gain saves work
        assert c.memory_words >= ctx.window  # it keeps at least the seek it learns from
    assert set(c.to_dict()) == {f.name for f in dataclasses.fields(UpdateCost)}


@pytest.mark.parametrize("name", ["ilc", "inverse", "kernel"])
def test_a_longer_seek_costs_more_arithmetic_and_memory(stw, gain_pop, name):
    """The counts follow the sizes the law works with (the seek's N samples), not a table of constants."""
    short, long = (AdaptContext(stw, gain_pop, stw.band, r_max=2.0, window=w) for w in (200, 400))
    a, b = (_stepped(c, name).update_cost() for c in (short, long))
    assert b.multiply_adds_fixed > a.multiply_adds_fixed
    assert b.memory_words > a.memory_words


def test_the_kernel_update_counts_the_decays_its_search_tried(ctx):
    law = _stepped(ctx, "kernel")
    c = law.update_cost()
    n, N = law.last.taps, ctx.window
    # Each decay tried is one n x n eigendecomposition (~9 n^3): the count moves with the search.
    per_decay = 9 * n**3 + n * n
    assert c.multiply_adds - law.last.evaluations * per_decay == N * n * n + 2 * n**3
    assert "QP" in c.not_counted


def test_a_kernel_law_before_its_first_step_says_it_is_not_counted_yet(ctx):
    c = make_law("kernel", ctx).update_cost()
    assert c.multiply_adds is None and "first step" in c.not_counted


def test_ident_reports_its_successors_cost_after_a_hand_over(ctx):
    law = make_law("ident", ctx)
    assert law.update_cost().multiply_adds is None  # its own fit is not counted
    law.successor = make_law("kernel", ctx)  # as a failed model check hands it over
    assert law.update_cost().law == "kernel"
