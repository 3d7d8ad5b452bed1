"""The embedded guide's STW table is what problems/scripts/embedded_table.py computes (ieej_hdd: make readme-check)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from ..guide import scripts_tables_differ, tables

ROOT = Path(__file__).resolve().parents[2]


def test_the_stw_table_is_recomputed_cell_for_cell():
    proc = subprocess.run(
        [sys.executable, str(ROOT / "problems/scripts/embedded_table.py"), "--problem", "stw"],
        capture_output=True, text=True, check=True, timeout=600, cwd=ROOT,
    )  # fmt: skip
    assert tables(proc.stdout), proc.stdout
    assert scripts_tables_differ(proc.stdout) == []
