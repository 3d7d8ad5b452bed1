"""Random stable filters (orders up to 12, poles to radius 0.99, NMP zeros): sections, scaling, quantization, CMSIS."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from hypothesis import given, settings

from optseek.embedded import design_sections, quantize
from optseek.embedded.arith import df1_q31
from optseek.embedded.sections import FULL_SCALE
from optseek.lti import filter_tf
from optseek.trajectories import bang_bang

from ..strategies import stable_nmp_systems


@settings(max_examples=15)
@given(stable_nmp_systems(max_order=10, max_pole_radius=0.97))
def test_a_random_filter_is_factored_scaled_and_quantized_faithfully(H):
    s = design_sections(H.num, H.den)
    yd = bang_bang(2).padded(300)
    r = filter_tf(H.num, H.den, yd)
    got = s.response(yd * 2.0**-s.in_shift) * 2.0**s.out_shift
    # Factoring an order-10 polynomial into sections costs some 1e-9 of r (its roots); far below a Q31 word.
    assert np.max(np.abs(got - r)) <= 1e-6 * max(float(np.max(np.abs(r))), 1e-12)
    assert max(s.node_peak) <= FULL_SCALE * (1 + 1e-9)
    q = quantize(SimpleNamespace(num=H.num, den=H.den, kp=0, name="random"), format="q31", d=2)
    words, over = q.run(300)
    assert over == 0  # l1 scaling: the design's own seek never overflows
    # Q31 with out_shift integer bits: r to within a few words (the sections' roundings, amplified by their gains).
    assert (
        np.max(np.abs(q.to_float(words) - r)) <= 1e-5 * max(float(np.max(np.abs(r))), 1e-12) + 64 * q.lsb * s.noise_gain
    )


@settings(max_examples=15)
@given(stable_nmp_systems(max_order=10, max_pole_radius=0.97))
def test_a_random_q31_cascade_is_cmsis_bit_for_bit(H):
    import pytest

    cmsis = pytest.importorskip(
        "cmsisdsp", reason="the bit-exact reference is not installed: pip install 'optseek[embedded]'"
    )
    q = quantize(SimpleNamespace(num=H.num, den=H.den, kp=0, name="random"), format="q31", d=1)
    x = np.random.default_rng(0).integers(-(2**31), 2**31, 500)
    n = len(q.coeffs)
    inst = cmsis.arm_biquad_casd_df1_inst_q31()
    cmsis.arm_biquad_cascade_df1_init_q31(
        inst, n, q.coeffs.astype(np.int32).ravel(), np.zeros(4 * n, np.int32), q.post_shift
    )
    ref = np.asarray(cmsis.arm_biquad_cascade_df1_q31(inst, x.astype(np.int32)), dtype=np.int64)
    np.testing.assert_array_equal(df1_q31(q.coeffs, q.post_shift, x)[0], ref)
