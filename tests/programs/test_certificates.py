"""The independent certificate check."""

from __future__ import annotations

import numpy as np

import optseek
from optseek.programs.certificates import check_multipliers, trivial_certificate
from optseek.programs.spec import ProgramSpec


def test_random_multipliers_prove_nothing(stw):
    spec = ProgramSpec((stw.system,), 50, optseek.Band.fraction(0.05))
    rng = np.random.default_rng(1)
    cert = check_multipliers(spec, 4, spec.band, 2.0, None, [rng.normal(size=50)], None)
    assert not cert.checked


def test_relative_degree_certificate(stw):
    spec = ProgramSpec((stw.system,), 50, optseek.Band.fraction(0.05))
    cert = trivial_certificate(spec, 1, spec.band, None, None)  # p = 2: y(1) = 0 for every input
    assert cert is not None and cert.checked and cert.kind == "relative_degree" and cert.radius == np.inf
    assert trivial_certificate(spec, 3, spec.band, None, None) is None


def test_certificate_for_a_feasible_ks_cannot_check(stw):
    from optseek.programs.search import SettleSearch

    spec = ProgramSpec((stw.system,), 100, optseek.Band.fraction(0.05))
    search = SettleSearch(spec)
    # Multipliers from the infeasible ks = 3 (|r| <= 2) reused for ks = 4, where inputs exist.
    probe, _, cert, _ = search.decide(3, spec.band, 2.0, None)
    assert probe.verdict == "infeasible" and cert.checked
    reused = check_multipliers(spec, 4, spec.band, 2.0, None, list(cert.band_multipliers), None)
    assert not reused.checked
