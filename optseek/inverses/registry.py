"""The inverse methods by name, each with the options it takes, declared once.

:data:`INVERSE_METHODS` maps a name (what ``optseek inverse METHOD`` and a study
spec's ``[[methods]] name`` say) to an :class:`InverseMethod`: the function that
designs the inverse from a model, and its :class:`Option` s.  The command line
builds its flags from these declarations and checks them with
:func:`method_options`; :data:`optseek.inverses.METHODS` is the same registry as
name -> function.  A method of your own is one :func:`register_inverse` call (see
the "Extending optseek" page of the docs).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

from ..errors import InverseError
from .base import Inverse

__all__ = [
    "INVERSE_METHODS",
    "METHODS",
    "RESERVED_OPTIONS",
    "InverseMethod",
    "Option",
    "method_options",
    "register_inverse",
]

#: How an option is given: a count (an integer >= 0), one of ``choices``, or an on/off flag.
OptionKind = Literal["count", "choice", "flag"]


@dataclass(frozen=True)
class Option:
    """One keyword option of an inverse method.

    Parameters
    ----------
    name : str
        The method function's keyword (``--name`` with dashes on the command line).
    kind : {"count", "choice", "flag"}
        An integer >= 0, one of ``choices``, or a boolean flag (given = True).
    help : str
        What it sets, for ``--help``.
    required : bool
        The method cannot run without it.
    choices : tuple of str
        The values of a ``choice`` option.
    default : object, optional
        The value used when it is not given (None: the function's own default).
    """

    name: str
    kind: OptionKind
    help: str
    required: bool = False
    choices: tuple[str, ...] = ()
    default: Any = None

    @property
    def flag(self) -> str:
        """The command-line flag, e.g. ``--normalize-dc``."""
        return "--" + self.name.replace("_", "-")


@dataclass(frozen=True)
class InverseMethod:
    """A named inverse method: ``function(system, **options) -> Inverse`` and the options it takes.

    Parameters
    ----------
    name : str
        Its name.
    function : callable
        ``function(system, **options)`` returns an :class:`~optseek.inverses.Inverse`.
    options : tuple of Option
        The keyword options it takes (every other keyword is refused).
    summary : str
        One line for listings: the paper's method number and equation.
    design : callable or str, optional
        ``design(system, trajectories, band, **options) -> (Inverse, extra)`` when choosing the
        design needs the trajectories (H-infinity without ``delta`` searches the weights); ``extra``
        is a JSON-able dict the command line adds to its output.  A ``"module:function"`` string
        is imported when first used (a hook that simulates seeks sits above the inverses' layer).
    """

    name: str
    function: Callable[..., Inverse]
    options: tuple[Option, ...] = ()
    summary: str = ""
    design: Callable[..., tuple[Inverse, dict[str, Any]]] | str | None = None

    def design_hook(self) -> Callable[..., tuple[Inverse, dict[str, Any]]] | None:
        """:attr:`design` as a function (a ``"module:function"`` string imported), or None."""
        if self.design is None or callable(self.design):
            return self.design
        module, _, attr = self.design.partition(":")
        hook: Callable[..., tuple[Inverse, dict[str, Any]]] = getattr(importlib.import_module(module), attr)
        return hook

    def option(self, name: str) -> Option | None:
        """The option called ``name``, or None."""
        return next((o for o in self.options if o.name == name), None)


#: Option names the ``optseek inverse`` command uses for itself (a method's option may not take them).
RESERVED_OPTIONS = frozenset({"method", "problem", "raw", "json", "d", "architecture", "max_window", "help"})

#: Method name -> its declaration, in the paper's order.
INVERSE_METHODS: dict[str, InverseMethod] = {}
#: Method name -> its function (the same registry; kept for scripts that call ``METHODS[name](H)``).
METHODS: dict[str, Callable[..., Inverse]] = {}


def register_inverse(method: InverseMethod, *, replace: bool = False) -> InverseMethod:
    """Add ``method`` to the registry (:data:`INVERSE_METHODS` and :data:`METHODS`); returns it.

    Parameters
    ----------
    method : InverseMethod
        The declaration.
    replace : bool
        Allow replacing a registered method (default False: a clash is an error).

    Returns
    -------
    InverseMethod
        ``method``.

    Raises
    ------
    InverseError
        For a declaration that is not an :class:`InverseMethod`, a name that is not an
        identifier, options that are not :class:`Option` s, or a clash without ``replace=True``.
    """
    if not isinstance(method, InverseMethod):
        raise InverseError(f"register_inverse takes an InverseMethod, got {type(method).__name__}")
    if not isinstance(method.name, str) or not method.name.isidentifier():
        raise InverseError(f"an inverse method's name must be an identifier like 'my_inverse', got {method.name!r}")
    if not callable(method.function):
        raise InverseError(f"{method.name}: function must be callable, got {method.function!r}")
    if not all(isinstance(o, Option) for o in method.options):
        raise InverseError(f"{method.name}: options must be Option declarations")
    if method.name in INVERSE_METHODS and not replace:
        raise InverseError(f"inverse method {method.name!r} is registered already; pass replace=True to replace it")
    for o in method.options:
        if not o.name.isidentifier() or o.name in RESERVED_OPTIONS:
            raise InverseError(
                f"{method.name}: option name {o.name!r} must be an identifier and not one of "
                f"{', '.join(sorted(RESERVED_OPTIONS))} (the command uses those)"
            )
        if o.kind not in ("count", "choice", "flag") or (o.kind == "choice") != bool(o.choices):
            raise InverseError(f"{method.name}: option {o.name!r} needs kind count, flag, or choice with choices")
        for other in INVERSE_METHODS.values():  # one flag per name: the same name means the same kind of value
            same = other.option(o.name)
            if other.name != method.name and same is not None and (same.kind, same.choices) != (o.kind, o.choices):
                raise InverseError(
                    f"{method.name}: option {o.name!r} is a {o.kind} here but a {same.kind} of {other.name}; rename it"
                )
    INVERSE_METHODS[method.name] = method
    METHODS[method.name] = method.function
    return method


def method_options(name: str, given: Mapping[str, Any]) -> dict[str, Any]:
    """The keywords of method ``name`` from ``given`` (option name -> value, None or False for not given).

    Every given option must be one the method declares, and every required one given; the
    messages name the command-line flags (``--k0 applies to preact_truncated only, not taylor``).

    Parameters
    ----------
    name : str
        The method.
    given : mapping
        Option name -> value (None or False: not given).

    Returns
    -------
    dict
        The keywords for the method's function, defaults filled in.

    Raises
    ------
    InverseError
        For an unknown method, an option the method does not take, or a required one missing.
    """
    entry = INVERSE_METHODS.get(name) if isinstance(name, str) else None
    if entry is None:
        raise InverseError(f"unknown inverse method {name!r}; choose one of {', '.join(INVERSE_METHODS)}")
    kw: dict[str, Any] = {}
    for opt_name, value in given.items():
        if value is None or value is False:
            continue
        if entry.option(opt_name) is None:
            takers = [m.name for m in INVERSE_METHODS.values() if m.option(opt_name) is not None]
            flag = "--" + opt_name.replace("_", "-")
            raise InverseError(f"{flag} applies to {' and '.join(takers) or 'no method'} only, not {name}")
        kw[opt_name] = value
    for o in entry.options:
        if o.name not in kw:
            if o.required:
                raise InverseError(f"{name} needs {o.flag}")
            if o.default is not None:
                kw[o.name] = o.default
    return kw
