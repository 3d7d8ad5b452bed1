"""The settle / effort trade-off."""

from __future__ import annotations

import numpy as np
import pytest

import optseek
from optseek.tradeoff import settle_tradeoff


@pytest.fixture(scope="module")
def tradeoff(stw):
    return settle_tradeoff(stw.system, ks_max=9)


def test_frontier_values(tradeoff):
    assert tradeoff.min_ks == 3
    peak = dict(zip(tradeoff.ks.tolist(), tradeoff.peak_frontier, strict=True))
    assert peak[3] == pytest.approx(3.0, abs=0.05)  # issue: 3 samples, peak |r| about 3.0
    assert peak[4] <= 1.2  # issue: 4 samples with |r| <= 1.2
    assert peak[5] <= 1.0 + 1e-6  # issue: 5 samples, never above the final value


def test_frontiers_never_rise_with_ks(tradeoff):
    assert np.all(np.diff(tradeoff.peak_frontier) <= 1e-6)
    assert np.all(np.diff(tradeoff.energy_frontier) <= 1e-6)


def test_no_method_beyond_the_frontier(tradeoff):
    assert tradeoff.beyond() == []
    names = {p.label.split("(")[0] for p in tradeoff.points}
    assert {
        "zero_order",
        "zpetc",
        "zmetc",
        "x0_zero",
        "state_transfer",
        "taylor",
        "preact_truncated",
        "min_energy",
    } <= names


def test_plot(tradeoff):
    import matplotlib

    matplotlib.use("Agg")
    axes = tradeoff.plot()
    assert len(axes) == 2


def test_the_plot_keeps_its_points_apart_and_an_outlier_off_the_scale(tradeoff):
    """Every method has its own colour and marker, no label sits on the points, and Method 3 (t_s far above the
    rest) is drawn at the top edge with its value in the legend instead of setting the axis."""
    from optseek.plotting import file_figure

    _, axes = file_figure(1, 2, figsize=(12, 4))
    tradeoff.plot(ax=axes)
    a = axes[0]
    points = [ln for ln in a.get_lines() if ln.get_linestyle() == "None"]
    assert len(points) == len(tradeoff.points)
    assert len({(ln.get_color(), ln.get_marker()) for ln in points}) == len(points)
    assert not a.texts  # the d of each method is in the legend, not piled on the points
    dt = 1e3 * tradeoff.system.dt
    ts = np.array([p.ks * dt for p in tradeoff.points])
    top = a.get_ylim()[1]
    assert np.sum(ts > top) >= 1 and top < ts.max()  # the outlier does not set the scale ...
    assert top >= np.quantile(ts, 0.8)  # ... and most methods are on it
    above = [ln for ln in points if ln.get_ydata()[0] == top]
    assert above and all("above" in ln.get_label() for ln in above)


def _synthetic(points):
    from optseek.tradeoff import Tradeoff, TradeoffPoint

    H = optseek.System([0.5], [1.0, -0.5], 1.0)
    return Tradeoff(
        system=H,
        horizon=50,
        ks=np.array([3, 4, 5]),
        peak_frontier=np.array([3.0, 1.2, 1.0]),
        energy_frontier=np.array([2.0, 1.0, 0.8]),
        points=tuple(TradeoffPoint(*p) for p in points),
        min_ks=3,
    )


@pytest.mark.parametrize(
    ("point", "beyond"),
    [
        (("on both", 4, 1.2, 1.0), False),
        (("beats energy only", 4, 1.5, 0.9), True),
        (("beats peak only", 5, 0.95, 0.9), True),
        (("worse on both", 3, 3.5, 2.5), False),
        (("faster than the minimum", 2, 9.0, 9.0), True),
        (("past the computed range", 9, 0.1, 0.1), False),
    ],
)
def test_beyond_checks_both_frontiers(point, beyond):
    tr = _synthetic([point])
    assert (tr.beyond() != []) is beyond
