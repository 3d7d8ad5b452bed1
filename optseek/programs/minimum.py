"""The minimum settle time over one design set (:func:`set_settle_time`, behind
:func:`~optseek.programs.min_settle_time`).

It seeds the search with the best closed-form inverse (any method that
cannot be evaluated is skipped with a note), chooses the horizon, runs the
certified search of :class:`~optseek.programs.search.SettleSearch`, and
measures how the returned input fares on nearby plants.  The robust program
(:mod:`.robust`) calls it every cutting-plane round; :func:`~optseek.programs.min_settle_time`
is the public front over both.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import inverses as inv
from ..batch import evaluate
from ..errors import OptseekError
from ..settle import Band
from ..systems import System
from ..trajectories import bang_bang
from .band_bound import certify_real_band
from .problem import SettleProblem
from .program import DEFAULT_HORIZON, SamplesProgram
from .result import SettleBound
from .spec import min_horizon

__all__ = ["AUTO_HORIZON_MAX", "INCUMBENT_D", "INCUMBENT_METHODS", "set_settle_time"]

#: Without an explicit horizon, M doubles up to this while the program is infeasible or the
#: closed-form incumbent settles sooner.
AUTO_HORIZON_MAX = 400
#: Closed-form methods tried as incumbents, and the bang-bang d values they are tried on.
INCUMBENT_METHODS = ("zero_order", "zmetc", "x0_zero", "zpetc")
INCUMBENT_D = range(1, 6)


def _incumbent(
    system: System, band: Band, r_max: float | None, max_window: int, plants: Sequence[System] = ()
) -> tuple[dict[str, Any] | None, list[str]]:
    """The best closed-form inverse on short trajectories (one batch evaluation), and the methods skipped.

    With ``plants`` (a robust program) a design's settle time is its worst over the nominal loop
    and every plant: the robust incumbent, against which the horizon is extended.
    """

    designs, skipped = [], []
    for name in INCUMBENT_METHODS:
        try:
            designs.append(inv.METHODS[name](system))
        except OptseekError as e:  # an incumbent is a hint: a method that does not apply is skipped
            skipped.append(f"{name}: {e}")
    if not designs:
        return None, skipped
    trajs = [bang_bang(d, final=band.target) for d in INCUMBENT_D]
    res = evaluate([system, *plants], designs, trajs, band=band, max_window=max_window)
    best: dict[str, Any] | None = None
    for j, i in enumerate(designs):
        failed = [msg for (pp, jj, _), msg in res.reasons.items() if jj == j and pp == 0]
        if len(failed) == len(trajs):
            skipped.append(f"{i.name}: {failed[0]}")
            continue
        for k, d in enumerate(INCUMBENT_D):
            col = res.ks[:, j, k]
            ks, peak = int(col.max()), float(np.max(res.peak_r[:, j, k]))
            if np.any(col < 0) or (r_max is not None and peak > r_max):
                continue
            if best is None or ks < int(best["ks"]):
                best = {"method": i.name, "d": d, "ks": ks, "peak_r": peak, "kp": i.kp}
    return best, skipped


def _hint(res: SettleBound, explicit: bool) -> str:
    """Whether and how a longer horizon could change an infeasible answer."""
    cert = res.certificate
    M = res.spec.horizon
    if cert is not None and cert.kind == "steady_state":
        return (
            f"no horizon helps: the input must rest at r_ss = {res.r_ss:.6g} (|r_ss| within r_max) and every "
            "plant's steady-state output must lie in the band"
        )
    where = f"the certificate covers M = {M} only"
    if explicit:
        return f"{where}; a longer horizon may give a finite bound: try --horizon {2 * M} (horizon={2 * M})"
    return f"{where} (tried {', '.join(map(str, res.horizons_tried))}); try --horizon {2 * M} or longer"


def set_settle_time(problem: SettleProblem) -> SettleBound:
    """:func:`~optseek.programs.min_settle_time` over ``problem``'s design set (no verification set).

    Parameters
    ----------
    problem : SettleProblem
        The question, checked (:meth:`SettleProblem.create` builds one from
        :func:`~optseek.programs.min_settle_time`'s keywords).

    Returns
    -------
    SettleBound
        As :func:`~optseek.programs.min_settle_time`.
    """
    t_start = time.perf_counter()
    H, allp, real_band, solve_band = problem.system, problem.all_plants, problem.band, problem.solve_band
    horizon, objective, band_margin = problem.horizon, problem.objective, problem.band_margin
    r_max, slew_max, incumbent, max_window = problem.r_max, problem.slew_max, problem.incumbent, problem.max_window
    gains = problem.sensitivity_gains
    M = max(DEFAULT_HORIZON, min_horizon(allp)) if horizon is None else horizon

    def compile_at(M: int) -> SamplesProgram:
        return SamplesProgram(
            H,
            horizon=M,
            plants=list(allp[1:]),
            objective=objective,
            rest=problem.rest,
            band=real_band,
            solver=problem.solver,
            fallback=problem.fallback,
            time_limit=problem.time_limit,
            max_window=max_window,
            vibration=problem.vibration,
            resimulate=problem.resimulate_plants,
        )

    # Validate everything (plants, horizon, memory, solvers, time limit, bounds) before the incumbent runs.
    prog = compile_at(M)
    bounds = prog.probe(prog.spec.horizon, real_band, r_max, slew_max)
    r_max, slew_max = bounds.r_max, bounds.slew_max
    inc: dict[str, Any] | None = None
    skipped: list[str] = []
    upper: int | None = None
    if incumbent is None:
        # The incumbent decides whether an automatic horizon is too short; with an explicit
        # horizon the program brackets the answer itself for less than the incumbent costs.
        incumbent = horizon is None
    if incumbent is True:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            inc, skipped = _incumbent(H, solve_band, r_max, max_window, allp[1:])
        upper = inc["ks"] if inc else None
    elif incumbent is not False:
        upper = int(incumbent)  # a non-negative int (SettleProblem checked it)
    # Rest at k = M is what makes the band hold forever exactly, but an input may need longer
    # to rest than to settle (lightly damped modes).  Without an explicit horizon, M doubles
    # while the program is infeasible or behind the closed-form incumbent, up to AUTO_HORIZON_MAX.
    tried = []
    while True:
        if prog.spec.horizon != M:  # the first pass reuses the program validated above
            prog = compile_at(M)
        res = prog.min_ks(
            band=real_band,
            r_max=r_max,
            slew_max=slew_max,
            upper=upper,
            band_margin=band_margin,
            sensitivity_gains=None,
            lower=problem.known_lower,
        )
        tried.append(M)
        behind = upper is not None and (res.ks is None or res.ks > upper)
        stuck = res.ks is None and not (res.certificate is not None and res.certificate.kind == "steady_state")
        if horizon is not None or not (behind or stuck) or M >= AUTO_HORIZON_MAX:
            break
        M = min(2 * M, AUTO_HORIZON_MAX)
    notes = []
    if problem.rest == "auto" and res.spec.rest == "hold":
        notes.append(
            "rest 'auto' chose 'hold': a mode rings past M (|pole|^M > AUTO_HOLD_DECAY), so resting by M would "
            "bind; the input is held at r_ss after M and the bound covers every such input"
        )
    if behind and inc is not None and res.ks is not None and res.spec.rest == "hold":
        notes.append(
            f"the closed-form incumbent ({inc['method']}, d={inc['d']}) settles in {inc['ks']} samples with an "
            f"input longer than M = {M} free samples; over inputs held after M the minimum is {res.ks}. A longer "
            "horizon may lower it (the certificate covers this horizon only)"
        )
    elif behind and inc is not None and res.ks is not None:
        notes.append(
            f"the closed-form incumbent ({inc['method']}, d={inc['d']}) settles in {inc['ks']} samples but does "
            f"not rest by k = {M}; with rest required at M = {M} the minimum is {res.ks}. A longer horizon "
            "may lower it (the certificate covers this horizon only)"
        )
    if skipped:
        notes.append(f"skipped as incumbents: {'; '.join(s.split(':')[0] for s in skipped)} (see skipped)")
    res = dataclasses.replace(
        res,
        incumbent=inc,
        horizons_tried=tuple(tried),
        note="; ".join(notes),
        sensitivity_gains=gains,
        max_window=max_window,
        band_margin=float(band_margin),
        skipped=tuple(skipped),
        verify_band=real_band if band_margin else None,
        timings=res.timings | {"total_s": time.perf_counter() - t_start},
    )
    if res.ks is None:
        res = dataclasses.replace(res, hint=_hint(res, horizon is not None))
    elif band_margin and problem.certify_real_band:
        res = certify_real_band(res, prog)
    return res
