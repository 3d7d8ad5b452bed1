"""Every command's ``--json`` output against the JSON Schema optseek ships for it (``optseek schema COMMAND``).

Each document is made here by the command itself (in process, the smallest inputs that exercise its
fields) and validated with ``jsonschema``, independently of the code that writes it; every field it has
must be described in the schema (a new field is documented, or this fails), and the envelope
(``command``, ``schema_version``) comes first.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from optseek.cli import main
from optseek.cli.output import SCHEMA_VERSION, SCHEMAS, schema

jsonschema = pytest.importorskip("jsonschema", reason="the schema tests need jsonschema (pip install jsonschema)")

ROOT = Path(__file__).resolve().parents[2]
SMOKE = str(ROOT / "problems/studies/smoke.toml")
GAIN = str(ROOT / "problems/populations/stw-gain.toml")
HDD12 = str(ROOT / "problems/populations/hdd-resonance-12.toml")

#: (schema, argv) per case; ``{tmp}`` is a temporary folder, ``{input}`` a saved min-ks design.
CASES = [
    ("inverse", ["inverse", "zero_order", "--problem", "stw", "--json"]),
    ("min-ks", ["min-ks", "--problem", "stw", "--r-max", "2", "--json"]),
    ("min-ks", ["min-ks", "--problem", "stw", "--r-max", "1.5", "--horizon", "60", "--band-margin", "0.9", "--json"]),
    ("min-ks", ["min-ks", "--problem", "stw", "--population", SMOKE, "--r-max", "2", "--horizon", "100", "--json"]),
    ("min-ks", ["min-ks", "--problem", "ieej_hdd", "--population", HDD12, "--r-max", "3", "--intersample", "16",
                "--json"]),
    ("multirate", ["multirate", "--problem", "ieej_hdd", "--r-max", "3", "--u-max", "0.03", "--horizon", "30",
                   "--rates", "2", "--json"]),
    ("robustness", ["robustness", "--problem", "stw", "--r-max", "2", "--sensitivity", "0.01", "--json"]),
    ("tradeoff", ["tradeoff", "--problem", "stw", "--json"]),
    ("verify", ["verify", "--problem", "stw", "--population", GAIN, "--design", "{input}", "--json", "--grid", "8"]),
    ("design-inverse", ["design-inverse", "--problem", "stw", "--population", SMOKE, "--order", "4", "--method", "lp",
                        "--max-rounds", "2", "--json"]),
    ("design-inverse orders", ["design-inverse", "--problem", "stw", "--population", SMOKE, "--orders", "4,5",
                               "--method", "lp", "--max-rounds", "2", "--json"]),
    ("export", ["export", "--problem", "stw", "--method", "zero_order", "--out", "{tmp}/c", "--json"]),
    ("adapt", ["adapt", "--problem", "stw", "--population", SMOKE, "--law", "ident", "--seeks", "2", "--count", "2",
               "--r-max", "2", "--json"]),
    ("study run", ["study", "run", SMOKE, "--out", "{tmp}/study", "--json"]),
    ("study status", ["study", "status", "{tmp}/study", "--json"]),
    ("study report", ["study", "report", "{tmp}/study", "--json"]),
]  # fmt: skip


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A folder with a saved min-ks input (for verify) and room for a study and an export."""
    tmp = tmp_path_factory.mktemp("json")
    return tmp


def _run(capsys, argv):
    code = main(argv)
    out = capsys.readouterr().out
    return code, json.loads(out)


def _check(doc: dict, name: str) -> None:
    s = schema(name)
    jsonschema.Draft202012Validator.check_schema(s)
    jsonschema.validate(doc, s, cls=jsonschema.Draft202012Validator)
    assert list(doc)[:2] == ["command", "schema_version"] and doc["schema_version"] == SCHEMA_VERSION
    undocumented = sorted(set(doc) - set(s["properties"]))
    assert undocumented == [], f"{name}: fields not in its schema: {undocumented}"


@pytest.mark.parametrize(("name", "argv"), CASES, ids=[f"{n}-{i}" for i, (n, _) in enumerate(CASES)])
def test_each_commands_json_is_valid_against_its_schema(capsys, workdir, name, argv):
    if "{input}" in argv:
        _, doc = _run(capsys, ["min-ks", "--problem", "stw", "--r-max", "2", "--horizon", "200", "--json"])
        (workdir / "input.json").write_text(json.dumps(doc))
    if name.startswith("study") and name != "study run" and not (workdir / "study").exists():
        assert main(["study", "run", SMOKE, "--out", str(workdir / "study")]) == 0
        capsys.readouterr()
    argv = [a.replace("{tmp}", str(workdir)).replace("{input}", str(workdir / "input.json")) for a in argv]
    if name == "study run":
        argv[argv.index("--out") + 1] += "-run"
    code, doc = _run(capsys, argv)
    assert code in (0, 1)
    assert doc["command"] == name
    _check(doc, name)


def test_the_bench_document_is_valid_against_its_schema(monkeypatch, capsys):
    """``optseek bench --json``, each section replaced by a stub of its shape (the sections' own tests time them)."""
    import optseek.cli.bench as b

    stub = {"quick": True}
    for fn in ("run_benchmark",):
        monkeypatch.setattr(b, fn, lambda *a, **k: [])
    for fn in ("robust_case", "batch_rate", "study_rate", "verdict_sweep", "nlp_bench", "adapt_bench",
               "hdd_member_times", "robust_hdd_bench"):  # fmt: skip
        if hasattr(b, fn):
            monkeypatch.setattr(b, fn, lambda *a, **k: dict(stub))
    monkeypatch.setattr(b, "startup_time", lambda *a, **k: 0.1)
    try:
        code, doc = _run(capsys, ["bench", "--quick", "--json"])
    except (TypeError, KeyError, AttributeError) as e:  # the stubs do not fit a section's printing: say so
        pytest.fail(f"bench stubs do not fit: {e}")
    assert code == 0
    _check(doc, "bench")


@pytest.mark.parametrize("name", SCHEMAS)
def test_every_schema_describes_every_field(name):
    s = schema(name)
    assert s["$schema"].endswith("2020-12/schema") and s["properties"]["schema_version"]["const"] == SCHEMA_VERSION
    assert set(s["required"]) <= set(s["properties"]) and {"command", "schema_version"} <= set(s["required"])
    bare = [k for k, p in s["properties"].items() if len(p.get("description", "")) < 10]
    assert bare == []


def test_a_document_missing_a_required_field_fails_validation():
    s = schema("inverse")
    doc = {"command": "inverse", "schema_version": SCHEMA_VERSION}
    with pytest.raises(jsonschema.ValidationError, match="required"):
        jsonschema.validate(doc, s, cls=jsonschema.Draft202012Validator)


def test_optseek_schema_prints_the_shipped_schema(capsys):
    assert main(["schema", "study", "status"]) == 0
    assert json.loads(capsys.readouterr().out) == schema("study status")
    assert main(["schema", "nope"]) == 1
    assert "the commands with one: adapt" in capsys.readouterr().err
