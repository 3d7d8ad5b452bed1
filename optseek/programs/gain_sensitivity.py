"""How robust an input is to the loop gain: its settle time with the gain scaled a little.

An input optimal for the nominal loop can rely on cancellations that a tiny loop-gain change
undoes; :func:`sensitivity` re-simulates it on ``H_k = k H / (1 + (k - 1) H)`` for a few ``k``
near 1, and :attr:`~optseek.programs.SettleBound.sensitivity` reads it when first asked.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..batch import evaluate
from ..checks import is_real
from ..errors import OptseekError, ProgramError
from ..inverses.base import sequence_input
from ..population import loop_gain
from ..results import Result
from ..settle import Band
from ..systems import System
from ..trajectories import Trajectory

__all__ = ["DEFAULT_SENSITIVITY", "Sensitivity", "gain_changes", "sensitivity"]

#: Relative loop-gain changes at which every answer's input is re-simulated.
DEFAULT_SENSITIVITY: tuple[float, ...] = (-0.01, -0.001, 0.001, 0.01)


@dataclass(frozen=True)
class Sensitivity(Result):
    """``k_s`` of the returned input on the nominal loop with its gain scaled by ``1 + gain_change``.

    ``ks`` is ``None`` when the input does not settle there (``reason`` says why).

    Attributes
    ----------
    gain_change : float
        The relative loop-gain change ``c`` (``k = 1 + c``).
    ks : int or None
        The input's settle time on that loop.
    reason : str
        Why it does not settle, when ``ks`` is None.
    """

    gain_change: float
    ks: int | None
    reason: str = ""


def gain_changes(values: Sequence[float] | None) -> tuple[float, ...]:
    """Relative loop-gain changes for :func:`sensitivity`, checked (each finite and > -1).

    Parameters
    ----------
    values : sequence of float or None
        The changes (None: none).

    Returns
    -------
    tuple of float

    Raises
    ------
    ProgramError
        For a change that is not finite or not above -1.
    """
    out = []
    for c in values or ():
        if not is_real(c) or not np.isfinite(c) or c <= -1:
            raise ProgramError(f"a sensitivity gain change must be a finite number > -1, got {c!r}")
        out.append(float(c))
    return tuple(out)


def sensitivity(
    system: System,
    r: np.ndarray,
    r_ss: float,
    band: Band,
    changes: Sequence[float] = DEFAULT_SENSITIVITY,
    *,
    max_window: int | None = None,
) -> tuple[Sensitivity, ...]:
    """``k_s`` of the input ``r`` (then ``r_ss``) on ``system`` with its loop gain scaled by ``1 + c``.

    The loop gain enters as ``H_k = k H / (1 + (k - 1) H)`` (see
    :func:`optseek.population.loop_gain`).  An input optimal for ``H`` can
    rely on cancellations that a tiny gain change undoes; this shows it.

    Parameters
    ----------
    system : System
        The nominal closed loop.
    r : ndarray
        The input's free samples.
    r_ss : float
        Its final value.
    band : Band
        The settle band.
    changes : sequence of float
        Relative loop-gain changes (each > -1).
    max_window : int
        Longest window for the tail proofs.

    Returns
    -------
    tuple of Sensitivity
        One per change, in order.
    """
    cs = gain_changes(changes)
    out: list[Sensitivity | None] = [None] * len(cs)
    plants, where = [], []
    for n, c in enumerate(cs):
        try:
            plants.append(loop_gain(system, 1.0 + c).require_stable("perturbed closed loop"))
            where.append(n)
        except OptseekError as e:
            out[n] = Sensitivity(c, None, str(e))
    if plants:
        # One batch evaluation of the input on every perturbed loop (the scalar verifier decides
        # any case the batch route cannot settle with confidence).
        res = evaluate(
            plants,
            [sequence_input(system, r, r_final=r_ss)],
            [Trajectory(np.array([0.0, band.target]))],
            band=band,
            max_window=max_window,
        )
        for i, n in enumerate(where):
            ks = int(res.ks[i, 0, 0])
            out[n] = Sensitivity(cs[n], ks if ks >= 0 else None, res.reasons.get((i, 0, 0), ""))
    return tuple(o for o in out if o is not None)
