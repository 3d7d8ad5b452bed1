"""What the safeguard's read schedule costs in physical seeks: powers of two, three per doubling, after every seek.

The safeguard reads a design's average only at the sizes of ``optseek.adapt.safeguard.LOOK_SIZES`` and
pays for that many reads in its Bonferroni ``z`` (``LOOKS``).  This script reruns the adaptation guide's
STW drives (``adapt_seeks_table.py --set stw``) with the schedule replaced in each worker process, so the
same drives, seeds and budget are compared under each schedule; ``every`` reads after every seek (1024
sizes), the sequential test the issue asked about.  A study harness: it sets the module's constants,
which the library does not offer as an option.  Run from the repository root::

    python problems/scripts/look_schedule_table.py --noise 0.01 --schedules 1,3,every
    python problems/scripts/look_schedule_table.py --noise 0.03 --schedules 1,3,every
    python problems/scripts/look_schedule_table.py --set hdd --count 30 --schedules 3,every
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))  # the seeks table's drives and rows, as they are run there

import adapt_seeks_table as table  # noqa: E402

from optseek.adapt import budget, safeguard  # noqa: E402
from optseek.adapt.budget import DEFAULT_MAX_SEEKS  # noqa: E402


def sizes(schedule: str) -> tuple[int, ...]:
    """The read sizes of a schedule: ``every`` seek, or ``k`` per doubling up to ``MAX_LOOKS``."""
    top = safeguard.MAX_LOOKS
    if schedule == "every":
        return tuple(range(1, top + 1))
    k = int(schedule)
    return tuple(sorted({round(2.0 ** (i / k)) for i in range(round(np.log2(top)) * k + 1)}))


def _patch(schedule: str) -> None:
    look = sizes(schedule)
    safeguard.LOOK_SIZES, safeguard.LOOKS, safeguard._LOOK_SET = look, len(look), frozenset(look)
    budget.LOOKS = len(look)


def main_(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--set", choices=("stw", "hdd"), default="stw")
    p.add_argument("--count", type=int, default=30, help="hdd: the first N resonance drives")
    p.add_argument("--noise", type=float, default=0.01)
    p.add_argument("--schedules", default="1,3,every", help="comma-separated: k sizes per doubling, or 'every'")
    p.add_argument("--seed", type=int, default=101)
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args(argv)
    print(
        "| read schedule | sizes | Bonferroni z | gap, median / worst | gap for every instant, median / worst "
        "| physical seeks, median / worst |"
    )
    print("|---|---|---|---|---|---|")
    for schedule in a.schedules.split(","):
        look = sizes(schedule)
        z = safeguard.noise_threshold(200, len(look), safeguard.BRACKET_MISS)
        keys: list[Any] = list(table.STW_DRIVES) if a.set == "stw" else list(range(a.count))
        jobs = [(n, "kernel", a.noise, DEFAULT_MAX_SEEKS, a.seed, 0.0) for n in keys]
        with ProcessPoolExecutor(a.workers, initializer=_patch, initargs=(schedule,)) as pool:
            rows = list(pool.map(table._stw if a.set == "stw" else table._hdd, jobs))
        label = "after every seek" if schedule == "every" else f"{schedule} per doubling"
        drives = "STW off the model" if a.set == "stw" else "`ieej_hdd` resonance"
        print(
            f"| {label} ({drives}, `kernel`, σ = {a.noise * 100:g} %, {DEFAULT_MAX_SEEKS} seeks) "
            f"| {len(look)} | {z:.2f} | {table._stat([r['gap'] for r in rows])} | "
            f"{table._stat([r['gap_between'] for r in rows])} | {table._stat([r['seeks'] for r in rows])} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main_())
