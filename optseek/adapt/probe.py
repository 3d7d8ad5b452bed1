"""A probing perturbation for the data-driven law: a design's seek chosen for what it teaches, not only for its settle.

Issue 42's item 3.  The ``kernel`` law's band margin is set by the largest posterior standard deviation
of the accepted design's predicted output after it settles (:func:`~.redesign.sized_margin`), at one
sample ``t*``.  What a seek teaches about that prediction is how much of its output moves with the
taps' posterior direction that carries it, ``g = C phi_t*`` (``C`` the taps' posterior covariance,
``phi_t*`` the design's regressor row at ``t*``): the output part ``G r = Toeplitz(g) r``.

The probe is the step ``delta`` of the design's free samples that raises ``||G r||^2`` fastest
(``max grad' delta``, ``grad = G' G r``) among the steps that keep the design's settle on the estimated
loop: an LP with ``|delta| <= probe * r_max``, ``|r + delta| <= r_max`` and the predicted output of
``r + delta`` using at most :data:`PROBE_ROOM` of the design's room to each edge of the band it was made on
(its margin), from the design's ``k_s`` to the window's end.  The probed input is kept only if the tail
certificate proves that settle past the window too; else the probe is halved, up to :data:`PROBE_HALVINGS`
times, and then the design is sought without one.

So a probe never costs settle time *on the estimate*; on the drive it can, and the safeguard judges the
probed design like any other.  Off by default (``probe = 0``): what it saves and costs is measured in the
adaptation guide.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg as sla

from ..checks import is_real
from ..errors import InputError
from ..highs_lp import solve_lp
from ..lti import markov
from ..programs.program import margin_band
from ..settle import Band
from ..systems import System
from .feedforward import InputSequence, true_ks
from .kernel import ResponseEstimate, _toeplitz
from .laws import AdaptContext

__all__ = ["PROBE_HALVINGS", "PROBE_ROOM", "PROBE_TIME_LIMIT", "check_probe", "probe_direction", "probed"]

#: Times the probe's size is halved before the design is sought without one.
PROBE_HALVINGS = 3
#: The fraction of the design's room to each band edge, after its settle, a probe's output may use.
PROBE_ROOM = 0.2
#: Wall-clock limit of one probe LP (s).
PROBE_TIME_LIMIT = 5.0


def check_probe(probe: Any) -> None:
    """Raise :class:`InputError` unless ``probe`` is a number in ``[0, 1]`` (the probe's peak over ``r_max``).

    Parameters
    ----------
    probe : object
        The option as given.

    Raises
    ------
    InputError
        Naming the option and what it may be.
    """
    if not is_real(probe) or not 0 <= probe <= 1:
        raise InputError(f"probe must be a fraction of r_max in [0, 1] (0: no probe), got {probe!r}")


def probe_direction(est: ResponseEstimate, r: np.ndarray, settle: int) -> np.ndarray | None:
    """The gradient, in the input's samples, of what a seek teaches about the design's widest prediction.

    Parameters
    ----------
    est : ResponseEstimate
        The taps' posterior.
    r : ndarray
        The design's loop input over the seek window.
    settle : int
        The design's settle sample on the estimate (its prediction counts from there).

    Returns
    -------
    ndarray or None
        ``G' G r`` (``r``'s length) scaled to a peak of 1, or ``None`` when there is nothing to learn (no
        sample after the settle, or no spread there).
    """
    r = np.asarray(r, dtype=float)
    n, s = r.size, min(int(settle), r.size)
    if s >= n:
        return None
    Phi = _toeplitz(r, est.taps)
    C = est.covariance
    var = np.sum((Phi[s:] @ C) * Phi[s:], axis=1)  # the design's predicted variance after its settle
    if not np.any(var > 0):
        return None
    g = C @ Phi[s + int(np.argmax(var))]  # the taps' posterior direction that carries the widest prediction
    G = _toeplitz(g, n)[:n]  # G r: the output part that moves with it (r convolved with g)
    grad = G.T @ (G @ r)  # the gradient of ||G r||^2 / 2
    peak = float(np.max(np.abs(grad)))
    return None if peak == 0 else grad / peak


def _rows(ctx: AdaptContext, system: System, design: InputSequence, ks: int, band: Band) -> tuple[np.ndarray, ...]:
    """The LP's output rows after the settle and their bounds, the same for every size tried."""
    m, n = design.r.size, ctx.window
    h = markov(system.realization, n)
    full = sla.toeplitz(h, np.zeros(n))  # y = full @ r on the window, from rest
    base = full @ design.sequence(n)  # the design's predicted output
    rows = full[ks:, :m]  # how the free samples' step moves the output after the settle
    # Only part of the design's room to each edge: a step to the edge itself leaves outputs that graze
    # the band on a drive whose loop the estimate has come close to (the routes then disagree on k_s).
    lo, hi = PROBE_ROOM * (band.lower - base[ks:]), PROBE_ROOM * (band.upper - base[ks:])
    return rows, lo, hi


def _step(
    r_max: float, design: InputSequence, rows: np.ndarray, lo: np.ndarray, hi: np.ndarray, grad: np.ndarray, size: float
) -> np.ndarray | None:
    """The LP's step ``delta`` of the design's free samples (``None`` when it fails or does not move)."""
    bound = size * r_max
    bounds = [(max(-bound, -r_max - x), min(bound, r_max - x)) for x in design.r]
    res, _ = solve_lp(
        -grad[: design.r.size],
        time_limit=PROBE_TIME_LIMIT,
        A_ub=np.vstack([rows, -rows]),
        b_ub=np.concatenate([hi, -lo]),
        bounds=bounds,
    )
    if res.status != 0 or res.x is None or not np.any(np.abs(res.x) > 0):
        return None
    return np.asarray(res.x, dtype=float)


def probed(
    ctx: AdaptContext,
    est: ResponseEstimate,
    system: System,
    design: InputSequence,
    ks: int,
    margin: float,
    probe: float,
) -> tuple[InputSequence, float] | None:
    """The design with the probe added, and the probe's peak over ``r_max``; ``None`` when no probe keeps its settle.

    Parameters
    ----------
    ctx : AdaptContext
        The band, ``r_max`` and window.
    est : ResponseEstimate
        The taps' posterior.
    system : System
        The estimated loop the design was made on.
    design : InputSequence
        The design (its free samples perturbed; ``r_ss`` kept).
    ks : int
        Its settle time on ``system``, on the band tightened by ``margin``.
    margin : float
        The band margin it was made at.
    probe : float
        The probe's largest peak, a fraction of ``r_max`` (halved up to :data:`PROBE_HALVINGS` times).

    Returns
    -------
    tuple or None
        ``(probed design, the probe's bound used)``.
    """
    if probe <= 0 or ctx.r_max is None:
        return None
    grad = probe_direction(est, design.sequence(ctx.window), ks)
    if grad is None:
        return None
    band = margin_band(ctx.band, margin)
    rows, lo, hi = _rows(ctx, system, design, ks, band)
    size = float(probe)
    for _ in range(PROBE_HALVINGS + 1):
        delta = _step(ctx.r_max, design, rows, lo, hi, grad, size)
        if delta is not None:
            trial = InputSequence(design.r + delta, design.r_ss)
            settled = true_ks(trial, system, band)
            if settled is not None and settled <= ks:  # the design's settle on the estimate, proved past the window
                return trial, size
        size /= 2
    return None
