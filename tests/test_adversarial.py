"""The adversarial search maximizes the band violation: planted interior maxima are found, in one and several
dimensions, and the violation window starts exactly at the claimed settle sample."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

import optseek
from optseek import adversarial
from optseek.adversarial import violation, worst_points
from optseek.population import Member, Population
from optseek.uncertainty import Parameter, UncertaintySet


@dataclass(frozen=True)
class _Box(Population):
    """A box of ``dims`` parameters on [0, 1] whose every point is the nominal loop: only the planted v matters."""

    dims: int = 1
    columns: tuple[str, ...] = field(default=(), init=False, repr=False)

    @property
    def uncertainty(self) -> UncertaintySet:
        return UncertaintySet("box", tuple(Parameter(f"p{i}", 0.0, 1.0, 0.0) for i in range(self.dims)))

    def build(self, nominal, point) -> Member:
        return Member(-1, dict(point), nominal.system)


#: The planted maxima: interior points away from every corner and from the box's centre.  In one dimension the
#: peak lies away from golden section's first two probes (0.382, 0.618), so only a search that climbs reaches it;
#: in several, Nelder-Mead from a corner gets SEARCH_EVALS steps.  v > 0 only within the radius of the peak.
_PEAKS = {1: (np.array([0.12]), 0.1), 2: (np.array([0.37, 0.62]), 0.15), 3: (np.array([0.37, 0.62, 0.45]), 0.15)}


@pytest.mark.parametrize("dims", [1, 2, 3])
def test_the_search_finds_a_planted_interior_maximum(stw, monkeypatch, dims):
    """Every sampled point (the corners) settles in 5; v is positive only in a small ball inside the box.

    A search that minimised v, or one that never leaves its start, returns no point with v > 0.
    """
    peak, radius = _PEAKS[dims]

    def planted(member, design, trajectories, bands, K, architecture="ffcli"):
        u = np.array([member.params[f"p{i}"] for i in range(dims)])
        v = radius**2 - float(np.sum((u - peak) ** 2))
        return (6 if v > 0 else 5), v

    monkeypatch.setattr(adversarial, "violation", planted)
    pop = _Box(count=1, dims=dims)
    sampled = [(m, 5) for m in pop.vertices(stw)]
    assert len(sampled) == 2**dims
    design = optseek.inverses.zero_order(stw.system)
    found = worst_points(pop, stw, design, [optseek.bang_bang(1)], [stw.band], sampled)
    assert found, "the search evaluated no point"
    best = max(found, key=lambda e: e.violation)
    assert best.violation > 0 and best.ks == 6
    u = np.array([best.member.params[f"p{i}"] for i in range(dims)])
    assert np.linalg.norm(u - peak) < radius
    assert all(e.member.origin == "search" for e in found)


@pytest.mark.parametrize("d", [1, 3])
def test_the_violation_window_starts_at_the_claimed_settle_sample(stw, d):
    """v(K) <= 0 exactly when the output is in the band from ``k_first + K`` on: at K = k_s, not at k_s - 1.

    A window that started one sample late would call ``k_s - 1`` settled; one sample early, ``k_s`` not settled.
    """
    design, yd = optseek.inverses.zero_order(stw.system), optseek.bang_bang(d)
    member = Member(-1, {"gain": 1.0}, stw.system)
    res = optseek.simulate(stw.system, design, yd)
    ks, v_at = violation(member, design, [yd], [stw.band], res.ks)
    assert ks == res.ks
    assert v_at <= 0
    _, v_before = violation(member, design, [yd], [stw.band], res.ks - 1)
    assert v_before > 0
    # v is the sample's own excursion in half-widths: the last sample outside the band, measured independently
    y_last = res.y[int(np.searchsorted(res.k, res.k_first + res.ks - 1))]
    lo, up = stw.band.target - stw.band.below, stw.band.target + stw.band.above
    assert v_before == pytest.approx(max((y_last - up) / stw.band.above, (lo - y_last) / stw.band.below))
