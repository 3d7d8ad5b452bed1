"""Loop-input sequences and the LTI generators that continue them.

An inverse turns a trajectory ``y_d`` into loop inputs ``(r, u_ff)`` on a
finite window.  The window can always be extended because every input beyond
it is produced by a stable LTI *generator* held at a constant input; the
settle metric needs that generator's state to prove that ``y`` stays in the
band forever.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .lti import StateSpace, fixed_point

__all__ = ["LoopInput", "TailGenerator", "constant_generator", "stack_generators"]


@dataclass(frozen=True, eq=False)
class TailGenerator:
    """``x+ = A x + B u``, ``[r; u_ff] = C x + D u + offset`` with constant ``u``.

    ``x`` is the state at the first sample *after* the window.

    Attributes
    ----------
    A, B, C, D : ndarray
        The generator's state space.
    x : ndarray
        Its state at the window's end.
    u : float
        Its constant input.
    offset : tuple of float
        Added to ``(r, u_ff)``.
    """

    A: np.ndarray
    B: np.ndarray  # (n,)
    C: np.ndarray  # (2, n)
    D: np.ndarray  # (2,)
    x: np.ndarray
    u: float
    offset: np.ndarray  # (2,)

    @property
    def stable(self) -> bool:
        """True when the generator's own modes decay."""
        return bool(self.A.size == 0 or np.all(np.abs(np.linalg.eigvals(self.A)) < 1.0))

    @property
    def x_ss(self) -> np.ndarray:
        """The generator's rest state ``(I - A)^-1 B u`` (meaningful when :attr:`stable`)."""
        return fixed_point(self.A, self.B * self.u)

    @property
    def final(self) -> np.ndarray:
        """The loop inputs ``[r; u_ff]`` it settles to (meaningful when :attr:`stable`)."""
        return self.C @ self.x_ss + self.D * self.u + self.offset


@dataclass(frozen=True, eq=False)
class LoopInput:
    """Loop inputs on the window ``k_start .. k_start + len(r) - 1``.

    ``tail`` is present for the state-space route only.

    Attributes
    ----------
    k_start : int
        The time index of the first sample (negative with preactuation).
    r, u_ff : ndarray
        The loop inputs on the window.
    tail : TailGenerator or None
        What generates them after the window (for the tail certificate).
    """

    k_start: int
    r: np.ndarray
    u_ff: np.ndarray
    tail: TailGenerator | None = None


def constant_generator(r_ss: float, u_ss: float = 0.0) -> TailGenerator:
    """A generator with no state: the inputs simply hold ``(r_ss, u_ss)``.

    Parameters
    ----------
    r_ss, u_ss : float
        The constant loop inputs.

    Returns
    -------
    TailGenerator
    """
    return TailGenerator(
        A=np.zeros((0, 0)),
        B=np.zeros(0),
        C=np.zeros((2, 0)),
        D=np.zeros(2),
        x=np.zeros(0),
        u=0.0,
        offset=np.array([r_ss, u_ss], dtype=float),
    )


def stack_generators(
    r_part: tuple[StateSpace, np.ndarray] | None,
    u_part: tuple[StateSpace, np.ndarray] | None,
    u: float,
    offset: tuple[float, float] = (0.0, 0.0),
) -> TailGenerator:
    """Join an ``r`` generator and a ``u_ff`` generator driven by the same input ``u``.

    Each part is ``(realization, state)``; ``None`` means that input is constant
    (given by ``offset``).

    Parameters
    ----------
    r_part, u_part : tuple or None
        ``(StateSpace, state)`` generating ``r`` and ``u_ff``.
    u : float
        Their constant input.
    offset : tuple of float
        Added to ``(r, u_ff)``.

    Returns
    -------
    TailGenerator
    """
    parts = [(i, p) for i, p in enumerate((r_part, u_part)) if p is not None]
    n = sum(p[0].order for _, p in parts)
    A = np.zeros((n, n))
    B = np.zeros(n)
    C = np.zeros((2, n))
    D = np.zeros(2)
    x = np.zeros(n)
    i0 = 0
    for row, (ss, state) in parts:
        m = ss.order
        A[i0 : i0 + m, i0 : i0 + m] = ss.A
        B[i0 : i0 + m] = ss.B[:, 0]
        C[row, i0 : i0 + m] = ss.C[0, :]
        D[row] = ss.D
        x[i0 : i0 + m] = state
        i0 += m
    return TailGenerator(A=A, B=B, C=C, D=D, x=x, u=float(u), offset=np.asarray(offset, dtype=float))
