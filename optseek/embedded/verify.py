"""Settle time after quantization: the DSP's loop input verified as any design, against float64.

:func:`check_quantized` re-simulates the quantized design's loop input (every sample as the DSP
computes it, :meth:`~.quantized.FixedPointDesign.as_input`) on the nominal loop and, with a population,
over its members, the uncertainty set's vertices and grid, the adversarial search and the loop-gain
proof where it applies (:func:`optseek.verify_design`), beside the same checks of the float64
design.  :func:`min_bits` finds the shortest word length whose design keeps the float64 ``k_s``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..checks import is_int
from ..errors import InputError, SettleError
from ..inverses.base import Inverse, SequenceInput, sequence_input
from ..members_between import BetweenOnMembers, between_points, verify_between
from ..population import Population
from ..problem import Problem
from ..results import Result
from ..simulation import simulate
from ..trajectories import Trajectory, bang_bang
from ..verification import VerifiedOn, verify_design
from .quantized import FixedPointDesign, quantize, resolve, word_format

__all__ = ["BITS", "MinBits", "QuantizedCheck", "check_quantized", "float_design", "min_bits"]

#: The word lengths :func:`min_bits` searches.
BITS = range(8, 33)


@dataclass(frozen=True, eq=False)
class QuantizedCheck(Result):
    """A quantized design's settle times beside its float64 design's.

    Attributes
    ----------
    implementation : dict
        :meth:`FixedPointDesign.to_dict` (format, structure, bits, ``post_shift``, scaling, ...).
    ks_float, ks_nominal : int or None
        ``k_s`` on the nominal loop in float64 and quantized (``None``: never settles).
    worst_float, worst : int or None
        The worst ``k_s`` over the population in float64 and quantized (``None`` without a
        population, or when a point never settles).
    overflows : int
        Section outputs that saturated or wrapped during the seek (0 for a sound scaling).
    keeps : bool
        Whether the quantized ``k_s`` are no worse than float64's, nominal and worst, at the samples.
    verified, verified_float : VerifiedOn or None
        The population checks (members, vertices, grid, search, proof).
    ks_float_between, ks_nominal_between : int or None
        On a problem with a continuous plant (``ieej_hdd``): ``k_s`` for every instant on the nominal
        loop, float64 and quantized (:func:`~optseek.intersample.settle_between`); ``None`` without a
        plant or when it never settles.
    keeps_between : bool or None
        Whether ``ks_nominal_between`` is no later than ``ks_float_between``, and with a population whose
        members carry their plants ``worst_between`` no later than ``worst_float_between`` (None without a
        plant).
    worst_float_between, worst_between : int or None
        With a population whose members carry continuous plants (an HDD population): the worst ``k_s``
        for every instant over its members, float64 and quantized, proved on each
        (:func:`~optseek.members_between.verify_between`; the members checked, a sample of the set);
        ``None`` otherwise or when a member is not proved.
    between, between_float : BetweenOnMembers or None
        Those proofs, member by member.
    """

    implementation: dict[str, Any]
    ks_float: int | None
    ks_nominal: int | None
    worst_float: int | None
    worst: int | None
    overflows: int
    keeps: bool
    verified: VerifiedOn | None = field(default=None, repr=False)
    verified_float: VerifiedOn | None = field(default=None, repr=False)
    ks_float_between: int | None = None
    ks_nominal_between: int | None = None
    keeps_between: bool | None = None
    worst_float_between: int | None = None
    worst_between: int | None = None
    between: BetweenOnMembers | None = field(default=None, repr=False)
    between_float: BetweenOnMembers | None = field(default=None, repr=False)
    _exclude = frozenset({"verified", "verified_float", "between", "between_float"})


def float_design(problem: Problem, design: Any, d: int | None) -> tuple[Inverse, list[Trajectory]]:
    """The float64 design as an optseek inverse and the trajectories it runs (for an input, a step window).

    Parameters
    ----------
    problem : Problem
        The nominal problem.
    design : Inverse, FilterInput or InputSequence
        The design.
    d : int or None
        A filter's trajectory ``d`` (a ``FilterInput`` carries its own).

    Returns
    -------
    tuple
        ``(inverse, trajectories)``.
    """
    inv, d, seq = resolve(design, d)
    if seq is not None:
        seq_inv = inv if isinstance(inv, SequenceInput) else sequence_input(problem.system, seq[0], r_final=seq[1])
        return seq_inv, [_window(problem)]
    assert d is not None  # resolve() refuses a filter without d
    return inv, [bang_bang(d, final=problem.band.target)]


def _window(problem: Problem) -> Trajectory:
    return Trajectory(np.array([0.0, problem.band.target]))


def _ks(problem: Problem, inv: Inverse, trajs: Sequence[Trajectory], *, between: bool = False) -> int | None:
    """The worst ``k_s`` over ``trajs`` on the nominal loop: at the samples, or with ``between`` for every instant
    on its continuous plant (None without one); None when it never provably settles."""
    if between and problem.sampled is None:
        return None
    target = problem if between else problem.system
    try:
        runs = [
            simulate(target, inv, t, band=problem.band, allow_mismatch=True, intersample=True if between else None)
            for t in trajs
        ]
    except SettleError:  # it never provably settles (a tail that cannot be proved included): no k_s
        return None
    return int(max(r.between.ks if between else r.ks for r in runs))


def check_quantized(
    problem: Problem,
    design: Any,
    fixed: FixedPointDesign,
    population: Population | None = None,
    *,
    d: int | None = None,
    reference: QuantizedCheck | None = None,
    intersample: bool | int | None = None,
    **verify: Any,
) -> QuantizedCheck:
    """``fixed``'s settle times, nominal and over ``population``, beside ``design``'s in float64.

    Parameters
    ----------
    problem : Problem
        The nominal problem.
    design : Inverse, FilterInput or InputSequence
        The float64 design ``fixed`` was quantized from.
    fixed : FixedPointDesign
        Its quantization (:func:`~.quantized.quantize`).
    population : Population, optional
        Drives to verify over (members, vertices, grid, search, the loop-gain proof).
    d : int, optional
        A filter's ``d`` (default: the design's, or ``fixed.d``).
    reference : QuantizedCheck, optional
        An earlier check of the same design, population and options: its float64 results are
        reused (the float64 verification is the same for every format).
    intersample : bool, int or None
        Over ``population``'s members, also prove both designs for every instant (``worst_between``):
        ``None`` (default) when the problem and the members carry continuous plants, ``False`` never,
        ``True`` or the grid points per period to insist.  The nominal loop is proved for every instant
        whenever the problem has a plant.
    **verify
        :func:`optseek.verify_design`'s options (``members``, ``vertices``, ``grid``, ``search``,
        ``certify``).

    Returns
    -------
    QuantizedCheck
    """
    points = None if population is None else between_points(problem, population, intersample)
    inv, trajs = float_design(problem, design, fixed.d if d is None else d)
    q_inv = fixed.as_input(problem.system)
    window = [_window(problem)]
    ks_float = _ks(problem, inv, trajs) if reference is None else reference.ks_float
    ks_q = _ks(problem, q_inv, window)
    _, overflows = fixed.run(int(fixed.hold_at or 0) + 1)
    von = von_f = None
    worst = worst_f = None
    if population is not None:
        if reference is not None and reference.verified_float is not None:
            von_f = reference.verified_float
        else:
            von_f = verify_design(problem, population, inv, trajs, band=problem.band, **verify)
        von = verify_design(problem, population, q_inv, window, band=problem.band, **verify)
        worst, worst_f = von.worst_ks, von_f.worst_ks
    between_f = _ks(problem, inv, trajs, between=True) if reference is None else reference.ks_float_between
    between_q = _ks(problem, q_inv, window, between=True)
    keeps = _no_worse(ks_q, ks_float) and (population is None or _no_worse(worst, worst_f))
    members_f = members_q = None
    if points is not None and population is not None:
        members_f = reference.between_float if reference is not None else None
        if members_f is None or members_f.points != points:
            members_f = verify_between(problem, population, inv, trajs, band=problem.band, points=points)
        members_q = verify_between(problem, population, q_inv, window, band=problem.band, points=points)
    keeps_between = None
    if problem.sampled is not None:
        keeps_between = _no_worse(between_q, between_f) and (
            members_q is None or members_f is None or _no_worse(members_q.worst_ks, members_f.worst_ks)
        )
    return QuantizedCheck(
        fixed.to_dict(), ks_float, ks_q, worst_f, worst, int(overflows), keeps, von, von_f, between_f, between_q,
        keeps_between, None if members_f is None else members_f.worst_ks,
        None if members_q is None else members_q.worst_ks, members_q, members_f,
    )  # fmt: skip


def _no_worse(k: int | None, ref: int | None) -> bool:
    """``k`` no later than ``ref`` (``k`` that never settles keeps nothing; ``ref`` that never does, anything)."""
    if ref is None:
        return True
    return k is not None and k <= ref


@dataclass(frozen=True, eq=False)
class MinBits(Result):
    """The shortest word length that keeps the float64 design's ``k_s``, per structure.

    Attributes
    ----------
    structure : str
        ``"sos"`` or ``"fir"``.
    bits : int or None
        The shortest word length whose design keeps ``k_s`` nominal and worst, with every longer
        one searched keeping it too (``None``: none of :data:`BITS` does).
    ks_float, worst_float : int or None
        The float64 design's ``k_s``, nominal and worst over the population.
    by_bits : dict
        ``bits -> [k_s nominal, worst]`` for every word length searched (worst ``None`` when not
        verified over the population: below the answer, only the nominal loop is checked).
    """

    structure: str
    bits: int | None
    ks_float: int | None
    worst_float: int | None
    by_bits: dict[int, list[int | None]]


def min_bits(
    problem: Problem,
    design: Any,
    population: Population | None = None,
    *,
    structure: str = "sos",
    bits: Sequence[int] = BITS,
    d: int | None = None,
    scaling: str = "l1",
    **verify: Any,
) -> MinBits:
    """The shortest word length (saturating ``q<bits>`` arithmetic, :func:`~.arith.df1_qn`) that keeps ``k_s``.

    Every word length is checked on the nominal loop; over the population, from the longest down to
    the first that loses ``k_s`` (the population's check is the expensive one).

    Parameters
    ----------
    problem : Problem
        The nominal problem.
    design : Inverse, FilterInput or InputSequence
        The float64 design.
    population : Population, optional
        Drives the worst ``k_s`` is taken over.
    structure : {"sos", "fir"}
        The structure.
    bits : sequence of int
        Word lengths searched (4 to 32).
    d : int, optional
        A filter's ``d``.
    scaling : {"l1", "peak"}
        The sections' scaling.
    **verify
        :func:`optseek.verify_design`'s options.

    Returns
    -------
    MinBits
    """
    if structure not in ("sos", "fir"):
        raise InputError(f"min_bits searches the sos and fir structures, not {structure!r}")
    if isinstance(bits, (str, bytes)) or not hasattr(bits, "__iter__"):
        raise InputError(f"bits must be a sequence of word lengths (4 to 32), got {bits!r}")
    given = list(bits)
    if not given or not all(is_int(v) for v in given):
        raise InputError(f"bits must be a non-empty sequence of integer word lengths from 4 to 32, got {given!r}")
    words = sorted({int(v) for v in given}, reverse=True)
    formats = {b: word_format(b) for b in words}  # names each word length; an out-of-range one is refused here
    inv, trajs = float_design(problem, design, d)
    ks_f = _ks(problem, inv, trajs)
    worst_f = None
    if population is not None:
        worst_f = verify_design(problem, population, inv, trajs, band=problem.band, **verify).worst_ks
    window = [_window(problem)]
    table: dict[int, list[int | None]] = {}
    best, verifying = None, True
    # From the longest word down: the answer is the last length before the first that loses k_s, so the
    # population (the expensive check) is verified only down to there; shorter words get the nominal check.
    for b in words:
        try:
            # a genuine b-bit word: "q15"/"q31" would be the 16- and 32-bit CMSIS formats
            q_inv = quantize(design, format=formats[b], structure=structure, d=d, scaling=scaling).as_input(
                problem.system
            )
        except InputError:
            table[b], verifying = [None, None], False
            continue
        ks_q = _ks(problem, q_inv, window)
        worst = None
        if verifying and _no_worse(ks_q, ks_f) and population is not None:
            worst = verify_design(problem, population, q_inv, window, band=problem.band, **verify).worst_ks
        table[b] = [ks_q, worst]
        if verifying and _no_worse(ks_q, ks_f) and (population is None or _no_worse(worst, worst_f)):
            best = b
        else:
            verifying = False
    return MinBits(structure, best, ks_f, worst_f, table)
