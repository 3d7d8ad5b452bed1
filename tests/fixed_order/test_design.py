"""design_inverse end to end: the population verified by lfilter, the comparisons, failures and bad input, the CLI."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import optseek
from optseek import inverses as inv
from optseek.errors import InputError, InverseError
from optseek.fixed_order import design_inverse
from optseek.population import LoopGainPopulation
from optseek.vibration import ModeRange, VibrationLimit

from .conftest import brute_ks

POP = LoopGainPopulation(low=0.85, high=1.15, count=40, seed=7)


@pytest.fixture(scope="module")
def lp_design(stw):
    return design_inverse(stw, POP, order=8, method="lp")


def test_the_lp_design_settles_the_population_as_reported(stw, lp_design):
    res = lp_design
    assert res.success and res.method == "lp" and res.order == 8 and len(res.num) <= len(res.den)
    members = [m.system for m in POP.members(stw)]
    yd = optseek.bang_bang(res.d).padded(40)
    brute = [brute_ks(p, res.num, res.den, yd) for p in members]
    assert list(res.ks_by_member) == brute  # every member re-simulated by plain lfilter
    assert res.worst_ks == max(brute) and res.worst_ks <= res.k_target
    # Its own certificate: no numerator over this denominator settles the design set one sample sooner.
    assert res.certified_lower == res.k_target and res.solver.status == "optimal"


def test_the_closed_form_comparison_is_the_verifiers(stw, lp_design):
    members = [m.system for m in POP.members(stw)]
    zo = inv.zero_order(stw.system)
    expected = max(optseek.simulate(p, zo, optseek.bang_bang(1), allow_mismatch=True).ks for p in members)
    assert lp_design.closed_form_worst["zero_order"] == expected
    assert lp_design.worst_ks < min(lp_design.closed_form_worst.values())  # the robust filter beats them all here


def test_without_the_comparison_the_same_filter_and_no_closed_forms(stw, lp_design, monkeypatch):
    """compare=False (adaptation's redesigns): the same LP filter, and no closed-form inverse is built."""
    import optseek.fixed_order.design as fd

    def refuse(H):
        raise AssertionError("a closed form was built")

    monkeypatch.setattr(fd, "_closed_forms", refuse)
    res = design_inverse(stw, POP, order=8, method="lp", compare=False)
    assert res.closed_form_worst == {}
    assert np.array_equal(res.num, lp_design.num) and res.worst_ks == lp_design.worst_ks


def test_a_band_margin_designs_on_the_tightened_band_and_verifies_on_the_real_one(stw, lp_design):
    res = design_inverse(stw, POP, order=8, method="lp", band_margin=0.3)
    assert res.success and res.band_margin == 0.3 and res.to_dict()["band_margin"] == 0.3
    assert res.certified_lower is None  # a target missed on 70 % of the band proves nothing about the band
    members = [m.system for m in POP.members(stw)]
    yd = optseek.bang_bang(res.d).padded(40)
    assert list(res.ks_by_member) == [brute_ks(p, res.num, res.den, yd) for p in members]  # on the real band
    assert res.k_target >= lp_design.k_target  # the tightened band can only ask for more


def test_the_design_is_an_inverse_like_the_others(stw, lp_design):
    Q = lp_design.inverse
    assert Q.name == "fixed_order" and Q.order == 8
    member = POP.member(stw, 3).system
    sim = optseek.simulate(member, Q, optseek.bang_bang(1), allow_mismatch=True)
    assert sim.ks == lp_design.ks_by_member[3]
    d = lp_design.to_dict()
    for key in ("num", "den", "kp", "order", "d", "worst_ks", "ks_by_member", "closed_form_worst", "program_bound"):
        assert key in d
    assert set(d["solver"]) >= {"status", "success", "iterations", "time_s"}


def test_an_impossible_target_is_a_clear_failure(stw):
    res = design_inverse(stw, POP, order=3, method="nlp", k_target=1, max_rounds=1)
    assert not res.success and res.num is None and res.worst_ks is None
    assert "k_target = 1" in res.note and not res.solver.success
    with pytest.raises(InverseError, match="failed"):
        _ = res.inverse


def test_a_failed_lp_search_says_what_its_probes_were(stw):
    res = design_inverse(stw, POP, order=3, method="lp", k_target=1, max_rounds=1)
    assert not res.success
    # y(k0) = 0 whatever the filter (relative degree 2): the one probe is infeasible, and proved so.
    assert "1 target probed up to k = 1, 1 infeasible (1 with a checked certificate)" in res.note


def test_the_nlp_designs_with_free_poles_inside_rho(stw):
    small = LoopGainPopulation(low=0.9, high=1.1, count=12, seed=3)
    res = design_inverse(stw, small, order=3, method="nlp", rho=0.9, max_rounds=2, design_members=2)
    assert res.success and res.method == "nlp"
    assert np.max(np.abs(np.roots(res.den))) < 0.9
    yd = optseek.bang_bang(1).padded(10)
    assert list(res.ks_by_member) == [brute_ks(m.system, res.num, res.den, yd) for m in small.members(stw)]


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"order": -1}, "order"),
        ({"order": 4, "kp": 9}, "kp"),
        ({"order": 4, "d": 0}, "d must be a positive integer"),
        ({"order": 4, "r_max": -1.0}, "r_max"),
        ({"order": 4, "method": "sqp"}, "method must be one of"),
        ({"order": 4, "simulation": "euler"}, "simulation"),
        ({"order": 2, "method": "lp", "den": [1.0, -2.5, 1.0]}, "pole at radius"),
        ({"order": 2, "method": "lp", "den": [1.0, 0.5]}, "order \\+ 1"),
        ({"order": 3, "k_target": 0}, "k_target must be a positive integer"),
        ({"order": 3, "max_rounds": 0}, "max_rounds must be a positive integer"),
        ({"order": 3, "horizon": 2.5}, "horizon must be a positive integer"),
        ({"order": 4, "vibration": VibrationLimit((ModeRange(100.0, 200.0),), level=0.1)}, "method='lp'"),
        ({"order": 4, "band_margin": 1.5}, "band_margin must be a fraction"),
        ({"order": 4, "band_margin": None}, "band_margin must be a fraction"),
    ],
)
def test_bad_input_is_refused_with_the_field(stw, kw, match):
    with pytest.raises(InputError, match=match):
        design_inverse(stw, POP, **kw)
    with pytest.raises(InputError, match="members"):
        design_inverse(stw, [], order=3)


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "optseek.cli", *args], capture_output=True, text=True)


def test_the_command_line_json_resimulates_by_lfilter(stw, tmp_path):
    pop = tmp_path / "pop.toml"
    pop.write_text('[population]\nkind = "loop_gain"\nlow = 0.85\nhigh = 1.15\ncount = 25\nseed = 5\n')
    out = _cli("design-inverse", "--problem", "stw", "--population", str(pop), "--order", "6", "--method", "lp",
               "--r-max", "2", "--band-margin", "0.1", "--json")  # fmt: skip
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["band_margin"] == 0.1  # designed on the tightened band; what follows checks the real one
    assert len(d["num"]) <= len(d["den"]) and d["order"] == 6 and d["solver"]["success"]
    members = LoopGainPopulation(low=0.85, high=1.15, count=25, seed=5).members(stw)
    yd = optseek.bang_bang(d["d"]).padded(40)
    assert d["ks_by_member"] == [brute_ks(m.system, d["num"], d["den"], yd) for m in members]
    assert d["worst_ks"] == max(d["ks_by_member"])
    r = np.convolve(np.ones(1), d["num"])  # |r| <= 2 on the window, by lfilter
    import scipy.signal as sig

    assert np.max(np.abs(sig.lfilter(r, d["den"], optseek.bang_bang(d["d"]).padded(400)))) <= 2.0 + 1e-6
    bad = _cli("design-inverse", "--problem", "stw", "--population", str(tmp_path / "none.toml"), "--order", "3")
    assert bad.returncode == 1 and "not found" in bad.stderr and "Traceback" not in bad.stderr
    fail = _cli("design-inverse", "--problem", "stw", "--population", str(pop), "--order", "2", "--method", "nlp",
                "--k-target", "1", "--max-rounds", "1")  # fmt: skip
    assert fail.returncode == 1 and "failed" in fail.stdout


def test_unstable_members_are_named(stw):
    from optseek.population import loop_gain

    with pytest.raises(InputError, match="members \\[1\\] have unstable closed loops"):
        design_inverse(stw, [stw.system, loop_gain(stw.system, 40.0)], order=3)


def test_an_unstable_vertex_is_named_not_dropped(stw):
    from optseek.errors import UnstableSystemError
    from optseek.population import loop_gain

    # The STW loop loses stability near gain 2.366: every member below it, the upper vertex above.
    assert loop_gain(stw.system, 2.36).is_stable and not loop_gain(stw.system, 2.38).is_stable
    pop = LoopGainPopulation(low=0.85, high=2.38, count=6, seed=1)
    assert all(m.system.is_stable for m in pop.members(stw))
    with pytest.raises(UnstableSystemError, match=r"vertices \[1\].*pole radius"):
        design_inverse(stw, pop, order=3, method="lp", max_rounds=1)
    # Without the vertices the grid still reaches past the stability limit, and says so.
    res = design_inverse(stw, pop, order=3, method="lp", max_rounds=1, vertices=False)
    von = res.verified_on
    assert von is not None and von.vertices.count == 0 and von.grid.never > 0 and not res.success
    assert "never settle" in res.note and "grid" in res.note


def test_the_order_table_and_the_plots(stw, lp_design):
    import matplotlib

    matplotlib.use("Agg")
    from optseek.fixed_order.table import order_table

    small = LoopGainPopulation(low=0.9, high=1.1, count=10, seed=3)
    tab = order_table(stw, small, [4, 8], methods=("lp",))
    assert [r.order for r in tab.rows] == [4, 8] and tab.members == 10
    assert tab.best("lp") == {r.order: r.worst_ks for r in tab.rows}
    for r, design in zip(tab.rows, tab.designs, strict=True):
        assert r.worst_ks == design.worst_ks == max(design.ks_by_member)
    assert len(tab.to_pandas()) == 2 and "rows" in tab.to_dict() and "designs" not in tab.to_dict()
    assert tab.plot().get_xlabel() == "filter order"
    df = lp_design.to_pandas()
    assert list(df.ks) == list(lp_design.ks_by_member)
    assert lp_design.plot().get_xlabel().startswith("settle time")


def test_several_trajectories_are_designed_for_together(stw):
    small = LoopGainPopulation(low=0.9, high=1.1, count=12, seed=3)
    res = design_inverse(stw, small, order=8, method="lp", d=[1, 4])
    assert res.success and res.d == (1, 4) and res.to_dict()["d"] == [1, 4]
    members = [m.system for m in small.members(stw)]
    worst_per_member = [
        max(brute_ks(p, res.num, res.den, optseek.bang_bang(d).padded(40)) for d in (1, 4)) for p in members
    ]
    assert list(res.ks_by_member) == worst_per_member  # each member's worst over both d, by lfilter


def test_a_closed_form_method_that_does_not_apply_is_left_out(hdd):
    """H-infinity at order 13 cannot invert the IEEJ loop: the comparison says so, the design still runs."""
    from optseek.fixed_order.checking import closed_form_worst
    from optseek.fixed_order.design import _closed_forms
    from optseek.fixed_order.design_set import DesignSet

    H = hdd.system
    ds = DesignSet((H,), 6, 200, hdd.band)
    out = closed_form_worst(_closed_forms(H), [H], ds, hdd, None, {})
    assert out["hinf"] is None
    zo = optseek.simulate(H, inv.zero_order(H), optseek.bang_bang(6)).ks
    assert out["zero_order"] == zo
