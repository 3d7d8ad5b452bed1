"""How a fixed-order design and its comparisons are verified: on a list of members, or over a population's set.

A list of closed loops is a finite verification set: every member is
re-simulated.  A :class:`~optseek.population.Population` is a claim about its
uncertainty set: a design is verified on its members, vertices, grid and an
adversarial search (:func:`optseek.verification.verify_design`), and the
worst point of all of them joins the design set; the closed-form inverses and
the robust program are measured on the same set.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..batch import evaluate
from ..errors import InputError
from ..inverses.base import Inverse
from ..members_between import BetweenOnMembers, verify_between
from ..population import NominalLike, Population
from ..programs.robust import robust_settle_time
from ..systems import System, SystemLike, as_system
from ..verification import VerifiedOn, points_of, require_stable_loops, verify_design
from .design_set import DesignSet
from .result import filter_inverse
from .search import NEVER, Candidate, worst

__all__ = ["PopulationCheck", "between_of", "closed_form_worst", "members_of", "program_bound_of"]


def members_of(
    nominal: NominalLike, members: Population | Sequence[SystemLike]
) -> tuple[System, list[System], Population | None]:
    """The nominal loop, the members' closed loops and the population (``None`` for a list), checked stable.

    Parameters
    ----------
    nominal : Problem or System
        The nominal problem.
    members : Population or sequence of System
        The members.

    Returns
    -------
    tuple
        ``(H, verify, pop)``.

    Raises
    ------
    InputError
        For an empty list, or a member whose loop is unstable.
    """
    H = as_system(nominal.system if hasattr(nominal, "system") else nominal)
    pop = members if isinstance(members, Population) else None
    if pop is not None:
        out = [m.system for m in points_of(pop, nominal, "members")]
    elif isinstance(members, (list, tuple)) and members:
        out = [as_system(getattr(m, "system", m)) for m in members]
    else:
        raise InputError("members must be a Population or a non-empty list of closed loops (the verification set)")
    require_stable_loops(out)
    return H, out, pop


def _verify(nominal: Any, pop: Population, design: Any, ds: DesignSet, opts: dict, certify: bool) -> VerifiedOn:
    return verify_design(
        nominal, pop, design, list(ds.trajectories), band=ds.band, grid=opts["grid"], search=opts["search"],
        vertices=opts["vertices"], certify=certify,
    )  # fmt: skip


class PopulationCheck:
    """The cutting planes' verifier over a population's set (with the proof: counterexamples join the design set).

    It keeps each candidate's verification, so the design returned reports the one its round made.

    Parameters
    ----------
    nominal : Problem or System
        What the population perturbs.
    pop : Population
        The population (members, vertices, grid, search, proof).
    ds : DesignSet
        The first design set (its ``d``, window and band are the verification's).
    kp : int
        The filter's preactuation.
    opts : dict
        ``grid``, ``search`` and ``vertices``.
    """

    def __init__(self, nominal: Any, pop: Population, ds: DesignSet, kp: int, opts: dict) -> None:
        self.nominal, self.pop, self.ds, self.kp, self.opts = nominal, pop, ds, kp, opts
        # id(candidate) -> (candidate, verification); holding the candidate keeps its id from being reused
        self._done: dict[int, tuple[Candidate, VerifiedOn]] = {}

    def verified(self, cand: Candidate) -> VerifiedOn:
        """``cand`` verified over the population's set, with the loop-gain proof where it applies."""
        hit = self._done.get(id(cand))
        if hit is None:
            inv = filter_inverse(self.ds.plants[0], cand.num, cand.den, kp=self.kp, options={})
            hit = self._done[id(cand)] = (cand, _verify(self.nominal, self.pop, inv, self.ds, self.opts, True))
        return hit[1]

    def __call__(self, cand: Candidate) -> tuple[int, np.ndarray, list[System]]:
        von = self.verified(cand)
        w = NEVER if von.worst_ks is None else von.worst_ks
        return w, np.asarray(von.member_ks), [m.system for m in von.worst_members if m.system.is_stable]


def between_of(
    nominal: NominalLike, pop: Population | None, design: Inverse, ds: DesignSet, points: int | None
) -> BetweenOnMembers | None:
    """``design`` proved for every instant on each of ``pop``'s members (``None`` for the samples alone).

    Parameters
    ----------
    nominal : Problem
        The nominal problem (with its continuous plant).
    pop : Population or None
        The population (``points`` is ``None`` without one).
    design : Inverse
        The filter (:attr:`~.result.FixedOrderDesign.inverse`).
    ds : DesignSet
        Its trajectories and band.
    points : int or None
        Grid points per period (:func:`optseek.members_between.between_points`).

    Returns
    -------
    BetweenOnMembers or None
    """
    if points is None or pop is None:
        return None
    return verify_between(nominal, pop, design, list(ds.trajectories), band=ds.band, points=points)


def closed_form_worst(
    built: dict[str, Any], verify: list[System], ds: DesignSet, nominal: NominalLike, pop: Population | None, opts: dict
) -> dict[str, int | None]:
    """Every closed-form inverse's worst ``k_s`` on the same verification set at the same ``d``.

    ``None``: the method does not apply to this system, or a point never settles.  Over a population
    the worst is taken over the same members, vertices, grid and search as the design's.

    Parameters
    ----------
    built : dict
        The closed-form inverses designed on the nominal model.
    verify : list of System
        The members.
    ds : DesignSet
        The design set (plants, ``d``, window, band).
    nominal, pop
        The population's nominal and the population (None for a list of loops).
    opts : dict
        The verification options.

    Returns
    -------
    dict
        Method -> worst ``k_s`` (None: one member never settles).
    """

    invs = [inv for inv in built.values() if inv is not None]
    res = evaluate(verify, invs, list(ds.trajectories), band=ds.band) if invs and pop is None else None
    out: dict[str, int | None] = {}
    j = 0
    for name, inv in built.items():  # in CLOSED_FORM's order
        if inv is None:
            out[name] = None
            continue
        if pop is not None:
            out[inv.label] = _closed_form_over(nominal, pop, inv, ds, opts)
        else:
            assert res is not None
            ks = res.ks[:, j, :]
            out[inv.label] = worst(ks) if np.all(ks >= 0) else None
        j += 1
    return out


#: (population, nominal, method, d, band, options) -> worst k_s: an order table compares the same inverses
#: on the same set at every order, and each costs a whole verification.
_CLOSED: dict[tuple, int | None] = {}


def _closed_form_over(nominal: Any, pop: Population, inv: Any, ds: DesignSet, opts: dict) -> int | None:
    H = ds.plants[0]
    key = (pop, H.num.tobytes(), H.den.tobytes(), inv.label, ds.d, repr(ds.band), tuple(sorted(opts.items())))
    if key not in _CLOSED:
        if len(_CLOSED) > 64:
            _CLOSED.clear()
        _CLOSED[key] = _verify(nominal, pop, inv, ds, opts, True).worst_ks
    return _CLOSED[key]


def program_bound_of(
    H: System, nominal: NominalLike, verify: Population | list[System], ds: DesignSet, r_max: float | None, opts: dict
) -> tuple[int | None, int | None]:
    """The robust settle program on the same verification set: its verified worst case, and its certified
    design-set optimum.

    The second is a lower bound, with proof, on the worst case of *any* input (this filter's
    included) over the program's final design set; ``None`` unless the program proved it.

    Parameters
    ----------
    H : System
        The nominal closed loop.
    nominal, verify
        The population's nominal and the verification set.
    ds : DesignSet
        The design set (plants, ``d``, window, band).
    r_max : float or None
        The same bound on ``|r|`` as the filter's.
    opts : dict
        The verification options.

    Returns
    -------
    tuple of int or None
        ``(worst verified k_s, certified design-set minimum)``.
    """

    extra = {} if not isinstance(verify, Population) else {"nominal": nominal, **opts}
    res = robust_settle_time(H, verify, plants=list(ds.plants[1:]), r_max=r_max, band=ds.band, **extra)
    v = res.verification
    return (None if v is None else v.worst_ks), res.lower_bound
