"""What a design study asks, as data: the TOML format users script against, and the same as Python.

A spec names a problem, a population of plants, a trajectory family and the
methods to run.  Designs are made on the nominal model (``design =
"nominal"``) and run on every member.  Everything is checked before any work
starts, and every message names the field::

    name = "stw-gain"
    problem = "stw"                  # a shipped name or a path
    design = "nominal"
    architecture = "ffcli"           # or "ffpi" / "ffmpi": plant inverses, the member's plant inside the loop
    intersample = 16                 # optional: each row's k_s also proved for every instant (column ks_between),
                                     # points per period; needs members that carry their continuous plants
    [population]
    kind = "loop_gain"               # H_k = k H / (1 + (k - 1) H), k uniform in [low, high]
    low = 0.85
    high = 1.15
    count = 1000
    seed = 7
    [trajectories]
    d = [1, 2, 3, 5, 8, 13, 21, 34, 50]
    [[methods]]
    name = "zero_order"
    [[methods]]
    name = "taylor"
    order = 2
    [[methods]]
    name = "min_ks"                  # the settle program: per member, or robust = true for one input for all
    r_max = 2.0
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..architectures import ARCHITECTURES
from ..checks import is_int, is_real
from ..errors import InputError, OptseekError
from ..intersample import DEFAULT_POINTS
from ..inverses import METHODS
from ..population import ModelListPopulation, Population
from ..population_kinds import kind_of, population_from_table
from ..population_kinds import load_population as _load_population
from ..tomlio import read_toml
from ..trajectories import MAX_D
from .registry import STUDY_METHODS

__all__ = [
    "DESIGNS",
    "FIXED_ORDER_OPTIONS",
    "PROGRAM_OPTIONS",
    "MethodSpec",
    "StudyError",
    "StudySpec",
    "load_population",
    "load_spec",
]

#: Where the closed-form inverses are designed.
DESIGNS = ("nominal",)
#: Options of the settle-program method ``min_ks`` and their types.
PROGRAM_OPTIONS: dict[str, type | tuple[type, ...]] = {
    "r_max": (int, float),
    "slew_max": (int, float),
    "horizon": int,
    "objective": str,
    "band_margin": (int, float),
    "rest": str,
    "robust": bool,
    "design_members": int,
    "max_rounds": int,
}
#: Options of the fixed-order robust inverse ``fixed_order`` (:func:`optseek.fixed_order.design_inverse`);
#: ``order`` is required, ``d`` defaults to the first trajectory.
FIXED_ORDER_OPTIONS: dict[str, type | tuple[type, ...]] = {
    "order": int,
    "kp": int,
    "d": (int, list),
    "r_max": (int, float),
    "method": str,
    "rho": float,
    "design_members": int,
    "max_rounds": int,
}
_TOP = {
    "name", "problem", "design", "architecture", "band", "chunk", "population", "trajectories", "methods",
    "intersample",
}  # fmt: skip


class StudyError(InputError):
    """A malformed study specification or study directory (the message names the field)."""


@dataclass(frozen=True)
class MethodSpec:
    """One method of a study: a closed-form inverse with its options, or the settle program ``min_ks``.

    Attributes
    ----------
    name : str
        A closed-form inverse (:data:`optseek.inverses.METHODS`) or a registered study method
        (:data:`optseek.studies.STUDY_METHODS`).
    options : dict
        Its options, checked when the spec is read.
    """

    name: str
    options: dict[str, Any] = field(default_factory=dict)

    @property
    def is_program(self) -> bool:
        """True for the settle program ``min_ks`` (kept for scripts; the registry decides what runs)."""
        return self.name == "min_ks"

    @property
    def is_fixed_order(self) -> bool:
        """True for the fixed-order robust inverse ``fixed_order`` (kept for scripts, as ``is_program``)."""
        return self.name == "fixed_order"

    @property
    def is_closed_form(self) -> bool:
        """True for a closed-form inverse designed on the nominal model (else a registered study method)."""
        return self.name in METHODS

    @property
    def params(self) -> str:
        """The options as canonical JSON text (the store's ``params`` column)."""
        return json.dumps(self.options, sort_keys=True)

    @property
    def label(self) -> str:
        """The method with its options, e.g. ``taylor(order=2)`` (two entries of one method differ here)."""
        if not self.options:
            return self.name
        return self.name + "(" + ", ".join(f"{k}={v}" for k, v in sorted(self.options.items())) + ")"


@dataclass(frozen=True)
class StudySpec:
    """A design study (see the module docstring).  ``StudySpec.from_dict`` checks a parsed TOML table.

    Attributes
    ----------
    name, problem : str
        The study's name and its problem (a shipped name or a path).
    population : Population
        The plants every method runs on.
    d : tuple of int
        The bang-bang trajectories.
    methods : tuple of MethodSpec
        The methods, in the spec's order (their index is the store's ``j``).
    design, architecture : str
        Where the closed-form inverses are designed, and the feedforward architecture.
    band : float or None
        The band half-width (None: the problem's).
    chunk : int
        Members per task.
    intersample : int
        Grid points per period of each row's settle time for every instant (column ``ks_between``,
        :func:`~optseek.intersample.settle_between`; a ``min_ks`` row's is the member's own minimum for
        every instant, :func:`~optseek.programs.min_settle_time` on its continuous plant); 0 (default): at
        the samples only.
    """

    name: str
    problem: str
    population: Population
    d: tuple[int, ...]
    methods: tuple[MethodSpec, ...]
    design: str = "nominal"
    architecture: str = "ffcli"
    band: float | None = None
    chunk: int = 50
    intersample: int = 0
    raw: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> StudySpec:
        """Check and build a spec from a parsed TOML table (raises :class:`StudyError` naming the field)."""
        if not isinstance(data, dict):
            raise StudyError("a study spec must be a table (TOML document or dict)")
        unknown = sorted(set(data) - _TOP)
        if unknown:
            raise StudyError(f"unknown key {unknown[0]!r} in the study spec; allowed: {', '.join(sorted(_TOP))}")
        name = _str(data, "name", "study")
        problem = _str(data, "problem", None)
        design = _str(data, "design", "nominal")
        if design not in DESIGNS:
            raise StudyError(f"design: {design!r} is not supported; choose one of {', '.join(DESIGNS)}")
        architecture = _str(data, "architecture", "ffcli")
        if architecture not in ARCHITECTURES:
            raise StudyError(f"architecture must be one of {', '.join(ARCHITECTURES)}, got {architecture!r}")
        band = data.get("band")
        if band is not None and (not is_real(band) or not 0 < band < 1):
            raise StudyError(f"band must be a half-width fraction in (0, 1), got {band!r}")
        chunk = data.get("chunk", 50)
        if not is_int(chunk) or chunk < 1:
            raise StudyError(f"chunk must be a positive integer (members per task), got {chunk!r}")
        population = _population(data.get("population"))
        d = _trajectories(data.get("trajectories"))
        methods = _methods(data.get("methods"))
        for m in methods:
            entry = STUDY_METHODS.get(m.name)
            if entry is not None and entry.architectures is not None and architecture not in entry.architectures:
                only = " or ".join(repr(a) for a in entry.architectures)
                raise StudyError(
                    f"{m.name} {entry.architecture_hint}: it runs with architecture = {only} only, not {architecture!r}"
                )
        if architecture != "ffcli" and isinstance(population, ModelListPopulation):
            raise StudyError(
                f"architecture = {architecture!r} needs plants in a loop; a models population lists closed loops"
            )
        inter = data.get("intersample", False)
        if inter is True:
            inter = DEFAULT_POINTS
        elif inter is False:
            inter = 0
        elif not is_int(inter) or not 2 <= inter <= 256:
            raise StudyError(
                f"intersample must be true, false or the grid points per sample period in [2, 256], got {inter!r}"
            )
        return cls(name, problem, population, d, methods, design, architecture, band, int(chunk), int(inter), raw=data)

    def to_dict(self) -> dict[str, Any]:
        """The spec as a TOML-shaped dict (what :meth:`from_dict` reads back)."""
        pop = {"kind": kind_of(self.population)} | self.population.to_table()
        out: dict[str, Any] = {
            "name": self.name,
            "problem": self.problem,
            "design": self.design,
            "architecture": self.architecture,
            "chunk": self.chunk,
            "population": pop,
            "trajectories": {"d": list(self.d)},
            "methods": [{"name": m.name} | m.options for m in self.methods],
        }
        if self.band is not None:
            out["band"] = self.band
        if self.intersample:  # only when set: a spec without it keeps the dict (and the fingerprint) it had
            out["intersample"] = self.intersample
        return out


def load_spec(source: str | Path | dict[str, Any]) -> StudySpec:
    """A checked :class:`StudySpec` from a TOML file path, TOML text or a dict.

    Parameters
    ----------
    source : str, Path or dict
        A spec file's path, TOML text, or the parsed table (the module docstring shows the format).

    Returns
    -------
    StudySpec
        Every field checked, before any work starts.

    Raises
    ------
    StudyError
        For a spec that cannot be read or parsed, or a field that is wrong (the message names it).

    Examples
    --------
    >>> spec = load_spec({"name": "x", "problem": "stw", "population": {"kind": "loop_gain", "count": 10},
    ...                   "trajectories": {"d": [1, 2]}, "methods": [{"name": "zero_order"}]})
    >>> spec.population.count, spec.d, [m.name for m in spec.methods]
    (10, (1, 2), ['zero_order'])
    """
    return StudySpec.from_dict(source if isinstance(source, dict) else _read_toml(source, "study spec"))


def load_population(source: str | Path | dict[str, Any]) -> Population:
    """:func:`optseek.population_kinds.load_population`, its errors as :class:`StudyError` (kept for scripts).

    Parameters
    ----------
    source : str, Path or dict
        As :func:`optseek.population_kinds.load_population`.

    Returns
    -------
    Population
    """
    try:
        return _load_population(source)
    except OptseekError as e:
        raise StudyError(str(e)) from None


def _read_toml(source: str | Path, what: str) -> dict[str, Any]:
    try:
        return read_toml(source, what)
    except InputError as e:
        raise StudyError(str(e)) from None


def _str(data: dict[str, Any], key: str, default: str | None) -> str:
    v = data.get(key, default)
    if v is None:
        raise StudyError(f'{key} is required (e.g. {key} = "stw")')
    if not isinstance(v, str) or not v:
        raise StudyError(f"{key} must be a non-empty string, got {v!r}")
    return v


def _population(table: Any) -> Population:
    try:
        return population_from_table(table)
    except OptseekError as e:  # the study's error type, the population's message
        raise StudyError(str(e)) from None


def _trajectories(table: Any) -> tuple[int, ...]:
    if not isinstance(table, dict) or "d" not in table:
        raise StudyError("[trajectories] is required, with d = [list of bang-bang half-durations]")
    unknown = sorted(set(table) - {"d"})
    if unknown:
        raise StudyError(f"unknown key trajectories.{unknown[0]}; allowed: d")
    d = table["d"]
    if not isinstance(d, list) or not d:
        raise StudyError(f"trajectories.d must be a non-empty list of integers, got {d!r}")
    for v in d:
        if not is_int(v) or not 1 <= v <= MAX_D:
            raise StudyError(f"trajectories.d: every d must be an integer in [1, {MAX_D}], got {v!r}")
    if len(set(d)) != len(d):
        raise StudyError("trajectories.d lists a value twice")
    return tuple(int(v) for v in d)


def _methods(entries: Any) -> tuple[MethodSpec, ...]:

    if not isinstance(entries, list) or not entries:
        raise StudyError('[[methods]] is required: at least one table with name = "zero_order" (or another method)')
    out = []
    for j, m in enumerate(entries):
        if not isinstance(m, dict) or "name" not in m:
            raise StudyError(f"methods[{j}] needs a name")
        name = m["name"]
        opts = {k: v for k, v in m.items() if k != "name"}
        entry = STUDY_METHODS.get(name) if isinstance(name, str) else None
        if entry is not None:
            allowed = entry.options
            for k, v in opts.items():
                if k not in allowed:
                    raise StudyError(
                        f"methods[{j}].{k}: unknown option of {name}; allowed: {', '.join(sorted(allowed))}"
                    )
                if not isinstance(v, allowed[k]) or (allowed[k] is int and isinstance(v, bool)):
                    raise StudyError(f"methods[{j}].{k} has the wrong type: {v!r}")
            for k, hint in entry.required.items():
                if k not in opts:
                    raise StudyError(f"methods[{j}] ({name}) needs {hint}")
        elif name not in METHODS:
            raise StudyError(
                f"methods[{j}].name: unknown method {name!r}; choose one of {', '.join([*METHODS, *STUDY_METHODS])}"
            )
        out.append(MethodSpec(name, opts))
    keys = [(m.name, m.params) for m in out]
    if len(set(keys)) != len(keys):
        raise StudyError("methods: the same method and options are listed twice")
    return tuple(out)
