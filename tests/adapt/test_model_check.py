"""Model checks: in-model drives pass, drives outside the range or the model class fail, and ident hands over."""

from __future__ import annotations

import numpy as np
import pytest

from optseek.adapt import Drive, adapt_drive, start_design
from optseek.adapt.estimation import estimate
from optseek.adapt.model_check import check_model
from optseek.extra_pole import extra_pole
from optseek.population import loop_gain


def _seeks(stw, H, noise, n=4, seed=0):
    drive = Drive(H, stw.band, noise=noise, seed=seed)
    ff = start_design(stw)
    return [(ff.sequence(drive.window), drive.seek(ff)) for _ in range(n)]


def _check(stw, gain_pop, H, noise):
    seeks = _seeks(stw, H, noise)
    return check_model(estimate(gain_pop, stw, seeks), seeks, stw.band)


@pytest.mark.parametrize("gain", [0.9, 1.0, 1.12])
@pytest.mark.parametrize("noise", [0.01, 0.03])
def test_a_drive_in_the_model_passes(stw, gain_pop, gain, noise):
    chk = _check(stw, gain_pop, loop_gain(stw.system, gain), noise)
    assert chk.passed, chk.reason
    assert chk.fit_ratio == pytest.approx(1.0, abs=0.2) and chk.whiteness <= chk.whiteness_limit


def test_noise_free_seeks_of_an_exact_model_pass(stw, gain_pop):
    chk = _check(stw, gain_pop, loop_gain(stw.system, 1.05), 0.0)
    assert chk.passed, chk.reason


@pytest.mark.parametrize(
    ("make", "what"),
    [
        (lambda H: loop_gain(H, 0.75), "edge"),  # outside the declared +-15 %
        (lambda H: loop_gain(H, 1.25), "edge"),
        (lambda H: extra_pole(H, 0.4), "white"),  # a pole the model lacks
    ],
)
def test_a_drive_outside_the_range_or_the_class_fails(stw, gain_pop, make, what):
    chk = _check(stw, gain_pop, make(stw.system), 0.01)
    assert not chk.passed and what in chk.reason
    assert chk.fit_ratio > chk.fit_limit


def test_ident_hands_an_off_model_drive_over_and_says_so(stw, ctx):
    res = adapt_drive(
        Drive(extra_pole(stw.system, 0.4), stw.band, noise=0.01, seed=3), "ident", ctx, seeks=4, evaluation_seeks=0
    )
    assert res.info["handover"]["step"] == 1 and "noise level" in res.info["handover"]["reason"]
    assert res.info["successor"]["law"] == "kernel"
    assert res.final_ks < res.start_ks


def test_ident_keeps_its_model_on_an_in_model_drive(stw, ctx):
    res = adapt_drive(
        Drive(loop_gain(stw.system, 1.1), stw.band, noise=0.01, seed=3), "ident", ctx, seeks=4, evaluation_seeks=0
    )
    assert res.info["handover"] is None and res.info["model_check"]["passed"]
    assert res.gap is not None and res.gap <= 1


def test_the_check_can_be_turned_off(stw, ctx):
    res = adapt_drive(
        Drive(loop_gain(stw.system, 0.75), stw.band, noise=0.01, seed=3),
        "ident",
        ctx,
        seeks=3,
        evaluation_seeks=0,
        optimum=False,
        model_check=False,
    )
    assert res.info["handover"] is None and "model_check" not in res.info
    assert np.isfinite(res.info["estimate"]["params"]["gain"])


def test_a_drive_just_past_the_ranges_edge_is_reported_on_it_but_fits(stw, gain_pop):
    """2 % past the edge: the edge's model explains the seeks to the noise, so the model is kept."""
    chk = _check(stw, gain_pop, loop_gain(stw.system, 0.83), 0.01)
    assert chk.on_boundary == ("gain",) and chk.passed, chk
