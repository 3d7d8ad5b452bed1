"""The named tolerances of the package, found by name, with the comment that says what each is for.

``python -m tests.tolerances`` prints the table of docs/tolerances.md; tests/test_tolerances.py
checks that the page lists every one with its value.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
import sys

import optseek

#: What a tolerance's name ends with.
PATTERN = re.compile(r"(_TOL|_RTOL|_ATOL|_EPS)$")


def tolerances() -> list[tuple[str, str, float, str]]:
    """``(module, name, value, comment)`` for every tolerance constant defined in optseek."""
    out = []
    for info in pkgutil.walk_packages(optseek.__path__, "optseek."):
        if info.name.endswith("__main__"):
            continue
        mod = importlib.import_module(info.name)
        lines = open(mod.__file__).read().splitlines()
        for i, line in enumerate(lines):
            m = re.match(r"^([A-Z][A-Z0-9_]*)\s*(?::[^=]*)?=", line)
            if not m or not PATTERN.search(m.group(1)):
                continue
            comment = []
            j = i - 1
            while j >= 0 and lines[j].startswith("#:"):
                comment.insert(0, lines[j][2:].strip())
                j -= 1
            out.append((info.name, m.group(1), getattr(mod, m.group(1)), " ".join(comment)))
    return out


def table() -> str:
    rows = ["| constant | value | what it is for |", "|---|---|---|"]
    bar = "\\|"  # a literal | inside a Markdown table cell
    rows += [f"| `{mod}.{name}` | {value:g} | {doc.replace('|', bar)} |" for mod, name, value, doc in tolerances()]
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    sys.stdout.write(table())
