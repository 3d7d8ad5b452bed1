"""The README and the guide: every Python example runs as pasted, on its own (a fresh namespace per block); the
front page's headline numbers are the guide's tested ones; every shipped file the pages name exists."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from .guide import GUIDE, ROOT, pages, text

#: Lines of the README at most: a front page, the rest is the guide.
README_MAX_LINES = 300


def _blocks(path: Path) -> list[tuple[int, str]]:
    body = path.read_text()
    return [(body[: m.start()].count("\n") + 2, m.group(1)) for m in re.finditer(r"```python\n(.*?)```", body, re.S)]


@pytest.fixture(scope="module")
def namespace(tmp_path_factory) -> dict:
    """Every Python block of the README and the guide, each run on its own; their names, merged."""
    import os

    merged: dict = {}
    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("examples"))  # the examples write their files (input.json) where they run
    try:
        for page in pages():
            for line, block in _blocks(page):
                ns: dict = {}  # on its own: a block that needs an earlier one's names fails here
                exec(compile("\n" * (line - 1) + block, str(page.relative_to(ROOT)), "exec"), ns)
                merged[page.stem] = merged.get(page.stem, {}) | ns
    finally:
        os.chdir(here)
    return merged


def test_the_python_examples_run_and_say_what_the_text_says(namespace):
    front, programs = namespace["README"], namespace["programs"]
    assert front["seek"].ks == 5 and front["res"].ks == 4 and front["res"].status == "optimal"
    assert front["robust"].ks == 8 and front["robust"].verification.guarantee == "certified"
    assert programs["res"].ks == 4 and programs["res"].status == "optimal"
    assert programs["robust"].ks == 8 and programs["robust"].status == "optimal"  # the guide quotes both
    ends = {(n, rest): (b.ks, b.status) for n, rest, b in programs["ends_all"]}  # the end conditions' block
    assert ends[("stw", "exact")] == ends[("stw", "hold")] == (4, "optimal")
    assert ends[("ieej_hdd", "exact")] == (53, "optimal") and ends[("ieej_hdd", "hold")] == (5, "optimal")
    fo = namespace["fixed-order"]["fo"]  # the guide quotes its worst case and the zero-order's
    assert fo.worst_ks == 7 and fo.closed_form_worst["zero_order"] == 21
    assert namespace["hdd"]["shaped"].ks == 7  # the vibration example (5 without its rows: tests/test_vibration.py)


def test_the_readme_is_a_front_page():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= README_MAX_LINES
    assert len(list(GUIDE.glob("*.md"))) >= 8


def _cells(table_text: str, row_start: str) -> list[str]:
    line = next(x for x in table_text.splitlines() if x.startswith(row_start))
    return [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]  # an escaped \| is a cell's own


def test_the_headline_numbers_are_the_guides_tested_ones():
    """Each headline cell against the guide's table it summarises (those tables are checked cell by cell:
    tests/test_verification.py, tests/readme_numbers.py), so a number changed in one place fails here."""
    readme, guide = (ROOT / "README.md").read_text(), text()
    head = {c[0]: c[1] for c in (_cells(readme, f"| {q}") for q in (
        "least settle time", "one input for every loop gain", "an order-8 filter", "the HDD resonance population",
        "adaptation on STW", "the drive's own bound",
    ))}  # fmt: skip
    stw = guide[guide.index("| design | worst `k_s` over [0.85, 1.15] | guarantee |") :]
    one_input = _cells(stw, "| `min-ks --population ... --r-max 2 --horizon 200` (one input)")[1]
    order8 = _cells(stw, "| `design-inverse --order 8 --method lp`")[1]
    zero_order = _cells(stw, "| zero-order, ZPETC")[1].split(",")[0].strip()
    assert head["one input for every loop gain in ±15 %, proved over the whole interval"].startswith(f"{one_input} ")
    assert head["an order-8 filter for the same range, proved"].startswith(f"{order8} samples, against {zero_order} ")
    hdd = guide[guide.index("| design | `d` | members (median) | vertices | grid | searched | worst |") :]
    hdd = hdd.split("\n\n")[0]
    robust = _cells(hdd, "| **robust input, defaults**")[-1].strip("*")
    filt = _cells(hdd, "| **order-21 LP filter**")[-1].strip("*")
    closed = min(int(_cells(hdd, f"| {m} |")[-1]) for m in ("zero-order", "ZPETC", "ZMETC", "Taylor(2)", "x0_zero"))
    want = f"robust input {robust}, order-21 filter {filt}, best closed form {closed} "
    assert head["the HDD resonance population, 1000 held-out drives"].startswith(want)
    emb = guide[guide.index("| design | format | structure | k_s nominal (float64) |") :].split("\n\n")[0]
    m9 = [_cells(emb, f"| zero-order (Method 9) | {f} | sos |") for f in ("q31", "q15")]
    o8 = _cells(emb, "| robust order 8 | q31 | sos |")
    nominal = m9[0][3].split()[0]
    worst = m9[0][4].split()[1].strip("(),")  # float64's worst, which both formats keep (the cell: "q (float),")
    assert all(c[3].split()[0] == nominal and c[7] == "yes" for c in m9)
    q15_worst = m9[1][4].split()[0]
    row = _cells(readme, "| Method 9 and the robust order-8 filter on a DSP")[1]
    want = f"Method 9 keeps its {nominal} nominal and {worst} worst in Q31 and Q15 ({q15_worst} worst in Q15; "
    assert row.startswith(want + f"`min_bits` {m9[0][-1]});")
    assert f"keeps {o8[3].split()[0]} / {o8[4].split()[0]} in Q31 only (`min_bits` {o8[-1]}:" in row
    margin = _cells(guide, "| 0.1 |")  # the band-margin table: margin, float64, q31, q15, f32, min_bits
    assert margin[4].startswith(margin[1] + ",") and "loses" not in margin[4]  # float32 keeps float64's k_s
    assert f"with a 0.1 band margin it keeps {margin[1]} in float32 too (`min_bits` {margin[5]})" in row
    ident = _cells(guide, "| `ident`, σ = 1 % | 1000 |")
    assert ident[7] == "100 %" and "within 1 sample" in head["adaptation on STW ±15 %, 1 % noise, 10 steps"]
    in_model = _cells(guide, "| `ident`, σ = 1 % | 40 | 6 / 20 |")  # the 40 drives' repeats: 10 steps beyond
    reps = [int(v) for v in in_model[-1].split(" / ")]
    seeks = f"on 40 of the drives {10 + reps[0]} physical seeks at the median, {10 + reps[1]} at the worst"
    assert seeks in head["adaptation on STW ±15 %, 1 % noise, 10 steps"]
    assert head[
        "least settle time on STW with `\\|r\\| <= 2`, over inputs of 100 free samples that rest by then, proved"
    ].startswith("4 samples")
    ends = guide[guide.index("| loop | exact rest at `M` | polytope | **hold**") :].split("\n\n")[0]
    nominal, members = _cells(ends, "| `ieej_hdd` nominal |"), _cells(ends, "| `ieej_hdd` members 0–29")
    own = next(v for k, v in head.items() if k.startswith("the drive's own bound on `ieej_hdd`"))
    assert own == (
        f"{nominal[3].strip('*')} samples; {members[3].strip('*')} on 30 resonance drives, as an independent LP finds "
        f"(resting by M = 100: {nominal[1]}) ([programs](docs/guide/programs.md))"
    )
    # Table I: the rows that match the paper, counted in the stored reproduction (make golden re-runs it)
    import json

    rows = json.loads((ROOT / "tests" / "golden" / "table1_stw.json").read_text())["rows"]
    same = sum(abs(r["min_ts_ms"] - r["paper_ts_ms"]) < 5e-4 and r["kp"] == r["paper_kp"] for r in rows)
    assert _cells(readme, "| the paper's Table I")[1].startswith(f"{same} of its {len(rows)} rows as printed")


def test_every_shipped_file_the_pages_name_exists():
    """A new user copies the commands: every ``problems/...`` path and every linked page must be there."""
    missing = []
    for page in pages():
        body = page.read_text()
        for path in sorted(set(re.findall(r"(problems/[\w./-]+\.(?:toml|json|py))", body))):
            if not (ROOT / path).exists():
                missing.append(f"{page.name}: {path}")
        for link in re.findall(r"\]\(([^)#]+\.md)\)", body):
            if not (page.parent / link).exists():
                missing.append(f"{page.name}: link {link}")
    assert missing == []


def test_the_stw_robustness_table_is_what_the_command_prints(capsys):
    """The guide's stw robustness table is this command's output, as printed today."""
    from optseek.cli import main

    cmd = "optseek robustness --problem stw --r-max 2 --sensitivity 0.001,0.01,0.05"
    body = text()
    start = body.index(f"$ {cmd}\n") + len(f"$ {cmd}\n")
    table = body[start : body.index("$ optseek robustness --problem ieej_hdd", start)]
    assert main(cmd.split()[1:]) == 0
    assert capsys.readouterr().out == table


def test_the_reference_lists_every_adaptation_law():
    """The reference's ``optseek adapt`` line names every registered law (it once left out ``kernel``)."""
    from optseek.adapt.laws import LAWS

    line = next(x for x in (GUIDE / "reference.md").read_text().splitlines() if x.startswith("optseek adapt "))
    listed = re.search(r"--law ([\w|]+)", line).group(1).split("|")
    assert sorted(listed) == sorted(LAWS)


def test_the_between_samples_headline_is_the_intersample_guides():
    """The README's every-instant row against docs/guide/intersample.md's per-drive table (which make readme-check
    recomputes): the nominal drive's two optima and the members' range."""
    readme = (ROOT / "README.md").read_text()
    guide = (ROOT / "docs" / "guide" / "intersample.md").read_text()
    table = guide[guide.index("| drive | k_s at the samples (optimum there) |") :].split("\n\n")[0]
    nominal = _cells(table, "| nominal |")
    members = [_cells(table, f"| member {i} |") for i in range(20)]
    cont = sorted(int(m[3]) for m in members)
    assert all(m[5] == "optimal" for m in members) and nominal[5] == "optimal"
    row = _cells(readme, "| the same for every instant between samples, proved")[1]
    assert row.startswith(
        f"{nominal[3]} samples, where the samples' optimum leaves the band between samples until sample {nominal[2]}; "
        f"{cont[0]}–{cont[-1]} on 20 resonance drives"
    )


def test_the_every_instant_adaptation_headline_is_the_intersample_guides():
    """The README's every-instant adaptation row against the guide's table (problems/scripts/adapt_between_table.py
    prints it): the drives within 1 for every instant with the axes and with kernel."""
    readme = (ROOT / "README.md").read_text()
    guide = (ROOT / "docs" / "guide" / "intersample.md").read_text()
    table = guide[guide.index("| law | drives | gap at the samples: median / worst |") :].split("\n\n")[0]
    axes = _cells(table, "| `ident`, no model check, every instant, robust along 2 axes |")
    kernel = _cells(table, "| `kernel` (learns and redesigns at the samples) |")
    row = _cells(readme, "| adaptation for every instant on 30 `ieej_hdd` resonance drives")[1]
    seeks_table = text()
    budgeted = _cells(seeks_table, "| `ieej_hdd` resonance, `ident` redesigning for every instant, robust along 2 axes")
    assert axes[1] == kernel[1] == budgeted[1] == "30"
    med, worst = budgeted[4].split(" / ")
    assert (
        f"for every instant on {axes[4]} drives, in {med} physical seeks at the median and {worst} at the worst "
        f"within the default budget of 1000 ({axes[5]} in an earlier run without a budget"
    ) in row
    assert f"`kernel`, which sees only the samples, on {kernel[4]} in that earlier run" in row
    assert budgeted[2] == budgeted[3] == "0 / 1"  # within 1 at the samples and for every instant, under the budget


def test_the_seek_budget_headline_is_the_adaptation_guides():
    """The README's off-model adaptation row against the guide's physical-seek table (adapt_seeks_table.py)."""
    readme, guide = (ROOT / "README.md").read_text(), text()
    table = guide[guide.index("| drives, law, noise, budget | drives | gap, median / worst |") :].split("\n\n")[0]
    one = _cells(table, "| STW off the model, `kernel` and `ident`, σ = 1 %, 1000 seeks |")
    three = _cells(table, "| STW off the model, `kernel`, σ = 3 %, 1000 seeks |")
    hdd = _cells(table, "| `ieej_hdd` resonance, `kernel`, σ = 1 %, 1000 seeks |")
    far = _cells(
        table, "| STW far from the model (open-loop pole 0.6, 0.65), `kernel` and `ident`, σ = 1 %, 1000 seeks |"
    )
    row = _cells(readme, "| adaptation on drives the model does not describe")[1]
    # the README says "ends at each drive's own optimum" at 1 %, and "within 1" on ieej_hdd
    assert one[2] == far[2] == "0 / 0" and int(three[2].split(" / ")[1]) <= 2 and hdd[2].split(" / ")[1] == "1"
    m1, w1 = one[4].split(" / ")
    free = _cells(table, "| STW off the model, `kernel`, σ = 1 %, no budget |")[4].split(" / ")[1]
    assert f"at 1 % noise in {m1} physical seeks at the median and {w1} at the worst ({free} at the worst" in row
    assert f"at 3 %: {three[4]} seeks)" in row and f"at the samples ({hdd[4]} seeks)" in row
    assert one[5] == three[5] == hdd[5] == far[5] == "0" and "no drive ends worse than its start" in row
    # the far drives' seeks, one per drive in the guide's bullet, and their median in the table
    a, b = (int(x) for x in re.search(r"the far drives at theirs in (\d+) and (\d+)", row).groups())
    assert far[4] == f"{(a + b) / 2:g} / {max(a, b)}"
