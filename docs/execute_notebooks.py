"""Execute every notebook in ``notebooks/`` in place, so that it is stored with its outputs and figures.

``make notebooks`` runs this; the docs site renders the stored outputs (it does not execute
them), and ``tests/test_notebooks.py`` checks that every stored notebook is executed, has a
figure and no error.  Run it after changing a notebook or what it shows.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
#: Longest a cell may take (the HDD notebook's robust design is the longest, about a minute).
CELL_TIMEOUT_S = 900


def execute(path: Path) -> float:
    """Execute ``path`` in a scratch directory and write it back with its outputs; return the seconds taken."""
    nb = nbformat.read(path, as_version=4)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        NotebookClient(
            nb, timeout=CELL_TIMEOUT_S, kernel_name="python3", resources={"metadata": {"path": tmp}}
        ).execute()
    nb.metadata.pop("widgets", None)
    for cell in nb.cells:  # run timestamps would make every re-run a diff
        cell.metadata.pop("execution", None)
        for out in cell.get("outputs", []):  # a warning's file name: the package's path, not this machine's
            if isinstance(out.get("text"), str):
                out["text"] = out["text"].replace(f"{ROOT}/", "")
    nbformat.write(nb, path)
    return time.perf_counter() - t0


def main(argv: list[str]) -> int:
    paths = [Path(a) for a in argv] or sorted(NOTEBOOKS.glob("*.ipynb"))
    for p in paths:
        print(f"{p.name}: {execute(p):.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
