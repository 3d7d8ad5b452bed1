"""The lower bound on the real band, for a program solved on a tightened one (``band_margin > 0``).

A program solved with a band margin proves that no input settles on the *tightened* band by
``ks - 1``; that says nothing about the real band, which admits more inputs.  An input solved with
room may settle the real band in ``ks`` samples while another input settles it in far fewer (a
margin of 0.9 can turn 7 into 67).  So the result's claim of optimality, and any lower bound it
reports, must be proved on the real band: :func:`certify_real_band` searches the real band over
the same plants, class of inputs and bounds, with the input's own settle time there as the upper
bracket, and keeps its checked certificate.

Without a margin the two bands are one and nothing is solved again.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from ..batch import evaluate
from ..inverses.base import sequence_input
from ..trajectories import Trajectory
from .result import SettleBound

__all__ = ["band_ks", "certify_real_band"]


def band_ks(res: SettleBound) -> int | None:
    """The returned input's settle time on the real band, at the samples: the worst over its plants.

    Re-simulated here by the batch route on :attr:`SettleBound.band` (not read from ``seeks``, which
    a relaxed robust target may have measured on the tightened band).

    Parameters
    ----------
    res : SettleBound
        A program's answer.

    Returns
    -------
    int or None
        ``None`` when there is no input or a plant's output never settles.
    """
    if res.r is None:
        return None
    plants = res.spec.plants
    inp = sequence_input(plants[0], res.r, r_final=res.r_ss)
    step = Trajectory(np.array([0.0, res.band.target]))
    ks = evaluate(list(plants), [inp], [step], band=res.band, max_window=res.max_window).ks[:, 0, 0]
    return None if bool(np.any(ks < 0)) else int(np.max(ks))


def certify_real_band(res: SettleBound, program: Any) -> SettleBound:
    """``res`` with its lower bound and status proved on the real band.

    Parameters
    ----------
    res : SettleBound
        The answer of a program solved on ``res.solve_band`` (``res.band_margin > 0``).
    program : SamplesProgram
        The same program (plants, horizon, rest, objective, solvers) to search on the real band.

    Returns
    -------
    SettleBound
        With ``real_lower_bound`` and ``real_certificate`` (the checked proof that no input of the
        class settles every plant on the real band in ``real_lower_bound - 1`` samples) and
        ``status``: ``"optimal"`` when the input's own settle time on the real band equals that
        bound, ``"feasible"`` when it is larger (the note gives the gap), ``"unverified"`` when
        the real band's bound could not be proved.
    """
    if res.band_margin == 0 or res.r is None or res.params is None:
        return res
    t0 = time.perf_counter()
    own = band_ks(res)
    p = res.params
    real = program.min_ks(
        band=res.band, r_max=p.r_max, slew_max=p.slew_max, upper=own, band_margin=0.0, sensitivity_gains=None
    )
    proved = real.ks is not None and (real.ks == 0 or real.certificate_checked)
    lower = real.ks if proved else None
    n = len(res.spec.plants)
    plants = "the plant" if n == 1 else f"all {n} plants of the design set"
    solved = (
        f"solved on the band tightened by {res.band_margin:g} ({res.solve_band.describe()}), where it settles in "
        f"{res.ks} samples; on the real band {res.band.describe()} the input settles {plants} in {own} samples at "
        "the samples"
    )
    if lower is None:
        status = "unverified"
        note = f"{solved}; no lower bound on the real band could be proved (status unverified)"
    elif own is not None and own <= lower:
        status = "optimal"
        note = f"{solved}, which is optimal there (certified: none settles in {lower - 1})"
    else:
        status = "feasible"
        note = (
            f"{solved}; the certified minimum on the real band is {lower} (an input without the margin settles in "
            f"{lower}), so this input is {(own or 0) - lower} sample(s) from optimal there"
        )
    return dataclasses.replace(
        res,
        status=status,
        real_lower_bound=lower,
        real_certificate=real.certificate,
        note="; ".join(x for x in (res.note, note) if x),
        timings=res.timings | {"real_band_s": time.perf_counter() - t0},
    )
