"""optseek.systems: construction, validation and the factorization of eq. (7)."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.signal as sig
from hypothesis import given, settings
from hypothesis import strategies as st

import optseek
from optseek import errors
from optseek.lti import fir, markov, parallel, simulate_ss

from .strategies import stable_nmp_systems


def test_stw_factorization_matches_section_iv(stw_raw):
    f = stw_raw.system.factor()
    assert (f.n, f.p, f.mn) == (7, 2, 2)
    # The paper prints the NMP zeros to 4 digits: -1.1946 +/- 0.3838j.
    z = np.sort_complex(f.nmp_zeros)
    np.testing.assert_allclose(z, [-1.1946 - 0.3838j, -1.1946 + 0.3838j], atol=5e-4)
    np.testing.assert_allclose(np.polymul(f.bm_with_gain, f.bn), stw_raw.system.num, rtol=1e-10)


def test_dc_gain_raw_and_normalized(stw, stw_raw):
    # The printed coefficients give 0.9838 (Section IV states unity); 4-digit check.
    assert stw_raw.system.dc_gain == pytest.approx(0.9838, abs=5e-5)
    assert stw.system.dc_gain == pytest.approx(1.0, abs=1e-12)
    assert stw.normalized and not stw_raw.normalized


@pytest.mark.parametrize(
    "make",
    [
        lambda num, den, dt: control.tf(num, den, dt),
        lambda num, den, dt: control.ss(control.tf(num, den, dt)),
        lambda num, den, dt: sig.dlti(num, den, dt=dt),
        lambda num, den, dt: (num, den, dt),
    ],
    ids=["control.tf", "control.ss", "scipy.dlti", "tuple"],
)
def test_accepts_common_lti_objects(make):
    num, den = [0.5, -0.1], [1.0, -0.9, 0.2]  # no pole-zero cancellation (slycot would remove it)
    s = optseek.as_system(make(num, den, 0.01))
    np.testing.assert_allclose(s.num, num, atol=1e-12)
    np.testing.assert_allclose(s.den, den, atol=1e-12)
    assert s.dt == 0.01


@pytest.mark.parametrize(
    ("make", "error"),
    [
        (lambda: optseek.as_system(control.tf([1], [1, 1])), errors.ContinuousTimeError),
        (lambda: optseek.System([1], [1, -0.5], None), errors.ContinuousTimeError),
        (lambda: optseek.System([1], [1, -0.5], -1e-3), errors.ContinuousTimeError),
        (lambda: optseek.as_system(sig.lti([1], [1, 1])), errors.ContinuousTimeError),
        (lambda: optseek.System([1, 2, 3], [1, -0.5], 1e-3), errors.ImproperSystemError),
        (lambda: optseek.System([1, np.nan], [1, -0.5], 1e-3), errors.NonFiniteError),
        (lambda: optseek.System([1], [1, np.inf], 1e-3), errors.NonFiniteError),
        (lambda: optseek.as_system(control.ss(np.eye(2) * 0.5, np.eye(2), np.eye(2), 0, 1e-3)), errors.NotSISOError),
        (lambda: optseek.System([1], [1, -1.5], 1e-3).require_stable(), errors.UnstableSystemError),
        (lambda: optseek.System([1, -1], [1, 0.5, 0.1], 1e-3).factor(), errors.UnitCircleZeroError),
        (lambda: optseek.System([1, 0, 1], [1, 0.5, 0.1, 0.01], 1e-3).factor(), errors.UnitCircleZeroError),
    ],
    ids=[
        "continuous-control",
        "dt-none",
        "dt-negative",
        "continuous-scipy",
        "improper",
        "nan",
        "inf",
        "mimo",
        "unstable",
        "zero-at-1",
        "zeros-at-j",
    ],
)
def test_bad_systems_raise_their_own_error(make, error):
    with pytest.raises(error) as info:
        make()
    assert isinstance(info.value, errors.OptseekError)
    assert str(info.value)  # every message says what was wrong


def test_unit_circle_error_says_why():
    with pytest.raises(errors.UnitCircleZeroError, match="exact inversion is undefined"):
        optseek.System([1, -1], [1, 0.5, 0.1], 1e-3).factor()


def test_unstable_problem_file_is_rejected(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("num = [1.0]\nden = [1.0, -1.2]\ndt = 1e-3\n")
    with pytest.raises(errors.UnstableSystemError, match="not stable"):
        optseek.load_problem(p)


def test_balanced_realization_reproduces_the_transfer_function(stw):
    ss = stw.system.realization
    z = np.exp(1j * np.linspace(0.1, 3.0, 7))
    h_ss = np.array([ss.C[0] @ np.linalg.solve(zi * np.eye(ss.order) - ss.A, ss.B[:, 0]) + ss.D for zi in z])
    h_tf = np.polyval(stw.system.num, z) / np.polyval(stw.system.den, z)
    np.testing.assert_allclose(h_ss, h_tf, rtol=1e-9)


def test_a_problem_is_taken_wherever_a_system_is(stw):
    assert optseek.as_system(stw) is stw.system
    inv = optseek.inverses.zero_order(stw)
    assert (
        optseek.simulate(stw, inv, optseek.bang_bang(1)).ks
        == optseek.simulate(stw.system, inv, optseek.bang_bang(1)).ks
    )
    assert optseek.min_settle_time(stw, r_max=2.0, sensitivity_gains=None).ks == 4


def test_an_hdd_population_on_a_bare_closed_loop_says_to_pass_the_problem(hdd):
    from optseek.errors import InputError
    from optseek.hdd_populations import ResonancePopulation

    with pytest.raises(InputError, match=r"pass the problem itself \(min_settle_time\(problem, verify_plants=pop\)"):
        optseek.min_settle_time(hdd.system, verify_plants=ResonancePopulation(count=3), horizon=100, r_max=3.0)


@settings(max_examples=25, deadline=None)
@given(H=stable_nmp_systems(max_order=8), taps=st.lists(st.floats(-1.0, 1.0), min_size=1, max_size=12))
def test_a_system_beside_an_fir_deviation_is_realized_in_parallel(H, taps):
    """``parallel(H.realization, fir(d))`` realizes ``H + sum d_j z^-j`` (its frequency response), and is accepted."""
    d = np.asarray(taps)
    shift = np.zeros(d.size)
    shift[0] = 1.0
    total = optseek.System(np.polyadd(np.polymul(H.num, shift), np.polymul(d, H.den)), np.polymul(H.den, shift), H.dt)
    ss = parallel(H.realization, fir(d))
    z = np.exp(1j * np.linspace(0.1, 3.0, 5))
    h_ss = np.array([ss.C[0] @ np.linalg.solve(zi * np.eye(ss.order) - ss.A, ss.B[:, 0]) + ss.D for zi in z])
    h_tf = np.polyval(total.num, z) / np.polyval(total.den, z)
    np.testing.assert_allclose(h_ss, h_tf, rtol=1e-7, atol=1e-9)
    assert total.with_realization(ss).realization is ss


def test_the_markov_parameters_are_the_impulse_response(stw):
    ss = stw.system.realization
    impulse = np.zeros(30)
    impulse[0] = 1.0
    np.testing.assert_allclose(markov(ss, 30), simulate_ss(ss, impulse)[0], rtol=0, atol=1e-14)
    assert markov(ss, 0).size == 0


def test_a_realization_of_another_system_is_refused(stw):
    H = stw.system
    other = optseek.population.loop_gain(H, 1.0 + 1e-6)
    with pytest.raises(errors.InvalidSystemError, match="realizes another system"):
        H.with_realization(other.realization)
    with pytest.raises(errors.InvalidSystemError, match="cannot realize"):
        H.with_realization(fir(np.ones(2)))
    with pytest.raises(ValueError, match="at least one tap"):
        fir(np.zeros(0))
