"""min_settle_time: DC gain, sensitivity, band margin, incumbents, hints; expected values computed independently."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as sig

import optseek
from optseek.programs import min_settle_time


def lfilter_z(H: optseek.System, u: np.ndarray) -> np.ndarray:
    """``H u`` by scipy (descending powers of z: pad the delay)."""
    return sig.lfilter(np.concatenate([np.zeros(len(H.den) - len(H.num)), H.num]), H.den, u)


def settle_by_filtering(H: optseek.System, r: np.ndarray, r_final: float, band: optseek.Band) -> int:
    """``k_s`` of an input held at ``r_final`` after ``r``, by 5000 samples of ``lfilter``."""
    y = lfilter_z(H, np.concatenate([r, np.full(5000, r_final)]))
    out = np.nonzero(~band.inside(y))[0]
    first = int(np.nonzero(np.abs(np.concatenate([r, [r_final]])) > 1e-14)[0][0])
    return int(out[-1] + 1 - first)


@pytest.fixture(scope="module")
def dc18(stw):
    """The STW loop with DC gain 1.8 instead of 1."""
    H = stw.system
    return optseek.System(1.8 * H.num, H.den, H.dt, name="stw_dc_1.8")


def test_steady_state_input_follows_the_dc_gain(dc18):
    res = min_settle_time(dc18, r_max=2.0 / 1.8, sensitivity_gains=None)
    assert res.status == "optimal"
    assert res.r_ss == pytest.approx(1 / 1.8, rel=1e-12)  # r_ss = target / H(1)
    band = optseek.Band.fraction(0.05)
    assert settle_by_filtering(dc18, res.r, res.r_ss, band) == res.ks


def test_dc_gain_scaling_scales_the_input_not_the_settle_time(stw, dc18):
    # H and 1.8 H with |r| <= 2 and |r| <= 2/1.8: the same outputs, inputs divided by 1.8.
    a = min_settle_time(stw.system, r_max=2.0, sensitivity_gains=None)
    b = min_settle_time(dc18, r_max=2.0 / 1.8, sensitivity_gains=None)
    assert a.ks == b.ks


def test_loop_gain_matches_python_control_feedback(stw):
    import control

    H = stw.system
    L = control.minreal(control.tf(H.num, H.den, H.dt) / (1 - control.tf(H.num, H.den, H.dt)), verbose=False)
    for k in (0.85, 1.001, 1.15):
        ref = control.feedback(k * L, 1)
        Hk = optseek.population.loop_gain(H, k)
        w = np.linspace(0.01, 3.1, 7)
        z = np.exp(1j * w)
        got = np.polyval(Hk.num, z) / np.polyval(Hk.den, z)
        want = np.array([complex(ref(zz)) for zz in z])
        np.testing.assert_allclose(got, want, rtol=1e-8)


def test_sensitivity_is_the_settle_time_on_perturbed_loops(stw):
    res = min_settle_time(stw.system, r_max=2.0, sensitivity_gains=(-0.01, 0.001))
    band = optseek.Band.fraction(0.05)
    for s in res.sensitivity:
        Hk = optseek.population.loop_gain(stw.system, 1 + s.gain_change)
        assert s.ks == settle_by_filtering(Hk, res.r, res.r_ss, band)


def test_fragile_flag_follows_the_rule(stw):
    res = min_settle_time(stw.system, r_max=2.0)
    worst = max(s.ks for s in res.sensitivity)
    assert res.fragile == (worst > max(2 * res.ks, res.ks + 10))


def test_band_margin_verifies_on_the_real_band(stw):
    res = min_settle_time(stw.system, r_max=2.0, band_margin=0.5, sensitivity_gains=None)
    real = optseek.Band.fraction(0.05)
    assert res.params.band.below == pytest.approx(0.025)  # solved on the tightened band
    # The input stays in the tightened band from ks on, so in the real band too.
    assert settle_by_filtering(stw.system, res.r, res.r_ss, optseek.Band.fraction(0.025)) <= res.ks
    assert res.seeks[0].ks == settle_by_filtering(stw.system, res.r, res.r_ss, real)
    assert res.to_dict()["band"]["below"] == pytest.approx(0.05)


def test_a_failing_incumbent_is_skipped_not_fatal(monkeypatch, stw):
    from optseek import batch
    from optseek.errors import SettleNotCertifiedError

    real_sim, real_inputs = batch.simulate, batch._inputs

    def flaky(target, inverse, *a, **k):
        if inverse.name == "zmetc":
            raise SettleNotCertifiedError("planted: cannot prove the tail")
        return real_sim(target, inverse, *a, **k)

    # zmetc goes to the scalar route, which fails for it: the incumbent must skip it, not stop.
    monkeypatch.setattr(batch, "_inputs", lambda inv, *a: [] if inv.name == "zmetc" else real_inputs(inv, *a))
    monkeypatch.setattr(batch, "simulate", flaky)
    res = min_settle_time(stw.system, r_max=2.0, sensitivity_gains=None)
    assert res.ks == 4 and res.status == "optimal"
    assert any(s.startswith("zmetc") for s in res.skipped)
    assert "zmetc" in res.note


def test_infeasible_answer_says_which_horizon_to_try(stw):
    res = min_settle_time(stw.system, r_max=1.0, horizon=20, rest="exact", sensitivity_gains=None)
    assert res.ks is None and res.status == "infeasible"
    assert "--horizon 40" in res.hint


def test_no_horizon_helps_when_the_steady_state_is_out_of_reach(stw):
    res = min_settle_time(stw.system, r_max=0.9, sensitivity_gains=None)  # r_ss = 1 > 0.9
    assert res.ks is None
    assert "no horizon helps" in res.hint
    assert res.horizons_tried == (100,)


def test_strict_json_with_an_unbounded_radius(stw):
    import json

    res = min_settle_time(stw.system, r_max=0.9, sensitivity_gains=None)
    text = optseek.jsonio.dumps(res.to_dict())
    cert = json.loads(text)["certificate"]
    assert cert["radius"] is None and cert["radius_unbounded"] is True


def test_a_negative_step_mirrors_the_positive_one(stw):
    # y -> -y under r -> -r: the same minimum, the input negated, both certified.
    up = min_settle_time(stw.system, r_max=2.0, sensitivity_gains=None)
    down = min_settle_time(stw.system, band=optseek.Band(-1.0, 0.05, 0.05), r_max=2.0, sensitivity_gains=None)
    assert (down.ks, down.status) == (up.ks, "optimal")
    assert down.r_ss == pytest.approx(-1.0)
    assert settle_by_filtering(stw.system, down.r, down.r_ss, optseek.Band(-1.0, 0.05, 0.05)) == down.ks


def test_a_robust_answer_is_not_fragile(stw):
    """An independent expectation for the flag: every nearby k_s within 2 k_s and k_s + 10 -> not fragile."""
    res = min_settle_time(stw.system, r_max=2.0, objective="energy", band_margin=0.5)
    nearby = [s.ks for s in res.sensitivity]
    assert all(k is not None and k <= res.ks + 3 for k in nearby)  # README table: 4 nominally, 4 at +-0.1 % and 1 %
    assert res.fragile is False
    raw = min_settle_time(stw.system, r_max=2.0)
    assert max(s.ks for s in raw.sensitivity) >= 25 and raw.fragile is True  # README table: 29 at -0.1 %
