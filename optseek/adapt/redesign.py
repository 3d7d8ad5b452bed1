"""Redesigns from an estimate: the settle program at a band margin sized from the estimate's spread.

Shared by the model-based law (:mod:`.ident`) and the data-driven one (:mod:`.kernel_law`), whose
spreads come from different estimates: :func:`sized_margin` turns a predicted output's spread into a
band margin, :func:`settle_redesign` runs the settle program at the first margin an input meets.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..checks import is_real
from ..errors import InputError, OptseekError
from ..programs import min_settle_time
from ..systems import System
from .feedforward import Feedforward, InputSequence, true_ks
from .laws import AdaptContext

__all__ = ["MAX_MARGIN", "MAX_SIZED_MARGIN", "check_confidence", "settle_redesign", "sized_margin"]

#: Largest band margin the estimate's spread may add.
MAX_SIZED_MARGIN = 0.5
#: Largest band margin of a redesign (the band must keep some width).
MAX_MARGIN = 0.95


def sized_margin(
    ctx: AdaptContext,
    accepted: Feedforward,
    system: System,
    spread: np.ndarray,
    confidence: float,
    *,
    settle: int | None = None,
) -> float:
    """``confidence`` times the predicted output's spread after the accepted design settles, as a fraction of the band.

    At most :data:`MAX_SIZED_MARGIN`; a redesign adds it to the context's band margin (the total at most
    :data:`MAX_MARGIN`).  Shared by the model-based law and the data-driven one
    (:mod:`optseek.adapt.kernel_law`), whose spreads come from different estimates.

    Parameters
    ----------
    ctx : AdaptContext
        The band and window.
    accepted : Feedforward
        The accepted design (its settle on ``system`` is where the spread starts to count).
    system : System
        The estimated loop.
    spread : ndarray
        The predicted output's standard deviation per sample of the seek window.
    confidence : float
        Standard deviations covered.
    settle : int, optional
        Where the spread starts to count, when the caller has it (the accepted design's settle on
        its predicted output); default its true settle on ``system`` (a simulation and a tail proof).

    Returns
    -------
    float
    """
    ks = (true_ks(accepted, system, ctx.band) or 0) if settle is None else int(settle)
    half = min(ctx.band.below, ctx.band.above)
    return float(min(MAX_SIZED_MARGIN, confidence * float(np.max(spread[ks:], initial=0.0)) / half))


def settle_redesign(
    ctx: AdaptContext,
    system: System,
    margins: Sequence[float],
    *,
    incumbent: int | None = None,
    plants: Sequence[Any] | None = None,
    rest: str = "auto",
    target: Any = None,
) -> tuple[InputSequence, int, float] | None:
    """The settle program on an estimated loop with the context's bounds, at the first band margin an input meets.

    A redesign's margin is sized from its estimate's spread; when no input of the horizon meets it (a
    wide spread at high noise, a posterior still wide after the first seeks), the next margin in
    ``margins`` (the context's own): the safeguard, not the margin, keeps a drive from a worse update.

    Parameters
    ----------
    ctx : AdaptContext
        The band, bounds and horizon.
    system : System
        The estimated loop.
    margins : sequence of float
        Band margins to try in order (repeats are tried once).
    incumbent : int, optional
        The last redesign's settle time: the search's first upper bracket (a warm start).
    plants : sequence of System or Member, optional
        Further loops the input must settle (robust over them; members that carry their continuous
        plants with ``target``).
    rest : str
        :func:`optseek.min_settle_time`'s ``rest``.
    target : Member, optional
        What carries the estimated loop's continuous plant (a member at the estimate): the program then
        claims for every instant on it (and on ``plants``), its default on a continuous plant.  Without
        it the claim is at the samples of ``system``.

    Returns
    -------
    tuple or None
        ``(input, k_s, margin)``, or ``None`` when no margin admits an input.
    """
    for margin in dict.fromkeys(margins):
        try:
            res = min_settle_time(
                system if target is None else target,
                plants=list(plants) if plants else None,
                band=ctx.band,
                r_max=ctx.r_max,
                horizon=ctx.horizon,
                band_margin=margin,
                incumbent=incumbent,
                sensitivity_gains=None,
                rest=rest,
            )
        except OptseekError:
            continue
        if res.r is not None and res.ks is not None:
            return InputSequence(res.r, res.r_ss), int(res.ks), float(margin)
    return None


def check_confidence(confidence: Any) -> None:
    """Raise :class:`InputError` unless ``confidence`` is a non-negative, finite number of standard deviations.

    Parameters
    ----------
    confidence : object
        The option as given.

    Raises
    ------
    InputError
        Naming the option and what it may be.
    """
    if not is_real(confidence) or not 0 <= confidence < np.inf:
        raise InputError(f"confidence must be a non-negative number of standard deviations, got {confidence!r}")
