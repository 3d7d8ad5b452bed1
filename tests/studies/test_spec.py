"""Study specs: every malformed spec is rejected before any work, with a message naming the field."""

from __future__ import annotations

import numpy as np
import pytest

from optseek.hdd_populations import ResonancePopulation
from optseek.population import LoopGainPopulation, member_rng
from optseek.studies import Study, StudyError, load_spec


def _set(spec, path, value):
    node = spec
    for p in path[:-1]:
        node = node[p]
    if value is _DEL:
        del node[path[-1]]
    else:
        node[path[-1]] = value


_DEL = object()


@pytest.mark.parametrize(
    ("path", "value", "match"),
    [
        (("colour",), "red", "unknown key 'colour'"),
        (("problem",), _DEL, "problem is required"),
        (("design",), "robust", "design: 'robust' is not supported"),
        (("chunk",), 0, "chunk must be a positive integer"),
        (("population", "kind"), "gauss", "population.kind must be one of"),
        (("population", "count"), 0, "population.count must be a positive integer"),
        (("population", "count"), "10", "population.count must be an integer"),
        (("population", "low"), 1.2, "population.low = 1.2 exceeds high = 1.15"),
        (("population", "width"), 3, "unknown key population.width"),
        (("trajectories", "d"), [1, 0], "every d must be an integer in"),
        (("trajectories", "d"), [], "non-empty list"),
        (("trajectories", "d"), [2, 2], "lists a value twice"),
        (("methods", 0, "name"), "zpetcc", "methods\\[0\\].name: unknown method 'zpetcc'"),
        (("methods", 3, "rmax"), 2.0, "methods\\[3\\].rmax: unknown option of min_ks"),
        (("methods", 3, "robust"), "yes", "methods\\[3\\].robust has the wrong type"),
        (("methods",), [], "\\[\\[methods\\]\\] is required"),
        (("methods", 0), {"name": "fixed_order"}, "methods\\[0\\] \\(fixed_order\\) needs order"),
        (("methods", 0), {"name": "fixed_order", "order": 3, "poles": 2}, "unknown option of fixed_order"),
        (("methods", 0), {"name": "fixed_order", "order": "8"}, "methods\\[0\\].order has the wrong type"),
    ],
)
def test_malformed_specs_name_the_field(small, path, value, match):
    _set(small, path, value)
    with pytest.raises(StudyError, match=match):
        load_spec(small)


def test_bad_method_options_are_caught_before_any_work(small, tmp_path):
    small["methods"][1] = {"name": "taylor", "order": -1}
    with pytest.raises(StudyError, match="methods\\[1\\] \\(taylor\\)"):
        Study.create(small, tmp_path / "s")
    assert not (tmp_path / "s").exists()  # nothing was written
    small["methods"][1] = {"name": "taylor", "degree": 2}
    with pytest.raises(StudyError, match=r"methods\[1\] \(taylor\).*degree"):
        Study.create(small, tmp_path / "s")


def test_the_toml_and_the_dict_are_the_same_spec(small, tmp_path):
    text = """
name = "stw-small"
problem = "stw"
design = "nominal"
chunk = 4
[population]
kind = "loop_gain"
low = 0.85
high = 1.15
count = 12
seed = 7
[trajectories]
d = [1, 2, 5]
[[methods]]
name = "zero_order"
[[methods]]
name = "taylor"
order = 2
[[methods]]
name = "x0_zero"
[[methods]]
name = "min_ks"
r_max = 2.0
horizon = 100
"""
    f = tmp_path / "spec.toml"
    f.write_text(text)
    assert load_spec(f).to_dict() == load_spec(small).to_dict() == load_spec(load_spec(small).to_dict()).to_dict()
    with pytest.raises(StudyError, match="not valid TOML"):
        load_spec("name = \n[")


def test_member_i_depends_on_seed_and_i_alone(stw):
    """Member i is the i-th child of SeedSequence(seed).spawn, whatever else is drawn, in any order."""
    pop = LoopGainPopulation(count=50, seed=7, low=0.85, high=1.15)
    children = np.random.SeedSequence(7).spawn(50)
    for i in (0, 17, 49):
        expected = 0.85 + 0.3 * np.random.default_rng(children[i]).random()
        assert pop.member(stw, i).params["gain"] == expected
        assert member_rng(7, i).random() == np.random.default_rng(children[i]).random()
    forward = [pop.member(stw, i).params["gain"] for i in range(50)]
    backward = [pop.member(stw, i).params["gain"] for i in reversed(range(50))][::-1]
    assert forward == backward and len(set(forward)) == 50
    assert all(0.85 <= g <= 1.15 for g in forward)


def test_a_resonance_population_without_spread_is_the_nominal_loop(hdd):
    pop = ResonancePopulation(count=3, seed=1, freq_spread=0.0, damping_ratio=1.0, gain_spread=0.0)
    m = pop.member(hdd, 2)
    H = hdd.system
    z = np.exp(1j * np.linspace(0.01, 3.0, 50))
    resp = lambda S: np.polyval(S.num, z) / np.polyval(S.den, z)  # noqa: E731
    np.testing.assert_allclose(resp(m.system), resp(H), rtol=1e-6, atol=1e-9)
    spread = ResonancePopulation(count=3, seed=1).member(hdd, 2)
    assert 0.95 <= spread.params["freq_1"] <= 1.05 and spread.system.is_stable


def test_resonance_members_move_the_modes_they_report(hdd):
    """The member plant's poles are exp(s dt) of the perturbed modes, computed here from the params alone."""
    from optseek.hdd import HDDPlantParams

    base = HDDPlantParams()
    pop = ResonancePopulation(count=40, seed=3)
    for i in (0, 17, 39):
        m = pop.member(hdd, i)
        poles = np.roots(m.loop.plant.den)
        for j, (f0, z0) in enumerate(zip(base.freqs_hz, base.damping, strict=True)):
            w = 2 * np.pi * f0 * m.params[f"freq_{j}"]
            zeta = z0 * m.params[f"damping_{j}"]
            s = -zeta * w + 1j * w * np.sqrt(1 - zeta**2)
            assert np.min(np.abs(poles - np.exp(s * base.dt))) < 1e-6, (i, j)
            assert abs(m.params[f"freq_{j}"] - 1) <= 0.05 and 1 / 1.5 <= m.params[f"damping_{j}"] <= 1.5
            assert abs(m.params[f"gain_{j}"] - 1) <= 0.10
    gains = [pop.member(hdd, i).params["freq_6"] for i in range(40)]
    assert np.ptp(gains) > 0.05  # the members genuinely differ (40 uniform draws in +-5 %)


def test_fixed_order_runs_with_ffcli_only(small):
    small["methods"].append({"name": "fixed_order", "order": 4})
    small["architecture"] = "ffpi"
    small["problem"] = "ieej_hdd"
    with pytest.raises(StudyError, match="fixed_order designs a filter on H_CL"):
        load_spec(small)


def test_a_population_file_is_read_and_checked(tmp_path):
    from optseek.studies import load_population

    f = tmp_path / "pop.toml"
    f.write_text('[population]\nkind = "loop_gain"\nlow = 0.9\nhigh = 1.1\ncount = 5\nseed = 2\n')
    pop = load_population(f)
    assert pop.count == 5 and isinstance(pop, LoopGainPopulation)
    f.write_text('[population]\nkind = "loop_gain"\ncount = 0\n')
    with pytest.raises(StudyError, match=r"population\.count must be a positive integer"):
        load_population(f)
    with pytest.raises(StudyError, match="not found"):
        load_population(tmp_path / "missing.toml")


@pytest.mark.parametrize("kind", [["loop_gain"], {"a": 1}, 3])
def test_a_kind_that_is_not_a_name_is_a_clear_error(kind):
    from optseek.studies.spec import StudyError, load_population

    with pytest.raises(StudyError, match=r"population\.kind must be one of loop_gain"):
        load_population({"population": {"kind": kind, "count": 3}})
