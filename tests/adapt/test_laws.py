"""The laws on STW drives: each improves on the nominal start; the registry and the context check their input."""

from __future__ import annotations

import numpy as np
import pytest

from optseek.adapt import (
    LAWS,
    AdaptContext,
    AdaptLaw,
    Drive,
    InputSequence,
    adapt_drive,
    make_law,
    register_law,
    start_design,
)
from optseek.adapt.laws import R_MAX_RTOL
from optseek.errors import InputError
from optseek.population import loop_gain
from optseek.population_kinds import load_population

EDGE_GAINS = (0.85, 1.15)  # the range's vertices: where the nominal design does worst


@pytest.mark.parametrize("robust", ["margin", "corners"])
@pytest.mark.parametrize("gain", EDGE_GAINS)
def test_ident_reaches_the_drives_own_optimum_at_the_edges(stw, ctx, gain, robust):
    drive = Drive(loop_gain(stw.system, gain), stw.band, noise=0.01, seed=1)
    res = adapt_drive(drive, "ident", ctx, seeks=4, evaluation_seeks=0, robust=robust)
    assert res.own_optimum is not None
    assert res.final_ks <= res.own_optimum + 1
    assert res.final_ks < res.start_ks
    est = res.info["estimate"]["params"]["gain"]
    assert est == pytest.approx(gain, abs=0.01)


@pytest.mark.parametrize("law", ["ilc", "inverse"])
@pytest.mark.parametrize("gain", EDGE_GAINS)
def test_the_model_free_laws_improve_on_the_start_at_the_edges(stw, ctx, law, gain):
    drive = Drive(loop_gain(stw.system, gain), stw.band, noise=0.01, seed=1)
    res = adapt_drive(drive, law, ctx, seeks=10, evaluation_seeks=0, optimum=False)
    assert res.final_ks < res.start_ks
    assert len(res.ks_by_seek) == 11 and len(res.measured_ks_by_seek) == 10


def test_the_inverse_law_returns_a_filter_with_the_start_dc_gain(stw, ctx):
    drive = Drive(loop_gain(stw.system, 0.9), stw.band, noise=0.01, seed=3)
    res = adapt_drive(drive, "inverse", ctx, seeks=6, evaluation_seeks=0, optimum=False)
    inv, start = res.final.inverse, start_design(stw).inverse
    assert np.sum(inv.num) / np.sum(inv.den) == pytest.approx(np.sum(start.num) / np.sum(start.den), rel=1e-9)
    assert {"num", "den", "kp", "d"} <= set(res.to_dict())


@pytest.mark.parametrize("gain", EDGE_GAINS)
def test_ident_with_the_fixed_order_redesign_reaches_the_own_optimum_at_the_edges(stw, ctx, gain):
    """Fig. 3's architecture with V redesigned from the estimate: a filter of the start's order."""
    drive = Drive(loop_gain(stw.system, gain), stw.band, noise=0.01, seed=1)
    res = adapt_drive(drive, "ident", ctx, seeks=3, evaluation_seeks=0, redesign="fixed_order")
    assert res.final.kind == "filter"
    assert len(res.final.inverse.den) == len(start_design(stw).inverse.den)
    assert res.own_optimum is not None and res.final_ks <= res.own_optimum + 1 < res.start_ks
    assert np.max(np.abs(res.final.sequence(200))) <= 2.0 + 1e-6


def test_ident_with_the_inverse_redesign_gives_a_filter(stw, ctx):
    drive = Drive(loop_gain(stw.system, 1.15), stw.band, noise=0.01, seed=1)
    res = adapt_drive(drive, "ident", ctx, seeks=3, evaluation_seeks=0, optimum=False, redesign="inverse")
    assert res.final.kind == "filter" and res.final_ks <= res.start_ks


def test_every_design_respects_r_max(stw, ctx):
    for law in ("ident", "ilc", "inverse"):
        drive = Drive(loop_gain(stw.system, 0.85), stw.band, noise=0.01, seed=4)
        res = adapt_drive(drive, law, ctx, seeks=5, evaluation_seeks=0, optimum=False)
        if res.final is not start_design(stw):
            assert np.max(np.abs(res.final.sequence(200))) <= 2.0 + 1e-6


def test_the_registry_takes_a_new_law(stw, ctx):
    class Repeat(AdaptLaw):
        """Never updates."""

        name = "repeat_test"

        def propose(self, history, accepted):
            return None

    register_law(Repeat)
    try:
        res = adapt_drive(Drive(stw.system, stw.band, seed=1), "repeat_test", ctx, seeks=3, optimum=False)
        assert res.reverted == 0 and set(res.ks_by_seek) == {res.start_ks}
        with pytest.raises(InputError, match="registered already"):
            register_law(Repeat)
    finally:
        LAWS.pop("repeat_test")


@pytest.mark.parametrize("cls", [int, type("NoName", (AdaptLaw,), {"name": "not an id"})])
def test_register_law_rejects_what_is_not_a_law(cls):
    with pytest.raises(InputError):
        register_law(cls)


def test_make_law_names_the_choices(ctx):
    with pytest.raises(InputError, match="ident, ilc, inverse"):
        make_law("nope", ctx)
    with pytest.raises(InputError, match="confidence"):
        make_law("ident", ctx, confidence=-1)
    with pytest.raises(InputError, match="law 'ilc'"):
        make_law("ilc", ctx, gain=2)
    with pytest.raises(InputError, match="redesign"):
        make_law("ident", ctx, redesign="magic")
    with pytest.raises(InputError, match="fixed_order"):
        make_law("ident", ctx, order=4)
    with pytest.raises(InputError, match="order must be"):
        make_law("ident", ctx, redesign="fixed_order", order=0)
    with pytest.raises(InputError, match="margin, corners, axes"):
        make_law("ident", ctx, robust="box")
    with pytest.raises(InputError, match="confidence"):
        make_law("ident", ctx, confidence="2")


def test_ident_corners_need_few_parameters(hdd):
    """The resonance population has 21 parameters: 2^21 corners is a clear error, not a hang."""
    pop = load_population("problems/populations/hdd-resonance-1000.toml")
    with pytest.raises(InputError, match="robust='margin'"):
        make_law("ident", AdaptContext(hdd, pop, hdd.band), robust="corners")
    assert make_law("ident", AdaptContext(hdd, pop, hdd.band)).robust == "margin"


def test_ident_claims_for_every_instant_where_the_members_carry_their_plants(hdd, ctx):
    """``intersample`` follows the population by default, refuses True without plants; ``axes`` gives 2 AXES plants
    at ``estimate +- confidence sqrt(lambda) v``, the members themselves (with their plants) when designing for every
    instant; ``prefers`` has no say at the samples or before an estimate."""
    from optseek.adapt import ident
    from optseek.adapt.estimation import Estimate

    pop = load_population("problems/populations/hdd-resonance-1000.toml")
    hctx = AdaptContext(hdd, pop, hdd.band, r_max=3.0)
    law = make_law("ident", hctx, robust="axes")
    assert law.intersample and not make_law("ident", hctx, intersample=False).intersample
    assert not make_law("ident", ctx).intersample  # STW gain: closed loops alone
    with pytest.raises(InputError, match="continuous plants"):
        make_law("ident", ctx, intersample=True)
    with pytest.raises(InputError, match="True, False or None"):
        make_law("ident", hctx, intersample=16)
    start = hctx.start()
    assert not law.prefers(start, start)  # no estimate yet
    U = pop.uncertainty
    n = len(U.parameters)
    cov = np.diag(np.linspace(1e-6, 1e-3, n))  # the widest axes: the last two parameters
    unit = U.to_unit(U.nominal)
    loop = pop.member_at(hdd, U.nominal).system
    est = Estimate(dict(U.nominal), dict.fromkeys(U.names, 0.0), 0.01, 0.01, 1, 1, True, loop, unit, cov)
    plants = law._plants(est)
    assert len(plants) == 2 * ident.AXES and all(p.sampled is not None for p in plants)
    moved = [np.flatnonzero(np.abs(U.to_unit(p.params) - unit) > 1e-12) for p in plants]
    assert [list(m) for m in moved] == [[n - 1], [n - 1], [n - 2], [n - 2]]
    step = abs(U.to_unit(plants[0].params)[n - 1] - unit[n - 1])
    assert step == pytest.approx(min(ident.CONFIDENCE * np.sqrt(1e-3), unit[n - 1], 1 - unit[n - 1]))
    samples = make_law("ident", hctx, robust="axes", intersample=False)
    assert all(not hasattr(p, "sampled") for p in samples._plants(est))  # closed loops at the samples


def test_ident_redesigns_from_its_last_settle_time(stw, ctx):
    """The warm start: each program redesign's k_s is the next one's first upper bracket."""
    drive = Drive(loop_gain(stw.system, 1.1), stw.band, noise=0.01, seed=2)
    law = make_law("ident", ctx)
    assert law.designed_ks is None
    res = adapt_drive(drive, law, ctx, seeks=3, evaluation_seeks=0, optimum=False)
    assert law.designed_ks is not None and law.designed_ks <= res.start_ks


def test_ident_needs_the_model_structure(stw):
    with pytest.raises(InputError, match="population"):
        make_law("ident", AdaptContext(stw, None, stw.band))


@pytest.mark.parametrize(
    "kw",
    [{"r_max": -1.0}, {"r_max": float("inf")}, {"horizon": 0}, {"horizon": 200}, {"band_margin": 1.0}, {"window": 3}],
)
def test_the_context_checks_its_bounds(stw, gain_pop, kw):
    with pytest.raises(InputError):
        AdaptContext(stw, gain_pop, stw.band, **kw)


@pytest.mark.parametrize("kw", [{"seeks": 0}, {"seeks": 1.5}, {"evaluation_seeks": -1}])
def test_adapt_drive_checks_its_counts(stw, ctx, kw):
    with pytest.raises(InputError):
        adapt_drive(Drive(stw.system, stw.band), "ilc", ctx, **kw)


def test_a_drive_and_context_of_different_windows_are_a_clear_error(stw, ctx):
    with pytest.raises(InputError, match="samples per seek"):
        adapt_drive(Drive(stw.system, stw.band, window=300), "ilc", ctx)


def test_a_bound_below_the_final_input_is_a_clear_error(stw, gain_pop):
    with pytest.raises(InputError, match="r_ss"):
        AdaptContext(stw, gain_pop, stw.band, r_max=0.5)


def test_the_start_designs_cache_key_includes_the_system(stw):
    """A variant of one problem (same name, another loop) gets its own start design, not the first one's."""
    import dataclasses

    from optseek.adapt.laws import best_zero_order

    first = start_design(stw)
    variant = dataclasses.replace(stw, system=loop_gain(stw.system, 0.5))
    got = start_design(variant)
    assert got.inverse.system is not first.inverse.system
    assert np.array_equal(got.inverse.system.den, variant.system.den)
    assert np.array_equal(got.inverse.num, best_zero_order(variant.system, variant.band).inverse.num)
    assert not np.array_equal(got.inverse.num, first.inverse.num)
    again = start_design(stw)
    assert np.array_equal(again.inverse.system.den, stw.system.den) and again.d == first.d


def test_a_short_window_is_named_not_the_horizon_it_clips(stw, gain_pop):
    from optseek.errors import LimitError

    with pytest.raises(LimitError, match=r"a seek window must be an integer in 16 \.\. 100000, got 3"):
        AdaptContext(stw, gain_pop, stw.band, window=3)


class _Recording(Drive):
    """A drive that records the largest |r| of every seek it is asked to make."""

    peak = 0.0

    def seek(self, ff):
        self.peak = max(self.peak, float(np.max(np.abs(ff.sequence(self.window)))))
        return super().seek(ff)


@pytest.mark.parametrize(
    ("law", "options"),
    [
        ("ilc", {}),
        ("inverse", {}),
        ("kernel", {}),
        ("ident", {}),
        ("ident", {"redesign": "inverse"}),
        ("ident", {"redesign": "fixed_order"}),
        ("ident", {"robust": "corners"}),
        ("ident", {"model_check": False, "redesign": "inverse"}),
    ],
)
@pytest.mark.parametrize("gain", [0.8, 1.2])
def test_every_law_and_redesign_keeps_r_max_on_every_seek(stw, gain_pop, law, options, gain):
    """A tight bound (the start needs 1.23 of it) on drives at the range's edges, where inverses ask for more."""
    r_max = 1.3
    ctx = AdaptContext(stw, gain_pop, stw.band, r_max=r_max)
    drive = _Recording(loop_gain(stw.system, gain), stw.band, noise=0.01, seed=4)
    res = adapt_drive(drive, law, ctx, seeks=5, evaluation_seeks=1, optimum=False, **options)
    assert 0 < drive.peak <= r_max * (1 + R_MAX_RTOL)
    assert float(np.max(np.abs(res.final.sequence(ctx.window)))) <= r_max * (1 + R_MAX_RTOL)


def test_a_law_that_proposes_beyond_r_max_is_stopped_with_its_name(stw, ctx):
    class Greedy(AdaptLaw):
        name = "greedy"

        def propose(self, history, accepted):
            return InputSequence(np.full(10, 5.0), 1.0)

    with pytest.raises(InputError, match=r"greedy.*\|r\| = 5 above r_max = 2"):
        adapt_drive(Drive(stw.system, stw.band, seed=1), Greedy(ctx), ctx, seeks=2, optimum=False)


def test_ident_falls_back_to_the_contexts_margin_when_its_sized_margin_leaves_no_input(stw, ctx, monkeypatch):
    """The redesign is asked at the sized margin first and then at the context's own: when no input meets
    the first (a wide spread), the drive is not left without a proposal (the safeguard guards the rest)."""
    import optseek.adapt.ident as ident

    asked: list[tuple[float, ...]] = []
    real = ident.settle_redesign

    def refusing_wide_margins(c, system, margins, **kw):
        asked.append(tuple(margins))
        narrow = [m for m in margins if m <= c.band_margin]  # as if no input met a margin above the context's
        return real(c, system, narrow, **kw) if narrow else None

    monkeypatch.setattr(ident, "settle_redesign", refusing_wide_margins)
    drive = Drive(loop_gain(stw.system, 1.1), stw.band, noise=0.01, seed=2)
    res = adapt_drive(drive, "ident", ctx, seeks=3, evaluation_seeks=0, optimum=False)
    assert asked and all(m[-1] == ctx.band_margin for m in asked)  # the context's margin is always offered
    assert any(m[0] > ctx.band_margin for m in asked)  # and the sized margin, refused here, came first
    assert any(res.accepted_by_seek[1:]) and res.final_ks <= res.start_ks  # the fallback's update was kept
