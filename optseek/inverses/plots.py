"""The figures of the inverse designs: an H-infinity design's frequency responses."""

from __future__ import annotations

from typing import Any

from ..plotting import new_axes

__all__ = ["plot_hinf_design"]


def plot_hinf_design(design: Any, ax: Any = None, **kwargs: Any) -> Any:
    """``|H_CL Q|`` and the tracking error of an :class:`~optseek.inverses.HinfDesign` against frequency (log-log).

    Parameters
    ----------
    design : HinfDesign
        The design.
    ax : Axes, optional
        Where to draw.
    **kwargs
        Line keywords.

    Returns
    -------
    Axes
    """
    ax = new_axes(ax)
    fr = design.frequency_response()
    ax.loglog(fr["f_hz"], fr["hq_mag"], label="|H_CL Q|", **kwargs)
    ax.loglog(fr["f_hz"], fr["error_mag"], label="|z^-delta - H_CL Q|", **kwargs)
    ax.set_title(f"H-infinity design: order {design.order}, delta {design.options.get('delta', 0)}", fontsize=9)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("magnitude")
    ax.legend()
    return ax
