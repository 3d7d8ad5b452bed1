"""What each method costs on the DSP, per sample and per seek, for stw and ieej_hdd (the embedded guide's table).

Run from the repository root::

    python problems/scripts/embedded_cost.py

Every closed-form inverse at the ``d`` in 1 .. 10 that settles the nominal loop soonest, the shipped
fixed-order filters, the robust input tables and the ``y_d`` generator, each quantized to Q31 second-order
sections (an input as its table) and counted as the generated C runs it (:func:`optseek.embedded.implementation_cost`).
Then each adaptation law's update between seeks (:meth:`optseek.adapt.laws.AdaptLaw.update_cost`), after
``UPDATE_SEEKS`` seeks of a drive off the nominal model at the laws' defaults.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import optseek
from optseek.adapt import AdaptContext, Drive, adapt_drive, make_law
from optseek.designs import load_design
from optseek.embedded import implementation_cost, quantize
from optseek.errors import OptseekError
from optseek.inverses import METHODS
from optseek.population import loop_gain
from optseek.population_kinds import load_population
from optseek.simulation import simulate
from optseek.trajectories import bang_bang

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = {
    "stw": [("robust order-8 filter", "problems/designs/stw-robust-order8.json")],
    "ieej_hdd": [
        ("order-21 robust filter", "problems/designs/hdd-resonance-order21.json"),
        ("robust input table", "problems/designs/hdd-resonance-robust-input.json"),
    ],
}
#: The closed-form inverses counted, with their options (Method 1 and the infinite preactuation are not causal
#: stable filters: their rows say so).
CLOSED_FORMS = (
    ("exact", {}),
    ("preact_infinite", {}),
    ("zpetc", {}),
    ("zmetc", {}),
    ("taylor", {"order": 2}),
    ("zero_order", {}),
    ("x0_zero", {}),
    ("hinf", {}),
)
#: The adaptation laws counted, and per problem the model they are told, the drive, its |r| bound.
LAWS = ("ilc", "inverse", "kernel", "ident")
DRIVES = {
    "stw": ("problems/populations/stw-gain-1000.toml", 2.0),
    "ieej_hdd": ("problems/populations/hdd-resonance-1000.toml", 3.0),
}
#: Steps before the update is counted, within the default budget (the kernel law's count depends on its decay search).
UPDATE_SEEKS = 4
UPDATE_HEADER = (
    "| problem | law | seek samples `N` / inputs `M` | multiply-adds per update, as written | with the gain "
    "frozen | words kept | not counted |\n|---|---|---|---|---|---|---|"
)
HEADER = (
    "| problem | design | `d` | k_s (nominal, Q31) | sections | multiplies / adds per sample "
    "| state / coefficient / table words | preactuation | samples to the hold | multiplies per seek |\n"
    "|---|---|---|---|---|---|---|---|---|---|"
)


def _best_d(pb, inv):
    best = None
    for d in range(1, 11):
        try:
            ks = simulate(pb.system, inv, bang_bang(d, final=pb.band.target), band=pb.band).ks
        except OptseekError:
            continue
        if best is None or ks < best[1]:
            best = (d, ks)
    return best


def _row(pb, label, design, d, structure=None):
    structure = structure or ("fir" if d is None else "sos")
    q = quantize(design, format="q31", structure=structure, d=d)
    ks = simulate(pb.system, q.as_input(pb.system), optseek.Trajectory([0.0, pb.band.target]), band=pb.band).ks
    c = implementation_cost(q)
    sections = q.coeffs.shape[0] if q.coeffs.size else 0
    return (
        f"| {pb.name} | {label} | {d if d is not None else '-'} | {ks} | {sections} | {c.multiplies} / {c.adds} | "
        f"{c.state_words} / {c.coefficient_words} / {c.table_words} | {c.preactuation} | {c.samples} | "
        f"{c.multiplies_per_seek} |"
    )


def main() -> None:
    print(HEADER)
    for name in ("stw", "ieej_hdd"):
        pb = optseek.load_problem(name)
        for method, opts in CLOSED_FORMS:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", optseek.UnboundedInputWarning)  # Method 1: its row says why
                    inv = METHODS[method](pb.system, **opts)
            except OptseekError as e:
                print(f"| {name} | {method} | - | not designed: {e} |  |  |  |  |  |  |", flush=True)
                continue
            best = _best_d(pb, inv)
            if best is None:
                continue
            try:
                print(_row(pb, method, inv, best[0]), flush=True)
            except OptseekError:  # not a stable filter: its input as a table, if it rests
                try:
                    print(_row(pb, f"{method} (table)", inv, best[0], "fir"), flush=True)
                    continue
                except OptseekError as e2:
                    e = e2
                print(f"| {name} | {method} | {best[0]} | not exported: {e} |  |  |  |  |  |  |", flush=True)
        for label, path in SHIPPED[name]:
            f = load_design(ROOT / path, pb)
            print(_row(pb, label, f.inverse, f.d if f.kind == "filter" else None), flush=True)
    print()
    print(UPDATE_HEADER)
    for name in ("stw", "ieej_hdd"):
        for row in update_rows(name):
            print(row, flush=True)


def update_rows(name: str) -> list[str]:
    """Each law's update cost on a drive at +10 % loop gain (STW) or the population's first member (ieej_hdd)."""
    pb = optseek.load_problem(name)
    path, r_max = DRIVES[name]
    pop = load_population(ROOT / path)
    ctx = AdaptContext(pb, pop, pb.band, r_max=r_max)
    true = loop_gain(pb.system, 1.1) if name == "stw" else pop.member(pb, 0).system
    rows = []
    for law_name in LAWS:
        law = make_law(law_name, ctx)
        adapt_drive(
            Drive(true, pb.band, noise=0.01, seed=1), law, ctx, seeks=UPDATE_SEEKS, evaluation_seeks=0, optimum=False
        )
        c = law.update_cost()
        cells = [str(v) if v is not None else "–" for v in (c.multiply_adds, c.multiply_adds_fixed, c.memory_words)]
        rows.append(
            f"| {name} | {law_name}{f' (→ {c.law})' if c.law != law_name else ''} | {ctx.window} / {ctx.horizon} | "
            + " | ".join(cells)
            + f" | {c.not_counted or 'nothing'} |"
        )
    return rows


if __name__ == "__main__":
    main()
