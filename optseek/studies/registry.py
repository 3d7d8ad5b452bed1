"""The study methods beside the closed-form inverses: each declares its options, its check and its tasks.

A ``[[methods]]`` entry of a study spec names a closed-form inverse
(:data:`optseek.inverses.METHODS`, designed on the nominal model and evaluated
on every member in one batch) or a method registered here.  A registered
method declares

* ``options``: the option names a spec may give it, with their types
  (``required`` names those it cannot run without, with a hint);
* ``check``: what is checked when the study is created, before any work
  starts (the functions the method calls check their own arguments);
* ``tasks``: the tasks of one spec entry (a task is a chunk of members, run by a
  worker from the spec alone);
* ``run``: how a worker turns one task into rows (``(rows, info)``; ``info``
  goes into the study's metadata).

``min_ks`` (the settle program, per member or robust) and ``fixed_order`` (one
low-order filter for the population) are registered by :mod:`.methods`.  A
method of your own is one :func:`register_study_method` call in a module that
is imported before the study runs (and on every worker: a Dask worker must be
able to import it); see the "Extending optseek" page of the docs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError
from ..inverses import METHODS

__all__ = ["STUDY_METHODS", "StudyMethod", "register_study_method"]


def _no_check(options: Mapping[str, Any], problem: Any, spec: Any) -> None:
    """Nothing to check beyond the option types."""


@dataclass(frozen=True)
class StudyMethod:
    """A study method: its options, its check at create time, its tasks and how a worker runs one.

    Parameters
    ----------
    name : str
        What a spec's ``[[methods]] name`` says.
    options : mapping of str to type or tuple of types
        The options a spec entry may give, and their types (``bool`` is not an ``int`` here).
    tasks : callable
        ``tasks(spec, j) -> list[Task]``: the tasks of the spec's method ``j``
        (:class:`optseek.studies.rows.Task` with ``method=j``).
    run : callable
        ``run(prepared, task) -> (rows, info)``: the rows of one task
        (:func:`optseek.studies.rows.row` builds one) and a JSON-able dict for the metadata.
    per_d : bool
        True when the method writes one row per member and ``d`` (a filter evaluated at every
        trajectory); False for one row per member with ``d`` null (an input designed per member).
    required : mapping of str to str
        Options the method cannot run without, each with the hint its error message gives.
    check : callable
        ``check(options, problem, spec)``: raises :class:`~optseek.OptseekError` for values the
        method cannot run with; called when the study is created.
    architectures : tuple of str, optional
        The feedforward architectures the method supports (None: all), with ``architecture_hint``
        saying why in the message.
    """

    name: str
    options: Mapping[str, type | tuple[type, ...]]
    tasks: Callable[[Any, int], list[Any]]
    run: Callable[[Any, Any], tuple[list[dict[str, Any]], dict[str, Any]]]
    per_d: bool = False
    required: Mapping[str, str] = field(default_factory=dict)
    check: Callable[[Mapping[str, Any], Any, Any], None] = _no_check
    architectures: tuple[str, ...] | None = None
    architecture_hint: str = ""


#: Study method name -> its declaration (the closed-form inverses are in :data:`optseek.inverses.METHODS`).
STUDY_METHODS: dict[str, StudyMethod] = {}


def register_study_method(method: StudyMethod, *, replace: bool = False) -> StudyMethod:
    """Add ``method`` to :data:`STUDY_METHODS` so that study specs may name it; returns it.

    Parameters
    ----------
    method : StudyMethod
        The declaration.
    replace : bool
        Allow replacing a registered method of the same name (default False: a clash is an error).

    Returns
    -------
    StudyMethod
        ``method``.

    Raises
    ------
    InputError
        For a declaration that is not a :class:`StudyMethod`, a name that is not an identifier, a
        name a closed-form inverse already has, or a registered name without ``replace=True``.
    """
    if not isinstance(method, StudyMethod):
        raise InputError(f"register_study_method takes a StudyMethod, got {type(method).__name__}")
    if not isinstance(method.name, str) or not method.name.isidentifier():
        raise InputError(f"a study method's name must be an identifier like 'my_method', got {method.name!r}")
    if method.name in METHODS:
        raise InputError(f"{method.name!r} is a closed-form inverse (optseek.inverses.METHODS); choose another name")
    if method.name in STUDY_METHODS and not replace:
        raise InputError(f"study method {method.name!r} is registered already; pass replace=True to replace it")
    STUDY_METHODS[method.name] = method
    return method
