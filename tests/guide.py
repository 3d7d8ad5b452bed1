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
