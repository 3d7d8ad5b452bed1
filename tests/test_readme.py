"""The README's Python examples each run as pasted, on their own (a fresh namespace per block)."""

from __future__ import annotations

import re
from pathlib import Path


def _blocks() -> list[tuple[int, str]]:
    text = (Path(__file__).parents[1] / "README.md").read_text()
    return [(text[: m.start()].count("\n") + 2, m.group(1)) for m in re.finditer(r"```python\n(.*?)```", text, re.S)]


def test_readme_python_blocks_run_each_on_its_own():
    blocks = _blocks()
    assert len(blocks) >= 4
    namespace: dict = {}
    for line, block in blocks:
        ns: dict = {}  # on its own: a block that needs an earlier one's names fails here
        exec(compile("\n" * (line - 1) + block, "README.md", "exec"), ns)
        namespace |= ns
    assert namespace["res"].ks == 4 and namespace["res"].status == "optimal"
    assert namespace["robust"].ks == 8 and namespace["robust"].status == "optimal"  # the README quotes both
    fo = namespace["fo"]  # the fixed-order example: the README quotes its worst case and the zero-order's
    assert fo.worst_ks == 7 and fo.closed_form_worst["zero_order"] == 21
    assert namespace["shaped"].ks == 14  # the vibration example (12 without its rows: tests/test_vibration.py)


def test_readme_robustness_table_for_stw_is_what_the_command_prints(capsys):
    """The README's stw robustness table is this command's output, as printed today."""
    from optseek.cli import main

    cmd = "optseek robustness --problem stw --r-max 2 --sensitivity 0.001,0.01,0.05"
    text = (Path(__file__).parents[1] / "README.md").read_text()
    start = text.index(f"$ {cmd}\n") + len(f"$ {cmd}\n")
    table = text[start : text.index("$ optseek robustness --problem ieej_hdd", start)]
    assert main(cmd.split()[1:]) == 0
    assert capsys.readouterr().out == table
