"""Feedforward architectures of Section III: FFCLI, FFPI and FFMPI.

* FFCLI (eqs. 11-16): ``u_ff = 0``, ``r = H_CL^-1 y_d``.
* FFPI (eqs. 5-10): ``u_ff = P^-1 y_d``, ``r = z^-kp y_d``.
* FFMPI (eqs. 17-20): ``u_ff = P^-1 y_d``, ``r = M y_d`` with
  ``M = Btilde_n^-1 B_n / z^kp`` (eq. 20), which makes ``y/y_d`` equal FFCLI's.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from .errors import InverseError
from .inverses.base import FilterInverse, Inverse, Route
from .lti import filter_tf, realize, simulate_ss
from .signals import LoopInput, stack_generators
from .trajectories import Trajectory

__all__ = ["ARCHITECTURES", "Architecture", "loop_inputs"]

Architecture = Literal["ffcli", "ffpi", "ffmpi"]
ARCHITECTURES: tuple[str, ...] = ("ffcli", "ffpi", "ffmpi")


def _filter(num: np.ndarray, den: np.ndarray, yd: Trajectory, length: int, route: Route) -> tuple[np.ndarray, Any]:
    u = yd.padded(length)
    if route == "tf":
        return filter_tf(num, den, u), None
    ss = realize(num, den, balanced=True)
    out, x = simulate_ss(ss, u)
    return out, (ss, x)


def loop_inputs(architecture: str, inverse: Inverse, yd: Trajectory, length: int, *, route: Route) -> LoopInput:
    """Loop inputs ``(r, u_ff)`` of ``architecture`` for ``yd`` on a window of ``length`` samples.

    Parameters
    ----------
    architecture : str
        ``"ffcli"``, ``"ffpi"`` or ``"ffmpi"``.
    inverse : Inverse
        The inverse.
    yd : Trajectory
        The desired output.
    length : int
        The window's end.
    route : {"ss", "tf"}
        The simulation route.

    Returns
    -------
    LoopInput
    """
    if architecture == "ffcli":
        return inverse.apply(yd, length, route=route)
    if architecture not in ARCHITECTURES:
        raise InverseError(f"unknown architecture {architecture!r}; choose one of {', '.join(ARCHITECTURES)}")
    if not isinstance(inverse, FilterInverse) or inverse.kp is None:
        raise InverseError(
            f"{architecture.upper()} needs an LTI plant inverse (zpetc, zmetc, taylor, zero_order, exact); "
            f"{inverse.name} is a preloaded exact inverse, available with FFCLI only"
        )
    u_ff, u_part = _filter(inverse.num, inverse.den, yd, length, route)
    if architecture == "ffpi":
        r_num, r_den = np.ones(1), np.concatenate([[1.0], np.zeros(inverse.kp)])
    else:
        r_num, r_den = inverse.tracking_map()
    r, r_part = _filter(r_num, r_den, yd, length, route)
    tail = stack_generators(r_part, u_part, u=yd.final) if route == "ss" else None
    return LoopInput(0, r, u_ff, tail)
