"""Perturbed closed loops: the members of a plant population.

A design is made on a nominal model and runs on drives that differ from it
(paper Section VII).  :func:`loop_gain` is the elementary perturbation of a
unity-feedback loop: the open-loop gain ``L`` scaled by ``k`` gives

``H_k = k L / (1 + k L) = k H / (1 + (k - 1) H)``   with ``H = L / (1 + L)``,

i.e. ``num_k = k num`` and ``den_k = den + (k - 1) num``.  ``H_k(1) = 1``
whenever ``H(1) = 1``, so a DC-normalized loop stays normalized.

Populations are data (:class:`LoopGainPopulation`,
:class:`ResonancePopulation`, :class:`ModelListPopulation`): member ``i`` is
drawn from ``numpy.random.SeedSequence(seed, spawn_key=(i,))`` alone (the
``i``-th child of ``SeedSequence(seed).spawn``), so it is the same on any
machine, in any order and with any number of workers.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .checks import is_int, is_real
from .errors import InputError, OptseekError
from .systems import System, as_system

__all__ = [
    "POPULATIONS",
    "LoopGainPopulation",
    "Member",
    "ModelListPopulation",
    "Population",
    "ResonancePopulation",
    "loop_gain",
    "member_rng",
]


def loop_gain(system: Any, k: float) -> System:
    """The closed loop ``H_k = k H / (1 + (k - 1) H)`` of a loop whose gain is scaled by ``k``.

    Parameters
    ----------
    system : System or anything :func:`~optseek.as_system` takes
        The nominal closed loop ``H`` (unity feedback).
    k : float
        Loop-gain factor, ``k > 0`` (``1`` is the nominal loop).

    Raises
    ------
    InputError
        For a non-positive or non-finite ``k``.
    UnstableSystemError
        Not raised here: the perturbed loop may be unstable, which callers
        check (``H_k.require_stable()``).

    Examples
    --------
    >>> H = System([0.5], [1.0, -0.5], dt=1.0)
    >>> loop_gain(H, 2.0).dc_gain
    1.0
    """
    if not is_real(k) or not np.isfinite(k) or k <= 0:
        raise InputError(f"the loop-gain factor k must be a positive number, got {k!r}")
    H = as_system(system)
    k = float(k)
    num = k * H.num
    pad = np.zeros(len(H.den) - len(H.num))
    den = H.den + (k - 1.0) * np.concatenate([pad, H.num])
    return System(num, den, H.dt, name=f"{H.name}*k={k:g}" if H.name else f"k={k:g}")


def member_rng(seed: int, i: int) -> np.random.Generator:
    """The random generator of member ``i``: ``SeedSequence(seed, spawn_key=(i,))``, the ``i``-th spawned child."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))


@dataclass(frozen=True)
class Member:
    """One member of a population: its index, its parameters and its closed loop (``system``) and plant loop."""

    index: int
    params: dict[str, float]
    system: System
    loop: Any = None  # the Loop (plant and nominal compensator) when the population perturbs a plant


@dataclass(frozen=True)
class Population:
    """Base of the populations: ``count`` members drawn deterministically from ``seed``."""

    count: int = 100
    seed: int = 0
    #: the member parameters written as columns of a study's results table
    columns: tuple[str, ...] = field(default=(), init=False, repr=False)

    def __post_init__(self) -> None:
        if not is_int(self.count) or self.count < 1:
            raise InputError(f"population.count must be a positive integer, got {self.count!r}")
        if not is_int(self.seed) or self.seed < 0:
            raise InputError(f"population.seed must be a non-negative integer, got {self.seed!r}")

    def member(self, nominal: Any, i: int) -> Member:
        """Member ``i`` (``0 <= i < count``) around the nominal problem ``nominal``."""
        raise NotImplementedError

    def members(self, nominal: Any, indices: Any = None) -> list[Member]:
        """The members at ``indices`` (default: all)."""
        idx = range(self.count) if indices is None else indices
        return [self.member(nominal, int(i)) for i in idx]

    def _check_index(self, i: int) -> None:
        if not 0 <= i < self.count:
            raise InputError(f"member index {i} is outside the population (0 .. {self.count - 1})")


def _range(name: str, low: Any, high: Any, *, positive: bool = True) -> tuple[float, float]:
    for what, v in (("low", low), ("high", high)):
        if not is_real(v) or not np.isfinite(v) or (positive and v <= 0):
            raise InputError(f"population.{name}{what} must be a {'positive ' if positive else ''}number, got {v!r}")
    if low > high:
        raise InputError(f"population.{name}low = {low} exceeds {name}high = {high}")
    return float(low), float(high)


@dataclass(frozen=True)
class LoopGainPopulation(Population):
    """Loop-gain scaling of the nominal closed loop: ``H_k`` with ``k`` uniform in ``[low, high]``.

    Member 0 is not the nominal loop: every member is drawn.  Its parameter is ``gain`` (``k``).
    For a problem with a :class:`~optseek.loops.Loop`, the plant is scaled (the same closed loop).
    """

    low: float = 0.85
    high: float = 1.15
    columns: tuple[str, ...] = field(default=("gain",), init=False, repr=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        _range("", self.low, self.high)

    def member(self, nominal: Any, i: int) -> Member:
        """Member ``i``: ``H_k`` with ``k = low + (high - low) U``, ``U`` from the member's generator."""
        self._check_index(i)
        k = float(self.low + (self.high - self.low) * member_rng(self.seed, i).random())
        H = nominal.system if hasattr(nominal, "system") else as_system(nominal)
        loop = getattr(nominal, "loop", None)
        if loop is not None:
            try:
                loop = dataclasses.replace(loop, plant=System(k * loop.plant.num, loop.plant.den, loop.plant.dt))
            except OptseekError:  # the scaled loop is unstable: the member stays, with no Loop to run
                loop = None
        return Member(i, {"gain": k}, loop_gain(H, k), loop)


@dataclass(frozen=True)
class ResonancePopulation(Population):
    """The IEEJ HDD plant with its mechanical modes perturbed, closed by the nominal compensator.

    Each mode ``i`` of :class:`~optseek.hdd.HDDPlantParams` gets its frequency scaled by a factor
    uniform in ``1 +- freq_spread``, its damping by a log-uniform factor in ``[1/damping_ratio,
    damping_ratio]`` and its modal gain by ``1 +- gain_spread``.  The defaults (+-5 %, x/÷1.5,
    +-10 %) are our choice: drive-to-drive and thermal spreads of suspension modes of a few per
    cent in frequency, damping known to within a factor of about two, modal gains to about ten per
    cent.  The compensator stays the nominal one (a drive's firmware is the same on every drive);
    the member's closed loop is therefore not normalized to unity DC gain unless the integrator
    makes it so (it does for the shipped compensator).
    """

    freq_spread: float = 0.05
    damping_ratio: float = 1.5
    gain_spread: float = 0.10
    columns: tuple[str, ...] = field(default=(), init=False, repr=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        for name, v, lo, hi in (
            ("freq_spread", self.freq_spread, 0.0, 0.5),
            ("damping_ratio", self.damping_ratio, 1.0, 10.0),
            ("gain_spread", self.gain_spread, 0.0, 0.9),
        ):
            if not is_real(v) or not lo <= v <= hi:
                raise InputError(f"population.{name} must be a number in [{lo}, {hi}], got {v!r}")

    def member(self, nominal: Any, i: int) -> Member:
        """Member ``i``: the perturbed plant closed by the nominal problem's compensator."""
        from .hdd import HDDPlantParams, hdd_plant
        from .loops import Loop

        self._check_index(i)
        loop = getattr(nominal, "loop", None)
        if loop is None:
            raise InputError("a resonance population needs a problem with a [loop] (e.g. ieej_hdd)")
        base = getattr(nominal, "plant_params", None) or HDDPlantParams()
        rng = member_rng(self.seed, i)
        m = len(base.freqs_hz)
        f = rng.uniform(1 - self.freq_spread, 1 + self.freq_spread, m)
        z = np.exp(rng.uniform(-np.log(self.damping_ratio), np.log(self.damping_ratio), m))
        g = rng.uniform(1 - self.gain_spread, 1 + self.gain_spread, m)
        params = dataclasses.replace(
            base,
            freqs_hz=tuple(float(a * b) for a, b in zip(base.freqs_hz, f, strict=True)),
            damping=tuple(float(a * b) for a, b in zip(base.damping, z, strict=True)),
            gains=tuple(float(a * b) for a, b in zip(base.gains, g, strict=True)),
        )
        member_loop = Loop(hdd_plant(params), loop.compensator, name=f"ieej_hdd member {i}")
        values = {f"freq_{j}": float(f[j]) for j in range(m)} | {f"damping_{j}": float(z[j]) for j in range(m)}
        values |= {f"gain_{j}": float(g[j]) for j in range(m)}
        return Member(i, values, member_loop.closed_loop, member_loop)


@dataclass(frozen=True)
class ModelListPopulation(Population):
    """An explicit list of closed loops from a TOML file: ``[[models]]`` tables with ``num``, ``den``, ``dt``.

    ``count`` and ``seed`` are set from the file (``seed`` is unused: the members are given).
    """

    path: str = ""
    models: tuple[System, ...] = field(default=(), repr=False)

    def __post_init__(self) -> None:
        if not self.models:
            object.__setattr__(self, "models", _read_models(self.path))
        object.__setattr__(self, "count", len(self.models))
        super().__post_init__()

    def member(self, nominal: Any, i: int) -> Member:
        """Member ``i``: the ``i``-th model of the file."""
        self._check_index(i)
        return Member(i, {}, self.models[i])


def _read_models(path: str) -> tuple[System, ...]:
    try:
        data = tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise InputError(f"population.path: cannot read the model list {path!r}: {e}") from None
    models = data.get("models")
    if not isinstance(models, list) or not models:
        raise InputError(f"population.path: {path!r} needs [[models]] tables with num, den and dt")
    out = []
    for j, m in enumerate(models):
        if not isinstance(m, dict) or not {"num", "den", "dt"} <= set(m):
            raise InputError(f"population.path: model {j} of {path!r} needs num, den and dt")
        out.append(System(m["num"], m["den"], m["dt"], name=str(m.get("name", f"model {j}"))))
    return tuple(out)


#: Population kind (a study spec's ``[population] kind``) -> class.
POPULATIONS: dict[str, type[Population]] = {
    "loop_gain": LoopGainPopulation,
    "resonance": ResonancePopulation,
    "models": ModelListPopulation,
}
