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

from .errors import InputError
from .hdd_populations import ResonancePopulation, SpreadPopulation
from .population import LoopGainPopulation, ModelListPopulation, Population

__all__ = ["POPULATIONS", "kind_of", "register_population"]

#: Population kind (a study spec's ``[population] kind``) -> class.
POPULATIONS: dict[str, type[Population]] = {
    "loop_gain": LoopGainPopulation,
    "resonance": ResonancePopulation,
    "spread": SpreadPopulation,
    "models": ModelListPopulation,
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
