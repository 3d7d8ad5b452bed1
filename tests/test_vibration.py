"""Vibration rows: the spectrum they constrain, computed a second way; programs that keep them."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from optseek.errors import InputError
from optseek.vibration import ModeRange, VibrationLimit, residual_vibration, spectrum_rows

DT = 1 / 26400  # the ieej_hdd sample time


@given(
    M=st.integers(4, 80),
    seed=st.integers(0, 10_000),
    lo=st.floats(100.0, 12_000.0),
    span=st.floats(0.0, 2000.0),
    sides=st.sampled_from([4, 6, 8, 16]),
    r_ss=st.floats(0.1, 10.0),
)
def test_polygon_rows_are_the_spectrum(M, seed, lo, span, sides, r_ss):
    """Each row is a projection of X(w) on a polygon direction: max |row| <= |X| <= max |row| / cos(pi / sides)."""
    r = np.random.default_rng(seed).normal(size=M) * r_ss
    mode = ModeRange(lo, lo + span)
    lim = VibrationLimit((mode,), level=0.05, sides=sides, points=7)
    A, low, high = spectrum_rows(lim, M, DT, r_ss)
    assert A.shape == (7 * sides // 2, M)
    eps = 0.05 * r_ss * math.cos(math.pi / sides)
    # lo = -eps - shift and hi = eps - shift: the centre gives the shift, so the row value is known
    shift = -(low + high) / 2
    proj = A @ r + shift
    assert np.allclose(high - low, 2 * eps)
    X = residual_vibration(r, r_ss, np.linspace(mode.low_hz, mode.high_hz, 7), DT) * r_ss
    best = np.max(np.abs(proj.reshape(sides // 2, 7)), axis=0)
    assert np.all(best <= X * (1 + 1e-9) + 1e-9)
    assert np.all(X <= best / math.cos(math.pi / sides) * (1 + 1e-9) + 1e-9)


@given(M=st.integers(4, 60), seed=st.integers(0, 10_000), f=st.floats(500.0, 12_000.0))
def test_derivative_rows_are_x_and_its_slope(M, seed, f):
    r = np.random.default_rng(seed).normal(size=M)
    A, low, high = spectrum_rows(VibrationLimit((ModeRange(f, f),), kind="derivative"), M, DT, 1.0)
    assert np.array_equal(low, high)
    vals = A @ r - low  # Re X, Im X, Re X', Im X' (X' up to the factor -i)
    X = residual_vibration(r, 1.0, np.array([f]), DT)[0]
    assert math.isclose(math.hypot(vals[0], vals[1]), X, rel_tol=1e-9, abs_tol=1e-9)
    w = 2 * np.pi * f * DT
    dr = np.diff(np.concatenate([[0.0], r, [1.0]]))
    k = np.arange(dr.size)
    dX = np.sum(k * dr * np.exp(-1j * w * k))  # = i dX/dw
    assert math.isclose(vals[2], dX.real, rel_tol=1e-9, abs_tol=1e-7)
    assert math.isclose(vals[3], dX.imag, rel_tol=1e-9, abs_tol=1e-7)


def test_a_step_has_unit_residual_everywhere():
    assert np.allclose(residual_vibration(np.ones(10), 1.0, np.linspace(100, 13_000, 50), DT), 1.0)


@pytest.mark.parametrize(
    "kw, what",
    [
        (dict(modes=()), "non-empty"),
        (dict(modes=(ModeRange(1, 2),), level=0), "positive"),
        (dict(modes=(ModeRange(1, 2),), kind="soc"), "unknown vibration kind"),
        (dict(modes=(ModeRange(1, 2),), sides=5), "even"),
        (dict(modes=(ModeRange(1, 2),), points=0), "points"),
        (dict(modes=[(1, 2)]), "ModeRange"),
    ],
)
def test_bad_limits_are_refused(kw, what):
    with pytest.raises(InputError, match=what):
        VibrationLimit(**kw)


@pytest.mark.parametrize("lo, hi", [(-1, 2), (3, 2), (float("nan"), 2), (1, float("inf"))])
def test_bad_ranges_are_refused(lo, hi):
    with pytest.raises(InputError):
        ModeRange(lo, hi)


@pytest.mark.parametrize("solver", ["daqp", "clarabel", "highs"])
def test_infeasibility_with_vibration_rows_is_certified(stw, solver):
    """The rows bind: STW settles in 4 without them, 6 with them, and 5 is proved impossible.

    The same probe without the rows is feasible, so a checked certificate at 5 must use the
    vibration multipliers (a certificate check that ignored them could not pass).
    """
    from optseek.programs import SettleProgram

    f = 0.2 / stw.system.dt
    vib = VibrationLimit((ModeRange(0.9 * f, 1.1 * f),), level=0.05)
    plain = SettleProgram(stw.system, horizon=60, solver=solver)
    shaped = SettleProgram(stw.system, horizon=60, solver=solver, vibration=vib)
    assert plain.feasible(5, r_max=3.0).verdict == "feasible"
    res = shaped.min_ks(r_max=3.0)
    assert (res.ks, res.status) == (6, "optimal")
    dec = shaped.feasible(5, r_max=3.0)
    assert dec.verdict == "infeasible" and dec.certificate is not None and dec.certificate.checked
    freqs = np.linspace(0.9 * f, 1.1 * f, 400)
    # the input keeps the level at the rows' points; between them by at most a few per cent of it
    assert residual_vibration(res.r, res.r_ss, freqs, stw.system.dt).max() <= 0.05 * 1.05


@pytest.fixture(scope="module")
def mode_5k(hdd):
    from optseek.hdd_populations import ResonancePopulation

    pop = ResonancePopulation(count=1, seed=11)
    (mode,) = [m for m in pop.mode_ranges(hdd) if "5000" in m.name]
    return pop, mode


def test_vibration_rows_hold_the_band_across_the_mode_range(hdd, mode_5k):
    """Brute force over 200 frequencies: an input that keeps its spectrum bound over the 5 kHz mode's
    range settles every member whose mode lies anywhere in it by its own k_s; without the rows,
    an input that rests by M rings most of those members out of the band for a hundred samples and more.

    (The held class, the default here, does not need the rows on this range: its least-energy input
    leaves the lightly damped modes alone instead of cancelling them by M, and settles all 200.)"""
    from optseek.batch import evaluate
    from optseek.inverses.base import sequence_input
    from optseek.programs import min_settle_time
    from optseek.trajectories import Trajectory

    pop, mode = mode_5k
    nominal = pop.uncertainty.nominal
    members = [pop.member_at(hdd, nominal | {"freq_6": float(f)}).system for f in np.linspace(0.95, 1.05, 200)]
    step = Trajectory(np.array([0.0, 1.0]))
    out = {}
    for vib in (None, VibrationLimit((mode,), level=0.05)):
        res = min_settle_time(
            hdd.system, horizon=200, vibration=vib, band_margin=0.2, rest="exact", sensitivity_gains=None
        )
        ks = evaluate(members, [sequence_input(hdd.system, res.r, r_final=res.r_ss)], [step]).ks[:, 0, 0]
        out[vib is not None] = (res.ks, ks)
    held = min_settle_time(hdd.system, horizon=200, band_margin=0.2, sensitivity_gains=None)
    assert held.spec.rest == "hold"
    ks_held = evaluate(members, [sequence_input(hdd.system, held.r, r_final=held.r_ss)], [step]).ks[:, 0, 0]
    assert np.all(ks_held >= 0) and ks_held.max() <= held.ks + 2
    ks_design, ks_members = out[True]
    assert np.all(ks_members >= 0) and ks_members.max() <= ks_design
    ks_plain, ks_unshaped = out[False]
    assert ks_plain < ks_design  # the rows cost a few samples nominally ...
    assert np.sum(ks_unshaped > ks_plain + 50) > 100  # ... and without them the range is lost


def test_the_vibration_objective_quiets_the_range(hdd, mode_5k):
    from optseek.programs import min_settle_time

    _, mode = mode_5k
    vib = VibrationLimit((mode,), level=None)
    quiet = min_settle_time(hdd.system, horizon=200, objective="vibration", vibration=vib, sensitivity_gains=None)
    plain = min_settle_time(hdd.system, horizon=200, sensitivity_gains=None)
    assert quiet.ks == plain.ks and quiet.objective_status == "optimal"
    freqs = np.linspace(mode.low_hz, mode.high_hz, 200)
    loud = residual_vibration(plain.r, plain.r_ss, freqs, hdd.system.dt)
    calm = residual_vibration(quiet.r, quiet.r_ss, freqs, hdd.system.dt)
    assert np.mean(calm**2) < 0.5 * np.mean(loud**2)


def test_the_vibration_objective_needs_the_modes(stw):
    from optseek.errors import ProgramError
    from optseek.programs import min_settle_time

    with pytest.raises(ProgramError, match="needs the modes"):
        min_settle_time(stw.system, objective="vibration")
