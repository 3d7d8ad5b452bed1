"""Drives outside the model class (optseek.extra_pole): each builder's loop checked by a second route."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter

from optseek.errors import InputError
from optseek.extra_pole import added_resonance, extra_pole, series_pole


def _step(num, den, n=300):
    """The step response by scipy alone (the numerator in descending powers of z, padded to the denominator's)."""
    num = np.concatenate([np.zeros(len(den) - len(num)), num])
    return lfilter(num, den, np.ones(n))


@pytest.mark.parametrize("p", [0.0, 0.3, 0.65])
def test_a_series_pole_filters_the_loops_output(stw, p):
    # The loop's step response, then the lag (1 - p) / (z - p) applied to it on its own: the same output.
    H = stw.system
    y = lfilter([0.0, 1.0 - p], [1.0, -p], _step(H.num, H.den))  # (1 - p) z^-1 / (1 - p z^-1)
    S = series_pole(H, p)
    assert np.allclose(_step(S.num, S.den), y, atol=1e-12)
    assert S.dc_gain == pytest.approx(1.0, abs=1e-12)
    assert set(np.round(np.abs(H.poles), 9)) <= set(np.round(np.abs(S.poles), 9))  # the loop's poles stay


def test_an_open_loop_pole_moves_the_loops_poles_where_a_series_one_does_not(stw):
    a, b = extra_pole(stw.system, 0.6), series_pole(stw.system, 0.6)
    assert np.max(np.abs(a.poles)) > 0.98 > np.max(np.abs(b.poles))  # the closed loop rings slowly


@pytest.mark.parametrize(("hz", "zeta"), [(2000.0, 0.02), (3000.0, 0.05)])
def test_an_added_resonance_has_its_frequency_and_damping(stw, hz, zeta):
    R = added_resonance(stw.system, hz, zeta)
    assert R.dc_gain == pytest.approx(1.0, abs=1e-10)
    new = [z for z in R.poles if not np.any(np.isclose(z, stw.system.poles, atol=1e-9))]
    z = max(new, key=lambda v: v.imag)
    s = np.log(z) / stw.dt  # the continuous pole: -zeta w + j w sqrt(1 - zeta^2)
    w = abs(s)
    assert w / (2 * np.pi) == pytest.approx(hz, rel=1e-9)
    assert -s.real / w == pytest.approx(zeta, rel=1e-9)


@pytest.mark.parametrize(
    ("call", "says"),
    [
        (lambda H: series_pole(H, 1.0), "series pole"),
        (lambda H: added_resonance(H, 1e6), "below Nyquist"),
        (lambda H: added_resonance(H, 2000.0, 0.0), "damping ratio"),
    ],
)
def test_bad_drives_are_refused(stw, call, says):
    with pytest.raises(InputError, match=says):
        call(stw.system)
