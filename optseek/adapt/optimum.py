"""A drive's own optimum: the certified minimum settle time of its true loop, what every law aims at.

Read only to evaluate an adaptation (:func:`~.run.adapt_drive`): no law sees it.
"""

from __future__ import annotations

from typing import Any

from ..errors import OptseekError
from ..programs import min_settle_time
from ..systems import System
from .laws import AdaptContext

__all__ = ["own_optimum", "own_optimum_between"]


def own_optimum(ctx: AdaptContext, system: System) -> int | None:
    """The certified minimum ``k_s`` of ``system`` with the context's bounds, no band margin (None if not certified).

    What any input within the bounds can reach on that loop: the target of every law.

    Parameters
    ----------
    ctx : AdaptContext
        The bounds and horizon.
    system : System
        The drive's true loop.

    Returns
    -------
    int or None
    """
    return _certified_minimum(ctx, system, system, intersample=None)


def own_optimum_between(ctx: AdaptContext, member: Any) -> int | None:
    """The certified minimum ``k_s`` for every instant of a drive that carries its continuous plant (else None).

    Parameters
    ----------
    ctx : AdaptContext
        The bounds and horizon.
    member : Member or None
        The drive.

    Returns
    -------
    int or None
    """
    if member is None or getattr(member, "sampled", None) is None:
        return None
    return _certified_minimum(ctx, member, member.system, intersample=True)


def _certified_minimum(ctx: AdaptContext, target: Any, system: System, *, intersample: bool | None) -> int | None:
    """``min_settle_time`` on ``target`` with the context's bounds: its ``k_s`` when optimal, else None."""
    if not system.is_stable:
        return None
    try:
        res = min_settle_time(
            target, band=ctx.band, r_max=ctx.r_max, horizon=ctx.horizon, sensitivity_gains=None, intersample=intersample
        )
    except OptseekError:
        return None
    return int(res.ks) if res.status == "optimal" and res.ks is not None else None
