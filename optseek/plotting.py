"""One plotting convention for every result that draws.

Every result's ``plot(ax=None, **kwargs)`` draws on ``ax`` (new axes when None: one, or the
panels the figure needs), passes ``kwargs`` on to its main series, gives the axes a title and
labels, and returns the axes it drew on.  :func:`style` gives series ``i`` a colour, a line style
and a marker that no other of the first 40 series shares, so a figure with more than ten series
stays readable in print.  matplotlib is imported only when something is drawn.
"""

from __future__ import annotations

from typing import Any

__all__ = ["LINESTYLES", "MARKERS", "file_figure", "new_axes", "style"]

#: Markers, one per colour of matplotlib's ten-colour cycle.
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">")
#: Line styles: the next ten series after the first ten repeat the colours with the next style.
LINESTYLES = ("-", "--", "-.", ":")


def style(i: int) -> dict[str, Any]:
    """``color``, ``linestyle`` and ``marker`` of series ``i``: distinct for the first 40 series.

    Parameters
    ----------
    i : int
        The series' index.

    Returns
    -------
    dict
        Keywords for ``Axes.plot``.

    Examples
    --------
    >>> style(0), style(10)["linestyle"]
    ({'color': 'C0', 'linestyle': '-', 'marker': 'o'}, '--')
    """
    # The marker moves on with the line style every ten series, so that markers alone (a scatter of
    # methods) are distinct too: series i and i + 10 share a colour but not a marker.
    k = i // 10
    return {
        "color": f"C{i % 10}",
        "linestyle": LINESTYLES[k % len(LINESTYLES)],
        "marker": MARKERS[(i % 10 + 3 * k) % len(MARKERS)],
    }


def new_axes(ax: Any, nrows: int = 1, ncols: int = 1, **figure: Any) -> Any:
    """``ax`` when given, else new axes (an array of them for several panels) from ``plt.subplots``.

    Parameters
    ----------
    ax : Axes, array of Axes, or None
        What the caller gave.
    nrows, ncols : int
        Panels to make when ``ax`` is None.
    **figure
        ``plt.subplots`` keywords (``figsize``, ``sharex``, ...).

    Returns
    -------
    Axes or ndarray of Axes
        ``ax``, or the new axes.
    """
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, out = plt.subplots(nrows, ncols, **figure)
    return out


def file_figure(nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float], **kw: Any) -> tuple[Any, Any]:
    """``(figure, axes)`` for a figure that is only written to a file.

    No pyplot and no backend change, so a notebook's inline backend (or an application's) is left
    alone; ``kw`` go to ``Figure.subplots``.

    Parameters
    ----------
    nrows, ncols : int
        Panels.
    figsize : tuple of float
        Inches.

    Returns
    -------
    tuple
        The ``Figure`` and its axes.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **kw)
