"""What an H-infinity design returns: the inverse, its norms and checks, and its frequency response."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..results import Result
from .base import FilterInverse
from .plots import plot_hinf_design

__all__ = ["HinfDesign"]


@dataclass(frozen=True, eq=False)
class HinfDesign(Result):
    """An H-infinity model-matching design and its checks.

    Attributes
    ----------
    inverse : FilterInverse
        The inverse (``kp = 0``: causal as designed, no delay added).
    grid_norm : float
        Optimal value of the gridded SOCP (a lower bound of the true norm).
    exact_norm : float
        H-infinity norm of the achieved error system (SLICOT ``ab13dd``).
    grid_points, refinements : int
    status : str
        The SOCP's status (``"optimal"``, or ``"optimal_inaccurate"`` accepted only
        because ``exact_norm`` confirmed the value).
    order, minimal_order : int
        Structural order and the order after removing numerically inert states
        (balanced truncation at :data:`INERT_HSV_RTOL`).
    dc_gain : float
        ``H_CL(1) Q(1)`` as designed (before any normalization).
    normalized : bool
    """

    inverse: FilterInverse
    grid_norm: float
    exact_norm: float
    grid_points: int
    refinements: int
    status: str
    order: int
    minimal_order: int
    dc_gain: float
    normalized: bool
    options: dict[str, Any]

    #: the inverse is written as its filter (kp, num, den); the options are flattened into the dict
    _exclude = frozenset({"inverse", "options"})

    def _derived(self) -> dict[str, Any]:
        return {
            "kp": self.inverse.kp,
            "num": self.inverse.num,
            "den": self.inverse.den,
            **self.options,
        }

    def frequency_response(self, points: int = 512) -> Any:
        """``|Q|``, ``|H_CL Q|`` and the tracking error ``|z^-delta - H_CL Q|`` on ``0 < w <= pi`` (a DataFrame)."""
        import pandas as pd

        inv, H = self.inverse, self.inverse.system
        w = np.linspace(np.pi / points, np.pi, points)
        z = np.exp(1j * w)
        q = np.polyval(inv.num, z) / np.polyval(inv.den, z)
        hq = np.polyval(H.num, z) / np.polyval(H.den, z) * q
        delta = int(self.options.get("delta", 0))
        return pd.DataFrame(
            {
                "w": w,
                "f_hz": w / (2 * np.pi * H.dt),
                "q_mag": np.abs(q),
                "hq_mag": np.abs(hq),
                "error_mag": np.abs(z ** (-delta) - hq),
            }
        ).set_index("w")

    def to_pandas(self) -> Any:
        """The design's frequency response (see :meth:`frequency_response`)."""
        return self.frequency_response()

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """``|H_CL Q|`` and the tracking error against frequency in Hz (log-log); see :mod:`optseek.inverses.plots`."""
        return plot_hinf_design(self, ax, **kwargs)
