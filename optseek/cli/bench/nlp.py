"""Timings of the fixed-order NLP: its three simulation routes and its starting points (``optseek bench``)."""

from __future__ import annotations

import statistics
from typing import Any

import numpy as np

from ...fixed_order.design import CLOSED_FORM
from ...fixed_order.design_set import DesignSet, horizon_for
from ...fixed_order.nlp import SIMULATIONS, CompiledNLP, cold_start
from ...fixed_order.search import lp_search
from ...fixed_order.shape import FilterShape
from ...fixed_order.warm import default_denominator, fit_inverse, from_denominator
from ...inverses import METHODS
from ...population import loop_gain
from ...problem import load_problem

__all__ = ["nlp_bench"]


def _design_set(order: int, plants: int) -> tuple[Any, DesignSet, FilterShape]:
    pb = load_problem("stw")
    H = pb.system
    members = [loop_gain(H, g) for g in np.linspace(0.85, 1.15, plants)]
    m = H.factor().bm_with_gain.size - 1
    shape = FilterShape(order, max(0, order - m))
    return H, DesignSet((H, *members), 1, horizon_for(shape.rho, shape.taps, 1), pb.band), shape


def nlp_bench(order: int = 8, plants: int = 9, runs: int = 3) -> dict[str, Any]:
    """STW, ``plants`` loop gains across +-15 % and the nominal model, one filter of ``order``.

    * ``simulations``: per route, the median time to build the NLP (graph and IPOPT's
      derivatives) and one solve from the LP design at its target less one;
    * ``starts``: a solve at the LP's own target (one it is known to reach) from a cold
      start, the LP design and each fitted closed-form inverse (iterations, time, final
      objective, whether the band was met).

    Parameters
    ----------
    order, plants, runs : int
        The filter's order, the design plants and repetitions.

    Returns
    -------
    dict
    """
    H, ds, shape = _design_set(order, plants)
    den = default_denominator(ds, shape)
    seed = lp_search(ds, den, shape.kp, r_max=None, k_min=H.relative_degree)
    assert seed is not None
    k = seed.k_target - 1
    lp_start = from_denominator(seed.den, seed.num, shape)
    routes: dict[str, Any] = {}
    for sim in SIMULATIONS:
        builds, solves, last = [], [], None
        for _ in range(runs if sim != "mapaccum" else 1):
            program = CompiledNLP(ds, shape, simulation=sim)
            builds.append(program.build_s)
            last = program.solve(k, lp_start)
            solves.append(last.time_s)
        assert last is not None
        routes[sim] = {
            "build_s": statistics.median(builds),
            "solve_s": statistics.median(solves),
            "iterations": last.iterations,
            "per_iteration_ms": 1e3 * statistics.median(solves) / max(last.iterations, 1),
        }
    program = CompiledNLP(ds, shape)
    points = {"cold": cold_start(ds, shape), "lp": lp_start}
    for name, opts in CLOSED_FORM:
        points[name] = fit_inverse(METHODS[name](H, **opts), ds, shape)
    starts = {}
    for name, start in points.items():
        a = program.solve(seed.k_target, start)
        starts[name] = {
            "iterations": a.iterations,
            "time_s": a.time_s,
            "objective": a.objective,
            "meets": a.meets,
            "status": a.status,
        }
    lp_time = next(a.time_s for a in seed.answers if a.k_target == seed.k_target)  # the probe that met it
    return {
        "order": order,
        "plants": len(ds.plants),
        "horizon": ds.horizon,
        "k_target": k,
        "start_target": seed.k_target,
        "lp_probe_s": lp_time,
        "simulations": routes,
        "starts": starts,
    }
