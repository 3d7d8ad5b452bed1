"""The data-driven law: the drive's own response by kernel-based identification, then the settle program on it.

Registered as ``"kernel"`` (``optseek adapt --law kernel [--taps N] [--kernel tc|dc] [--probe F]``); ``ident`` hands a
drive to it when the drive fails its model checks (:mod:`.model_check`).

Each step estimates the drive's deviation from the nominal closed loop from every seek so far
(:func:`~optseek.adapt.kernel.estimate_response`: no parametric model of the drive, so a drive
outside the population's range or model class is described as well as one inside it), turns the
posterior mean into a loop ``H_0 + D`` (``D`` the FIR deviation), and redesigns with the settle
program on it, with ``|r| <= r_max`` and the band narrowed by ``confidence`` posterior standard
deviations of the predicted output after the accepted design's settle.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InputError, OptseekError
from ..lti import fir, parallel
from ..systems import System
from .cost import UpdateCost
from .drive import measured_ks
from .feedforward import Feedforward
from .kernel import Products, ResponseEstimate, check_options, estimate_response
from .laws import AdaptContext, AdaptLaw, SeekRecord, grouped, register_law
from .probe import check_probe, probed
from .redesign import MAX_MARGIN, check_confidence, settle_redesign, sized_margin
from .tail import TAIL_EVIDENCE, mode_den, search_pole, tail_start, truncated

__all__ = ["CONFIDENCE", "TAPS", "KernelLaw", "estimated_loop"]

#: Standard deviations of the predicted output the redesign's band margin covers.
CONFIDENCE = 2.0
#: Default deviation length in samples.
TAPS = 80


def estimated_loop(est: ResponseEstimate) -> System:
    """``H_0(z) + sum_j d_j z^-j`` as one transfer function (over ``z^(n-1)`` times ``H_0``'s denominator).

    Parameters
    ----------
    est : ResponseEstimate
        The posterior.

    Returns
    -------
    System
        The estimated closed loop, from ``r`` to ``y``, with the estimate's slow mode if it has one.
    """
    H0, d = est.nominal, est.deviation
    shift = np.zeros(d.size)
    shift[0] = 1.0  # z^(n-1) in descending powers, n = taps
    num = np.polyadd(np.polymul(H0.num, shift), np.polymul(d, H0.den))
    den = np.polymul(H0.den, shift)
    # H_0's balanced realization beside the deviation's delay line: what the companion form of the
    # sum would need two Lyapunov solves of order n + deg H_0 to condition (most of a redesign's
    # re-simulation).
    real = parallel(H0.realization, fir(d))
    if est.tail_den is not None and est.tail_gain is not None:  # the slow mode beside them
        mode = System(np.concatenate([[0.0], est.tail_gain]), est.tail_den, H0.dt)
        num = np.polyadd(np.polymul(num, mode.den), np.polymul(mode.num, den))
        den = np.polymul(den, mode.den)
        real = parallel(real, mode.realization)
    return System(num, den, H0.dt, name=f"{H0.name} + kernel estimate").with_realization(real)


class KernelLaw(AdaptLaw):
    """Data-driven adaptation: a nonparametric estimate of the drive's response, then the settle program on it.

    Parameters
    ----------
    ctx : AdaptContext
        What the law knows (no population needed).
    taps : int
        The deviation's length.
    kernel : {"tc", "dc"}
        The prior's stable-spline kernel.
    confidence : float
        Posterior standard deviations of the predicted output the band margin covers.
    probe : float
        A probing step's largest peak, as a fraction of ``r_max``, added to each design's free samples
        where it teaches most and kept when the design still settles by its ``k_s`` on the estimate
        (:mod:`.probe`); 0 (the default): none.
    """

    name = "kernel"

    def __init__(
        self,
        ctx: AdaptContext,
        *,
        taps: int = TAPS,
        kernel: str = "tc",
        confidence: float = CONFIDENCE,
        probe: float = 0.0,
    ) -> None:
        super().__init__(ctx)
        check_options(taps, kernel)
        check_confidence(confidence)
        check_probe(probe)
        if probe and ctx.r_max is None:
            raise InputError(
                "a probe is sized as a fraction of r_max: give r_max (--r-max on the command line), or probe = 0"
            )
        self.probe = float(probe)
        #: Each proposal's probe peak (a fraction of ``r_max``; 0: sought without one).
        self.probes: list[float] = []
        if int(taps) > ctx.window:  # a tap past the seek's last sample is never seen in any measurement
            raise InputError(
                f"taps = {taps} is longer than the seek window of {ctx.window} samples: the deviation's later "
                f"taps would never be observed; give --taps {ctx.window} or fewer"
            )
        self.taps, self.kernel, self.confidence = int(taps), kernel, float(confidence)
        self.last: ResponseEstimate | None = None
        self._products: Products = {}
        self.designed_ks: int | None = None
        #: The slow mode's pole pair ``(radius, angle)`` while the estimate keeps one (:mod:`.tail`).
        self._pole: tuple[float, float] | None = None
        #: The last step's work for :meth:`update_cost`: decays tried over all its estimates, and the
        #: estimates with a mode (each forms the mode's products with every design sought).
        self._work: tuple[int, int, int] = (0, 0, 0)
        #: The band margin of the last design.
        self.margin: float | None = None

    def _margin(self, est: ResponseEstimate, accepted: Feedforward, system: System) -> float:
        """The context's band margin, widened by the predicted output's spread after the accepted design settles."""
        mean, std = est.predict(accepted.sequence(self.ctx.window))
        # Where the spread starts to count: the accepted design's settle on the predicted output (what the
        # window shows; the tail proof of a true_ks on the estimated loop would double the step's cost).
        sized = sized_margin(self.ctx, accepted, system, std, self.confidence, settle=measured_ks(mean, self.ctx.band))
        return min(MAX_MARGIN, self.ctx.band_margin + sized)

    def propose(self, history: Sequence[SeekRecord], accepted: Feedforward) -> Feedforward | None:
        """Estimate from every seek so far, then the settle program on the estimate (``None`` if none settles).

        The band margin sized from the posterior comes first; when no input of the horizon meets it
        (a posterior still wide after the first seeks), the context's margin alone: the safeguard,
        not the margin, is what keeps a drive from an update that is worse.
        """
        try:
            est = self._estimate(grouped(history))
        except OptseekError:
            return None
        self.last = est
        system = estimated_loop(est)
        # Held after M: resting by M would pin the FIR deviation's n - 1 delay states, leaving a few free
        # samples; the held class is the drive's own (issue 30).
        margins = (self._margin(est, accepted, system), self.ctx.band_margin)
        out = settle_redesign(self.ctx, system, margins, incumbent=self.designed_ks, rest="hold")
        if out is None:
            return None
        ff, self.designed_ks, self.margin = out
        if self.probe:
            with_probe = probed(self.ctx, est, system, ff, self.designed_ks, self.margin, self.probe)
            self.probes.append(0.0 if with_probe is None else with_probe[1])
            if with_probe is not None:
                ff = with_probe[0]
        return ff

    def _estimate(self, seeks: list[tuple[np.ndarray, np.ndarray, int]]) -> ResponseEstimate:
        """The taps' posterior, with a slow mode beside them once the taps show a tail they cannot hold.

        The mode is sought (from the last one, or from an AR(2) fit to the taps) when the taps have not
        decayed by their end (:func:`~optseek.adapt.tail.truncated`) or a mode was kept before, and kept
        when the marginal likelihood rises by more than ``TAIL_EVIDENCE log N`` (:mod:`.tail`).
        """

        work = [0, 0]  # decays tried, estimates with a mode
        # Each estimate by its mode's denominator: the kept pair is the search's best vertex, already
        # estimated there (the same floats: search_pole maps its result as it maps each point).
        seen: dict[bytes, ResponseEstimate] = {}

        def at(tail: np.ndarray | None) -> ResponseEstimate:
            key = b"" if tail is None else np.asarray(tail, dtype=float).tobytes()
            if key in seen:
                return seen[key]
            est = seen[key] = estimate_response(
                self.ctx.problem.system,
                seeks,
                taps=self.taps,
                kernel=self.kernel,
                start=None if self.last is None else self.last.hyper,  # warm: the decay moves little per seek
                cache=self._products,  # a design sought again reuses its Gram matrix
                tail=tail,
            )
            work[0] += est.evaluations
            work[1] += tail is not None
            return est

        est = at(None)
        try:
            if self._pole is None and not truncated(est.deviation, est.std):
                return est
            radius, angle = self._pole if self._pole is not None else tail_start(est.deviation)
            fit = search_pole(lambda den: -at(den).log_likelihood, radius, angle, warm=self._pole is not None)
            with_tail = at(mode_den(fit.radius, fit.angle))
            if with_tail.log_likelihood - est.log_likelihood <= TAIL_EVIDENCE * np.log(est.samples):
                self._pole = None
                return est
            self._pole = (fit.radius, fit.angle)
            return with_tail
        finally:
            self._work = (work[0], work[1], len(seeks))

    def update_cost(self) -> UpdateCost:
        """The last step's estimate on ``n`` taps from an ``N``-sample seek; the redesign's QP is not counted.

        As written, per decay tried (``evaluations``): the eigendecomposition of ``L' G L`` (about
        ``9 n^3``), which for the TC kernel is ``G``'s cumulative sums scaled (``n^2``) and for DC a
        Cholesky factor and two products (``n^3 / 3 + 2 n^3``); per step: ``G`` and ``b`` from the new
        seek (``N n^2``) and the posterior (``2 n^3``).  A step that sought a slow mode (:mod:`.tail`)
        counts every decay its estimates tried, and per estimate with a mode its products with each
        design sought (``2 N n + 2 N``, the mode's two regressors filtered and correlated with the seek)
        and its posterior again.  Firmware with the hyperparameters frozen: ``G``
        and ``b`` updated by the seek's shift structure (``N n``) and the posterior mean by one Cholesky
        solve (``n^3 / 3 + 2 n^2``), keeping ``G`` and its factor (``n (n + 1) / 2`` each), ``b``, the
        deviation, the kernel's factor (``n`` words for TC) and the seek.  Before a first step: not counted.
        """
        est = self.last
        qp = "the settle program on the estimate (a QP of M inputs: an active-set solver's work depends on the data)"
        if est is None:
            return UpdateCost(self.name, None, None, None, "counted after a first step; " + qp)
        N, n = self.ctx.window, est.taps
        per_decay = 9 * n**3 + (n * n if est.kernel == "tc" else n**3 // 3 + 2 * n**3)
        factor = n if est.kernel == "tc" else n * (n + 1) // 2
        decays, moded, designs = self._work
        mode = moded * (designs * (2 * N * n + 2 * N) + 2 * n**3)
        return UpdateCost(
            self.name,
            decays * per_decay + N * n * n + 2 * n**3 + mode,
            N * n + n**3 // 3 + 2 * n * n,
            n * (n + 1) + 2 * n + factor + N,
            qp,
        )

    def info(self) -> dict[str, Any]:
        """The last estimate's hyperparameters."""
        if self.last is None:
            return {}
        out = {"kernel": self.last.kernel, "taps": self.taps, "hyper": dict(self.last.hyper), "margin": self.margin}
        return out | ({"probe_by_step": list(self.probes)} if self.probe else {})


register_law(KernelLaw)
