"""The HDD populations: the resonance box and the Fig. 1-style spread, as data and as sets."""

from __future__ import annotations

import numpy as np
import pytest

from optseek.errors import InputError, UnstableSystemError
from optseek.hdd import HDDPlantParams
from optseek.hdd_populations import SPLIT_HZ, ResonancePopulation, SpreadPopulation
from optseek.programs import robust_settle_time


@pytest.fixture(scope="module")
def spread():
    return SpreadPopulation(count=40, seed=3)


def test_member_i_is_deterministic_and_order_free(hdd, spread):
    a = spread.member(hdd, 17)
    again = SpreadPopulation(count=40, seed=3).members(hdd, [20, 17])[1]
    assert a.params == again.params
    assert np.array_equal(a.system.den, again.system.den)
    assert a.params != spread.member(hdd, 18).params
    assert SpreadPopulation(count=40, seed=4).member(hdd, 17).params != a.params


def test_tight_below_7_khz_wide_above(hdd, spread):
    """Each member's factors lie in its side's range, and the two sides differ as Fig. 1 does."""
    freqs = HDDPlantParams().freqs_hz
    unc = spread.uncertainty
    spans = {p.name: p.high - p.low for p in unc.parameters}
    for j, f in enumerate(freqs):
        want = 2 * (spread.high_freq_spread if f >= SPLIT_HZ else spread.freq_spread)
        assert spans[f"freq_{j}"] == pytest.approx(want)
    for m in spread.members(hdd):
        unc.check(m.params)  # inside the box
        assert all(spread.extra_low_hz <= m.params[f"extra_freq_{e}"] <= spread.extra_high_hz for e in range(2))
    assert spread.high_freq_spread >= 4 * spread.freq_spread


def test_extra_modes_enter_the_plant(hdd, spread):
    nominal = spread.member_at(hdd, spread.uncertainty.nominal)
    assert np.allclose(nominal.system.den, hdd.system.den)  # extra gains 0: the nominal plant
    loud = spread.member_at(hdd, spread.uncertainty.nominal | {"extra_gain_0": 0.05, "extra_freq_0": 9000.0})
    assert loud.system.order == hdd.system.order + 2  # one extra mode (the other has no gain): two states
    w = 2 * np.pi * 9000.0 * hdd.system.dt
    poles = np.roots(loud.system.den)
    assert np.min(np.abs(np.angle(poles) - w)) < 0.02  # a lightly damped pole near 9 kHz


def test_every_vertex_is_a_stable_loop(hdd, spread):
    vertices = spread.vertices(hdd)  # building one checks its closed loop's stability
    assert len(vertices) == 8 * (7 + 2) + 8


def test_declared_modes_cover_the_extra_range(hdd, spread):
    ranges = spread.mode_ranges(hdd)
    assert any(r.low_hz == spread.extra_low_hz and r.high_hz == spread.extra_high_hz for r in ranges)
    low = [r for r in ranges if r.high_hz < SPLIT_HZ]
    assert low and all((r.high_hz - r.low_hz) / r.centre_hz == pytest.approx(2 * spread.freq_spread) for r in low)


def test_resonance_modes_are_the_lightly_damped_ones(hdd):
    ranges = ResonancePopulation(count=1).mode_ranges(hdd)
    assert len(ranges) == 6 and not any("90 Hz" in r.name for r in ranges)


def test_declared_modes_are_the_ranges_or_an_error_naming_who_asked(hdd, spread):
    from optseek.population import LoopGainPopulation

    assert spread.declared_modes(hdd, needed_by="x") == spread.mode_ranges(hdd)
    with pytest.raises(InputError, match=r"--vibration-level needs .*LoopGainPopulation declares none.*'resonance'"):
        LoopGainPopulation(count=3).declared_modes(hdd, needed_by="--vibration-level")


@pytest.mark.parametrize(
    "kw",
    [dict(extra_modes=-1), dict(extra_modes=9), dict(extra_gain=-0.1), dict(extra_low_hz=9000, extra_high_hz=8000)],
)
def test_bad_spread_settings_are_refused(kw):
    with pytest.raises(InputError):
        SpreadPopulation(**kw)


def test_a_study_spec_names_the_spread_kind(tmp_path):
    from optseek.studies.spec import load_spec

    spec = tmp_path / "s.toml"
    spec.write_text(
        'name = "s"\nproblem = "ieej_hdd"\n[population]\nkind = "spread"\ncount = 3\nextra_modes = 1\n'
        '[trajectories]\nd = [2]\n[[methods]]\nname = "zero_order"\n'
    )
    s = load_spec(spec)
    assert isinstance(s.population, SpreadPopulation) and s.population.extra_modes == 1
    assert s.to_dict()["population"]["kind"] == "spread"


def test_a_drive_the_compensator_does_not_stabilize_is_a_member_not_an_error(hdd):
    # With gains this wide the shipped compensator loses some drives: each stays in the population
    # (its loop never settles) instead of making the population unusable.
    wide = SpreadPopulation(count=20, seed=1, high_gain_spread=0.9, gain_spread=0.5)
    members = wide.members(hdd)
    unstable = [m for m in members if not m.system.is_stable]
    assert unstable and all(m.loop is None for m in unstable)
    assert all(m.loop is not None for m in members if m.system.is_stable)
    # ... and a robust design over them is refused up front, naming the first such loop.
    with pytest.raises(UnstableSystemError, match=f"first: member {unstable[0].index}, pole radius"):
        robust_settle_time(hdd, wide, horizon=200)
