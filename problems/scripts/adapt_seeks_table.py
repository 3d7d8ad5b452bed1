"""The adaptation guide's tables in physical seeks (issue 42): each drive's gap to its own optimum within a budget.

Every drive is adapted by ``adapt_drive`` under the budget (``--max-seeks``, default the library's), its
physical seeks counted by the drive itself, and its final design re-simulated on its true loop.  The STW
drives are off the model the laws are told (loop gain +-15 %): loop gains across 0.65 .. 1.35, one
unmodelled real pole of 0.3 .. 0.65 in the open loop (``extra_pole``) or after the closed loop
(``series_pole``), and a lightly damped mode at 2 or 3 kHz (``added_resonance``); ``--set far`` the two
open-loop poles of 0.6 and 0.65, whose loops ring past the window.  Run from the
repository root::

    python problems/scripts/adapt_seeks_table.py --set stw --noise 0.01 --laws kernel,ident
    python problems/scripts/adapt_seeks_table.py --set stw --noise 0.01 --laws kernel --budgets 20,50,100
    python problems/scripts/adapt_seeks_table.py --set far --noise 0.01 --laws kernel
    python problems/scripts/adapt_seeks_table.py --set hdd --count 30 --laws kernel
    python problems/scripts/adapt_seeks_table.py --set stw --noise 0.03 --laws kernel --probe 0.05

It prints one Markdown row per law (and budget) and, with ``--drives``, one line per drive.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import optseek
from optseek.adapt import AdaptContext, Drive, adapt_drive, ks_statistic
from optseek.adapt.budget import DEFAULT_MAX_SEEKS
from optseek.extra_pole import added_resonance, extra_pole, series_pole
from optseek.population import LoopGainPopulation, loop_gain
from optseek.population_kinds import load_population

#: The STW drives off the model: name -> how its loop is made from the nominal one.
STW_DRIVES: dict[str, Any] = {
    **{f"gain {g}": (lambda H, g=g: loop_gain(H, g)) for g in (0.65, 0.8, 1.2, 1.35)},
    **{f"open-loop pole {a}": (lambda H, a=a: extra_pole(H, a)) for a in (0.3, 0.45)},
    **{f"series pole {a}": (lambda H, a=a: series_pole(H, a)) for a in (0.3, 0.45, 0.6, 0.65)},
    **{f"mode {f} Hz": (lambda H, f=f: added_resonance(H, f, 0.02)) for f in (2000.0, 3000.0)},
}
#: The drives far from the model: an open-loop pole of 0.6 or 0.65 puts a closed-loop pair at radius 0.984
#: or 0.993, whose start rings past the 200-sample window (issue 42's item 4).
FAR_DRIVES: dict[str, Any] = {f"open-loop pole {a}": (lambda H, a=a: extra_pole(H, a)) for a in (0.6, 0.65)}
HEADER = (
    "| drives, law, noise, budget | drives | gap, median / worst | gap for every instant, median / worst "
    "| physical seeks, median / worst | worse than start | budget ended early |\n|---|---|---|---|---|---|---|"
)


def _options(law: str, probe: float) -> dict[str, Any]:
    return {"probe": probe} if probe else {}


def _stw(job: tuple[str, str, float, int | None, int, float]) -> dict[str, Any]:
    name, law, noise, budget, seed, probe = job
    stw = optseek.load_problem("stw")
    ctx = AdaptContext(stw, LoopGainPopulation(low=0.85, high=1.15, count=1000, seed=1), stw.band, r_max=2.0)
    drive = Drive({**STW_DRIVES, **FAR_DRIVES}[name](stw.system), stw.band, noise=noise, seed=seed)
    res = adapt_drive(drive, law, ctx, steps=10, evaluation_seeks=0, max_seeks=budget, **_options(law, probe))
    return _row(name, res, drive)


def _hdd(job: tuple[int, str, float, int | None, int, float]) -> dict[str, Any]:
    i, law, noise, budget, seed, probe = job
    pb = optseek.load_problem("ieej_hdd")
    pop = load_population("problems/populations/hdd-resonance-1000.toml")
    ctx = AdaptContext(pb, pop, pb.band, r_max=3.0)
    drive = Drive.of(pop, pb, i, band=pb.band, noise=noise, seed=seed)
    res = adapt_drive(drive, law, ctx, steps=10, evaluation_seeks=0, max_seeks=budget, **_options(law, probe))
    return _row(f"member {i}", res, drive)


def _row(name: str, res: Any, drive: Drive) -> dict[str, Any]:
    assert res.final_ks == drive.true_ks(res.final)  # re-simulated on the true loop
    assert drive.count == res.physical_seeks
    return {
        "name": name, "start": res.start_ks, "final": res.final_ks, "own": res.own_optimum, "gap": res.gap,
        "gap_between": res.gap_between, "seeks": res.physical_seeks, "exhausted": res.budget_exhausted,
        "handover": bool(res.info.get("handover")),
    }  # fmt: skip


def _stat(values: list[Any]) -> str:
    """Median / worst, a None (no proved settle, no gap known) counting as infinite (``ks_statistic``)."""
    if all(x is None for x in values):
        return "–"
    fmt = lambda x: "none" if x is None else f"{x:g}"  # noqa: E731
    return f"{fmt(ks_statistic(values, 'median'))} / {fmt(ks_statistic(values, 'worst'))}"


def main_(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--set", choices=("stw", "far", "hdd"), default="stw")
    p.add_argument("--noise", type=float, default=0.01)
    p.add_argument("--laws", default="kernel,ident")
    p.add_argument("--budgets", default="default", help="comma-separated budgets; 'default' or 'none' allowed")
    p.add_argument("--count", type=int, default=30, help="hdd: the first N resonance drives")
    p.add_argument("--seed", type=int, default=101)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--drives", action="store_true", help="print one line per drive too")
    p.add_argument("--probe", type=float, default=0.0, help="kernel: the probe's peak over r_max (default 0: none)")
    a = p.parse_args(argv)
    budgets = [DEFAULT_MAX_SEEKS if b == "default" else None if b == "none" else int(b) for b in a.budgets.split(",")]
    print(HEADER)
    with ProcessPoolExecutor(a.workers) as pool:
        for law in a.laws.split(","):
            for budget in budgets:
                if a.set in ("stw", "far"):
                    names = STW_DRIVES if a.set == "stw" else FAR_DRIVES
                    jobs: list[Any] = [(n, law, a.noise, budget, a.seed, a.probe) for n in names]
                    rows = list(pool.map(_stw, jobs))
                else:
                    rows = list(pool.map(_hdd, [(i, law, a.noise, budget, a.seed, a.probe) for i in range(a.count)]))
                label = {"stw": "STW off the model", "far": "STW far from it", "hdd": "`ieej_hdd` resonance"}[a.set]
                worse = sum(r["final"] is None or (r["start"] is not None and r["final"] > r["start"]) for r in rows)
                spend = "no budget" if budget is None else f"{budget} seeks"
                spend += f", probe {a.probe:g} r_max" if a.probe else ""
                print(
                    f"| {label}, `{law}`, σ = {a.noise * 100:g} %, {spend} | {len(rows)} | "
                    f"{_stat([r['gap'] for r in rows])} | {_stat([r['gap_between'] for r in rows])} | "
                    f"{_stat([r['seeks'] for r in rows])} | {worse} | {sum(r['exhausted'] for r in rows)} |",
                    flush=True,
                )
                if a.drives:
                    for r in rows:
                        print(f"    {r}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main_())
