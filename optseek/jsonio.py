"""Strict JSON: every document optseek writes parses in any JSON reader.

``NaN`` and ``Infinity`` are not JSON.  Results replace non-finite numbers by
``null`` where they build their dicts (with a field saying why), and
:func:`dumps` refuses anything that slipped through (``allow_nan=False``),
so a defect shows as an error instead of an unreadable file.
"""

from __future__ import annotations

import json
import math
from typing import Any

__all__ = ["dumps", "finite_or_none"]


def finite_or_none(x: float | None) -> float | None:
    """``x`` as a float, or ``None`` when it is ``None``, NaN or infinite.

    Parameters
    ----------
    x : float or None
        A number.

    Returns
    -------
    float or None
        ``float(x)``, or None.
    """
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def dumps(obj: Any, **kw: Any) -> str:
    """``json.dumps`` with ``allow_nan=False`` and two-space indents.

    Parameters
    ----------
    obj : object
        Plain JSON data (a result's ``to_dict()``).
    **kw
        Further ``json.dumps`` keywords.

    Returns
    -------
    str
        Strict JSON.

    Raises
    ------
    ValueError
        For a NaN or an infinity (results write ``null`` for them, with a field saying why).
    """
    kw.setdefault("indent", 2)
    return json.dumps(obj, allow_nan=False, **kw)
