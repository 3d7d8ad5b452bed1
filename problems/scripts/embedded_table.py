"""The embedded guide's tables: designs quantized to Q31, Q15 and float32, their k_s against float64, min_bits.

Run from the repository root::

    python problems/scripts/embedded_table.py --problem stw
    python problems/scripts/embedded_table.py --problem ieej_hdd --min-bits-count 100

Each row re-verifies the quantized design (every sample of its loop input as the DSP computes it)
on the nominal loop and over the population (members, vertices, grid, search, the loop-gain proof
where it applies), beside the float64 design; ``min_bits`` is the shortest word length whose
saturating Q arithmetic keeps both ``k_s`` (with ``--min-bits-count N``: over the first N members and
the vertices only, no grid or search, for the ``ieej_hdd`` designs whose held inputs run 95,000 samples).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import optseek
from optseek.adapt.laws import start_design
from optseek.designs import load_design
from optseek.embedded import check_quantized, implementation_cost, min_bits, quantize
from optseek.population_kinds import load_population

ROOT = Path(__file__).resolve().parents[2]
#: problem -> (population file, [(label, design file or None for Method 9, structure)]).
SETUPS = {
    "stw": (
        "problems/populations/stw-gain.toml",
        [("zero-order (Method 9)", None, "sos"), ("robust order 8", "problems/designs/stw-robust-order8.json", "sos")],
    ),
    "ieej_hdd": (
        "problems/populations/hdd-resonance-1000.toml",
        [
            ("order-21 robust filter", "problems/designs/hdd-resonance-order21.json", "sos"),
            ("robust input", "problems/designs/hdd-resonance-robust-input.json", "fir"),
        ],
    ),
}
HEADER = (
    "| design | format | structure | k_s nominal (float64) | worst over the population (float64) | members / "
    "vertices / grid / searched | overflows | keeps k_s | multiplies / adds per sample | min_bits |\n"
    "|---|---|---|---|---|---|---|---|---|---|"
)


def _ks(v: int | None) -> str:
    return "never" if v is None else str(v)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--problem", default="stw", choices=sorted(SETUPS))
    p.add_argument("--formats", default="q31,q15,f32")
    p.add_argument("--min-bits-count", type=int, help="members min_bits verifies over (default: all)")
    args = p.parse_args()
    pb = optseek.load_problem(args.problem)
    pop_file, designs = SETUPS[args.problem]
    pop = load_population(str(ROOT / pop_file))
    small = pop if args.min_bits_count is None else replace(pop, count=args.min_bits_count)
    print(HEADER)
    for label, path, structure in designs:
        design = start_design(pb) if path is None else load_design(ROOT / path, pb)
        src = design if path is None else design.inverse
        d = getattr(design, "d", None)
        t0 = time.perf_counter()
        quick = {} if args.min_bits_count is None else {"grid": 0, "search": False}
        mb = min_bits(pb, src, small, structure=structure, d=d, **quick)
        ref = None
        for fmt in args.formats.split(","):
            fixed = quantize(src, format=fmt, structure=structure, d=d)
            # The table's columns are at the samples (export --population proves every member for every instant;
            # on 1000 HDD members, twice per format, that is minutes more): intersample off.
            chk = check_quantized(pb, src, fixed, pop, d=d, reference=ref, intersample=False)
            ref = ref or chk
            sets = " / ".join(_ks(s.worst_ks) for s in chk.verified.checked_sets.values())
            cost = implementation_cost(fixed)
            print(
                f"| {label} | {fmt} | {structure} | {_ks(chk.ks_nominal)} ({_ks(chk.ks_float)}) | {_ks(chk.worst)} "
                f"({_ks(chk.worst_float)}), {chk.verified.guarantee} | {sets} | {chk.overflows} | "
                f"{'yes' if chk.keeps else '**no**'} | {cost.multiplies} / {cost.adds} | "
                f"{_ks(mb.bits) if fmt == args.formats.split(',')[0] else ''} |",
                flush=True,
            )
        print(f"<!-- {label}: {time.perf_counter() - t0:.0f} s; min_bits by word length {mb.by_bits} -->", flush=True)


if __name__ == "__main__":
    main()
