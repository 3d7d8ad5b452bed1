"""Quantized designs: the loop input the DSP makes, its hold, its settle time against float64."""

from __future__ import annotations

import numpy as np
import pytest

from optseek.embedded import check_quantized, min_bits, quantize, to_fixed, word_format
from optseek.embedded.arith import df1_q15
from optseek.errors import InputError
from optseek.population import LoopGainPopulation


@pytest.fixture(scope="module")
def pop():
    """The issue's +-15 % loop-gain population, 40 members (the vertices, grid and proof cover the range)."""
    return LoopGainPopulation(low=0.85, high=1.15, count=40, seed=1)


def test_to_fixed_rounds_and_saturates():
    ints, clipped = to_fixed(np.array([0.5, -1.0, 0.9999, 1.5, -2.0]), 16)
    assert ints.tolist() == [16384, -32768, 32765, 32767, -32768] and clipped == 2
    ints, _ = to_fixed(np.array([3.0]), 16, int_bits=2)  # 2 integer bits: 3 is 3 * 2^13
    assert ints.tolist() == [3 * 2**13]


@pytest.mark.parametrize(("fmt", "structure"), [("q15", "sos"), ("q31", "sos"), ("q31", "sos32x64"), ("f32", "sos")])
def test_the_dsp_output_is_the_cascade_on_the_yd_table_then_the_hold(zero_order, fmt, structure):
    q = quantize(zero_order, format=fmt, structure=structure)
    assert q.hold_at is not None and q.hold_at >= q.table.size
    words, over = q.run(q.hold_at + 50)
    raw, _, _ = q.cascade(q.inputs(q.hold_at + 50))
    np.testing.assert_array_equal(words[: q.hold_at], raw[: q.hold_at])  # the cascade until the hold
    assert np.all(words[q.hold_at :] == q.hold) and over == 0
    if q.period == 1:  # a fixed point: the hold is what the cascade does anyway
        np.testing.assert_array_equal(words, raw)


def test_the_quantized_input_is_the_float_design_to_its_rounding(zero_order, stw):
    r_float = zero_order.sequence(200)
    for fmt, tol in (("q31", 1e-6), ("q15", 2e-2)):  # a few words of 2^(out_shift - bits + 1) after 4 sections
        q = quantize(zero_order, format=fmt)
        r = q.as_input(stw.system).r
        n = min(r.size, r_float.size)
        assert np.max(np.abs(r[:n] - r_float[:n])) < tol


@pytest.mark.parametrize("fmt", ["q31", "q15"])
def test_method_9_keeps_its_settle_time_in_q31_and_q15(stw, zero_order, pop, fmt):
    """Re-simulated over members, vertices, grid and search, with the loop-gain proof, beside float64."""
    chk = check_quantized(stw, zero_order, quantize(zero_order, format=fmt), pop)
    assert chk.ks_float is not None and chk.worst_float is not None
    assert chk.keeps and chk.ks_nominal <= chk.ks_float and chk.worst <= chk.worst_float
    assert chk.overflows == 0 and chk.verified.guarantee == "certified"


def test_a_design_that_loses_its_settle_time_is_reported_so(stw, zero_order):
    """At 12 bits the rounding of r moves the output's final value out of the band: never settles, not kept."""
    chk = check_quantized(stw, zero_order, quantize(zero_order, format="q12"))
    assert chk.ks_nominal is None or chk.ks_nominal > chk.ks_float
    assert not chk.keeps


def test_scaling_removed_overflows_and_is_caught(stw, zero_order, monkeypatch):
    """The planted overflow: sections left unscaled saturate in Q15, and the check says so."""
    import optseek.embedded.sections as sections

    monkeypatch.setattr(sections, "FULL_SCALE", 40.0)  # "scale" each node to 40: no scaling at all
    q = quantize(zero_order, format="q15")
    chk = check_quantized(stw, zero_order, q)
    assert chk.overflows > 0 and not chk.keeps


def test_min_bits_is_the_shortest_word_that_keeps_ks(stw, zero_order):
    mb = min_bits(stw, zero_order, bits=range(10, 21))
    assert mb.bits is not None and 10 < mb.bits <= 20
    for b, (k, _) in mb.by_bits.items():
        if b >= mb.bits:
            assert k is not None and k <= mb.ks_float
    below = mb.by_bits[mb.bits - 1][0]
    assert below is None or below > mb.ks_float


def test_an_input_table_is_its_samples_then_r_ss(hdd, hdd_input):
    q = quantize(hdd_input.inverse, format="q15", structure="fir")
    inv = hdd_input.inverse
    r = q.as_input(hdd.system)
    assert q.coeffs.size == 0 and q.hold_at == inv.r.size
    np.testing.assert_allclose(r.r_final, inv.r_final, atol=q.lsb)
    assert np.max(np.abs(r.r - inv.r[np.flatnonzero(inv.r)[0] :])) <= q.lsb / 2 * (1 + 1e-12)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"format": "q64"}, "format"),
        ({"format": "q31", "structure": "lattice"}, "structure"),
        ({"format": "q15", "structure": "sos32x64"}, "runs in"),
    ],
)
def test_bad_quantizations_get_clear_errors(zero_order, kw, match):
    with pytest.raises(InputError, match=match):
        quantize(zero_order, **kw)


def test_a_filter_needs_its_d_and_an_input_its_table(zero_order, hdd_input):
    with pytest.raises(InputError, match="pass d"):
        quantize(zero_order.inverse)
    with pytest.raises(InputError, match="structure='fir'"):
        quantize(hdd_input.inverse, structure="sos")
    with pytest.raises(InputError, match="cannot export"):
        quantize(object())


def test_q15_saturation_in_the_model_is_counted():
    y, _, clipped = df1_q15(np.array([[32767, 32767, 32767, 0, 0]]), 0, np.array([32767, 32767, 32767]))
    assert clipped == 2 and y.tolist()[-1] == 32767


def test_min_bits_builds_the_word_it_names(stw, zero_order, monkeypatch):
    """Asked for 15 or 31 bits, min_bits runs a 15- or 31-bit word, not CMSIS's 16-bit q15 or 32-bit q31."""
    import optseek.embedded.verify as ver

    built: list[tuple[int, str]] = []
    real = ver.quantize

    def spy(*a, **kw):
        q = real(*a, **kw)
        built.append((q.bits, q.format))
        return q

    monkeypatch.setattr(ver, "quantize", spy)
    mb = min_bits(stw, zero_order, bits=[15, 16, 31, 32])
    assert sorted(b for b, _ in built) == [15, 16, 31, 32]
    assert all(fmt == word_format(b) for b, fmt in built)
    for b, (k, _) in mb.by_bits.items():  # each row is the word it is keyed by, simulated again here
        q = real(zero_order, format=word_format(b))
        assert q.bits == b
        assert check_quantized(stw, zero_order, q).ks_nominal == k


def test_a_31_bit_word_is_not_the_32_bit_q31():
    q31, w31 = to_fixed(np.array([0.3]), 32)[0], to_fixed(np.array([0.3]), 31)[0]
    assert q31[0] != w31[0] and abs(int(q31[0]) - 2 * int(w31[0])) <= 1


@pytest.mark.parametrize("bits", [[], [31.5], "31", [3], [33]])
def test_min_bits_refuses_a_bad_list_of_words(stw, zero_order, bits):
    with pytest.raises(InputError, match="word length"):
        min_bits(stw, zero_order, bits=bits)


def test_a_filter_too_large_for_float64_is_refused_clearly(stw):
    from optseek.inverses.base import FilterInverse

    huge = FilterInverse("huge", 0, stw.system, np.array([1e200, 0.5]), np.array([1.0, -0.5]), 0, 1)
    with pytest.raises(InputError, match="overflows float64"):
        check_quantized(stw, huge, quantize(huge, format="q31", d=2), d=2)


@pytest.mark.parametrize("pairing", ["minimal", "keep_odd"])
def test_a_pairing_scipy_cannot_do_is_a_clear_error(stw, pairing):
    from optseek.inverses import METHODS

    with pytest.raises(InputError, match="pairing 'nearest'"):
        quantize(METHODS["zpetc"](stw.system), format="q31", d=2, pairing=pairing)


@pytest.mark.parametrize("bits", [16, 24, 32])
def test_the_top_code_is_not_counted_as_saturated(bits):
    """A value that rounds to the largest code is held exactly; only one past it is clipped."""
    half = 2.0 ** (bits - 1)
    top, past = (half - 1) / half, (half - 0.5) / half  # the top code, and one that rounds past it
    ints, clipped = to_fixed(np.array([top, -1.0]), bits)
    assert ints.tolist() == [half - 1, -half] and clipped == 0
    ints, clipped = to_fixed(np.array([past, -1.0 - 1.0 / half]), bits)
    assert ints.tolist() == [half - 1, -half] and clipped == 2


@pytest.mark.parametrize("bits", [16, 32])
def test_a_coefficient_just_below_one_gets_a_post_shift_not_saturation(bits):
    """0.99999 rounds to 2^(bits-1) in Q(bits-1), one past the top code: CMSIS's postShift must hold it."""
    from types import SimpleNamespace

    from optseek.embedded.quantized import _cmsis_coeffs

    past = [1.0 - 2.0**-bits, 1.0 - 2.0 ** -(bits + 1)] + ([0.99999] if bits == 16 else [])  # round to 2^(bits-1)
    for c in [1.0 - 2.0 ** -(bits - 1), *past]:
        sos = np.array([[c, 0.1, 0.0, 1.0, -0.5, 0.0]])
        ints, post, clipped = _cmsis_coeffs(SimpleNamespace(sos=sos), bits, f"q{bits - 1}")
        assert clipped == 0 and (post >= 1 or c not in past), (c, post)
        np.testing.assert_allclose(ints[0, 0] * 2.0 ** (post - (bits - 1)), c, atol=2.0 ** (post - bits))
    ints, post, clipped = _cmsis_coeffs(SimpleNamespace(sos=np.array([[0.5, 0.1, 0, 1, -0.5, 0]])), bits, "q15")
    assert post == 0 and clipped == 0  # one that fits needs no shift


def test_the_check_claims_every_instant_where_the_problem_has_a_plant(stw, zero_order, hdd, hdd_input):
    """On ieej_hdd the check proves the quantized design between samples too (the brute force of the
    intersample tests agrees); on STW, with no continuous plant, it has nothing to claim there."""
    from optseek.trajectories import Trajectory
    from tests.test_intersample import brute_force

    assert check_quantized(stw, zero_order, quantize(zero_order, format="q15")).ks_nominal_between is None
    q = quantize(hdd_input, format="q15", structure="fir")
    chk = check_quantized(hdd, hdd_input, q)
    assert chk.ks_nominal_between is not None and chk.ks_float_between is not None
    assert chk.ks_nominal_between >= chk.ks_nominal
    assert chk.keeps == (chk.ks_nominal <= chk.ks_float)
    assert chk.keeps_between == (chk.ks_nominal_between <= chk.ks_float_between)
    n = int(q.hold_at or 0) + 200
    inp = q.as_input(hdd.system).apply(Trajectory(np.array([0.0, 1.0])), n)
    t, y = brute_force(hdd.sampled, inp.r, n)
    k0 = int(np.nonzero(np.abs(inp.r) > 0)[0][0])
    assert np.max(np.abs(y[t >= (k0 + chk.ks_nominal_between) * hdd.dt - 1e-15] - 1.0)) <= 0.05
