"""Method 10: the H-infinity model-matching inverse as an SOCP."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import optseek
from optseek.errors import InverseError
from optseek.hinf_search import hinf_search
from optseek.inverses.hinf import GRID_RTOL, classical_hinf, hinf_design


@pytest.fixture(scope="module")
def searched(stw):
    return hinf_search(stw.system, stw.trajectories())


@pytest.fixture(scope="module")
def searched_dc(stw):
    return hinf_search(stw.system, stw.trajectories(), normalize_dc=True)


def test_table_i_row(searched):
    # Paper Table I: H-infinity model matching, 0.340 ms, kp = 0, order 13 (exact in samples).
    d = searched.design
    assert searched.ks == 5 and d.inverse.kp == 0 and d.order == 13
    assert 1e3 * searched.ks * 68e-6 == pytest.approx(0.340, abs=1e-9)


def test_dc_normalized_option_reaches_lower(searched, searched_dc):
    assert searched_dc.design.normalized and searched_dc.ks <= searched.ks
    # Normalized: the y_d -> y map has unity DC gain, computed from the filter by hand (Q(1) H(1)).
    q = searched_dc.design.inverse
    assert np.polyval(q.num, 1.0) / np.polyval(q.den, 1.0) * stw_dc_gain(searched_dc) == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("kw", [{}, {"delta": 2, "weight_order": 1}, {"parametrization": "fir", "order": 30}])
def test_exact_norm_against_grid(stw, kw):
    d = hinf_design(stw.system, **kw)
    assert d.exact_norm <= d.grid_norm * (1 + GRID_RTOL)  # the grid was refined until this holds
    assert d.grid_norm <= d.exact_norm * (1 + 1e-6)  # a max over a grid cannot exceed the sup (solver tolerance)


def test_an_inaccurate_optimum_is_said_in_optseeks_words(stw):
    """delta = 2 ends with Clarabel's optimal_inaccurate: cvxpy's "try another solver" does not reach the
    user; optseek's warning says the exact norm was checked and the design kept."""
    import warnings

    from optseek.errors import InaccurateSolutionWarning

    hinf = importlib.import_module("optseek.inverses.hinf")  # the module (optseek.inverses.hinf is also Method 10)

    hinf._DESIGNS.clear()  # solved afresh here (a design solved before is not solved, nor warned of, again)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        d = hinf_design(stw.system, delta=2, weight_order=1)
    messages = [str(w.message) for w in caught]
    assert not any("Solution may be inaccurate" in m for m in messages)
    ours = [w for w in caught if issubclass(w.category, InaccurateSolutionWarning)]
    assert (d.status == "optimal_inaccurate") == bool(ours)
    assert d.status == "optimal_inaccurate"  # this case: the warning is really exercised
    assert f"{d.exact_norm:.6g}" in str(ours[0].message) and "kept" in str(ours[0].message)


@pytest.mark.parametrize("kw", [{}, {"parametrization": "fir", "order": 20}])
def test_design_is_stable_and_causal(stw, kw):
    inv = hinf_design(stw.system, **kw).inverse
    assert np.all(np.abs(np.roots(inv.den)) < 1.0)
    assert len(inv.num) <= len(inv.den) and inv.kp == 0


def test_convex_design_within_a_few_percent_of_classical_synthesis(stw):
    g = classical_hinf(stw.system)
    fir = hinf_design(stw.system, parametrization="fir", order=60)
    # Stated margin: a 60-tap FIR reaches the optimal (full-order) level within 2%.
    assert g <= fir.exact_norm * (1 + 1e-6) and fir.exact_norm <= 1.02 * g


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"bandwidth": 0.0}, "bandwidth"),
        ({"bandwidth": 1.5}, "bandwidth"),
        ({"delta": -1}, "delta"),
        ({"effort": -1.0}, "effort"),
        ({"order": 3}, "too low"),
        ({"parametrization": "fir", "order": 3, "delta": 40}, "delta"),
        ({"parametrization": "poles"}, "parametrization"),
    ],
)
def test_ill_posed_designs_are_refused(stw, kw, match):
    with pytest.raises(InverseError, match=match):
        hinf_design(stw.system, **kw)


def test_registered_like_the_other_methods(stw):
    inv = optseek.inverses.METHODS["hinf"](stw.system)
    res = optseek.simulate(stw.system, inv, optseek.bang_bang(1))
    assert res.ks == 5 and inv.name == "hinf" and inv.method == 10


def stw_dc_gain(found) -> float:
    H = found.design.inverse.system
    return float(np.polyval(H.num, 1.0) / np.polyval(H.den, 1.0))


def test_a_repeated_design_is_solved_and_warned_of_once(stw, monkeypatch):
    """The DC-normalized design is the same SOCP's answer rescaled (reproduce asks for both): one solve, one
    warning, and the two designs differ only by the DC factor."""
    import warnings

    from optseek.errors import InaccurateSolutionWarning

    hinf = importlib.import_module("optseek.inverses.hinf")  # the module (optseek.inverses.hinf is also Method 10)

    hinf._DESIGNS.clear()
    solves = []
    real = hinf._solve
    monkeypatch.setattr(hinf, "_solve", lambda *a: solves.append(1) or real(*a))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        a = hinf_design(stw.system, delta=2, weight_order=1)
        b = hinf_design(stw.system, delta=2, weight_order=1, normalize_dc=True)
    assert len([w for w in caught if issubclass(w.category, InaccurateSolutionWarning)]) == 1
    rounds = a.refinements
    assert len(solves) == rounds  # one solve per grid refinement, for the first design only
    assert np.allclose(b.inverse.num * a.dc_gain, a.inverse.num) and np.array_equal(b.inverse.den, a.inverse.den)
