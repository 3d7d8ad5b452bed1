"""optseek's defaults in one documented place: solver time limits and the tail-proof window.

In the manner of python-control's ``config.defaults``: :data:`defaults` maps a dotted name to
the value a function uses when its keyword is not given (``None``), read at call time, so a
change reaches every later call::

    >>> import optseek
    >>> optseek.defaults.set_defaults("programs", time_limit=120.0)
    >>> optseek.defaults.get("programs.time_limit")
    120.0
    >>> optseek.defaults.reset_defaults()
    >>> optseek.defaults.get("programs.time_limit")
    30.0

A keyword given in a call always wins (``min_settle_time(H, time_limit=5)``).  The
tolerances stay named constants beside the code they belong to (``optseek.systems.UNIT_CIRCLE_TOL``,
``optseek.simulation.ROUTE_RTOL``, ...): a tolerance is part of a proof, not a preference.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from .checks import is_int, is_real
from .errors import InputError

__all__ = ["FACTORY", "Default", "defaults", "describe", "get", "reset_defaults", "set_defaults"]


@dataclass(frozen=True)
class Default:
    """One default: its factory value, what it bounds, and its unit.

    Attributes
    ----------
    value : float
        The factory value.
    doc : str
        What it bounds.
    unit : str
        Its unit (seconds).
    low, cap : float or None
        The smallest and largest values the functions that read it accept (``None``: any positive one).
    """

    value: float | int
    doc: str
    unit: str = "s"
    low: float | None = None
    cap: float | None = None


#: Name -> factory default.
FACTORY: dict[str, Default] = {
    "programs.time_limit": Default(30.0, "one settle-program solver call; past it the fallback decides"),
    "programs.certify_time_limit": Default(
        10.0, "the robust program's final certificate over the whole design set (never above time_limit)"
    ),
    "fixed_order.lp_time_limit": Default(30.0, "one fixed-denominator LP (HiGHS, then its fallback)"),
    "fixed_order.nlp_time_limit": Default(60.0, "one fixed-order NLP solve (IPOPT's wall time)"),
    "inverses.hinf_time_limit": Default(60.0, "the H-infinity model-matching SOCP (Clarabel)"),
    "simulation.max_window": Default(
        1 << 15,
        "the longest window a tail proof may take before the settle time is refused",
        unit="samples",
        low=16,
        cap=1 << 20,  # a window is simulated sample by sample, twice
    ),
}

#: Name -> the value in force (change it with :func:`set_defaults`, or by assignment).
defaults: dict[str, Any] = {name: d.value for name, d in FACTORY.items()}


def get(name: str) -> Any:
    """The default in force for ``name``, checked (a positive, finite number).

    Parameters
    ----------
    name : str
        A key of :data:`FACTORY`, e.g. ``"programs.time_limit"``.

    Returns
    -------
    float or int
        The value in force (an integer for a count of samples).

    Raises
    ------
    InputError
        For an unknown name (the message lists the known ones) or a value set to something
        that is not a positive number.
    """
    if name not in FACTORY:
        raise InputError(f"unknown default {name!r}; known: {', '.join(FACTORY)}")
    v = defaults.get(name, FACTORY[name].value)
    whole = isinstance(FACTORY[name].value, int)  # a count of samples: an integer, like its factory value
    d = FACTORY[name]
    if isinstance(v, bool) or not (is_int(v) if whole else is_real(v)) or not 0 < v < float("inf"):
        kind = "positive integer" if whole else "positive number"
        raise InputError(
            f"optseek.defaults[{name!r}] = {v!r} is not a {kind} of {d.unit}; "
            f"set a {kind} or call optseek.defaults.reset_defaults()"
        )
    if (d.low is not None and v < d.low) or (d.cap is not None and v > d.cap):
        span = f"{d.low or 0:.15g} .. {d.cap or float('inf'):.15g}"
        raise InputError(
            f"optseek.defaults[{name!r}] = {v!r} {d.unit} lies outside {span}; set a value within or call "
            "optseek.defaults.reset_defaults()"
        )
    return int(v) if whole else float(v)


def set_defaults(module: str, **values: float) -> None:
    """Set the defaults ``module.KEY`` from the keywords, e.g. ``set_defaults("programs", time_limit=60)``.

    Parameters
    ----------
    module : str
        The key's prefix (``"programs"``, ``"fixed_order"``, ``"inverses"``).
    **values : float
        The keys under it and their new values.

    Raises
    ------
    InputError
        For an unknown name or a value that is not a positive number (nothing is changed then).
    """
    new = {f"{module}.{k}": v for k, v in values.items()}
    before = dict(defaults)
    defaults.update(new)
    try:
        for name in new:
            get(name)
    except InputError:
        defaults.clear()
        defaults.update(before)
        raise


def reset_defaults() -> None:
    """Every default back to its factory value."""
    defaults.clear()
    defaults.update({name: d.value for name, d in FACTORY.items()})


def describe() -> Iterator[str]:
    """One line per default: name, value in force, factory value and what it bounds.

    Yields
    ------
    str
        ``name = value s (factory ...): what it bounds``.
    """
    for name, d in FACTORY.items():
        yield f"{name} = {defaults.get(name)!r} {d.unit} (factory {d.value!r}): {d.doc}"
