"""The CasADi + IPOPT NLP: closed-form results reproduced, three simulation routes against numpy, clear failures."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as sig

import optseek
from optseek import inverses as inv
from optseek.fixed_order.design_set import DesignSet, horizon_for
from optseek.fixed_order.nlp import EFFORT, NLP_MARGIN, SIMULATIONS, CompiledNLP, cold_start, solve_nlp
from optseek.fixed_order.shape import FilterShape
from optseek.fixed_order.warm import fit_inverse

from .conftest import brute_ks


@pytest.fixture(scope="module")
def nominal(stw):
    return DesignSet((stw.system,), 1, horizon_for(0.95, 8, 1), stw.band)


def test_warm_started_from_the_zero_order_series_it_meets_its_settle_time(stw, nominal):
    zo = inv.zero_order(stw.system)
    ks = optseek.simulate(stw.system, zo, optseek.bang_bang(1)).ks  # the closed-form result (5 samples)
    shape = FilterShape(zo.order, zo.kp)
    start = fit_inverse(zo, nominal, shape)
    np.testing.assert_allclose(shape.den(start[0]), zo.den / zo.den[0], atol=1e-5)  # same order: the fit is exact
    a = solve_nlp(nominal, shape, ks, start=start)
    assert a.meets and a.success
    assert brute_ks(stw.system, a.num, a.den, nominal.yds[0]) <= ks
    assert np.max(np.abs(np.roots(a.den))) < shape.rho


def test_a_cold_start_meets_a_generous_target(stw, nominal):
    shape = FilterShape(4, 1)
    a = solve_nlp(nominal, shape, 12)
    assert a.meets and a.iterations > 0
    assert brute_ks(stw.system, a.num, a.den, nominal.yds[0]) <= 12
    assert np.max(np.abs(np.roots(a.den))) < shape.rho


def test_an_impossible_target_is_not_met(stw, nominal):
    a = solve_nlp(nominal, FilterShape(3, 0), 1)  # below the relative degree: y = 0 there
    assert not a.meets and a.violation > 1.0


def _numpy_objective(ds, shape, theta, b, k_target):
    """The NLP's objective recomputed with scipy.signal.lfilter (another route than any CasADi graph)."""
    den = shape.den(theta)
    r = sig.lfilter(b, den, ds.yds[0])
    lo = ds.band.target - ds.band.below * (1 - NLP_MARGIN)
    hi = ds.band.target + ds.band.above * (1 - NLP_MARGIN)
    half = 0.5 * (ds.band.below + ds.band.above)
    total = 0.0
    for p in ds.plants:
        y = sig.lfilter(np.r_[np.zeros(len(p.den) - len(p.num)), p.num], p.den, r)[ds.rows_from(k_target) :]
        total += np.sum(np.maximum(0, y - hi) ** 2 + np.maximum(0, lo - y) ** 2) / half**2
    return total + EFFORT * np.mean((r - ds.r_ss) ** 2)


@pytest.mark.parametrize("simulation", SIMULATIONS)
def test_every_simulation_route_computes_the_same_objective(stw, stw_gains, simulation):
    ds = DesignSet((stw.system, stw_gains[0], stw_gains[-1]), 2, 120, stw.band)
    shape = FilterShape(3, 1)
    theta, b = np.array([0.3, -0.2]), np.array([0.2, 0.5, -0.1, 0.4])
    b = b * (ds.r_ss * np.sum(shape.den(theta)) / np.sum(b))  # on the rest constraint
    program = CompiledNLP(ds, shape, simulation=simulation, max_iter=0)
    a = program.solve(6, (theta, b))
    np.testing.assert_allclose(a.theta, theta, atol=1e-6)
    assert a.objective == pytest.approx(_numpy_objective(ds, shape, theta, b, 6), rel=1e-6)


def test_the_cold_start_meets_the_rest_condition(nominal):
    shape = FilterShape(5, 2)
    theta, b = cold_start(nominal, shape)
    assert np.sum(b) / np.sum(shape.den(theta)) == pytest.approx(nominal.r_ss)


def test_a_recursion_past_the_machines_memory_is_refused_and_toeplitz_named(stw, nominal, monkeypatch):
    """Past the machine's memory the build was killed after minutes with no message (ieej_hdd, 69 plants)."""
    import optseek.fixed_order.nlp as nlp
    from optseek.errors import LimitError

    shape = FilterShape(4, 1)
    need = nlp.recursion_bytes(nominal, shape)
    assert need == nlp.RECURSION_BYTES * nominal.horizon * (stw.system.order + shape.taps)
    monkeypatch.setattr(nlp, "physical_memory", lambda: int(need))  # the estimate is above 80 % of it
    with pytest.raises(LimitError, match="--simulation toeplitz"):
        CompiledNLP(nominal, shape)
    CompiledNLP(nominal, shape, simulation="toeplitz")  # the route the message names is not refused
    monkeypatch.setattr(nlp, "physical_memory", lambda: int(2 * need))
    CompiledNLP(nominal, shape)  # within 80 %: built
