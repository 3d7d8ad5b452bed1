"""The settle-time / effort trade-off: Pareto frontiers and the methods against them.

For every ``k_s`` from the minimum on, the least peak ``|r|`` (an LP) and the
least ``||r - r_ss||_2`` (a QP) of any input that settles by ``k_s`` and rests
at the horizon; each frontier input is re-simulated like any program answer.
The closed-form inverses (at their best ``d``) and the minimum-energy
transfers are then placed against the frontiers: no method may beat them.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from . import inverses as inv
from .errors import OptseekError, ProgramError, VerificationError
from .family import sweep
from .hinf_search import hinf_search
from .programs.plots import plot_tradeoff
from .programs.search import SettleSearch, optimize_at
from .programs.settle_time import min_settle_time
from .programs.spec import ProgramSpec
from .results import Result
from .settle import Band
from .systems import System, SystemLike, as_system
from .trajectories import bang_bang_family
from .transfer import min_energy_transfer

__all__ = ["FRONTIER_RTOL", "Tradeoff", "TradeoffPoint", "settle_tradeoff"]

#: Default last k_s of the frontiers.
KS_MAX_DEFAULT = 24
#: A method "beats" the frontier only by more than this relative margin.
FRONTIER_RTOL = 1e-6


@dataclass(frozen=True)
class TradeoffPoint(Result):
    """One input: its settle time and efforts.

    Attributes
    ----------
    label : str
        The method.
    ks : int
        Its best settle time.
    peak_r, energy : float
        Its peak ``|r|`` and ``||r - r_ss||_2``.
    d : int or None
        The trajectory of its best settle time.
    """

    label: str
    ks: int
    peak_r: float
    energy: float
    d: int | None = None  # the bang-bang trajectory of the method's best k_s (None: not a trajectory method)


@dataclass(frozen=True, eq=False)
class Tradeoff(Result):
    """Frontiers (by ``k_s``) and the points of the methods (:func:`settle_tradeoff`).

    Attributes
    ----------
    system : System
        The closed loop.
    horizon : int
        The programs' horizon ``M``.
    ks : ndarray of int
        The settle times of the frontier, from ``min_ks`` on.
    peak_frontier, energy_frontier : ndarray
        The least peak ``|r|`` and ``||r - r_ss||_2`` of any input that settles in ``ks[i]``.
    points : tuple of TradeoffPoint
        Each closed-form method at its best ``d``, the H-infinity designs and the
        minimum-energy transfers.
    min_ks : int
        The certified minimum settle time.
    skipped : tuple of str
        Methods that do not apply to this system, with why.
    """

    system: System
    horizon: int
    ks: np.ndarray
    peak_frontier: np.ndarray
    energy_frontier: np.ndarray
    points: tuple[TradeoffPoint, ...]
    min_ks: int
    #: Methods that could not be evaluated on this system, and why.
    skipped: tuple[str, ...] = ()

    def beyond(self) -> list[TradeoffPoint]:
        """Points that beat a frontier (must be empty; a non-empty list means a bug or a horizon effect)."""
        out = []
        for p in self.points:
            if p.ks < self.min_ks:
                out.append(p)
                continue
            if p.ks > int(self.ks[-1]):
                continue  # beyond the computed range: not compared (see settle_tradeoff's ks_max)
            i = int(np.searchsorted(self.ks, p.ks))
            if p.peak_r < self.peak_frontier[i] * (1 - FRONTIER_RTOL) or p.energy < self.energy_frontier[i] * (
                1 - FRONTIER_RTOL
            ):
                out.append(p)
        return out

    _exclude = frozenset({"system", "ks", "peak_frontier", "energy_frontier"})  # the frontier is one table
    _rename: ClassVar[Mapping[str, str]] = {"skipped": "skipped_methods"}

    def frontier(self) -> list[dict[str, Any]]:
        """One record per ``k_s``: ``ks``, ``ts_ms``, ``peak_r`` and ``energy`` of the frontiers."""
        return [
            {"ks": int(k), "ts_ms": 1e3 * int(k) * self.system.dt, "peak_r": float(p), "energy": float(e)}
            for k, p, e in zip(self.ks, self.peak_frontier, self.energy_frontier, strict=True)
        ]

    def _derived(self) -> dict[str, Any]:
        return {"frontier": self.frontier(), "beyond_frontier": [p.label for p in self.beyond()]}

    def to_pandas(self) -> Any:
        """The frontiers as a ``pandas.DataFrame``, one row per ``k_s`` (see :meth:`frontier`)."""
        import pandas as pd

        return pd.DataFrame(self.frontier())

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Two panels: ``k_s`` against peak ``|r|`` and against ``||r - r_ss||_2``; returns the axes.

        See :func:`optseek.programs.plots.plot_tradeoff` (each method's point labelled with its ``d``).
        """
        return plot_tradeoff(self, kwargs.pop("axes", ax), **kwargs)  # ``axes=`` is the old keyword


def _frontier(search: SettleSearch, objective: str, ks: int, band: Band) -> tuple[float, np.ndarray]:
    """The least ``objective`` at ``ks`` (verified like any program answer)."""
    spec = search.spec.with_(objective=objective)
    opt = optimize_at(search, spec, spec.probe(ks, band))
    if opt is None:
        raise VerificationError(f"no solver returned a verified {objective} frontier point at ks = {ks}")
    r, _, value = opt
    return value, r


def settle_tradeoff(
    system: SystemLike,
    *,
    band: Band | float | None = None,
    horizon: int = 100,
    ks_max: int = 12,
    d_range: tuple[int, int] = (1, 20),
) -> Tradeoff:
    """Pareto frontiers of ``k_s`` against peak ``|r|`` and ``||r - r_ss||_2``, with the methods as points.

    Parameters
    ----------
    system : System
        The closed loop.
    band : Band or float, optional
        The band (default +/-5% of a unit step).
    horizon : int
        Program horizon ``M``.
    ks_max : int, optional
        Last ``k_s`` of the frontier; by default the largest ``k_s`` of the methods,
        up to :data:`KS_MAX_DEFAULT` (methods beyond the range are not compared).
    d_range : tuple of int
        Trajectories over which each closed-form inverse's best ``d`` is taken.

    Returns
    -------
    Tradeoff
        The frontiers (every point a verified program answer) and each method's point.

    Raises
    ------
    ProgramError
        When no input settles within ``horizon`` (the message says which to try).
    VerificationError
        When no solver returns a verified frontier point.

    Examples
    --------
    >>> import optseek
    >>> tr = optseek.settle_tradeoff(optseek.load_problem("stw").system)
    >>> tr.min_ks
    3
    """
    H = as_system(system)
    band = Band.coerce(band)
    bound = min_settle_time(H, band=band, horizon=horizon, incumbent=False, sensitivity_gains=None)
    if bound.ks is None:
        raise ProgramError(f"no input settles within the horizon M = {horizon}: {bound.hint}")
    points = []
    skipped: list[str] = []
    fam = bang_bang_family(d_range, final=band.target)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # Every bounded closed-form inverse (Method 1's r is unbounded; Method 3's preactuation is
        # truncated at machine precision, so it enters as the long-preactuation point it is).
        # A method that does not apply to this system, or cannot be evaluated, is skipped and listed.
        makers = [
            (n, lambda n=n: inv.METHODS[n](H))
            for n in ("state_transfer", "preact_infinite", "x0_zero", "zpetc", "zmetc", "zero_order")
        ]
        makers += [(f"preact_truncated(k0={k})", lambda k=k: inv.preact_truncated(H, k0=k)) for k in (2, 4)]
        makers += [(f"taylor(order={m})", lambda m=m: inv.taylor(H, order=m)) for m in (1, 2, 4)]
        for name, make in makers:
            try:
                method = make()
                b = sweep(H, method, fam, band=band).best
            except OptseekError as e:
                skipped.append(f"{name}: {e}")
                continue
            points.append(TradeoffPoint(method.label, b.ks, b.peak_r, b.r_dev_l2, b.d))
        # Method 10, the settle-aware H-infinity design, with its DC gain as designed and normalized.

        for normalize in (False, True):
            try:
                found = hinf_search(H, fam, normalize_dc=normalize, band=band)
            except OptseekError as e:
                skipped.append(f"hinf{'(dc=1)' if normalize else ''}: {e}")
                continue
            b = found.sweep.best
            points.append(TradeoffPoint("hinf" + ("(dc=1)" if normalize else ""), b.ks, b.peak_r, b.r_dev_l2, b.d))
    for ell in (H.order, H.order + 2):
        try:
            t = min_energy_transfer(H, ell, band=band)
        except OptseekError as e:
            skipped.append(f"min_energy(l={ell}): {e}")
            continue
        points.append(TradeoffPoint(f"min_energy(l={ell})", t.ks, t.seek.peak_r, t.seek.r_dev_l2))
    search = SettleSearch(ProgramSpec((H,), horizon, band))
    last = ks_max if ks_max is not None else min(KS_MAX_DEFAULT, max(p.ks for p in points))
    ks = np.arange(bound.ks, max(bound.ks, last) + 1)
    peak = np.array([_frontier(search, "peak", int(k), band)[0] for k in ks])
    energy = np.array([_frontier(search, "energy", int(k), band)[0] for k in ks])
    return Tradeoff(H, horizon, ks, peak, energy, tuple(points), bound.ks, tuple(skipped))
