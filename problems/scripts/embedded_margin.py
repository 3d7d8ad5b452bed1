"""What a band margin in the design buys in fixed point: STW's robust order-8 filter at several margins.

Run from the repository root::

    python problems/scripts/embedded_margin.py

Each row designs the order-8 LP filter over STW's ±15 % loop-gain population
(``problems/populations/stw-gain.toml``) with the band tightened by the margin
(:func:`optseek.fixed_order.design_inverse`, ``band_margin``), verifies it on the real band in float64,
then quantizes it to Q31, Q15 and float32 second-order sections and verifies each the same way
(members, vertices, grid, search, the loop-gain proof: :func:`optseek.embedded.check_quantized`), and
finds ``min_bits`` (:func:`optseek.embedded.min_bits`).  The margin-0 row is the shipped design's
(``problems/designs/stw-robust-order8.json``), which settles at the band's edge.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import optseek
from optseek.embedded import check_quantized, min_bits, quantize
from optseek.fixed_order import design_inverse
from optseek.population_kinds import load_population

ROOT = Path(__file__).resolve().parents[2]
POPULATION = "problems/populations/stw-gain.toml"
#: The band margins designed with (fractions of each band half-width).
MARGINS = (0.0, 0.1, 0.2, 0.3)
FORMATS = ("q31", "q15", "f32")
HEADER = (
    "| band margin | float64 nominal / worst | q31 nominal / worst | q15 nominal / worst | f32 nominal / worst "
    "| min_bits |\n|---|---|---|---|---|---|"
)


def _ks(v: int | None) -> str:
    return "never" if v is None else str(v)


def row(margin: float) -> str:
    """One margin's row: the design, its three quantizations, ``min_bits``."""
    pb = optseek.load_problem("stw")
    pop = load_population(str(ROOT / POPULATION))
    res = design_inverse(pb, pop, order=8, method="lp", band_margin=margin)
    if not res.success:
        return f"| {margin:g} | no filter: {res.note} |  |  |  |  |"
    inv, d = res.inverse, int(res.d) if isinstance(res.d, int) else int(res.d[0])
    cells, ref = [], None
    for fmt in FORMATS:
        chk = check_quantized(pb, inv, quantize(inv, format=fmt, structure="sos", d=d), pop, d=d, reference=ref)
        if ref is None:
            cells.append(f"{_ks(chk.ks_float)} / {_ks(chk.worst_float)}")
            ref = chk
        mark = "" if chk.keeps else " (**loses**)"
        cells.append(f"{_ks(chk.ks_nominal)} / {_ks(chk.worst)}, {chk.verified.guarantee}{mark}")
    mb = min_bits(pb, inv, pop, structure="sos", d=d)
    return f"| {margin:g} | " + " | ".join(cells) + f" | {_ks(mb.bits)} |"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--margins", default=",".join(f"{m:g}" for m in MARGINS))
    args = p.parse_args()
    print(HEADER)
    for m in args.margins.split(","):
        print(row(float(m)), flush=True)


if __name__ == "__main__":
    main()
