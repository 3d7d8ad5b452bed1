"""``inverse``: adapt the dynamic inverse itself, its numerator taps and its trajectory's ``d`` (paper Fig. 3).

The drive keeps the structure it ships with: a filter ``V(z) = theta(z) / den(z)`` driven by the
bang-bang trajectory of half-duration ``d``, started from the nominal zero-order series
(:func:`~.laws.start_design`).  The denominator ``den = z^kp B_m(z)`` stays the nominal one (its
poles are the nominal loop's minimum-phase zeros, stable, as for the fixed-order LP filters of
:mod:`optseek.fixed_order.lp`), so that the loop input is linear in the taps,
``r = Phi_d theta``, and every update is a filter the DSP can run.

Each update is the ILC's settle-weighted step (:mod:`.ilc`, same target ``k_t``, same weight)
restricted to the taps: ``min ||W^1/2 (e - G_0 Phi_d N z)||^2 + s ||Phi_d N z||^2`` with
``theta <- theta + N z``, where ``N`` spans the tap changes that keep ``V(1)`` (so the input's
final value stays ``1 / H(1)``, the same for every drive of a loop-gain population).  A step that
would leave ``|r| <= r_max`` is shortened to the box.  When two tap updates in a row are rejected
(the taps have converged for this ``d``) the law tries ``d - 1`` and then ``d + 1`` with the same
taps; the safeguard keeps whichever measures better.

**When it converges.** The tap update is the ILC of :func:`~.ilc.contraction` with the lifted model
``G Phi_d N``: it contracts under the same condition on that narrower model, and since its
columns are few (the filter's order) the step averages the noise over the whole window.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..fixed_order.result import filter_inverse
from ..trajectories import bang_bang
from .cost import UpdateCost
from .feedforward import Feedforward, FilterInput
from .ilc import IlcLaw
from .laws import AdaptContext, SeekRecord, register_law

__all__ = ["TAP_STEP_PENALTY", "InverseLaw"]

#: Default ``s`` of the tap update (a penalty on the change of ``r``, per sample).
TAP_STEP_PENALTY = 0.05
#: Rejected tap updates in a row after which ``d`` is tried one sample shorter and longer.
STALL = 2


class InverseLaw(IlcLaw):
    """Adapt the filter's numerator taps and the trajectory's ``d`` (see the module).

    Parameters
    ----------
    ctx : AdaptContext
        What the law knows (the nominal model).
    s : float
        The penalty on the change of ``r``.
    """

    name = "inverse"

    def __init__(self, ctx: AdaptContext, *, s: float = TAP_STEP_PENALTY) -> None:
        start = ctx.start()
        self.den = np.asarray(start.inverse.den, float)
        self.kp = int(start.inverse.kp or 0)
        theta = _taps(start, self.den.size)  # num padded to len(den): causal, same V
        self.theta = theta
        self.d = int(start.d)
        # The tap changes that keep V(1): the orthogonal complement of the all-ones row.
        q, _ = np.linalg.qr(np.ones((theta.size, 1)), mode="complete")
        self.N = q[:, 1:]
        self.stall = 0
        self.tried: list[int] = []
        self.d_by_update: list[int] = []
        super().__init__(ctx, s=s, rho=0.0)

    def _inputs(self) -> int:
        return self.ctx.window

    def _filter(self, theta: np.ndarray, d: int) -> FilterInput:
        inv = filter_inverse(self.ctx.problem.system, theta, self.den, kp=self.kp, options={"adapted": True})
        return FilterInput(inv, d)

    def _basis(self, d: int) -> np.ndarray:
        """``Phi_d``: the loop input of each unit tap, in the current design's seek frame."""
        n = self.ctx.window
        raw = np.column_stack(
            [
                self._filter(np.eye(self.theta.size)[i], d)
                .inverse.apply(bang_bang(d), n + 2 * d + 2 + self.kp, route="tf")
                .r
                for i in range(self.theta.size)
            ]
        )
        r = raw @ self.theta
        nz = np.flatnonzero(r)
        off = int(nz[0]) if nz.size else 0
        return raw[off : off + n]

    def propose(self, history: Sequence[SeekRecord], accepted: Feedforward) -> Feedforward | None:
        """A tap step on the accepted filter, or a neighbouring ``d`` once the taps have stalled."""
        if isinstance(accepted, FilterInput):
            self.theta = _taps(accepted, self.theta.size)
            self.d = accepted.d
        if self.stall >= STALL:
            for d in (self.d - 1, self.d + 1):
                if d >= 1 and d not in self.tried:
                    self.tried.append(d)
                    ff = self._filter(self.theta, d)
                    if not self.ctx.within(ff):  # a shorter trajectory may need more than r_max
                        continue
                    self.d_by_update.append(d)
                    return ff
        self.d_by_update.append(self.d)
        return super().propose(history, accepted)

    def _step(self, last: SeekRecord, e: np.ndarray, w: np.ndarray) -> Feedforward | None:
        phi = self._basis(self.d)
        A0 = self.G0 @ phi @ self.N
        sw = np.sqrt(w)
        A = np.vstack([sw[:, None] * A0, np.sqrt(self.s_eff) * (phi @ self.N)])
        b = np.concatenate([sw * e, np.zeros(phi.shape[0])])
        z = np.linalg.lstsq(A, b, rcond=None)[0]
        dr = phi @ self.N @ z
        r = phi @ self.theta
        alpha = 1.0
        if self.ctx.r_max is not None:  # shorten the step to the box: r + alpha dr stays in |r| <= r_max
            rm = self.ctx.r_max
            with np.errstate(divide="ignore", invalid="ignore"):
                room = np.where(dr > 0, (rm - r) / dr, np.where(dr < 0, (-rm - r) / dr, np.inf))
            alpha = float(np.clip(np.min(room, initial=1.0), 0.0, 1.0))
        if alpha <= 0.0:
            return None
        return self._filter(self.theta + alpha * (self.N @ z), self.d)

    def rejected(self, ff: Feedforward) -> None:
        """Back off the target; count a stalled tap update (a rejected ``d`` trial is just dropped)."""
        if isinstance(ff, FilterInput) and ff.d != self.d:
            return
        super().rejected(ff)
        self.stall += 1

    def info(self) -> dict[str, Any]:
        """The target and the ``d`` at each update, the final taps."""
        return super().info() | {"d_by_update": list(self.d_by_update), "taps": [float(x) for x in self.theta]}

    def update_cost(self) -> UpdateCost:
        """One least-squares step on the filter's ``p + 1`` taps from an ``N``-sample seek.

        As written: each tap's input through the filter (``2 (p + 1) p N``), the lifted model on them
        (``N^2 p``) and the least squares (``2 N p^2``).  Firmware with the gain fixed: ``z = L e``
        (``p N``) and the new input from the taps' responses (``(p + 1) N``), keeping the gain, those
        responses, the error and the taps.
        """
        N, taps = self.ctx.window, int(self.theta.size)
        p = taps - 1
        return UpdateCost(
            self.name,
            taps * N * 2 * p + N * N * p + 2 * N * p * p,
            p * N + taps * N,
            p * N + taps * N + N + taps,
        )


def _taps(ff: FilterInput, size: int) -> np.ndarray:
    num = np.asarray(ff.inverse.num, float)
    out = np.zeros(size)
    out[-num.size :] = num
    return out


register_law(InverseLaw)
