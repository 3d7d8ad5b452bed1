"""The independent certificate check."""

from __future__ import annotations

import numpy as np
import pytest

import optseek
from optseek.programs import min_settle_time
from optseek.programs.certificates import check_multipliers, trivial_certificate
from optseek.programs.spec import ProgramSpec


def test_random_multipliers_prove_nothing(stw):
    spec = ProgramSpec((stw.system,), 50, optseek.Band.fraction(0.05))
    rng = np.random.default_rng(1)
    cert = check_multipliers(spec, spec.probe(4, r_max=2.0), [rng.normal(size=50)], None)
    assert not cert.checked


def test_relative_degree_certificate(stw):
    spec = ProgramSpec((stw.system,), 50, optseek.Band.fraction(0.05))
    cert = trivial_certificate(spec, spec.probe(1))  # p = 2: y(1) = 0 for every input
    assert cert is not None and cert.checked and cert.kind == "relative_degree" and cert.radius == np.inf
    assert trivial_certificate(spec, spec.probe(3)) is None


def test_certificate_for_a_feasible_ks_cannot_check(stw):
    from optseek.programs.search import SettleSearch

    spec = ProgramSpec((stw.system,), 100, optseek.Band.fraction(0.05))
    search = SettleSearch(spec)
    # Multipliers from the infeasible ks = 3 (|r| <= 2) reused for ks = 4, where inputs exist.
    dec = search.decide(spec.probe(3, r_max=2.0))
    probe, cert = dec.probe, dec.certificate
    assert probe.verdict == "infeasible" and cert.checked
    reused = check_multipliers(spec, spec.probe(4, r_max=2.0), list(cert.band_multipliers), None)
    assert not reused.checked


@pytest.mark.parametrize("solver", ["highs", "clarabel", "daqp"])
def test_slew_bounded_programs_are_certified_by_every_solver(stw, solver):
    """Slew rows enter the certificate (their multipliers come from a ray, a conic dual or a phase-1 QP)."""
    res = min_settle_time(stw.system, slew_max=0.5, horizon=60, solver=solver, fallback=None, sensitivity_gains=None)
    assert res.status == "optimal" and res.certificate.checked and res.certificate.kind == "farkas"
    # Three solvers, three routes to the multipliers: they must agree on the minimum.
    assert res.ks == min_settle_time(stw.system, slew_max=0.5, horizon=60, solver="clarabel", sensitivity_gains=None).ks
    dr = np.diff(np.concatenate([[0.0], res.r, [res.r_ss]]))
    assert np.max(np.abs(dr)) <= 0.5 * (1 + 1e-7)  # the bound, checked on the input itself


def test_certificate_json_contract(stw):
    res = min_settle_time(stw.system, r_max=2.0, horizon=50, sensitivity_gains=None)
    d = res.to_dict()["certificate"]
    c = res.certificate
    assert (d["ks"], d["horizon"], d["kind"], d["checked"]) == (res.ks - 1, 50, "farkas", True)
    assert d["radius"] >= 2.0 and d["radius_unbounded"] is False and d["radius_note"] == ""
    assert d["covers"] == c.covers and "r_max = 2" in d["covers"]
    assert d["phi"] == pytest.approx(c.phi) and d["residual_l1"] == pytest.approx(c.residual_l1)


@pytest.mark.parametrize(
    ("band", "phi"),
    [
        (optseek.Band.fraction(0.05), 0.95),  # multiplier +1 on y(p-1) = 0 >= 0.95: phi = lower edge
        (optseek.Band(1.0, 0.02, 0.1), 0.98),
        (optseek.Band(-1.0, 0.05, 0.2), 0.8),  # multiplier -1 on y(p-1) = 0 <= -0.8: phi = -(upper edge)
    ],
)
def test_relative_degree_certificate_value_by_hand(stw, band, phi):
    """The certificate inequality w'r >= phi with w = 0: phi is the band edge nearest 0, exactly."""
    spec = ProgramSpec((stw.system,), 30, band)
    cert = trivial_certificate(spec, spec.probe(1, band))
    assert cert.checked and cert.residual_l1 == 0.0
    assert cert.phi == pytest.approx(phi, abs=1e-12)


def test_a_combination_with_no_margin_proves_nothing(stw):
    """Zero multipliers combine to 0 <= 0: no contradiction.  The check's tolerance must work against the
    certificate (a tolerance with its sign flipped would accept this as an infinite-radius proof)."""
    spec = ProgramSpec((stw.system,), 50, optseek.Band.fraction(0.05))
    params = spec.probe(4, r_max=2.0)  # feasible: min-ks is 4 with |r| <= 2
    cert = check_multipliers(spec, params, [np.zeros(50)], None, [np.zeros(x.size) for x in spec.x_ss])
    assert not cert.checked and cert.radius == 0.0


@pytest.mark.parametrize("rest", ["tail", "polytope"])
def test_the_rest_term_is_the_rest_sets_support_function(stw, rest):
    """``phi`` of rest multipliers equals ``min lam' x`` over the set, found at its vertices: exact, not loose."""
    from optseek.population import loop_gain
    from optseek.programs.certificates import _rest_phi

    band = optseek.Band.fraction(0.05)
    spec = ProgramSpec((stw.system, loop_gain(stw.system, 1.1)), 60, band, rest=rest)
    rng = np.random.default_rng(4)
    sizes = [x.size for x in spec.x_ss]
    lam = rng.normal(size=sum(sizes))
    lam_i = np.split(lam, np.cumsum(sizes)[:-1])
    low = 0.0
    for li, x, G, m, h in zip(
        lam_i, spec.x_ss, spec.rest_weights, spec.rest_margins(band), spec.rest_box(band), strict=True
    ):
        if rest == "polytope":  # vertices +-(m / G_k) e_k
            low += min(float(li @ x) + sg * m / G[k] * li[k] for k in range(x.size) for sg in (1, -1))
        else:  # the box's minimizing corner
            low += float(li @ x - np.abs(li) @ h)
    np.testing.assert_allclose(_rest_phi(spec, band, lam), low, rtol=1e-12)
