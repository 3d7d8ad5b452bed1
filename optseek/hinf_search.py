"""Settle-aware choice of the H-infinity weights (Method 10): the design with the lowest ``k_s``.

A search over designs and a sweep over trajectories, so it lives above
:mod:`optseek.inverses` (which only designs filters) beside :mod:`optseek.family`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from .errors import InverseError, OptseekError
from .family import Sweep, sweep
from .inverses.hinf import HinfDesign, hinf_design
from .results import Result
from .settle import Band
from .systems import SystemLike, as_system
from .trajectories import Trajectory

__all__ = ["HinfSearch", "hinf_search", "settle_aware_hinf"]


@dataclass(frozen=True, eq=False)
class HinfSearch(Result):
    """The settle-aware choice among H-infinity designs (:func:`hinf_search`).

    Attributes
    ----------
    design : HinfDesign
        The chosen design.
    ks, d, peak_r
        Its best settle time, the trajectory where it occurs and its peak ``|r|``.
    tried : tuple of dict
        Every weight choice: ``delta``, ``weight_order``, ``bandwidth``, ``effort``, ``ks`` (``None`` and ``why``
        for a design that failed).
    sweep : Sweep
        The chosen design over the trajectories.
    """

    design: HinfDesign
    ks: int
    d: int | None
    peak_r: float
    tried: tuple[dict[str, Any], ...]
    sweep: Sweep

    def to_pandas(self) -> Any:
        """One row per weight choice tried (see ``tried``)."""
        import pandas as pd

        return pd.DataFrame(list(self.tried))

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """The chosen design's ``t_s`` against ``t_d`` (see :meth:`Sweep.plot`)."""
        return self.sweep.plot(ax, **kwargs)


def hinf_search(
    system: SystemLike,
    trajectories: Sequence[Trajectory],
    *,
    order: int = 13,
    normalize_dc: bool = False,
    deltas: tuple[int, ...] = (2, 3, 4),
    weight_orders: tuple[int, ...] = (1, 2, 3),
    bandwidths: tuple[float, ...] = (0.05, 0.2),
    effort: float = 0.01,
    band: Band | None = None,
) -> HinfSearch:
    """Pick the H-infinity design with the lowest ``k_s`` over ``trajectories`` (ties: lower peak ``|r|``).

    Designs whose output never settles (a DC gain far from one, left as designed) are kept in
    ``tried`` with ``ks = None``.

    Parameters
    ----------
    system : SystemLike
        The system to invert.
    trajectories : sequence of Trajectory
        The family the settle time is taken over.
    order : int
        The filter's order.
    normalize_dc : bool
        Scale each design to unity DC gain.
    deltas, weight_orders, bandwidths : tuple
        The grid of weights tried.
    effort : float
        The effort penalty.
    band : Band, optional
        The settle band.

    Returns
    -------
    HinfSearch

    Raises
    ------
    InverseError
        When no design of the grid settles.
    """
    system = as_system(system)
    best, tried = None, []
    for delta in deltas:
        for m in weight_orders:
            for bw in bandwidths:
                entry: dict[str, Any] = {"delta": delta, "weight_order": m, "bandwidth": bw, "effort": effort}
                try:
                    des = hinf_design(
                        system,
                        delta=delta,
                        weight_order=m,
                        bandwidth=bw,
                        effort=effort,
                        order=order,
                        normalize_dc=normalize_dc,
                    )
                    sw = sweep(system, des.inverse, trajectories, band=band)
                    b = sw.best
                except OptseekError as e:
                    tried.append(entry | {"ks": None, "why": str(e)[:120]})
                    continue
                tried.append(entry | {"ks": b.ks, "d": b.d, "peak_r": b.peak_r, "exact_norm": des.exact_norm})
                if best is None or (b.ks, b.peak_r) < (best[1].best.ks, best[1].best.peak_r):
                    best = (des, sw)
    if best is None:
        raise InverseError("no H-infinity design in the search settles; widen the search")
    des, sw = best
    b = sw.best
    return HinfSearch(design=des, ks=b.ks, d=b.d, peak_r=b.peak_r, tried=tuple(tried), sweep=sw)


def settle_aware_hinf(
    system: SystemLike,
    trajectories: Sequence[Trajectory],
    band: Band | None = None,
    *,
    delta: int | None = None,
    order: int = 13,
    normalize_dc: bool = False,
) -> tuple[Any, dict[str, Any]]:
    """Method 10 for a trajectory family: ``delta`` as given, or chosen by :func:`hinf_search`.

    The design hook of the registry's ``hinf`` entry (:class:`optseek.inverses.InverseMethod`):
    returns the inverse and ``{"hinf": design, "hinf_search": tried}`` (the search's record only
    when it ran) for the command line's output.

    Parameters
    ----------
    system : SystemLike
        The system to invert.
    trajectories : sequence of Trajectory
        The family.
    band : Band, optional
        The settle band.
    delta : int, optional
        The target delay (None: searched).
    order : int
        The filter's order.
    normalize_dc : bool
        Scale to unity DC gain.

    Returns
    -------
    tuple
        The inverse and the JSON-able record.
    """
    extra: dict[str, Any] = {}
    if delta is None:
        found = hinf_search(system, trajectories, order=order, normalize_dc=normalize_dc, band=band)
        design = found.design
        extra["hinf_search"] = list(found.tried)
    else:
        design = hinf_design(system, delta=delta, order=order, normalize_dc=normalize_dc)
    return design.inverse, extra | {"hinf": design.to_dict()}
