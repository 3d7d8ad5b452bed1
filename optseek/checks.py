"""Type predicates for validating user parameters: one definition of "a real number" and "an integer".

``bool`` is excluded from both (``True`` is an ``int`` to Python, never a
horizon or a width to a user); numpy scalars are included.  The callers keep
their own bounds and messages, which name the parameter and what to change.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["is_int", "is_real"]


def is_real(v: Any) -> bool:
    """True for a real number (Python or numpy, not ``bool``); finiteness is the caller's check.

    Parameters
    ----------
    v : object
        A value.

    Returns
    -------
    bool
        A real number (numpy's too), not a bool.
    """
    return not isinstance(v, bool) and isinstance(v, (int, float, np.integer, np.floating))


def is_int(v: Any) -> bool:
    """True for an integer (Python or numpy, not ``bool``).

    Parameters
    ----------
    v : object
        A value.

    Returns
    -------
    bool
        An integer (numpy's too), not a bool.
    """
    return not isinstance(v, bool) and isinstance(v, (int, np.integer))
