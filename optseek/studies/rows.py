"""The rows of a study's table, and what every task needs to build them (built once per process).

:func:`prepare` loads the problem and designs the closed-form inverses on the nominal model,
checking every method's options; :func:`row` is one row of the results table and
:func:`evaluated_rows` the rows of designs evaluated on members by one batch evaluation.  The
tasks (:mod:`.tasks`) and the fixed-order method (:mod:`.fixed`) build their rows from these.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..batch import evaluate
from ..errors import OptseekError, SettleError, UnboundedInputWarning
from ..intersample import settle_between
from ..inverses import METHODS
from ..members_between import design_inputs
from ..population import Member, NominalLike, Population
from ..problem import Problem, load_problem
from ..settle import Band
from ..trajectories import Trajectory, bang_bang
from ..vibration import VibrationLimit
from .registry import STUDY_METHODS
from .spec import StudyError, StudySpec
from .store import row_key

__all__ = ["UNSTABLE", "Prepared", "Task", "evaluated_rows", "modes_limit", "prepare", "require_member_plant", "row"]

#: The status of a member whose loop is unstable (it cannot run any input).
UNSTABLE = "failed: the member's loop is unstable"


@dataclass(frozen=True)
class Task:
    """One unit of work: ``kind`` is ``"closed"`` (every closed-form method on a chunk) or a registered
    method's own (``"program"``, ``"robust"``, ``"fixed_order"``, ...) for the spec's method ``method``.

    Attributes
    ----------
    kind : str
        ``"closed"`` or a registered method's own kind.
    members : tuple of int
        The members it runs on.
    method : int
        The spec's method index (-1 for ``"closed"``).
    """

    kind: str
    members: tuple[int, ...]
    method: int = -1  # the spec's method index (programs); closed-form tasks run every closed-form method

    def keys(self, spec: StudySpec) -> list[str]:
        """The row keys this task writes."""
        if self.kind == "closed":
            closed = [j for j, m in enumerate(spec.methods) if m.is_closed_form]
            return [row_key(i, j, d) for i in self.members for j in closed for d in spec.d]
        if STUDY_METHODS[spec.methods[self.method].name].per_d:
            return [row_key(i, self.method, d) for i in self.members for d in spec.d]
        return [row_key(i, self.method, None) for i in self.members]


@dataclass(frozen=True)
class Prepared:
    """What every task of a study needs, built once per process: problem, band, trajectories, designs.

    Attributes
    ----------
    spec : StudySpec
        The spec.
    problem : Problem
        Its problem.
    band : Band
        The band.
    trajectories : tuple of Trajectory
        The bang-bang trajectories of ``spec.d``.
    designs : tuple
        ``(method index, Inverse)`` of the closed-form methods.
    """

    spec: StudySpec
    problem: Problem
    band: Band
    trajectories: tuple[Trajectory, ...]
    designs: tuple[tuple[int, Any], ...]  # (method index, Inverse) of the closed-form methods


_CACHE: dict[str, Prepared] = {}


def prepare(spec: StudySpec) -> Prepared:
    """Load the problem and design every closed-form inverse on the nominal model (checked: errors name the method).

    Parameters
    ----------
    spec : StudySpec
        The spec.

    Returns
    -------
    Prepared

    Raises
    ------
    StudyError
        For a problem that cannot be loaded, or a method whose options fail its check.
    """
    key = json.dumps(spec.to_dict(), sort_keys=True, default=str)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit

    try:
        pb = load_problem(spec.problem)
    except OptseekError as e:
        raise StudyError(f"problem: {e}") from None
    band = pb.band if spec.band is None else Band.fraction(spec.band, step=pb.band.target)
    if spec.architecture != "ffcli" and pb.loop is None:
        raise StudyError(f"architecture = {spec.architecture!r} needs a problem with a [loop]; {pb.name} has H_CL only")
    if spec.intersample and pb.sampled is None:
        raise StudyError(
            f"intersample = {spec.intersample} needs the problem's continuous plant, and {pb.name} has none; drop "
            "intersample or use a problem with one (ieej_hdd)"
        )
    # What the closed-form methods invert: H_CL for FFCLI, the nominal plant for FFPI/FFMPI.
    base = pb.system if pb.loop is None or spec.architecture == "ffcli" else pb.loop.plant
    trajs = tuple(bang_bang(d, final=band.target) for d in spec.d)
    designs = []
    for j, m in enumerate(spec.methods):
        if not m.is_closed_form:
            try:
                STUDY_METHODS[m.name].check(m.options, pb, spec)
            except OptseekError as e:
                raise StudyError(f"methods[{j}] ({m.name}): {e}") from None
            continue
        try:
            with warnings.catch_warnings():  # Method 1's unbounded-input warning: its rows say it fails
                warnings.simplefilter("ignore", UnboundedInputWarning)
                designs.append((j, METHODS[m.name](base, **m.options)))
        except TypeError as e:
            raise StudyError(f"methods[{j}] ({m.name}): {e}") from None
        except OptseekError as e:
            raise StudyError(f"methods[{j}] ({m.name}): {e}") from None
    if len(_CACHE) > 8:
        _CACHE.clear()
    out = _CACHE[key] = Prepared(spec, pb, band, trajs, tuple(designs))
    return out


def modes_limit(population: Population, pb: NominalLike) -> VibrationLimit:
    """The population's declared modes for the ``"vibration"`` objective (no level), or a clear error.

    Parameters
    ----------
    population : Population
        The population.
    pb : NominalLike
        Its nominal.

    Returns
    -------
    VibrationLimit
    """
    return VibrationLimit(population.declared_modes(pb, needed_by="objective = 'vibration'"), level=None)


def row(
    prep: Prepared,
    member: Member,
    j: int,
    d: int | None,
    method: str,
    ks: int | None,
    status: str,
    *,
    kp: int | None = None,
    peak_r: float | None = None,
    series: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """One row of the results table (``ts_ms`` from ``ks``, the key from member, method and ``d``).

    Parameters
    ----------
    prep : Prepared
        The study's preparation.
    member : Member
        The member.
    j : int
        The method's index.
    d : int or None
        The trajectory.
    method : str
        The method's label.
    ks : int or None
        Its settle time.
    status : str
        ``"ok"`` or why not.
    kp, peak_r : optional
        Preactuation and peak ``|r|``.
    series : dict, optional
        A per-seek record (JSON data), stored in the ``series`` column.

    Returns
    -------
    dict
    """
    spec = prep.spec
    cols = {c: member.params.get(c) for c in spec.population.columns}
    return cols | {
        "key": row_key(member.index, j, d),
        "member": member.index,
        "member_params": json.dumps(member.params, sort_keys=True),
        "method": method,
        "params": spec.methods[j].params,
        "d": d,
        "ks": ks,
        "ts_ms": None if ks is None else 1e3 * (ks * prep.problem.dt),
        "kp": kp,
        "peak_r": peak_r,
        "status": status,
        "series": None if series is None else json.dumps(series, sort_keys=True),
    }


def evaluated_rows(prep: Prepared, everyone: list[Any], designs: list[tuple[int, str, Any]]) -> list[dict[str, Any]]:
    """One row per member, design ``(method index, label, Inverse)`` and ``d``, by one batch evaluation.

    Parameters
    ----------
    prep : Prepared
        The study's preparation.
    everyone : list of Member
        The members.
    designs : list of tuple
        ``(method index, label, Inverse)``.

    Returns
    -------
    list of dict
    """

    spec = prep.spec
    ffcli = spec.architecture == "ffcli"
    members = [m for m in everyone if (m.system.is_stable if ffcli else m.loop is not None)]
    kept = {m.index for m in members}
    rows = [
        row(prep, m, j, d, label, None, UNSTABLE, kp=design.kp)
        for m in everyone
        if m.index not in kept
        for j, label, design in designs
        for d in spec.d
    ]
    if not members:
        return rows
    plants = [m.system if ffcli else m.loop for m in members]
    res = evaluate(
        plants, [d for _, _, d in designs], list(prep.trajectories), band=prep.band, architecture=spec.architecture
    )
    inputs = [design_inputs(design, prep.trajectories) for _, _, design in designs] if spec.intersample else None
    for p, m in enumerate(members):
        for jj, (j, label, design) in enumerate(designs):
            for k, d in enumerate(spec.d):
                ks = int(res.ks[p, jj, k])
                peak = float(res.peak_r[p, jj, k])
                status = "ok" if ks >= 0 else "failed: " + res.reasons.get((p, jj, k), "no settle time")
                out = row(
                    prep,
                    m,
                    j,
                    d,
                    label,
                    ks if ks >= 0 else None,
                    status,
                    kp=design.kp,
                    peak_r=peak if np.isfinite(peak) else None,
                )
                if inputs is not None:
                    out["ks_between"] = _ks_between(m, inputs[jj][k], prep.band, spec.intersample)
                rows.append(out)
    return rows


def require_member_plant(member: Any) -> None:
    """Raise :class:`StudyError` for a member without its continuous plant (a study with ``intersample``).

    Parameters
    ----------
    member : Member
        The member.
    """
    if member.sampled is None:
        raise StudyError(
            "intersample needs each member's continuous plant, and this population's members carry none: use an HDD "
            "population (kind 'resonance' or 'spread') of a problem with a plant, or drop intersample"
        )


def _ks_between(member: Any, inp: Any, band: Any, points: int) -> int | None:
    """A row's settle time for every instant on the member's continuous plant (None: none, or never proved)."""
    require_member_plant(member)
    try:
        return int(settle_between(member, inp.r, inp.u_ff, band=band, points=points, tail=inp.tail).ks)
    except SettleError:
        return None
