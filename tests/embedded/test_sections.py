"""Second-order sections: the factorization reproduces the filter, the scaling keeps every node in range."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as sig

from optseek.embedded.sections import FULL_SCALE, design_sections, impulse_l1
from optseek.errors import InputError
from optseek.lti import filter_tf
from optseek.trajectories import bang_bang


def _nodes(sos, u):
    out, x = [], u
    for row in sos:
        x = sig.sosfilt(row[None, :], x)
        out.append(np.max(np.abs(x)))
    return out


@pytest.mark.parametrize("which", ["zero_order", "hdd_order21"])
def test_the_scaled_cascade_is_the_filter(request, which):
    design = request.getfixturevalue(which)
    inv, d = design.inverse, design.d
    s = design_sections(inv.num, inv.den)
    yd = bang_bang(d).padded(300)
    r = filter_tf(inv.num, inv.den, yd)
    # The roots of an order-21 polynomial cost about 2e-9 of r: far below a Q31 word (2^-24 of r at out_shift 7).
    got = s.response(yd * 2.0**-s.in_shift) * 2.0**s.out_shift
    np.testing.assert_allclose(got, r, rtol=0, atol=1e-8 * np.max(np.abs(r)))


@pytest.mark.parametrize("which", ["zero_order", "hdd_order21"])
def test_l1_scaling_keeps_every_node_in_range_for_any_bounded_input(request, which):
    design = request.getfixturevalue(which)
    s = design_sections(design.inverse.num, design.inverse.den)
    assert max(s.node_peak) <= FULL_SCALE * (1 + 1e-9)
    rng = np.random.default_rng(0)
    bound = 2.0**-s.in_shift
    worst = 0.0
    for _ in range(5):  # the worst input for a node is the sign of its impulse response; random signs come close
        u = bound * np.sign(rng.standard_normal(4000))
        worst = max(worst, max(_nodes(s.sos, u)))
    assert worst <= FULL_SCALE * (1 + 1e-9)  # a random sign sequence reaches the bound up to rounding


def test_peak_scaling_is_finer_on_the_lightly_damped_filter(hdd_order21):
    """l1 holds any bounded input; the seek's feedforward only ever sees y_d, and its peaks are far lower."""
    inv = hdd_order21.inverse
    l1 = design_sections(inv.num, inv.den)
    peak = design_sections(inv.num, inv.den, scaling="peak", trajectory=bang_bang(hdd_order21.d).samples)
    assert peak.out_shift < l1.out_shift  # r needs fewer integer bits for y_d than for any input
    assert max(peak.node_peak) <= FULL_SCALE * (1 + 1e-9)


def test_the_noise_gain_counts_the_last_rounding_once(zero_order):
    s = design_sections(zero_order.inverse.num, zero_order.inverse.den)
    assert s.noise_gain >= 1.0
    one = design_sections([1.0, 0.5], [1.0, -0.3])  # one section: only its own rounding
    assert one.count == 1 and one.noise_gain == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("num", "den", "kw", "match"),
    [
        ([1.0, 0.0, 0.0], [1.0, 0.5], {}, "improper"),
        ([1.0], [1.0, -1.0], {}, "radius"),
        ([1.0], [1.0, 0.5], {"pairing": "best"}, "pairing"),
        ([1.0], [1.0, 0.5], {"scaling": "linf"}, "scaling"),
        ([1.0], [1.0, 0.5], {"scaling": "peak"}, "trajectory"),
        ([np.nan], [1.0, 0.5], {}, "finite"),
    ],
)
def test_bad_filters_get_clear_errors(num, den, kw, match):
    with pytest.raises(InputError, match=match):
        design_sections(num, den, **kw)


def test_impulse_l1_of_a_first_order_section():
    sos = np.array([[1.0, 0.0, 0.0, 1.0, -0.5, 0.0]])
    assert impulse_l1(sos) == pytest.approx(2.0, rel=1e-9)  # sum 0.5^k


def test_a_strictly_proper_filter_keeps_its_delay():
    """zpk2sos pads zeros at the origin; the excess of poles over zeros comes back as a delay of the input."""
    num, den = [0.3, 0.1], [1.0, -0.9, 0.2, -0.01]  # relative degree 2
    s = design_sections(num, den)
    assert s.delay == 2
    u = np.random.default_rng(1).standard_normal(60)
    expected = filter_tf(num, den, u) * 2.0 ** (s.in_shift - s.out_shift)
    np.testing.assert_allclose(s.response(u), expected, rtol=0, atol=1e-12)
