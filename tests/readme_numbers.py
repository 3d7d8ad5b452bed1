"""The README's slow numbers, recomputed and compared (CI runs this after the suite: ``make readme-check``).

Some tables take minutes, too long for the test suite, so they are checked here:

* the ``ieej_hdd`` robustness table (``optseek robustness --problem ieej_hdd --r-max 3 ...``), a few
  minutes on 2 cores;
* the ``ieej_hdd`` resonance table of the closed-form inverses verified over the set
  (``problems/scripts/hdd_resonance_verify.py``), about 4 minutes;
* the embedded guide's ``ieej_hdd`` quantization table (``problems/scripts/embedded_table.py --problem
  ieej_hdd ...``, about 10 minutes), its cost tables (``problems/scripts/embedded_cost.py``) and its
  band-margin table (``problems/scripts/embedded_margin.py``);
* the shipped order-21 filter's row (``problems/designs/hdd-resonance-order21.json``) and the
  shipped robust input's (``problems/designs/hdd-resonance-robust-input.json``), each re-verified
  on the 1000 held-out members, the vertices, the grid and the search, about 2 minutes each;
* the intersample guide's tables (``problems/scripts/intersample_table.py``: 20 drives at the samples and
  for every instant, the shipped designs between samples on 1000 members), a few minutes, and its
  multirate table (``problems/scripts/multirate_table.py``), about a minute.

Run from the repository root::

    python -m tests.readme_numbers            # both
    python -m tests.readme_numbers robustness

Exit status 0 when every number matches, 1 otherwise (with the difference).
"""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROBUSTNESS = "optseek robustness --problem ieej_hdd --r-max 3 --sensitivity 0.001,0.01,0.05"
#: README method names in the resonance table -> the script's labels.
RESONANCE_ROWS = {
    "zero-order": "zero_order",
    "ZPETC": "zpetc",
    "ZMETC": "zmetc",
    "Taylor(2)": "taylor(order=2)",
    "x0_zero": "x0_zero(gamma=own_sample)",
}


def _readme() -> str:
    from .guide import text

    return text()


def check_robustness() -> list[str]:
    """The README's ieej_hdd robustness block against the command's output today."""
    from optseek.cli import main

    text = _readme()
    start = text.index(f"$ {ROBUSTNESS}\n") + len(f"$ {ROBUSTNESS}\n")
    table = text[start : text.index("```", start)]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(ROBUSTNESS.split()[1:])
    if code != 0:
        return [f"{ROBUSTNESS} exited {code}"]
    if out.getvalue() == table:
        return []
    return [f"README robustness table differs:\n--- README\n{table}--- today\n{out.getvalue()}"]


def check_resonance() -> list[str]:
    """The README's resonance table against ``problems/scripts/hdd_resonance_verify.py --json``."""
    proc = subprocess.run(
        [sys.executable, str(ROOT / "problems/scripts/hdd_resonance_verify.py"), "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        return [f"hdd_resonance_verify.py failed: {proc.stderr[-2000:]}"]
    rows = {r["method"]: r for r in json.loads(proc.stdout)}
    text = _readme()
    start = text.index("| method | `d` | members | vertices | grid | searched | worst |")
    lines = text[start:].split("\n\n")[0].splitlines()[2:]
    problems = []
    for line in lines:
        cells = [c.strip() for c in line.strip("|").split("|")]
        r = rows[RESONANCE_ROWS[cells[0]]]
        today = [str(r[k]) for k in ("d", "members_worst", "vertices", "grid", "searched", "worst_ks")]
        if cells[1:] != today:
            problems.append(f"resonance row {cells[0]}: README {cells[1:]}, today {today}")
    return problems


#: The README rows of the shipped designs, and the files they re-verify.
FILTER_ROW = "| **order-21 LP filter**"
FILTER_DESIGN = "problems/designs/hdd-resonance-order21.json"
ROBUST_ROW = "| **robust input, defaults**"
ROBUST_DESIGN = "problems/designs/hdd-resonance-robust-input.json"
#: At the samples, as the README's rows (the intersample guide's tables check every instant on the same members).
VERIFY = (
    "optseek verify --problem ieej_hdd --population problems/populations/hdd-resonance-1000.toml --json "
    "--no-intersample --design"
)


def _check_design_row(row: str, path: str) -> list[str]:
    """A README row of a shipped design against ``optseek verify`` of it today (and the members' median)."""
    import numpy as np

    import optseek
    from optseek.cli import main
    from optseek.designs import load_design
    from optseek.studies.spec import load_population
    from optseek.verification import verify_design

    pb = optseek.load_problem("ieej_hdd")
    f = load_design(ROOT / path, pb)
    design, kind, d = f.inverse, f.kind, f.d
    cmd = f"{VERIFY} {path}" + (f" --d {d}" if kind == "filter" else "")
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.chdir(ROOT):
        code = main(cmd.split()[1:])
    if code != 0:
        return [f"{cmd} exited {code}"]
    v = json.loads(out.getvalue())
    ks = [v[k]["worst_ks"] for k in ("members", "vertices", "grid", "searched")]
    # The members' median (the command reports worst cases only): the same members, re-simulated.
    pop = load_population(str(ROOT / "problems/populations/hdd-resonance-1000.toml"))
    traj = optseek.bang_bang(d) if kind == "filter" else optseek.Trajectory(np.array([0.0, pb.band.target]))
    members = verify_design(pb, pop, design, traj, grid=0, vertices=False, search=False)
    head = str(d) if kind == "filter" else "–"
    today = [head, f"{ks[0]} ({np.median(members.member_ks):g})", *map(str, ks[1:]), f"**{v['worst_ks']}**"]
    line = next(x for x in _readme().splitlines() if x.startswith(row))
    cells = [c.strip() for c in line.strip("|").split("|")][1:]
    return [] if cells == today else [f"{row}: README {cells}, today {today}"]


def check_filter() -> list[str]:
    """The README's order-21 filter row against ``optseek verify`` of the shipped design today."""
    return _check_design_row(FILTER_ROW, FILTER_DESIGN)


def check_robust() -> list[str]:
    """The README's robust-input row against ``optseek verify`` of the shipped input today."""
    return _check_design_row(ROBUST_ROW, ROBUST_DESIGN)


def _script(*args: str) -> tuple[str, list[str]]:
    """A script's output, or the reason it has none."""
    proc = subprocess.run([sys.executable, *args], capture_output=True, text=True, check=False, cwd=ROOT)
    if proc.returncode != 0:
        return "", [f"{' '.join(args)} failed: {proc.stderr[-2000:]}"]
    return proc.stdout, []


def check_embedded() -> list[str]:
    """The embedded guide's ``ieej_hdd`` quantization table against ``embedded_table.py`` today (about 10 minutes)."""
    from .guide import scripts_tables_differ

    out, failed = _script(*EMBEDDED_HDD)
    return failed or scripts_tables_differ(out)


def check_margin() -> list[str]:
    """The embedded guide's band-margin table against ``embedded_margin.py`` today (about a minute)."""
    from .guide import scripts_tables_differ

    out, failed = _script("problems/scripts/embedded_margin.py")
    return failed or scripts_tables_differ(out)


def check_costs() -> list[str]:
    """The embedded guide's cost tables (the designs per sample, the laws' updates) against ``embedded_cost.py``."""
    from .guide import scripts_tables_differ

    out, failed = _script("problems/scripts/embedded_cost.py")
    return failed or scripts_tables_differ(out)


def check_intersample() -> list[str]:
    """The intersample guide's tables (20 drives; the shipped designs on 1000 members) against the script today."""
    from .guide import scripts_tables_differ

    out, failed = _script("problems/scripts/intersample_table.py")
    return failed or scripts_tables_differ(out)


def check_multirate() -> list[str]:
    """The intersample guide's multirate table (``ieej_hdd`` at 1, 2 and 4 feedforward changes per period)."""
    from .guide import scripts_tables_differ

    out, failed = _script("problems/scripts/multirate_table.py")
    return failed or scripts_tables_differ(out)


#: The command of the embedded guide's ``ieej_hdd`` table.
EMBEDDED_HDD = (
    "problems/scripts/embedded_table.py", "--problem", "ieej_hdd", "--min-bits-count", "30", "--formats", "q31,q15",
)  # fmt: skip


CHECKS = {
    "robustness": check_robustness,
    "resonance": check_resonance,
    "filter": check_filter,
    "robust": check_robust,
    "embedded": check_embedded,
    "costs": check_costs,
    "margin": check_margin,
    "intersample": check_intersample,
    "multirate": check_multirate,
}


#: Checks that only run scripts in subprocesses (no in-process CLI with redirected stdout), so that one of them
#: can run on the second core beside the others: the ieej_hdd quantization table is most of the time.
BESIDE = ("embedded", "intersample")


def main(argv: list[str] | None = None) -> int:
    """Run the named checks (default: all); print what differs and how long each took.

    :data:`BESIDE` runs in a thread beside the others (its work is a subprocess): on two cores the whole
    check takes about as long as its longest part.
    """
    import threading
    import time

    names = (argv if argv is not None else sys.argv[1:]) or list(CHECKS)
    results: dict[str, tuple[list[str], float]] = {}
    lock = threading.Lock()

    def one(name: str) -> None:
        t0 = time.perf_counter()
        problems = CHECKS[name]()
        results[name] = (problems, time.perf_counter() - t0)
        # To the real stdout: a check beside the others finishes while one of them redirects sys.stdout to read
        # an in-process command's JSON, and a print would land in that command's output.
        line = f"readme numbers: {name}: {'ok' if not problems else 'DIFFERS'} ({results[name][1]:.0f} s)\n"
        with lock:
            sys.__stdout__.write(line)
            sys.__stdout__.flush()

    beside = [threading.Thread(target=one, args=(n,)) for n in names if n in BESIDE]
    for t in beside:
        t.start()
    for name in names:
        if name not in BESIDE:
            one(name)
    for t in beside:
        t.join()
    failed = [p for n in names for p in results[n][0]]
    for p in failed:
        print(p)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
