"""The population kinds a study spec's ``[population]`` table may name, and how a new one is added.

A kind is a frozen dataclass subclass of :class:`~optseek.population.Population`:

* its fields are the table's keys (``kind`` aside; :attr:`~optseek.population.Population.table_skip`
  names fields a table does not give), and its ``__post_init__`` checks them, with
  messages that name the key;
* :attr:`~optseek.population.Population.uncertainty` is the set it claims to cover;
* :meth:`~optseek.population.Population.draw` draws member ``i``'s parameters and
  :meth:`~optseek.population.Population.build` builds the member at a point.

:func:`register_population` adds it under a name; ``load_population`` and study specs then
read it from TOML, and every design and verification takes it like the shipped kinds.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from .checks import is_int
from .errors import InputError
from .extra_pole import ExtraPolePopulation
from .hdd_populations import ResonancePopulation, SpreadPopulation
from .population import LoopGainPopulation, ModelListPopulation, Population
from .tomlio import read_toml

__all__ = ["POPULATIONS", "kind_of", "load_population", "population_from_table", "register_population"]

#: Population kind (a study spec's ``[population] kind``) -> class.
POPULATIONS: dict[str, type[Population]] = {
    "loop_gain": LoopGainPopulation,
    "resonance": ResonancePopulation,
    "spread": SpreadPopulation,
    "models": ModelListPopulation,
    "extra_pole": ExtraPolePopulation,
}


def register_population(kind: str, cls: type[Population], *, replace: bool = False) -> type[Population]:
    """Let study specs and population files name ``cls`` as ``kind``; returns ``cls``.

    Parameters
    ----------
    kind : str
        The name a ``[population]`` table's ``kind`` gives.
    cls : type
        A dataclass subclass of :class:`~optseek.population.Population`.
    replace : bool
        Allow replacing a registered kind (default False: a clash is an error).

    Returns
    -------
    type
        ``cls``.

    Raises
    ------
    InputError
        For a kind that is not an identifier, a class that is not a ``Population``
        dataclass, or a registered kind without ``replace=True``.

    Examples
    --------
    >>> register_population("loop_gain", LoopGainPopulation, replace=True).__name__
    'LoopGainPopulation'
    """
    if not isinstance(kind, str) or not kind.isidentifier():
        raise InputError(f"a population kind must be an identifier like 'my_kind', got {kind!r}")
    if not (isinstance(cls, type) and issubclass(cls, Population) and "__dataclass_fields__" in vars(cls)):
        raise InputError(f"register_population takes a dataclass subclass of Population, got {cls!r}")
    if kind in POPULATIONS and POPULATIONS[kind] is not cls and not replace:
        raise InputError(f"population kind {kind!r} is registered already; pass replace=True to replace it")
    POPULATIONS[kind] = cls
    return cls


def kind_of(population: Population) -> str:
    """The registered kind of ``population`` (its exact class: a spread population is a resonance one too).

    Parameters
    ----------
    population : Population
        A population.

    Returns
    -------
    str
        Its kind, as a ``[population]`` table's ``kind`` names it.

    Raises
    ------
    InputError
        For a population whose class is not registered.
    """
    for kind, cls in POPULATIONS.items():
        if type(population) is cls:
            return kind
    raise InputError(
        f"{type(population).__name__} is not a registered population kind; register it with "
        "optseek.population_kinds.register_population"
    )


def population_from_table(table: Any) -> Population:
    """The population a ``[population]`` table describes (``kind`` and the kind's fields), checked.

    Parameters
    ----------
    table : dict
        ``{"kind": ..., field: value, ...}`` as in a study spec or a population file.

    Returns
    -------
    Population
        An instance of the registered kind.

    Raises
    ------
    InputError
        For a missing table, an unknown kind or key, or a value the kind refuses (its own
        error: ``LimitError`` for a count over the cap, ...).

    Examples
    --------
    >>> population_from_table({"kind": "loop_gain", "low": 0.9, "high": 1.1, "count": 5}).count
    5
    """
    if not isinstance(table, dict):
        raise InputError("[population] is required: a table with kind = " + " | ".join(repr(k) for k in POPULATIONS))
    kind = table.get("kind")
    if not isinstance(kind, str) or kind not in POPULATIONS:
        raise InputError(f"population.kind must be one of {', '.join(POPULATIONS)}, got {kind!r}")
    cls = POPULATIONS[kind]
    allowed = {f.name for f in dataclasses.fields(cls) if f.init} - set(cls.table_skip)
    unknown = sorted(set(table) - allowed - {"kind"})
    if unknown:
        raise InputError(
            f"unknown key population.{unknown[0]} for kind {kind!r}; allowed: {', '.join(sorted(allowed))}"
        )
    for k, v in table.items():
        if k in ("count", "seed") and not is_int(v):
            raise InputError(f"population.{k} must be an integer, got {v!r}")
    try:
        return cls(**{k: v for k, v in table.items() if k != "kind"})
    except TypeError as e:  # a required field of a registered kind left out
        raise InputError(f"population: {e}") from None


def load_population(source: str | Path | dict[str, Any]) -> Population:
    """A checked population from a TOML file (path or text) or dict with a ``[population]`` table.

    The table is the one study specs have (:mod:`optseek.studies.spec`); ``optseek verify``,
    ``optseek design-inverse`` and ``optseek min-ks --population`` read it.

    Parameters
    ----------
    source : str, Path or dict
        A file path, TOML text, or the parsed file.

    Returns
    -------
    Population
        As :func:`population_from_table`.

    Raises
    ------
    InputError
        For a file that cannot be read or parsed, or a table :func:`population_from_table` refuses.

    Examples
    --------
    >>> load_population('[population]\\nkind = "loop_gain"\\ncount = 3\\n').count
    3
    """
    data = source if isinstance(source, dict) else read_toml(source, "population file")
    return population_from_table(data.get("population"))
