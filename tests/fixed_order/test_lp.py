"""The fixed-denominator LP: designs checked by plain lfilter, certificates that can fail."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize as so
import scipy.signal as sig

from optseek.errors import InputError
from optseek.fixed_order.design_set import DesignSet, horizon_for
from optseek.fixed_order.lp import check_farkas, fixed_denominator
from optseek.vibration import ModeRange, VibrationLimit, residual_vibration

from .conftest import brute_ks


@pytest.fixture(scope="module")
def design(stw, stw_gains):
    H = stw.system
    bm = H.factor().bm_with_gain
    den = np.r_[bm / bm[0], np.zeros(5)]  # order 8 over B_mCL: the closed-form inverses' denominator
    ds = DesignSet((H, *stw_gains[::2]), 1, horizon_for(0.95, 9, 1), stw.band)
    return ds, den


def test_a_feasible_design_settles_every_design_plant_by_the_target(design):
    ds, den = design
    a = fixed_denominator(ds, den, 9)
    assert a.status == "feasible" and a.num is not None
    assert abs(np.sum(a.num) / np.sum(den) - ds.r_ss) < 1e-9  # Q(1) = r_ss: the input ends at rest
    for p in ds.plants:
        assert brute_ks(p, a.num, den, ds.yds[0]) <= 9  # independent: scipy lfilter over 3000 samples


def test_a_target_below_the_relative_degree_is_certified_impossible(design, stw):
    ds, den = design
    assert stw.system.relative_degree == 2
    a = fixed_denominator(ds, den, 1)  # y(k0) = y(k0 + 1) = 0: outside the band whatever the filter
    assert a.status == "infeasible" and a.certified


def test_the_certificate_check_rejects_multipliers_that_prove_nothing(design):
    ds, den = design
    k = 1
    rows = ds.horizon - ds.rows_from(k)
    m = rows * len(ds.plants)
    rng = np.random.default_rng(0)
    assert not check_farkas(ds, den, k, None, rng.normal(size=m) * 1e-3)  # random multipliers
    assert not check_farkas(ds, den, k, None, np.zeros(m))  # nothing
    assert not check_farkas(ds, den, k, None, np.ones(3))  # the wrong length
    # The honest certificate for k = 1: the first row of the nominal plant (y = 0 < 0.95, whatever b).
    mu = np.zeros(m)
    mu[0] = 1.0
    assert check_farkas(ds, den, k, None, mu)
    assert not check_farkas(ds, den, k, None, -mu)  # its sign flipped proves nothing


def test_the_input_bound_is_met_and_can_make_a_target_infeasible(design):
    ds, den = design
    free = fixed_denominator(ds, den, 8)
    bounded = fixed_denominator(ds, den, 8, r_max=1.2)
    assert free.status == "feasible" and free.peak_r > 1.2
    assert bounded.status == "infeasible"
    ok = fixed_denominator(ds, den, 12, r_max=2.0)
    assert ok.status == "feasible" and ok.peak_r <= 2.0 + 1e-7


def _spectrum(ds, num, den, mode, n):
    """|X| / |r_ss| of the filter's output at the mode's n points, by plain lfilter and the direct sum."""
    r = sig.lfilter(num, den, ds.yds[0])  # the window the rows see, then r_ss
    freqs = np.linspace(mode.low_hz, mode.high_hz, n)
    return residual_vibration(r, ds.r_ss, freqs, ds.plants[0].dt)


def test_vibration_rows_bound_the_filters_output_spectrum(design, stw):
    ds, den = design
    # A band around the structural mode of the STW loop (z^2 + 1.233 z + 0.878: about 0.36 of the rate).
    fs = 1.0 / stw.dt
    mode = ModeRange(0.30 * fs, 0.42 * fs, "structural")
    free = fixed_denominator(ds, den, 12)
    level = 0.5 * float(np.max(_spectrum(ds, free.num, den, mode, 16)))
    quiet = DesignSet(ds.plants, ds.d, ds.horizon, ds.band, VibrationLimit((mode,), level=level, points=16))
    a = next(a for k in range(12, 40) if (a := fixed_denominator(quiet, den, k)).status == "feasible")
    assert np.max(_spectrum(ds, free.num, den, mode, 16)) > 1.9 * level  # the rows have work to do
    assert np.max(_spectrum(ds, a.num, den, mode, 16)) <= level * (1 + 1e-6)
    for p in ds.plants:  # and the design still settles what it was designed for
        assert brute_ks(p, a.num, den, ds.yds[0]) <= a.k_target


def test_a_vibration_limit_must_be_one(stw):
    with pytest.raises(InputError, match="VibrationLimit"):
        DesignSet((stw.system,), 1, 60, stw.band, vibration=0.1)


def _max_band_error(ds, num, den, k_from):
    """Largest |y - target| / half-width over the design plants after ``k0 + k_from``, by plain lfilter."""
    worst = 0.0
    u = np.r_[ds.yds[0], np.full(3000 - ds.horizon, ds.yds[0][-1])]
    r = sig.lfilter(num, den, u)
    for p in ds.plants:
        pn = np.r_[np.zeros(len(p.den) - len(p.num)), p.num]
        y = sig.lfilter(pn, p.den, r)
        worst = max(worst, float(np.max(np.abs(y[ds.k0 + k_from :] - ds.band.target))) / ds.band.below)
    return worst


def test_a_band_margin_keeps_the_design_inside_the_tightened_band(design):
    ds, den = design
    tight = DesignSet(ds.plants, ds.d, ds.horizon, ds.band, band_margin=0.3)
    assert tight.solve_band.below == pytest.approx(0.7 * ds.band.below) and tight.band == ds.band
    k = next(k for k in range(9, 60) if fixed_denominator(tight, den, k).status == "feasible")
    a = fixed_denominator(tight, den, k)
    # Independently (lfilter): every design plant stays within 70 % of the half-width after k.
    assert _max_band_error(ds, a.num, den, k) <= 0.7 * (1 + 1e-6)
    free = fixed_denominator(ds, den, k)
    assert _max_band_error(ds, free.num, den, k) > 0.7  # without the margin the same target uses the room


def test_a_target_missed_on_a_tightened_band_is_not_certified(design):
    ds, den = design
    tight = DesignSet(ds.plants, ds.d, ds.horizon, ds.band, band_margin=0.3)
    a = fixed_denominator(tight, den, 1)
    assert a.status == "infeasible" and not a.certified  # a proof about 70 % of the band is none about the band
    assert fixed_denominator(ds, den, 1).certified


@pytest.mark.parametrize("margin", [-0.1, 0.95, float("nan"), "0.1"])
def test_a_band_margin_must_be_a_fraction(stw, margin):
    with pytest.raises(InputError, match="band_margin"):
        DesignSet((stw.system,), 1, 60, stw.band, band_margin=margin)


def test_a_numerical_failure_of_the_simplex_is_retried_not_taken_for_a_miss(design, monkeypatch):
    import optseek.highs_lp as lp

    ds, den = design
    real = lp.so.linprog
    methods: list[str] = []

    def flaky(*args, method, **kwargs):  # the dual simplex's "HiGHS Status 0: Not Set", as seen on HDD rows
        methods.append(method)
        if method == "highs":
            return so.OptimizeResult(status=lp.NUMERICAL_FAILURE, message="(HiGHS Status 0: Not Set)", nit=0)
        return real(*args, method=method, **kwargs)

    monkeypatch.setattr(lp.so, "linprog", flaky)
    a = fixed_denominator(ds, den, 9)
    assert methods == list(lp.LP_METHODS) and a.status == "feasible"
    for p in ds.plants:
        assert brute_ks(p, a.num, den, ds.yds[0]) <= 9
    methods.clear()
    monkeypatch.setattr(lp, "LP_METHODS", ("highs",))  # with nothing to fall back on, a failure says so
    assert fixed_denominator(ds, den, 9).status.startswith("failed")
