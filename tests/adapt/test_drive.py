"""The simulated drive: noise of the stated level, repeatable seeds, runout through S = 1 - H, clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from optseek.adapt import Drive, InputSequence, Runout, measured_ks, start_design, true_ks
from optseek.errors import InputError, OptseekError
from optseek.lti import filter_tf
from optseek.population import loop_gain
from optseek.simulation import simulate
from optseek.trajectories import bang_bang


def test_a_seek_is_the_true_output_plus_noise_of_the_stated_level(stw):
    H = loop_gain(stw.system, 1.1)
    drive = Drive(H, stw.band, noise=0.02, seed=4, window=2000)
    ff = InputSequence([1.0], 1.0)
    y = drive.seek(ff)
    n = y - filter_tf(H.num, H.den, ff.sequence(2000))
    # 2000 samples: the sample std of Gaussian noise is within 4 / sqrt(2 * 2000) = 6 % of sigma.
    assert np.std(n) == pytest.approx(0.02, rel=0.06)
    assert abs(np.mean(n)) < 4 * 0.02 / np.sqrt(2000)


def test_seeks_are_repeatable_by_seed_and_independent_between_seeks(stw):
    ff = InputSequence([1.0], 1.0)
    a, b = Drive(stw.system, stw.band, seed=9), Drive(stw.system, stw.band, seed=9)
    first = [a.seek(ff), a.seek(ff)]
    assert np.array_equal(first[0], b.seek(ff)) and np.array_equal(first[1], b.seek(ff))
    assert not np.array_equal(first[0], first[1])
    assert a.count == 2


def test_members_get_distinct_noise_from_one_seed(stw, gain_pop):
    ff = InputSequence([1.0], 1.0)
    d0 = Drive.of(gain_pop, stw, 0, band=stw.band, seed=3)
    d1 = Drive.of(gain_pop, stw, 1, band=stw.band, seed=3)
    e0 = d0.seek(ff) - filter_tf(d0.truth.num, d0.truth.den, ff.sequence(200))
    e1 = d1.seek(ff) - filter_tf(d1.truth.num, d1.truth.den, ff.sequence(200))
    assert abs(np.corrcoef(e0, e1)[0, 1]) < 0.3
    assert d0.member.params["gain"] == gain_pop.member(stw, 0).params["gain"]


def test_runout_is_the_disturbance_filtered_by_the_sensitivity(stw):
    """Runout enters at the loop's output: the seek shows ``S = 1 - H`` times each harmonic, a new phase per seek."""
    A = 0.02
    drive = Drive(stw.system, stw.band, noise=0.0, runout=A, seed=1, window=4000)
    ff = InputSequence([1.0], 1.0)
    clean = filter_tf(stw.system.num, stw.system.den, ff.sequence(4000))
    ro = drive.seek(ff) - clean
    H = stw.system
    gains = []
    for h in (1, 2, 3):
        z = np.exp(2j * np.pi * h * 120.0 * H.dt)
        gains.append(A / h * abs(1 - np.polyval(H.num, z) / np.polyval(H.den, z)))
    assert np.max(np.abs(ro)) <= sum(gains) * (1 + 1e-9)
    assert np.max(np.abs(ro)) >= 0.5 * gains[0]  # the fundamental shows over 4000 samples (> 1 period)
    assert not np.allclose(ro, drive.seek(ff) - clean)


def test_true_ks_is_the_core_metric(stw):
    start = start_design(stw)
    H = loop_gain(stw.system, 0.9)
    core = simulate(H, start.inverse, bang_bang(start.d, final=stw.band.target), band=stw.band, allow_mismatch=True)
    assert true_ks(start, H, stw.band) == core.ks == Drive(H, stw.band).true_ks(start)


def test_measured_ks_is_the_last_exit_plus_one(stw):
    y = np.ones(10)
    y[3] = 2.0
    assert measured_ks(y, stw.band) == 4
    assert measured_ks(np.ones(5), stw.band) == 0


@pytest.mark.parametrize(
    "kw",
    [
        {"noise": -0.1},
        {"noise": 2.0},
        {"noise": float("nan")},
        {"noise": "x"},
        {"seed": -1},
        {"seed": 1.5},
        {"window": 3},
        {"runout": -1.0},
    ],
)
def test_bad_drive_arguments_are_clear_errors(stw, kw):
    with pytest.raises(OptseekError):
        Drive(stw.system, stw.band, **kw)


def test_a_drive_needs_a_system_and_a_band(stw):
    with pytest.raises(InputError, match="System"):
        Drive("H", stw.band)
    with pytest.raises(InputError, match="Band"):
        Drive(stw.system, 0.05)


def test_runout_arguments_are_checked():
    with pytest.raises(OptseekError):
        Runout(0.01, spindle_hz=-1)
    with pytest.raises(OptseekError):
        Runout(0.01, harmonics=0)


def test_an_input_longer_than_the_seek_is_a_clear_error(stw):
    with pytest.raises(InputError, match="window"):
        Drive(stw.system, stw.band, window=20).seek(InputSequence(np.ones(30), 1.0))


def test_an_unstable_drive_is_refused_by_name(stw):
    from optseek.errors import UnstableSystemError
    from optseek.population import LoopGainPopulation, loop_gain

    with pytest.raises(UnstableSystemError, match="pole radius"):
        Drive(loop_gain(stw.system, 3.0), stw.band)
    with pytest.raises(InputError, match="seed must be a non-negative integer"):
        Drive.of(LoopGainPopulation(count=3), stw, 0, band=stw.band, seed=-1)


def test_a_population_with_unstable_drives_is_refused_before_any_work(stw, capsys, tmp_path):
    """Loop gains up to 4 (STW is unstable above ~2.3): named, not averaged as if the window were a settle time."""
    import warnings

    from optseek.adapt import adapt_population
    from optseek.cli import main
    from optseek.errors import UnstableSystemError
    from optseek.population import LoopGainPopulation

    pop = LoopGainPopulation(low=0.85, high=4.0, count=6, seed=1)
    unstable = [i for i in range(6) if not pop.member(stw, i).system.is_stable]
    assert unstable and len(unstable) < 6
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow warning leaks either
        with pytest.raises(UnstableSystemError, match=f"members {', '.join(map(str, unstable))}"):
            adapt_population(stw, pop, "ilc", seeks=2, r_max=2.0)
    toml = tmp_path / "pop.toml"
    toml.write_text('[population]\nkind = "loop_gain"\nlow = 0.85\nhigh = 4.0\ncount = 6\nseed = 1\n')
    code = main(["adapt", "--problem", "stw", "--population", str(toml), "--law", "ilc", "--seeks", "2", "--json"])
    out, err = capsys.readouterr()
    assert code == 1 and out == "" and "unstable closed loops" in err and "Warning" not in err
    stable = [i for i in range(6) if i not in unstable]
    rep = adapt_population(stw, pop, "ilc", seeks=1, r_max=2.0, members=stable, evaluation_seeks=0, optimum=False)
    assert len(rep.drives) == len(stable)  # the advice works: the stable members adapt
    with pytest.raises(InputError, match="more than once"):
        adapt_population(stw, pop, "ilc", seeks=1, members=[stable[0], stable[0]])
    with pytest.raises(InputError, match="seed must be a non-negative integer"):
        adapt_population(stw, pop, "ilc", seeks=1, members=stable, seed=-1)
