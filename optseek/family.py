"""One inverse over a family of trajectories, on one loop (a design study over a population is
:mod:`optseek.studies`).

:func:`sweep` evaluates an inverse on every ``y_d`` of a family and returns
a :class:`Sweep` with the settle time against ``t_d`` (Figs. 14a, 15a) and
the best trajectory.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import TrajectoryError
from .inverses.base import Inverse
from .loops import Loop
from .results import Result
from .seek_plots import plot_sweep
from .settle import Band
from .simulation import SeekResult, simulate
from .systems import System
from .trajectories import Trajectory, trajectory_settle

__all__ = ["Sweep", "sweep"]


@dataclass(frozen=True, eq=False)
class Sweep(Result):
    """Settle results of one inverse over a trajectory family.

    Attributes
    ----------
    method, label : str
        The inverse's method name (``"zero_order"``) and its descriptive label.
    kp : int or None
    order : int
    results : tuple of SeekResult
        One per trajectory, in the family's order.
    td : tuple of int
        Each trajectory's own settle time in samples.
    """

    method: str
    label: str
    kp: int | None
    order: int
    results: tuple[SeekResult, ...]
    td: tuple[int, ...]

    @property
    def best(self) -> SeekResult:
        """The result with the smallest ``k_s`` (ties: smaller peak ``|r|``, then smaller ``d``)."""
        return min(self.results, key=lambda r: (r.ks, r.peak_r, r.d if r.d is not None else 0))

    @property
    def ks(self) -> np.ndarray:
        """``k_s`` per trajectory."""
        return np.array([r.ks for r in self.results])

    #: the per-trajectory seeks are summarized in ``by_d`` (their signals are not written)
    _exclude = frozenset({"results", "td"})

    def _derived(self) -> dict[str, Any]:
        """``best`` and ``by_d``: ``d``, ``ks``, ``ts_ms``, ``peak_r`` (and ``td`` per trajectory)."""
        b = self.best
        return {
            "best": {"d": b.d, "ks": b.ks, "ts_ms": b.ts_ms, "peak_r": b.peak_r},
            "by_d": [
                {"d": r.d, "ks": r.ks, "ts_ms": r.ts_ms, "peak_r": r.peak_r, "td": td}
                for r, td in zip(self.results, self.td, strict=True)
            ],
        }

    def to_pandas(self) -> Any:
        """One row per trajectory: ``d``, ``td``, ``ks``, ``ts_ms``, ``peak_r``, ``r_dev_l2``."""
        import pandas as pd

        return pd.DataFrame(
            [
                {"d": r.d, "td": td, "ks": r.ks, "ts_ms": r.ts_ms, "peak_r": r.peak_r, "r_dev_l2": r.r_dev_l2}
                for r, td in zip(self.results, self.td, strict=True)
            ]
        )

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """``t_s`` against ``t_d`` in ms (Figs. 14a, 15a); see :func:`optseek.seek_plots.plot_sweep`."""
        return plot_sweep(self, ax, **kwargs)


def sweep(
    target: System | Loop,
    inverse: Inverse,
    trajectories: Sequence[Trajectory],
    *,
    band: Band | None = None,
    architecture: str = "ffcli",
    max_window: int | None = None,
) -> Sweep:
    """Simulate ``inverse`` on every trajectory of a family: ``t_s`` against ``t_d`` (Figs. 14a, 15a).

    Parameters
    ----------
    target : System or Loop
        The closed loop ``H_CL`` (FFCLI), or the plant and compensator for FFPI/FFMPI.
    inverse : Inverse
        The inverse (any method of :mod:`optseek.inverses`, a fixed-order filter, an input).
    trajectories : sequence of Trajectory
        The family, e.g. ``problem.trajectories()`` (the bang-bang ``d = 1 .. 50`` of eqs. 1-4).
    band : Band, optional
        The settle band (default +/-5 % of each trajectory's final value).
    architecture : {"ffcli", "ffpi", "ffmpi"}
        Where the inverse's loop inputs enter (Fig. 9).
    max_window : int
        Longest window for proving a tail (:func:`~optseek.simulate`).

    Returns
    -------
    Sweep
        One :class:`~optseek.SeekResult` per trajectory (each re-simulated by two routes and
        its tail certified), each trajectory's own ``t_d``, and ``best``.

    Raises
    ------
    TrajectoryError
        For an empty family.
    SettleNotCertifiedError
        When a tail cannot be proved within ``max_window`` (see :func:`~optseek.simulate`).

    Examples
    --------
    >>> import optseek
    >>> pb = optseek.load_problem("stw")
    >>> fam = optseek.sweep(pb.system, optseek.inverses.zero_order(pb.system), pb.trajectories()[:5])
    >>> fam.best.d, fam.best.ks
    (1, 5)
    """
    if not trajectories:
        raise TrajectoryError("give at least one trajectory")
    results = tuple(
        simulate(target, inverse, yd, band=band, architecture=architecture, max_window=max_window)
        for yd in trajectories
    )
    tds = tuple(trajectory_settle(yd, results[0].band) for yd in trajectories)
    return Sweep(method=inverse.name, label=inverse.label, kp=inverse.kp, order=inverse.order, results=results, td=tds)
