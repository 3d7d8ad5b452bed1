"""CMSIS-DSP's biquad cascades in direct form I, bit for bit, on Python integers.

Each function runs one cascade over a block of samples exactly as CMSIS-DSP's portable C does
(the code path without the Cortex-M DSP extension, which computes the same numbers), from the
state it is given, and returns the output, the new state and how many samples overflowed:

* :func:`df1_q15` is ``arm_biquad_cascade_df1_q15``: Q15 data and coefficients (``b0, 0, b1,
  b2, a1, a2`` per section in CMSIS's table; here ``b0, b1, b2, a1, a2``), a 64-bit accumulator,
  ``acc >> (15 - postShift)`` and saturation to 16 bits (``__SSAT``);
* :func:`df1_q31` is ``arm_biquad_cascade_df1_q31``: Q31, a 64-bit accumulator that wraps,
  ``acc >> (31 - postShift)`` and a *wrapping* cast to 32 bits (CMSIS does not saturate here);
* :func:`df1_32x64` is ``arm_biquad_cas_df1_32x64_q31``: Q31 input and coefficients, the output
  history kept in 64 bits (1.63) and multiplied by ``mult32x64``, for sections whose poles sit
  so near the unit circle that 32-bit feedback loses the response;
* :func:`df1_qn` is :func:`df1_q15`'s arithmetic at any word length ``bits`` (data and
  coefficients of ``bits`` bits, a wide accumulator, saturation): at 16 bits it *is*
  :func:`df1_q15`, and it is what :func:`optseek.embedded.min_bits` searches over;
* :func:`df1_f32` is ``arm_biquad_cascade_df1_f32``: IEEE single precision, the products summed
  left to right.

CMSIS's feedback coefficients are the denominator's *negated*: a section computes
``y = b0 x + b1 x1 + b2 x2 + a1 y1 + a2 y2`` with ``a1 = -den[1]``, ``a2 = -den[2]``.  A right
shift of a negative number rounds towards minus infinity (an arithmetic shift, as the C compilers
CMSIS supports do it).  The state of one section is ``(x[n-1], x[n-2], y[n-1], y[n-2])``.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

import numpy as np

__all__ = ["df1_32x64", "df1_f32", "df1_q15", "df1_q31", "df1_qn", "f32", "saturate", "wrap"]

#: Coefficients of one section in the order the functions take them.
SECTION = ("b0", "b1", "b2", "a1", "a2")


def wrap(v: int, bits: int) -> int:
    """``v`` as a two's-complement integer of ``bits`` bits (what a C cast or an overflowing add leaves).

    Parameters
    ----------
    v : int
        Any integer.
    bits : int
        The word length.

    Returns
    -------
    int
    """
    half = 1 << (bits - 1)
    return ((v + half) & ((1 << bits) - 1)) - half


def saturate(v: int, bits: int) -> int:
    """``v`` clipped to the ``bits``-bit signed range (CMSIS's ``__SSAT``).

    Parameters
    ----------
    v : int
        Any integer.
    bits : int
        The word length.

    Returns
    -------
    int
    """
    half = 1 << (bits - 1)
    return -half if v < -half else half - 1 if v > half - 1 else v


def _states(states: np.ndarray | None, sections: int) -> list[list[int]]:
    if states is None:
        return [[0, 0, 0, 0] for _ in range(sections)]
    return [[int(v) for v in row] for row in np.asarray(states).reshape(sections, 4)]


def _rows(coeffs: np.ndarray | Sequence[Sequence[int]]) -> list[list[int]]:
    c = np.asarray(coeffs)
    if c.ndim != 2 or c.shape[1] != len(SECTION):
        raise ValueError(f"coefficients must be (sections, 5) as {SECTION}, got shape {c.shape}")
    return [[int(v) for v in row] for row in c]


def df1_qn(
    coeffs: np.ndarray, post_shift: int, x: np.ndarray, bits: int, states: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, int]:
    """A saturating DF1 cascade with ``bits``-bit data and coefficients (:func:`df1_q15` at 16 bits).

    Parameters
    ----------
    coeffs : ndarray of int, shape (sections, 5)
        ``b0, b1, b2, a1, a2`` per section, in Q(bits - 1) scaled by ``2^-post_shift``.
    post_shift : int
        The left shift that restores the coefficients' scale.
    x : ndarray of int
        Input samples, Q(bits - 1).
    bits : int
        The word length.
    states : ndarray of int, optional
        ``(sections, 4)``; zero (at rest) by default.

    Returns
    -------
    tuple
        ``(y, states, saturated)``: the output (int64), the new states, and how many section
        outputs were clipped.
    """
    rows, st = _rows(coeffs), _states(states, len(coeffs))
    shift = bits - 1 - int(post_shift)
    sig = [int(v) for v in np.asarray(x).ravel()]
    clipped = 0
    for (b0, b1, b2, a1, a2), s in zip(rows, st, strict=True):
        x1, x2, y1, y2 = s
        out = []
        for xn in sig:
            acc = (b0 * xn + b1 * x1 + b2 * x2 + a1 * y1 + a2 * y2) >> shift
            yn = saturate(acc, bits)
            clipped += yn != acc
            x2, x1, y2, y1 = x1, xn, y1, yn
            out.append(yn)
        s[:] = [x1, x2, y1, y2]
        sig = out
    return np.asarray(sig, dtype=np.int64), np.asarray(st, dtype=np.int64), clipped


def df1_q15(
    coeffs: np.ndarray, post_shift: int, x: np.ndarray, states: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, int]:
    """``arm_biquad_cascade_df1_q15`` (see the module): :func:`df1_qn` at 16 bits.

    Parameters
    ----------
    coeffs : ndarray of int, shape (sections, 5)
        ``b0, b1, b2, a1, a2`` per section, scaled by ``2^-post_shift``.
    post_shift : int
        CMSIS's ``postShift``.
    x : ndarray of int
        Input words.
    states : ndarray, optional
        ``(sections, 4)``; at rest by default.

    Returns
    -------
    tuple
        ``(y, states, saturated: section outputs clipped)``.
    """
    return df1_qn(coeffs, post_shift, x, 16, states)


def df1_q31(
    coeffs: np.ndarray, post_shift: int, x: np.ndarray, states: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, int]:
    """``arm_biquad_cascade_df1_q31``: a wrapping 64-bit accumulator and a wrapping cast to 32 bits.

    ``wrapped`` counts the section outputs the cast changed (an overflow the hardware does not
    clip: the output jumps by ``2^32``).

    Parameters
    ----------
    coeffs : ndarray of int, shape (sections, 5)
        ``b0, b1, b2, a1, a2`` per section, scaled by ``2^-post_shift``.
    post_shift : int
        CMSIS's ``postShift``.
    x : ndarray of int
        Input words.
    states : ndarray, optional
        ``(sections, 4)``; at rest by default.

    Returns
    -------
    tuple
        ``(y, states, wrapped)``.
    """
    rows, st = _rows(coeffs), _states(states, len(coeffs))
    shift = 31 - int(post_shift)
    sig = [int(v) for v in np.asarray(x).ravel()]
    wrapped = 0
    for (b0, b1, b2, a1, a2), s in zip(rows, st, strict=True):
        x1, x2, y1, y2 = s
        out = []
        for xn in sig:
            acc = wrap(b0 * xn + b1 * x1 + b2 * x2 + a1 * y1 + a2 * y2, 64) >> shift
            yn = wrap(acc, 32)
            wrapped += yn != acc
            x2, x1, y2, y1 = x1, xn, y1, yn
            out.append(yn)
        s[:] = [x1, x2, y1, y2]
        sig = out
    return np.asarray(sig, dtype=np.int64), np.asarray(st, dtype=np.int64), wrapped


def _mult32x64(x: int, y: int) -> int:
    """CMSIS's ``mult32x64``: a 1.63 number times a 1.31 one, the low word's product shifted first."""
    return (((x & 0xFFFFFFFF) * y) >> 32) + ((x >> 32) * y)


def df1_32x64(
    coeffs: np.ndarray, post_shift: int, x: np.ndarray, states: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, int]:
    """``arm_biquad_cas_df1_32x64_q31``: the output history in 64 bits (``states[:, 2:]`` are 1.63).

    ``wrapped`` counts the outputs whose 32-bit word is not the accumulator's value (as :func:`df1_q31`).

    Parameters
    ----------
    coeffs : ndarray of int, shape (sections, 5)
        ``b0, b1, b2, a1, a2`` per section, scaled by ``2^-post_shift``.
    post_shift : int
        CMSIS's ``postShift``.
    x : ndarray of int
        Input words.
    states : ndarray, optional
        ``(sections, 4)``; at rest by default.

    Returns
    -------
    tuple
        ``(y, states, wrapped)``.
    """
    rows, st = _rows(coeffs), _states(states, len(coeffs))
    shift = int(post_shift) + 1
    low = 32 - shift
    sig = [int(v) for v in np.asarray(x).ravel()]
    wrapped = 0
    for (b0, b1, b2, a1, a2), s in zip(rows, st, strict=True):
        x1, x2, y1, y2 = s
        out = []
        for xn in sig:
            acc = wrap(b0 * xn + b1 * x1 + b2 * x2, 64)
            acc = wrap(acc + _mult32x64(y1, a1), 64)
            acc = wrap(acc + _mult32x64(y2, a2), 64)
            x2, x1, y2 = x1, xn, y1
            y1 = wrap(acc << shift, 64)
            yn = wrap((((acc & 0xFFFFFFFF) >> low) | (((acc >> 32) & 0xFFFFFFFF) << shift)) & 0xFFFFFFFF, 32)
            wrapped += yn != (acc >> low)
            out.append(yn)
        s[:] = [x1, x2, y1, y2]
        sig = out
    return np.asarray(sig, dtype=np.int64), np.asarray(st, dtype=np.int64), wrapped


_F32 = struct.Struct("f")


def f32(v: float) -> float:
    """``v`` rounded to IEEE single precision (to nearest, ties to even), as a Python float.

    Parameters
    ----------
    v : float
        A double.

    Returns
    -------
    float
    """
    return _F32.unpack(_F32.pack(v))[0]


def df1_f32(coeffs: np.ndarray, x: np.ndarray, states: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """``arm_biquad_cascade_df1_f32``: single precision, ``b0 x + b1 x1 + b2 x2 + a1 y1 + a2 y2`` left to right.

    Each product and sum is rounded to single precision.  Computing it in double first and rounding
    once gives the single-precision result exactly (a product of two singles is exact in double,
    and double has more than twice single's digits plus two, so a sum's double rounding is harmless).

    Parameters
    ----------
    coeffs : array_like, shape (sections, 5)
        ``b0, b1, b2, a1, a2`` per section (single precision).
    x : array_like
        Input samples.
    states : ndarray, optional
        ``(sections, 4)``; at rest by default.

    Returns
    -------
    tuple
        ``(y, states, non_finite)`` (float32), ``non_finite`` counting outputs that are not finite.
    """
    rows = [[f32(float(v)) for v in row] for row in np.asarray(coeffs, dtype=np.float32)]
    st = (
        [[0.0] * 4 for _ in rows]
        if states is None
        else [[float(v) for v in r] for r in np.asarray(states).reshape(len(rows), 4)]
    )
    sig = [f32(float(v)) for v in np.asarray(x, dtype=np.float32).ravel()]
    for (b0, b1, b2, a1, a2), s in zip(rows, st, strict=True):
        x1, x2, y1, y2 = s
        out = []
        for xn in sig:
            acc = f32(f32(b0 * xn) + f32(b1 * x1))
            acc = f32(acc + f32(b2 * x2))
            acc = f32(acc + f32(a1 * y1))
            yn = f32(acc + f32(a2 * y2))
            x2, x1, y2, y1 = x1, xn, y1, yn
            out.append(yn)
        s[:] = [x1, x2, y1, y2]
        sig = out
    y = np.asarray(sig, dtype=np.float32)
    return y, np.asarray(st, dtype=np.float32), int(np.sum(~np.isfinite(y)))
