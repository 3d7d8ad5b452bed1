"""What a design costs on the DSP, per sample and per seek: the paper's computational argument, counted.

:func:`implementation_cost` counts a quantized design (:class:`~.quantized.FixedPointDesign`) as the
generated C runs it; :func:`filter_cost` counts a filter ``num / den`` in direct form before any
quantization (what each closed-form method needs).  Counts are of the arithmetic in the sample
loop: a multiply-accumulate is one multiply and one add; shifts, saturation and table reads are
not counted as arithmetic.  After the hold sample the feedforward costs nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..lti import poly_trim
from ..results import Result
from .quantized import FixedPointDesign

__all__ = ["Cost", "filter_cost", "implementation_cost"]


@dataclass(frozen=True, eq=False)
class Cost(Result):
    """Arithmetic and memory of one feedforward.

    Attributes
    ----------
    multiplies, adds : int
        Per sample while it runs.
    state_words, coefficient_words, table_words : int
        Memory: the recursion's state, its coefficients, its tables (``y_d`` or ``r``).
    preactuation : int
        Samples the loop input leads ``y_d`` (the design's ``kp``).
    samples : int or None
        Samples it runs per seek before it holds (``None``: it never stops).
    multiplies_per_seek, adds_per_seek : int or None
        ``multiplies * samples`` and ``adds * samples``.
    """

    multiplies: int
    adds: int
    state_words: int
    coefficient_words: int
    table_words: int
    preactuation: int
    samples: int | None
    multiplies_per_seek: int | None
    adds_per_seek: int | None


def implementation_cost(design: FixedPointDesign) -> Cost:
    """The generated C's cost (see the module): 5 multiplies and 4 adds per section and sample.

    Parameters
    ----------
    design : FixedPointDesign
        The quantized design.

    Returns
    -------
    Cost
    """
    sections = int(design.coeffs.shape[0]) if design.coeffs.size else 0
    mul, add = 5 * sections, 4 * sections
    n = design.hold_at
    return Cost(
        mul,
        add,
        4 * sections + 1,  # x1, x2, y1, y2 per section and the sample count
        5 * sections,
        int(design.table.size) + 2,  # the table, its rest value and the held word
        int(design.kp),
        None if n is None else int(n),
        None if n is None else mul * int(n),
        None if n is None else add * int(n),
    )


def filter_cost(num: np.ndarray, den: np.ndarray, *, kp: int = 0, d: int | None = None) -> Cost:
    """A filter's cost in direct form II (one multiply per nonzero coefficient, ``order`` state words).

    Parameters
    ----------
    num, den : array_like
        The filter, descending powers of ``z``.
    kp : int
        Its preactuation samples.
    d : int, optional
        The trajectory's ``d`` (its table has ``2d + 1`` words).

    Returns
    -------
    Cost
        ``samples`` is ``None``: an unquantized filter never reaches a fixed point by itself.
    """
    b, a = poly_trim(np.asarray(num, dtype=float)), poly_trim(np.asarray(den, dtype=float))
    a = a / a[0]
    nb = int(np.count_nonzero(b))
    na = int(np.count_nonzero(a[1:]))
    order = max(b.size, a.size) - 1
    mul = nb + na  # the leading denominator coefficient normalized to 1
    table = 0 if d is None else 2 * int(d) + 1
    return Cost(mul, max(mul - 1, 0), order, mul, table, int(kp), None, None, None)
