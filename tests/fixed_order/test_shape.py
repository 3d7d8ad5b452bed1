"""The pole parameterization: stable by construction, and its inverse map."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from optseek.errors import InputError
from optseek.fixed_order.shape import THETA_MAX, FilterShape, den_from_theta, theta_from_poles


@given(
    order=st.integers(1, 10),
    rho=st.floats(0.3, 0.99),
    data=st.data(),
)
def test_every_parameter_gives_poles_inside_rho(order, rho, data):
    kp = data.draw(st.integers(0, order))
    shape = FilterShape(order, kp, rho)
    n = shape.n_theta
    theta = np.array(data.draw(st.lists(st.floats(-THETA_MAX, THETA_MAX), min_size=n, max_size=n)))
    den = shape.den(theta)
    assert den.size == order + 1 and den[0] == 1.0
    if order:
        assert np.max(np.abs(np.roots(den))) < rho + 1e-7  # independent: numpy's roots of the product
    assert np.all(den[den.size - kp :] == 0.0)  # the kp delays


@given(data=st.data())
def test_the_inverse_map_recovers_the_poles(data):
    n_pairs = data.draw(st.integers(0, 2))
    n_real = data.draw(st.integers(0, 3))
    rho = 0.95
    poles = []
    for _ in range(n_pairs):
        r, th = data.draw(st.floats(0.05, 0.9)), data.draw(st.floats(0.1, 3.0))
        poles += [r * np.exp(1j * th), r * np.exp(-1j * th)]
    poles += [data.draw(st.floats(-0.9, 0.9)) for _ in range(n_real)]
    if not poles:
        return
    den = den_from_theta(theta_from_poles(np.array(poles), rho), rho)
    np.testing.assert_allclose(np.sort_complex(np.roots(den)), np.sort_complex(np.array(poles, complex)), atol=1e-6)


def test_poles_outside_rho_are_clipped_inside():
    den = den_from_theta(theta_from_poles(np.array([0.999, 0.2]), 0.9), 0.9)
    assert np.max(np.abs(np.roots(den))) < 0.9


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"order": -1}, "order must be an integer"),
        ({"order": 3, "kp": 4}, "kp must be an integer"),
        ({"order": 3, "rho": 1.0}, "rho"),
        ({"order": 2.5}, "order must be an integer"),
    ],
)
def test_bad_shapes_are_refused(kw, match):
    with pytest.raises(InputError, match=match):
        FilterShape(**kw)


def test_a_pole_outside_rho_fails_the_check():
    with pytest.raises(InputError, match="outside rho"):
        FilterShape(2, 0, 0.5).check_poles(np.array([1.0, -1.4, 0.49]))  # a double pole at 0.7
