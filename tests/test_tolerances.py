"""docs/tolerances.md lists every named tolerance of the package with its value (tests/tolerances.py finds them)."""

from __future__ import annotations

from pathlib import Path

from tests.tolerances import table, tolerances

PAGE = Path(__file__).parents[1] / "docs" / "tolerances.md"


def test_the_page_lists_every_tolerance_with_its_value():
    assert len(tolerances()) >= 20
    assert PAGE.read_text().endswith(table()), "regenerate the table: python -m tests.tolerances"
