"""Which program answers survive small model errors: objectives and band margins side by side.

An input that is optimal for the nominal loop can rely on cancellations a
tiny loop-gain change undoes (``SettleBound.fragile``).  :func:`robustness_table`
solves the same program with each objective and band margin and reports the
settle time of every answer on the nominal loop and on loops with perturbed
gain, so the trade-off between nominal speed and robustness is measured, not
guessed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..results import Result
from ..settle import Band
from ..systems import SystemLike
from .settle_time import DEFAULT_SENSITIVITY, min_settle_time
from .spec import PLANT_OBJECTIVES

__all__ = ["RobustnessRow", "robustness_table"]


@dataclass(frozen=True)
class RobustnessRow(Result):
    """One answer: its program, nominal ``k_s`` and ``k_s`` at each gain change (``None``: never settles).

    Attributes
    ----------
    objective : str
        The objective solved for.
    band_margin : float
        The margin solved with.
    ks, status, peak_r
        The answer.
    nearby : tuple
        ``(gain change, k_s)`` on the nearby loops.
    fragile : bool
        True when a nearby loop settles much later.
    """

    objective: str
    band_margin: float
    ks: int | None
    status: str
    peak_r: float | None
    nearby: tuple[tuple[float, int | None], ...]
    fragile: bool

    @property
    def worst(self) -> int | None:
        """Largest ``k_s`` over the nominal and perturbed loops (``None`` if one never settles)."""
        vals = [self.ks, *(k for _, k in self.nearby)]
        return None if any(v is None for v in vals) else max(v for v in vals if v is not None)

    _exclude = frozenset({"nearby"})

    def _derived(self) -> dict[str, Any]:
        return {"nearby": [{"gain_change": c, "ks": k} for c, k in self.nearby], "worst": self.worst}


def robustness_table(
    system: SystemLike,
    *,
    band: Band | float | None = None,
    r_max: float | None = None,
    horizon: int | None = None,
    objectives: Sequence[str] = PLANT_OBJECTIVES,
    band_margins: Sequence[float] = (0.0, 0.2, 0.5),
    gain_changes: Sequence[float] = DEFAULT_SENSITIVITY,
    **kwargs: Any,
) -> list[RobustnessRow]:
    """Solve :func:`~optseek.programs.min_settle_time` for every objective x band margin; re-simulate nearby.

    Extra keyword arguments go to :func:`~optseek.programs.min_settle_time`.

    Parameters
    ----------
    system : SystemLike
        The nominal closed loop.
    band, r_max, horizon, time_limit, max_window
        As :func:`~optseek.programs.min_settle_time`.
    objectives : sequence of str
        The objectives solved for.
    band_margins : sequence of float
        The band margins solved with.
    gain_changes : sequence of float
        The loop-gain changes each answer is re-simulated at.

    Returns
    -------
    list of RobustnessRow
    """
    rows = []
    for objective in objectives:
        for m in band_margins:
            res = min_settle_time(
                system,
                band=band,
                r_max=r_max,
                horizon=horizon,
                objective=objective,
                band_margin=m,
                sensitivity_gains=gain_changes,
                **kwargs,
            )
            rows.append(
                RobustnessRow(
                    objective=objective,
                    band_margin=float(m),
                    ks=res.ks,
                    status=res.status,
                    peak_r=res.peak_r,
                    nearby=tuple((s.gain_change, s.ks) for s in res.sensitivity),
                    fragile=res.fragile,
                )
            )
    return rows
