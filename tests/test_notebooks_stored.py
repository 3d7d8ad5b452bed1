"""The notebooks are stored executed, top to bottom, with their figures (the docs site shows them as stored).

``make notebooks`` executes them in place; ``tests/test_notebooks.py`` (``pytest tests/test_notebooks.py``)
runs them again from scratch.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_stored_executed_in_order_with_a_figure_and_no_error(path):
    cells = [c for c in json.loads(path.read_text())["cells"] if c["cell_type"] == "code"]
    counts = [c["execution_count"] for c in cells]
    assert counts == list(range(1, len(cells) + 1)), "run `make notebooks` (every cell, in order, once)"
    outputs = [o for c in cells for o in c["outputs"]]
    assert not [o for o in outputs if o["output_type"] == "error"]
    assert any("image/png" in o.get("data", {}) for o in outputs), "a notebook shows at least one figure"


def test_there_are_the_seven_notebooks():
    assert len(NOTEBOOKS) == 7


#: An absolute path on a machine (a user's home, a CI work tree, a scratch directory).
MACHINE_PATH = r"(?<![\w.])/(?:home|root|work|tmp|Users|private)/[\w./-]+"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_no_machine_path_is_stored(path):
    """What the site shows must not carry the machine it was executed on (warnings print their file name)."""
    import re

    cells = json.loads(path.read_text())["cells"]
    texts = ["".join(o.get("text", "")) for c in cells for o in c.get("outputs", [])]
    assert [m for t in texts for m in re.findall(MACHINE_PATH, t)] == []
