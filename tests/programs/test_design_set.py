"""The robust program's first design set: the nominal model and every vertex of the population's box; without the
vertices, neither designed for nor checked."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from optseek.population import Member, Population, loop_gain
from optseek.programs import robust
from optseek.systems import as_system
from optseek.uncertainty import Parameter, UncertaintySet


@dataclass(frozen=True)
class _GainPair(Population):
    """Two factors of the loop gain, ``k = a * b``: four corners, four distinct loops."""

    columns: tuple[str, ...] = field(default=("a", "b"), init=False, repr=False)

    @property
    def uncertainty(self) -> UncertaintySet:
        return UncertaintySet("box", (Parameter("a", 0.9, 1.1, 1.0), Parameter("b", 0.95, 1.05, 1.0)))

    def draw(self, i: int) -> dict[str, float]:
        return {"a": 0.9 + 0.2 * (i % 3) / 2, "b": 1.0}

    def build(self, nominal, point) -> Member:
        H = nominal.system if hasattr(nominal, "system") else as_system(nominal)
        return Member(-1, dict(point), loop_gain(H, point["a"] * point["b"]))


def _key(sys) -> tuple:
    return tuple(np.round(np.r_[sys.num, sys.den], 12))


@pytest.mark.parametrize("vertices", [True, False])
def test_the_first_design_set_holds_the_nominal_model_and_every_vertex(stw, monkeypatch, vertices):
    seen: list[tuple] = []
    solve = robust.set_settle_time

    def record(problem):
        seen.append(problem.all_plants)
        return solve(problem)

    monkeypatch.setattr(robust, "set_settle_time", record)
    pop = _GainPair(count=3, seed=0)
    res = robust.robust_settle_time(
        stw, pop, r_max=2.0, horizon=100, max_rounds=1, grid=0, search=False, vertices=vertices,
        sensitivity_gains=None,
    )  # fmt: skip
    first = [_key(p) for p in seen[0]]
    corners = [_key(m.system) for m in pop.vertices(stw)]
    assert len(corners) == 4
    assert first[0] == _key(stw.system)  # the nominal model, first
    if vertices:
        assert len(first) == 1 + 4 and set(corners) <= set(first)  # count them: the nominal and four corners
    else:
        assert len(first) == 1
    # --no-vertices reaches the verification too: the corners are neither designed for nor checked
    assert res.verification.verified_on.vertices.count == (4 if vertices else 0)
