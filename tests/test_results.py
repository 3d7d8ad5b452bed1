"""The result base: to_dict from the fields, strict JSON, to_pandas and plot on every result."""

from __future__ import annotations

import dataclasses
import json

import matplotlib
import numpy as np
import pytest

import optseek
from optseek import inverses as inv
from optseek.batch import BatchResult, evaluate
from optseek.hinf_search import HinfSearch
from optseek.inverses.hinf import HinfDesign, hinf_design
from optseek.jsonio import dumps
from optseek.results import Result, jsonable
from optseek.tradeoff import Tradeoff, TradeoffPoint

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def design(stw) -> HinfDesign:
    return hinf_design(stw.system)


@pytest.fixture(scope="module")
def results(stw, design) -> dict[str, Result]:
    """One instance of every result class, computed on the paper's STW model."""
    H = stw.system
    fam = optseek.bang_bang_family((1, 3))
    sw = optseek.sweep(H, inv.zero_order(H), fam)
    bound = optseek.min_settle_time(H, r_max=2.0, horizon=50, sensitivity_gains=(0.01,))
    tradeoff = Tradeoff(
        H, 50, np.array([4, 5]), np.array([2.0, 1.5]), np.array([3.0, 2.5]), (TradeoffPoint("x", 6, 1.0, 2.0),), 4
    )
    hsweep = optseek.sweep(H, design.inverse, fam)
    b = hsweep.best
    return {
        "SeekResult": sw.results[0],
        "Sweep": sw,
        "SettleBound": bound,
        "TransferResult": optseek.min_energy_transfer(H, 7),
        "HinfDesign": design,
        "Tradeoff": tradeoff,
        "BatchResult": evaluate([H], [inv.zero_order(H), inv.zpetc(H)], list(fam)),
        "HinfSearch": HinfSearch(design, b.ks, b.d, b.peak_r, ({"delta": 3, "ks": b.ks},), hsweep),
    }


NAMES = ["SeekResult", "Sweep", "SettleBound", "TransferResult", "HinfDesign", "Tradeoff", "BatchResult", "HinfSearch"]


@pytest.mark.parametrize("name", NAMES)
def test_to_dict_is_the_fields_in_strict_json(results, name):
    res = results[name]
    d = res.to_dict()
    for f in dataclasses.fields(res):
        if f.name not in res._exclude:
            assert res._rename.get(f.name, f.name) in d, f.name
    assert json.loads(dumps(d)) == d  # strict JSON (allow_nan=False) that reads back unchanged


@pytest.mark.parametrize("name", NAMES)
def test_to_pandas_and_plot(results, name):
    import matplotlib.pyplot as plt

    res = results[name]
    df = res.to_pandas()
    assert len(df) >= 1
    assert res.plot() is not None
    plt.close("all")


def test_one_vocabulary():
    """``r_ss`` (never ``r_final``) and ``method`` beside ``label`` in every result with a method."""
    for cls in (optseek.SeekResult, optseek.Sweep, optseek.SettleBound, optseek.TransferResult, BatchResult):
        names = {f.name for f in dataclasses.fields(cls)}
        assert "r_final" not in names, cls
        if "method" in names or "methods" in names:
            assert {"label", "labels"} & names, cls


def test_values_json_cannot_hold_become_null():
    v = jsonable({"a": np.array([1.0, np.nan, np.inf]), "b": (np.float64(-np.inf), np.int64(3)), "c": np.bool_(1)})
    assert v == {"a": [1.0, None, None], "b": [None, 3], "c": True}
    assert jsonable(np.array([[1, 2], [3, 4]])) == [[1, 2], [3, 4]]
    with pytest.raises(TypeError, match="no JSON form"):
        jsonable(object())


def test_derived_entries_match_the_fields(results):
    sk = results["SeekResult"]
    d = sk.to_dict()
    assert d["ts_ms"] == pytest.approx(1e3 * sk.ks * sk.dt)
    assert d["y"] == sk.y.tolist() and d["band"] == {"target": 1.0, "below": 0.05, "above": 0.05}
    b = results["SettleBound"].to_dict()
    assert b["r_max"] == 2.0 and b["r_ss"] == pytest.approx(1.0) and b["plants"] == 1
    assert b["skipped_methods"] == [] and "skipped" not in b


def test_hinf_frequency_response_against_python_control(stw, design):
    """|H_CL Q| on the unit circle, computed again by python-control from the filter's coefficients."""
    import control

    fr = design.frequency_response(64)
    q = design.inverse
    hq = control.tf(np.polymul(stw.system.num, q.num), np.polymul(stw.system.den, q.den), stw.dt)
    ref = np.abs(hq(np.exp(1j * fr.index.to_numpy())))
    np.testing.assert_allclose(fr["hq_mag"], ref, rtol=1e-9)
    # Its DC value is the design's DC gain as recorded.
    assert abs(ref[0] - abs(design.dc_gain)) < 1e-2


def test_deprecated_names_warn(results):
    with pytest.warns(DeprecationWarning, match="use to_dict"):
        assert results["SeekResult"].summary() == results["SeekResult"].to_dict()
    with pytest.warns(DeprecationWarning, match="use r_ss"):
        assert results["SettleBound"].r_final == results["SettleBound"].r_ss


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), np.float64("nan")])
def test_strict_json_refuses_non_finite_numbers(bad):
    """JSON has no NaN or Infinity: dumps refuses them, and results write null instead."""
    with pytest.raises(ValueError):
        dumps({"x": bad})
    assert json.loads(dumps(jsonable({"x": bad, "y": [1.0, bad]}))) == {"x": None, "y": [1.0, None]}
