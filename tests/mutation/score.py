"""Mutation score per module from ``mutmut results --all true`` (run after ``mutmut run``).

    python -m tests.mutation.score            # table: module, killed, survived, no tests, score

The score is killed / (killed + survived + no tests + timeout); mutants not yet
checked are counted separately and left out of the score.
"""

from __future__ import annotations

import collections
import re
import subprocess
import sys

_LINE = re.compile(r"^\s*(?P<name>[\w.ǁ]+)__mutmut_\d+: (?P<status>.+?)\s*$")


def module_of(name: str) -> str:
    """``optseek.settle.xǁBandǁinside`` -> ``optseek.settle``; ``optseek.settle.x_certify_tail`` -> same."""
    parts = name.split(".")
    while parts and (parts[-1].startswith("x_") or parts[-1].startswith("xǁ")):
        parts.pop()
    return ".".join(parts)


def main() -> int:
    """Print the table; exit 0."""
    out = subprocess.run(
        [sys.executable, "-m", "mutmut", "results", "--all", "true"], capture_output=True, text=True, check=False
    ).stdout
    counts: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    for line in out.splitlines():
        m = _LINE.match(line)
        if m:
            counts[module_of(m["name"])][m["status"]] += 1
    print(f"{'module':<36}{'killed':>8}{'survived':>10}{'no tests':>10}{'timeout':>9}{'unchecked':>11}{'score':>8}")
    total: collections.Counter = collections.Counter()
    for mod in sorted(counts):
        c = counts[mod]
        total.update(c)
        _row(mod, c)
    _row("all", total)
    return 0


def _row(mod: str, c: collections.Counter) -> None:
    judged = c["killed"] + c["survived"] + c["no tests"] + c["timeout"]
    score = f"{100 * c['killed'] / judged:.0f}%" if judged else "-"
    print(
        f"{mod:<36}{c['killed']:>8}{c['survived']:>10}{c['no tests']:>10}{c['timeout']:>9}"
        f"{c['not checked']:>11}{score:>8}"
    )


if __name__ == "__main__":
    sys.exit(main())
