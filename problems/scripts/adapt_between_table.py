"""The intersample guide's adaptation table: where each law leaves the head between samples on HDD drives.

Runs ``optseek adapt --json`` on ``ieej_hdd``'s resonance drives (``|r| <= 3``, ``M = 100``, 1 % noise)
for each law setting into ``--out`` (a run whose JSON is there is read, not redone) and prints, per
setting, the gap to each drive's own optimum at the samples and for every instant, and the physical
seeks the drives paid.  Run from the repository root::

    python problems/scripts/adapt_between_table.py --count 30 --out runs/adapt-between

Every number is read from the runs' JSON: the final designs' settle times re-simulated on the drives'
true loops (at the samples) and proved for every instant on their continuous plants, the own optima
certified by ``min_settle_time`` on each member.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from adapt_table import run  # the same folder (a script's own is on sys.path): one optseek adapt --json run, cached

#: Setting name -> (label, the law's flags).
SETTINGS = {
    "kernel": ("`kernel` (learns and redesigns at the samples)", ["--law", "kernel"]),
    "ident-samples": (
        "`ident`, no model check, redesign at the samples",
        ["--law", "ident", "--no-model-check", "--intersample", "off"],
    ),
    "ident-between": (
        "`ident`, no model check, redesign for every instant",
        ["--law", "ident", "--no-model-check"],
    ),
    "ident-axes": (
        "`ident`, no model check, every instant, robust along 2 axes",
        ["--law", "ident", "--no-model-check", "--robust", "axes"],
    ),
}
HEADER = (
    "| law | drives | gap at the samples: median / worst | gap for every instant: median / worst "
    "| within 1 for every instant | physical seeks per drive: median / worst |\n|---|---|---|---|---|---|"
)


def _median(v: list[int]) -> float:
    s = sorted(v)
    n = len(s)
    return float(s[n // 2]) if n % 2 else (s[n // 2 - 1] + s[n // 2]) / 2


def row(label: str, d: dict) -> str:
    """One table row from a run's JSON (gaps per drive recomputed from the drives' own fields)."""
    drives = d["drives"]
    g = [x["final_ks"] - x["own_optimum"] for x in drives]
    gb = [x["final_ks_between"] - x["own_optimum_between"] for x in drives]
    seeks = [x["seeks_total"] for x in drives]
    within = sum(v <= 1 for v in gb)
    return (
        f"| {label} | {len(drives)} | {_median(g):g} / {max(g)} | {_median(gb):g} / {max(gb)} "
        f"| {within} of {len(drives)} | {_median(seeks):g} / {max(seeks)} |"
    )


def main_(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--count", default="30", help="the first N drives of the resonance population")
    p.add_argument("--settings", default=",".join(SETTINGS), help="comma-separated keys of SETTINGS")
    p.add_argument("--workers", default="2")
    p.add_argument(
        "--max-seeks", default="none", help="the budget of physical seeks per drive (default none: the table's run)"
    )
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    base = [
        "--problem", "ieej_hdd", "--population", "problems/populations/hdd-resonance-1000.toml",
        "--r-max", "3", "--count", a.count, "--seeks", "10", "--noise", "0.01", "--seed", "5",
        "--evaluation-seeks", "0", "--workers", a.workers, "--max-seeks", a.max_seeks,
    ]  # fmt: skip
    print(HEADER)
    for key in a.settings.split(","):
        label, flags = SETTINGS[key]
        print(row(label, run(out, key, [*base, *flags])), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main_())
