"""The README and the guide (``docs/guide/*.md``): where the tests read the numbers and examples they check."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The guide's pages, in the site's order (docs/index.md lists them).
GUIDE = ROOT / "docs" / "guide"


def pages() -> list[Path]:
    """The README, then every guide page."""
    return [ROOT / "README.md", *sorted(GUIDE.glob("*.md"))]


def text() -> str:
    """The README and the guide, one after the other (a table is found wherever it moved)."""
    return "\n\n".join(p.read_text() for p in pages())


def tables(output: str) -> list[list[str]]:
    """The Markdown tables in ``output``: each a list of its ``|`` lines.

    A table ends at a line that is not one of its rows; an HTML comment (a script's timing note) does not end it.
    """
    out: list[list[str]] = []
    current: list[str] = []
    for line in output.splitlines():
        if line.startswith("<!--"):
            continue
        if line.startswith("|"):
            current.append(line)
        elif current:
            out.append(current)
            current = []
    return [*out, current] if current else out


def table_with(row: str) -> list[str]:
    """The README's or guide's table that holds the line ``row`` (a data row: headers repeat across tables)."""
    for table in tables(text()):
        if row in table:
            return table
    raise AssertionError(f"no table in the README or the guide has the row {row!r}")


def scripts_tables_differ(output: str) -> list[str]:
    """Each table a script printed against the guide's table with the same first data row: what differs."""
    problems = []
    for table in tables(output):
        try:
            guide = table_with(table[2])
        except AssertionError as e:
            problems.append(str(e))
            continue
        if guide != table:
            problems.append("table differs:\n--- guide\n" + "\n".join(guide) + "\n--- today\n" + "\n".join(table))
    return problems
