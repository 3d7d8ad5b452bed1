"""optseek.defaults: one place for the time limits, read at call time, a keyword in a call always winning."""

from __future__ import annotations

import pytest

import optseek
from optseek import defaults
from optseek.errors import InputError
from optseek.programs import min_settle_time
from optseek.programs.search import SettleSearch
from optseek.programs.spec import ProgramSpec


@pytest.fixture(autouse=True)
def _factory():
    defaults.reset_defaults()
    yield
    defaults.reset_defaults()


@pytest.fixture
def spec(stw):
    return ProgramSpec((stw.system,), horizon=40, band=stw.band)


def test_a_changed_default_reaches_the_next_call_and_a_keyword_wins(spec):
    assert SettleSearch(spec).time_limit == defaults.FACTORY["programs.time_limit"].value
    defaults.set_defaults("programs", time_limit=7.5)
    assert SettleSearch(spec).time_limit == 7.5
    assert SettleSearch(spec, time_limit=2.0).time_limit == 2.0
    defaults.reset_defaults()
    assert SettleSearch(spec).time_limit == 30.0


def test_the_answer_does_not_depend_on_a_generous_limit(stw):
    base = min_settle_time(stw.system, r_max=2.0, sensitivity_gains=None)
    defaults.set_defaults("programs", time_limit=120.0)
    assert min_settle_time(stw.system, r_max=2.0, sensitivity_gains=None).ks == base.ks == 4


@pytest.mark.parametrize(
    ("module", "kw", "match"),
    [
        ("programs", {"time_limit": -1}, "not a positive number"),
        ("programs", {"time_limit": True}, "not a positive number"),
        ("programs", {"time_limit": float("inf")}, "not a positive number"),
        ("programs", {"time_limt": 5}, "unknown default 'programs.time_limt'"),
        ("nope", {"time_limit": 5}, "known: programs.time_limit"),
        (
            "simulation",
            {"max_window": 10**9},
            r"simulation.max_window'\] = 1000000000 samples lies outside 16 .. 1048576",
        ),
        ("simulation", {"max_window": 8}, "lies outside 16 .. 1048576"),
    ],
)
def test_a_bad_default_is_refused_and_nothing_changes(module, kw, match):
    before = dict(defaults.defaults)
    with pytest.raises(InputError, match=match):
        defaults.set_defaults(module, **kw)
    assert defaults.defaults == before


def test_a_bad_value_assigned_directly_is_named_when_read(spec):
    defaults.defaults["programs.time_limit"] = "soon"
    with pytest.raises(InputError, match=r"optseek.defaults\['programs.time_limit'\] = 'soon'"):
        SettleSearch(spec)


def test_a_default_beyond_its_cap_is_named_when_a_function_reads_it(stw):
    """Assigned directly (set_defaults refuses it): the error names the default, not a flag the user never gave."""
    defaults.defaults["simulation.max_window"] = 1 << 24
    with pytest.raises(InputError, match=r"optseek.defaults\['simulation.max_window'\]"):
        optseek.simulate(stw.system, optseek.inverses.zero_order(stw.system), optseek.bang_bang(1))


def test_describe_lists_every_default():
    lines = list(defaults.describe())
    assert len(lines) == len(defaults.FACTORY) and all(name in "".join(lines) for name in defaults.FACTORY)
    assert optseek.defaults is defaults


def test_the_window_cap_is_a_default_too():
    """A slow loop (pole 0.99) settles at 299 samples: a 64-sample window cannot prove it."""
    H = optseek.System([0.01], [1.0, -0.99], 1e-4)
    step, seek = optseek.Trajectory([0.0, 1.0]), optseek.inverses.base.passthrough(H)
    assert optseek.simulate(H, seek, step).ks == 299
    defaults.set_defaults("simulation", max_window=64)
    with pytest.raises(optseek.SettleNotCertifiedError, match="within 64 samples"):
        optseek.simulate(H, seek, step)
    assert optseek.simulate(H, seek, step, max_window=1 << 12).ks == 299  # a keyword in the call wins
    with pytest.raises(InputError, match="not a positive integer of samples"):
        defaults.set_defaults("simulation", max_window=100.5)
