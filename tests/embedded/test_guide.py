"""The embedded guide's STW table is what problems/scripts/embedded_table.py computes today."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_the_stw_table_is_recomputed_cell_for_cell():
    proc = subprocess.run(
        [sys.executable, str(ROOT / "problems/scripts/embedded_table.py"), "--problem", "stw"],
        capture_output=True, text=True, check=True, timeout=600, cwd=ROOT,
    )  # fmt: skip
    rows = [line for line in proc.stdout.splitlines() if line.startswith("|")]
    guide = (ROOT / "docs/guide/embedded.md").read_text()
    start = guide.index(rows[0])
    block = [line for line in guide[start:].split("\n\n")[0].splitlines() if line.startswith("|")]
    assert block == rows
