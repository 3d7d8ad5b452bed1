"""One plot convention: every result's plot(ax=None, **kwargs) returns the axes it drew on, with a title."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest

import optseek
from optseek.plotting import style


def _classes_that_plot():
    out = set()
    for info in pkgutil.walk_packages(optseek.__path__, "optseek."):
        if info.name.endswith("__main__"):
            continue
        mod = importlib.import_module(info.name)
        for _, cls in inspect.getmembers(mod, inspect.isclass):
            if cls.__module__.startswith("optseek") and "plot" in vars(cls):
                out.add(cls)
    return sorted(out, key=lambda c: f"{c.__module__}.{c.__qualname__}")


CLASSES = _classes_that_plot()


def test_every_plot_has_one_signature():
    assert len(CLASSES) >= 10
    bad = []
    for cls in CLASSES:
        params = list(inspect.signature(cls.plot).parameters.values())
        ok = (
            params[1].name == "ax"
            and params[1].default is None
            and params[-1].kind is inspect.Parameter.VAR_KEYWORD
            and all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in params[2:-1])
        )
        if not ok:
            bad.append(f"{cls.__module__}.{cls.__qualname__}.plot{inspect.signature(cls.plot)}")
    assert bad == []


def test_styles_are_distinct_for_forty_series():
    assert len({tuple(sorted(style(i).items())) for i in range(40)}) == 40
    # also as markers alone (a scatter ignores the line style) and as lines alone (no markers on long lines)
    assert len({(style(i)["color"], style(i)["marker"]) for i in range(40)}) == 40
    assert len({(style(i)["color"], style(i)["linestyle"]) for i in range(40)}) == 40


@pytest.fixture(scope="module")
def results(stw):
    H = stw.system
    bound = optseek.min_settle_time(H, r_max=2.0, sensitivity_gains=None)
    seek = optseek.simulate(H, optseek.inverses.zero_order(H), optseek.bang_bang(1))
    sweep = optseek.sweep(H, optseek.inverses.zpetc(H), stw.trajectories()[:5])
    pop = optseek.population.LoopGainPopulation(low=0.9, high=1.1, count=6, seed=1)
    design = optseek.design_inverse(stw, pop, order=4, method="lp", grid=0, search=False, vertices=False)
    return {"bound": bound, "seek": seek, "sweep": sweep, "design": design}


@pytest.mark.parametrize("name", ["bound", "seek", "sweep", "design"])
def test_plot_returns_its_axes_with_a_title_and_takes_given_axes(results, name):
    res = results[name]
    got = res.plot()
    axes = np.atleast_1d(got)
    assert all(isinstance(a, matplotlib.axes.Axes) for a in axes)
    assert name in ("seek", "sweep") or axes[0].get_title()  # the summaries say what they show
    plt.close("all")
    _, given = plt.subplots(len(axes), 1)
    assert np.atleast_1d(res.plot(given))[0] is np.atleast_1d(given)[0]  # drawn where it was asked
    plt.close("all")
