"""``output_in_basis``: an output of one realization on another's state, against the exact similarity."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from optseek.basis import output_in_basis
from optseek.errors import InvalidSystemError
from optseek.lti import markov

from .strategies import stable_nmp_systems


@settings(max_examples=25, deadline=None)
@given(sys=stable_nmp_systems(), seed=st.integers(0, 2**31 - 1), outputs=st.integers(1, 4))
def test_rows_are_the_similarity_image_on_random_systems(sys, seed, outputs):
    """Another basis X = T^{-1} x of the same system: the rows on x are C_X T^{-1}, the impulse responses equal."""
    like = sys.realization
    n = like.order
    rng = np.random.default_rng(seed)
    T = np.eye(n) + 0.3 * rng.standard_normal((n, n))  # well-conditioned, generic
    A = np.linalg.solve(T, like.A @ T)  # X(k+1) = A X(k) + B u, with x = T X
    B = np.linalg.solve(T, like.B[:, 0])
    C = rng.standard_normal((outputs, n))  # outputs on X: each has the same denominator
    rows = output_in_basis(like, A, B, C)
    assert rows.shape == (outputs, n)
    np.testing.assert_allclose(rows, C @ np.linalg.inv(T), rtol=1e-6, atol=1e-8 * np.abs(C).max())
    # The impulse responses, independently: C A^k B against rows like.A^k like.B.
    x, y = B.copy(), []
    for _ in range(3 * n):
        y.append(C @ x)
        x = A @ x
    from optseek.lti import StateSpace

    for i in range(outputs):
        mine = markov(StateSpace(like.A, like.B, rows[i][None, :], 0.0), 3 * n + 1)[1:]
        np.testing.assert_allclose(mine, np.array(y)[:, i], rtol=1e-6, atol=1e-9 * np.abs(y).max())


def test_the_loops_physical_state_maps_to_the_closed_loops_balanced_one(hdd):
    """The loop's physical state to the closed loop's balanced one, rows checked over 3000 samples."""
    loop, like = hdd.sampled, hdd.system.realization
    lift = loop.lift(loop.grid(8))
    rows = output_in_basis(like, lift.A, lift.B[:, 0], lift.C)
    from optseek.lti import StateSpace

    for i in (0, 3, 7):
        mine = markov(StateSpace(like.A, like.B, rows[i][None, :], 0.0), 3000)[1:]
        x, ref = lift.B[:, 0].copy(), []
        for _ in range(2999):
            ref.append(lift.C[i] @ x)
            x = lift.A @ x
        assert np.max(np.abs(mine - np.array(ref))) <= 1e-10 * np.max(np.abs(ref))


def test_shapes_that_do_not_fit_are_refused(hdd):
    like = hdd.system.realization
    with pytest.raises(InvalidSystemError, match="do not fit"):
        output_in_basis(like, np.eye(3), np.ones(2), np.ones((1, 3)))
