"""Perturbed closed loops: the members of a plant population.

A design is made on a nominal model and runs on drives that differ from it
(paper Section VII).  :func:`loop_gain` is the elementary perturbation of a
unity-feedback loop: the open-loop gain ``L`` scaled by ``k`` gives

``H_k = k L / (1 + k L) = k H / (1 + (k - 1) H)``   with ``H = L / (1 + L)``,

i.e. ``num_k = k num`` and ``den_k = den + (k - 1) num``.  ``H_k(1) = 1``
whenever ``H(1) = 1``, so a DC-normalized loop stays normalized.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .checks import is_real
from .errors import InputError
from .systems import System, as_system

__all__ = ["loop_gain"]


def loop_gain(system: Any, k: float) -> System:
    """The closed loop ``H_k = k H / (1 + (k - 1) H)`` of a loop whose gain is scaled by ``k``.

    Parameters
    ----------
    system : System or anything :func:`~optseek.as_system` takes
        The nominal closed loop ``H`` (unity feedback).
    k : float
        Loop-gain factor, ``k > 0`` (``1`` is the nominal loop).

    Raises
    ------
    InputError
        For a non-positive or non-finite ``k``.
    UnstableSystemError
        Not raised here: the perturbed loop may be unstable, which callers
        check (``H_k.require_stable()``).

    Examples
    --------
    >>> H = System([0.5], [1.0, -0.5], dt=1.0)
    >>> loop_gain(H, 2.0).dc_gain
    1.0
    """
    if not is_real(k) or not np.isfinite(k) or k <= 0:
        raise InputError(f"the loop-gain factor k must be a positive number, got {k!r}")
    H = as_system(system)
    k = float(k)
    num = k * H.num
    pad = np.zeros(len(H.den) - len(H.num))
    den = H.den + (k - 1.0) * np.concatenate([pad, H.num])
    return System(num, den, H.dt, name=f"{H.name}*k={k:g}" if H.name else f"k={k:g}")
