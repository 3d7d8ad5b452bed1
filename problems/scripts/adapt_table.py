"""The README's adaptation tables: every law over a population of drives, from `optseek adapt` runs.

Runs ``optseek adapt ... --json`` for each law and noise setting into ``--out`` (a run whose JSON
is already there is read, not redone) and prints the Markdown table.  Run from the repository root::

    python problems/scripts/adapt_table.py --out runs/adapt --laws ident,ilc,inverse,ident:corners
    python problems/scripts/adapt_table.py --population problems/populations/stw-gain-wide.toml \
        --model problems/populations/stw-gain-1000.toml --count 40 --configs n1 --laws ident,kernel,ilc --gaps \
        --out runs/w
    python problems/scripts/adapt_table.py --count 100 --configs n1 --laws ident+fixed_order --out runs/adapt
    python problems/scripts/adapt_table.py --problem ieej_hdd \
        --population problems/populations/hdd-resonance-1000.toml \
        --r-max 3 --count 100 --configs n1 --laws ilc,inverse --no-optimum --out runs/adapt-hdd

The first form is the issue's: STW, loop gain +-15 %, 1000 drives, ``|r| <= 2``, 10 seeks, at 1 %
and 3 % noise and at 1 % with runout, each law and ``ident`` robust over its box's corners.  It
took 13 minutes on 2 cores (every drive's own optimum is certified).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
from pathlib import Path

from optseek.cli import main

#: Configuration name -> the noise flags.
CONFIGS = {
    "n1": ("σ = 1 %", ["--noise", "0.01"]),
    "n3": ("σ = 3 %", ["--noise", "0.03"]),
    "ro": ("σ = 1 %, runout 0.02", ["--noise", "0.01", "--runout", "0.02"]),
}
LAWS = ("ident", "ilc", "inverse", "kernel")
STW_POPULATION = """[population]
kind = "loop_gain"
low = 0.85
high = 1.15
count = 1000
seed = 1
"""


def run(out: Path, name: str, argv: list[str]) -> dict:
    """The JSON of one ``optseek adapt`` run (read from ``out/name.json`` when it is there)."""
    path = out / f"{name}.json"
    if path.is_file() and path.stat().st_size:
        return json.loads(path.read_text())
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["adapt", *argv, "--json"])
    if code != 0:
        raise SystemExit(f"optseek adapt {' '.join(argv)} exited with {code}")
    path.write_text(buf.getvalue())
    return json.loads(buf.getvalue())


def table_row(label: str, d: dict, gap_columns: bool = False) -> str:
    """One Markdown row: the statistics by seek, the gap to the own optima, the measured averages."""
    med, worst, drives, own = d["median_ks_by_seek"], d["worst_ks_by_seek"], d["drives"], d["own_optimum"]
    last = len(med) - 1
    cols = [f"{med[j]} / {worst[j]}" for j in (0, min(2, last), min(5, last), last)]
    gaps = [
        x["ks_by_seek"][-1] - x["own_optimum"] for x in drives if None not in (x["own_optimum"], x["ks_by_seek"][-1])
    ]
    within = f"{100 * sum(g <= 1 for g in gaps) / len(gaps):.0f} %" if gaps else "–"
    if own["median"] is None or own["worst"] is None:
        first = "–"
    else:
        hit = [
            j
            for j in range(len(med))
            if None not in (med[j], worst[j]) and med[j] <= own["median"] + 1 and worst[j] <= own["worst"] + 2
        ]
        first = str(hit[0]) if hit else "not within 10"
    before = [x["measured_before"] for x in drives if x["measured_before"] is not None]
    after = [x["measured_after"] for x in drives if x["measured_after"] is not None]
    meas = f"{sum(before) / len(before):.1f} → {sum(after) / len(after):.1f}" if before and after else "–"
    t = sum(x["time_s"] for x in drives) / len(drives)
    own_s = f"{own['median']} / {own['worst']}" if own["median"] is not None else "–"
    row = (
        f"| {label} | {len(drives)} | "
        + " | ".join(cols)
        + f" | {own_s} | {within} | {first} | {meas} | {1e3 * t:.0f} ms |"
    )
    if not gap_columns:
        return row
    gap = d.get("gap", {})
    reps = d.get("repeat_seeks", {})
    gap_s = f"{gap['median']:g} / {gap['worst']:g}" if gap.get("median") is not None else "–"
    return row + f" {gap_s} | {d.get('worse_than_start', '–')} | {reps.get('median', '–')} / {reps.get('worst', '–')} |"


HEADER = (
    "| law, noise | drives | start | seek 2 | seek 5 | seek 10 | own optimum | final within 1 of own | "
    "first seek: median ≤ own + 1, worst ≤ own + 2 | measured k_s, start → adapted | adaptation time per drive |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|"
)
#: With ``--gaps`` (issue 31's tables): the gap to the own optimum at the last seek, the drives that end worse
#: than their start, and the safeguard's repeated seeks per drive.
GAP_HEADER = (
    HEADER.split("\n")[0]
    + " gap at seek 10, median / worst | worse than start | repeat seeks per drive, median / worst |\n"
    + "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
)


def main_(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--problem", default="stw")
    p.add_argument("--population", help="a population TOML (default: STW's +-15 %% gain, 1000 members)")
    p.add_argument("--r-max", default="2")
    p.add_argument("--count", type=int, help="the first N members only")
    p.add_argument("--configs", default="n1,n3,ro")
    p.add_argument(
        "--laws",
        default=",".join(LAWS),
        help="laws, comma-separated; ident:corners adds --robust corners, ident+fixed_order --redesign fixed_order",
    )
    p.add_argument("--seeks", default="10")
    p.add_argument("--seed", default="5")
    p.add_argument("--workers", default="2")
    p.add_argument("--no-optimum", action="store_true")
    p.add_argument("--horizon", help="free input samples (optseek adapt's default 100)")
    p.add_argument("--band-margin", help="the designs' band margin (optseek adapt's default)")
    p.add_argument("--model", help="the model structure the laws are told (optseek adapt --model)")
    p.add_argument("--gaps", action="store_true", help="add the gap, worse-than-start and repeat-seek columns")
    p.add_argument(
        "--max-seeks",
        default="none",
        help="the budget of physical seeks per drive (default none: the guide's tables before issue 42 were run so)",
    )
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    pop = a.population
    if pop is None:
        pop = str(out / "pop.toml")
        Path(pop).write_text(STW_POPULATION)
    base = (
        [
            "--problem",
            a.problem,
            "--population",
            pop,
            "--r-max",
            a.r_max,
            "--seeks",
            a.seeks,
            "--seed",
            a.seed,
            "--workers",
            a.workers,
            "--max-seeks",
            a.max_seeks,
        ]
        + (["--count", str(a.count)] if a.count else [])
        + (["--no-optimum"] if a.no_optimum else [])
        + (["--horizon", a.horizon] if a.horizon else [])
        + (["--band-margin", a.band_margin] if a.band_margin else [])
        + (["--model", a.model] if a.model else [])
    )
    print(GAP_HEADER if a.gaps else HEADER)
    for cfg in a.configs.split(","):
        label, flags = CONFIGS[cfg]
        for entry in a.laws.split(","):
            # "ident:corners": --robust corners; "ident+fixed_order": --redesign fixed_order
            entry, _, redesign = entry.partition("+")
            law, _, robust = entry.partition(":")
            extra = (["--robust", robust] if robust else []) + (["--redesign", redesign] if redesign else [])
            tags = [t for t in (robust, redesign) if t]
            d = run(out, "-".join([law, *tags, cfg]), [*base, "--law", law, *extra, *flags])
            print(table_row(f"`{law}`{''.join(f' ({t})' for t in tags)}, {label}", d, a.gaps), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main_())
