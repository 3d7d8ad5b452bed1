"""``ident``: identify the drive's parameters from its seeks, then redesign for the identified loop.

Each update estimates the population's parameters from every seek so far
(:func:`~.estimation.estimate`, warm-started from the last estimate) and redesigns for the
estimated loop:

* ``redesign="program"`` (default): the settle program (:func:`optseek.min_settle_time`) with
  the drive's bounds on the estimated loop, its band margin widened by the predicted output's
  spread after the settle (``confidence`` standard deviations of the estimate, as a fraction of
  the band; ``robust="margin"``, default) or, for up to :data:`MAX_CORNER_PARAMETERS`
  parameters, robust over the corners of ``estimate +- confidence * std`` as well
  (``robust="corners"``), or along the estimate covariance's widest principal axes
  (``robust="axes"``); warm-started with the last redesign's settle time as the search's
  first upper bracket.  On a population whose members carry their continuous plants the program
  claims for every instant on the member at the estimate (``intersample``, its default there);
  the samples cannot see the head between them, so the law tells the safeguard which of two designs
  tied at the samples its model prefers (:meth:`IdentLaw.prefers`);
* ``redesign="inverse"``: the zero-order series (Method 9) of the estimated loop at its best ``d``;
* ``redesign="fixed_order"``: a fixed-order filter ``V`` for the accepted design's trajectory
  (:func:`optseek.fixed_order.design_inverse`, the LP over the zero-order denominator), of the start
  filter's order by default, on the estimated loop (and the box's corners with ``robust="corners"``)
  with the same sized margin: the architecture of Fig. 3 with ``V`` redesigned from the estimate.

**When it converges.** The estimate is consistent when the seeks excite the parameters (every
seek excites the loop gain; a mode is excited when the input has energy near it) and the model
structure holds the drive; its spread falls as ``1 / sqrt(seeks)``, the confidence box shrinks to
the drive, and the design tends to the drive's own optimum with the same bounds and margin.

**When the model is wrong.**  After each estimate the law checks it against the seeks
(:func:`~.model_check.check_model`: the residual against the noise level, its whiteness, the
parameters on the declared range's edge).  The first time a check fails it hands the drive over
to the data-driven law (:mod:`.kernel_law`), which needs no model, and says so in its report
(``info()["handover"]``: the step and the reason).  ``model_check=False`` keeps the model to the end.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..checks import is_int
from ..errors import InputError, OptseekError
from ..fixed_order import design_inverse
from ..lti import filter_tf
from ..systems import System
from .cost import UpdateCost
from .estimation import REGULARIZATION, Estimate, estimate
from .feedforward import Feedforward, FilterInput, true_ks_between
from .kernel_law import KernelLaw
from .laws import AdaptContext, AdaptLaw, SeekRecord, best_zero_order, pooled, register_law
from .model_check import ModelCheck, check_model
from .redesign import MAX_MARGIN, MAX_SIZED_MARGIN, check_confidence, settle_redesign, sized_margin

__all__ = [
    "AXES",
    "CONFIDENCE",
    "MAX_CORNER_PARAMETERS",
    "MAX_MARGIN",
    "MAX_SIZED_MARGIN",
    "REDESIGNS",
    "ROBUST",
    "IdentLaw",
    "sized_margin",
]

#: Standard deviations of the estimate the redesign is robust over.
CONFIDENCE = 2.0
#: Up to this many parameters, the redesign is robust over every corner of the confidence box.
MAX_CORNER_PARAMETERS = 2
#: Largest order of a ``fixed_order`` redesign.
MAX_FILTER_ORDER = 40
#: ``robust="axes"``: the principal axes of the estimate's covariance the redesign is robust along (two plants each).
AXES = 2
#: The redesigns ``ident`` offers.
REDESIGNS = ("program", "inverse", "fixed_order")
#: How the program redesign allows for the estimate's uncertainty (the first is the default).
ROBUST = ("margin", "corners", "axes")


class IdentLaw(AdaptLaw):
    """Model-based adaptation: estimate the drive's parameters, redesign for them (see the module).

    Parameters
    ----------
    ctx : AdaptContext
        What the law knows (its ``population`` is the model structure, required).
    redesign : {"program", "inverse", "fixed_order"}
        What is redesigned on the estimate.
    confidence : float
        Standard deviations the redesign is robust over.
    regularization : float
        The estimate's pull towards the nominal parameters.
    robust : {"margin", "corners", "axes"}
        How the program redesign allows for the estimate's spread: ``"margin"`` (default), on the
        estimated loop alone with the band margin widened by the predicted output's spread after the
        settle (one plant); ``"corners"``, robust over the confidence box's corners as well (``2^p + 1``
        plants, up to :data:`MAX_CORNER_PARAMETERS` parameters); ``"axes"``, robust over
        ``estimate +- confidence sqrt(lambda) v`` along the estimate covariance's :data:`AXES` widest
        principal axes (``2 AXES + 1`` plants, any number of parameters).  On ``stw`` at +-15 % gain the
        margin converged as fast as the corners and its step is about half as long (docs/guide/adaptation.md, BENCH.md).
        For every instant on the HDD resonance drives (21 parameters) ``"axes"`` keeps the redesigns
        from ringing between samples where the seeks have not pinned a mode down (docs/guide/intersample.md).
    order : int, optional
        ``redesign="fixed_order"``: the filter's order (default: the start filter's).
    model_check : bool
        Check each estimate against the seeks and hand over to the ``kernel`` law when it fails.
    intersample : bool, optional
        Where the program redesign's claim is: ``None`` (default) for every instant when the
        population's members carry their continuous plants (the HDD populations), else at the
        samples; ``True`` asks for every instant (an error without plants); ``False`` the samples.
        For every instant the redesign is :func:`optseek.min_settle_time` on the member at the
        estimate, and the law :meth:`prefers` an update the estimate proves sooner for every instant,
        so that the safeguard seeks a tie at the samples again instead of reverting it.
    """

    name = "ident"

    def __init__(
        self,
        ctx: AdaptContext,
        *,
        redesign: str = "program",
        confidence: float = CONFIDENCE,
        regularization: float = REGULARIZATION,
        robust: str = ROBUST[0],
        order: int | None = None,
        model_check: bool = True,
        intersample: bool | None = None,
    ) -> None:
        super().__init__(ctx)
        if ctx.population is None:
            raise InputError("the ident law needs the population's model structure (give --population)")
        if redesign not in REDESIGNS:
            raise InputError(f"redesign must be one of {', '.join(REDESIGNS)}, got {redesign!r}")
        check_confidence(confidence)
        if robust not in ROBUST:
            raise InputError(f"robust must be one of {', '.join(ROBUST)}, got {robust!r}")
        n = len(ctx.population.uncertainty.parameters)
        if robust == "corners" and n > MAX_CORNER_PARAMETERS:
            raise InputError(
                f"robust='corners' designs over all 2^p corners of the confidence box, for up to "
                f"{MAX_CORNER_PARAMETERS} parameters; this population has {n}: use robust='margin'"
            )
        if order is not None and (not is_int(order) or not 1 <= order <= MAX_FILTER_ORDER):
            raise InputError(f"order must be an integer in 1 .. {MAX_FILTER_ORDER}, got {order!r}")
        if order is not None and redesign != "fixed_order":
            raise InputError("order is an option of redesign='fixed_order'")
        if intersample is not None and not isinstance(intersample, bool):
            raise InputError(f"intersample must be True, False or None (automatic), got {intersample!r}")
        carries = ctx.population.member_at(ctx.problem, ctx.population.uncertainty.nominal).sampled is not None
        if intersample and not carries:
            raise InputError(
                "intersample=True needs members that carry their continuous plants (an HDD population); this "
                "population's members are closed loops alone: give intersample=False"
            )
        #: Whether the program redesign claims for every instant (on the member at the estimate).
        self.intersample = carries if intersample is None else bool(intersample)
        self.redesign = redesign
        self.robust = robust
        start = ctx.start().inverse
        self.order = int(order) if order is not None else len(start.den) - 1
        self.confidence = float(confidence)
        self.regularization = float(regularization)
        self.last: Estimate | None = None
        self._at: tuple[Estimate, Any] | None = None  # the last estimate and the member at it
        #: The settle time of the last program redesign on its estimate (the next one's warm start).
        self.designed_ks: int | None = None
        self.model_check = bool(model_check)
        self.check: ModelCheck | None = None
        #: The data-driven law the drive was handed to, and when and why.
        self.successor: AdaptLaw | None = None
        self.handover: dict[str, Any] | None = None
        self.steps = 0

    def propose(self, history: Sequence[SeekRecord], accepted: Feedforward) -> Feedforward | None:
        """Estimate from every seek so far, check the model, then redesign for the estimate (``None``: none settles).

        Once a model check has failed, the data-driven law proposes instead (see the module).
        """
        self.steps += 1
        if self.successor is not None:
            return self.successor.propose(history, accepted)
        pop = self.ctx.population
        assert pop is not None
        est = estimate(
            pop,
            self.ctx.problem,
            pooled(history),
            start=None if self.last is None else self.last.params,
            regularization=self.regularization,
        )
        self.last = est
        if self.model_check:
            self.check = check_model(est, [(h.r, h.y) for h in history], self.ctx.band)
            if not self.check.passed:
                self.handover = {"step": self.steps, "reason": self.check.reason}
                self.successor = KernelLaw(self.ctx)
                return self.successor.propose(history, accepted)
        try:
            if self.redesign == "program":
                return self._program(est, accepted)
            if self.redesign == "fixed_order":
                return self._fixed_order(est, accepted)
            return self._inverse(est.system)
        except OptseekError:
            return None

    def _plants(self, est: Estimate) -> list[Any]:
        pop = self.ctx.population
        assert pop is not None
        U = pop.uncertainty
        if self.robust == "margin":
            return []
        corners: list[dict[str, float]] = [{}]
        if self.robust == "axes":
            corners = _axis_points(est, U, self.confidence)
        else:
            for p in U.parameters:
                lo = max(p.low, est.params[p.name] - self.confidence * est.std[p.name])
                hi = min(p.high, est.params[p.name] + self.confidence * est.std[p.name])
                corners = [c | {p.name: v} for c in corners for v in sorted({lo, hi})]
        members = [pop.member_at(self.ctx.problem, c, origin="point") for c in corners]
        return members if self.intersample and self.redesign == "program" else [m.system for m in members]

    def _sized_margin(self, est: Estimate, accepted: Feedforward) -> float:
        """The predicted output's spread after the accepted design's settle, as a fraction of the band."""
        pop = self.ctx.population
        assert pop is not None
        U = pop.uncertainty
        r = accepted.sequence(self.ctx.window)
        sys0 = est.system
        y0 = _filter(sys0, r)
        J = np.empty((r.size, est.unit.size))
        for k in range(est.unit.size):
            u = est.unit.copy()
            u[k] = u[k] + 1e-4 if u[k] < 1 - 1e-4 else u[k] - 1e-4
            J[:, k] = (_filter(pop.member_at(self.ctx.problem, U.from_unit(u), origin="point").system, r) - y0) / (
                u[k] - est.unit[k]
            )
        spread = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", J, est.covariance, J), 0.0))
        return sized_margin(self.ctx, accepted, sys0, spread, self.confidence)

    def _margin(self, est: Estimate, accepted: Feedforward, plants: list[System]) -> float:
        """The design's band margin: the context's, widened by the spread when no corners carry it."""
        if plants:
            return self.ctx.band_margin
        return min(MAX_MARGIN, self.ctx.band_margin + self._sized_margin(est, accepted))

    def _fixed_order(self, est: Estimate, accepted: Feedforward) -> Feedforward | None:
        plants = self._plants(est)
        d = accepted.d if isinstance(accepted, FilterInput) else self.ctx.start().d
        des = design_inverse(
            est.system,
            [est.system, *plants],
            order=self.order,
            d=d,
            r_max=self.ctx.r_max,
            method="lp",
            band=self.ctx.band,
            band_margin=self._margin(est, accepted, plants),
            search=False,
            vertices=False,
            compare=False,
        )
        if not des.success:
            return None
        return FilterInput(des.inverse, d)

    def _program(self, est: Estimate, accepted: Feedforward) -> Feedforward | None:
        plants = self._plants(est)
        # Warm start: the last design's settle time is the search's first upper bracket (a hint: the
        # search gallops up from it if the new estimate needs longer).  Re-simulating the accepted design
        # on the new plants for a tighter bracket costs more than the probes it saves.
        margins = (self._margin(est, accepted, plants), self.ctx.band_margin)
        target = self._member(est) if self.intersample else None
        out = settle_redesign(self.ctx, est.system, margins, incumbent=self.designed_ks, plants=plants, target=target)
        if out is None:
            return None
        ff, self.designed_ks, _ = out
        return ff

    def _member(self, est: Estimate) -> Any:
        """The member at ``est``, built once per estimate (the redesign and :meth:`prefers` share it, and its loop's
        lifting with it)."""
        if self._at is None or self._at[0] is not est:
            pop = self.ctx.population
            assert pop is not None
            self._at = (est, pop.member_at(self.ctx.problem, est.params, origin="point"))
        return self._at[1]

    def prefers(self, trial: Feedforward, accepted: Feedforward) -> bool:
        """On the last estimate's continuous plant, whether ``trial`` settles sooner for every instant.

        ``False`` at the samples (``intersample`` off), before an estimate, after a hand-over to the
        data-driven law (which sees only the samples), and when the trial never provably settles.
        """
        if not self.intersample or self.last is None or self.successor is not None:
            return False
        member = self._member(self.last)
        ks_t = true_ks_between(trial, member, self.ctx.band)
        ks_a = true_ks_between(accepted, member, self.ctx.band)
        return ks_t is not None and (ks_a is None or ks_t < ks_a)

    def _inverse(self, system: System) -> Feedforward | None:
        return best_zero_order(system, self.ctx.band, r_max=self.ctx.r_max)

    def rejected(self, ff: Feedforward) -> None:
        """Passed on to the data-driven law once the drive is handed over."""
        if self.successor is not None:
            self.successor.rejected(ff)

    def update_cost(self) -> UpdateCost:
        """Not counted (a nonlinear fit of the model and a redesign); after a hand-over, the successor's."""
        if self.successor is not None:
            return self.successor.update_cost()
        return UpdateCost(
            self.name, None, None, None, "a nonlinear least-squares fit and a redesign: their work depends on the data"
        )

    def info(self) -> dict[str, Any]:
        """The last estimate, the last model check, and the hand-over (``None`` when the model held)."""
        out: dict[str, Any] = {} if self.last is None else {"estimate": self.last.to_dict()}
        if self.check is not None:
            out["model_check"] = self.check.to_dict()
        out["handover"] = self.handover
        if self.successor is not None:
            out["successor"] = {"law": self.successor.name} | self.successor.info()
        return out


def _axis_points(est: Estimate, U: Any, confidence: float) -> list[dict[str, float]]:
    """``estimate +- confidence sqrt(lambda_i) v_i`` along the covariance's :data:`AXES` widest principal axes.

    In unit coordinates, clipped to the declared box: the directions the seeks have pinned down least,
    whatever the parameters' count (the corners' ``2^p`` is out of reach at the HDD populations' 21).
    """
    w, V = np.linalg.eigh(est.covariance)  # symmetric: eigh, ascending
    out = []
    for i in np.argsort(w)[::-1][:AXES]:
        step = confidence * float(np.sqrt(max(w[i], 0.0))) * V[:, i]
        for sign in (-1.0, 1.0):
            out.append(U.from_unit(np.clip(est.unit + sign * step, 0.0, 1.0)))
    return out


def _filter(system: System, r: np.ndarray) -> np.ndarray:
    return filter_tf(system.num, system.den, r)


register_law(IdentLaw)
