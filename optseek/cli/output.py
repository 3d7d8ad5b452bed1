"""The JSON every command prints with ``--json``: its envelope, its schema version, and the schemas shipped.

Every document starts with ``command`` (``"min-ks"``, ``"study status"``) and ``schema_version``
(:data:`SCHEMA_VERSION`): a field is only ever added within a version; removing or retyping one raises
it.  The JSON Schema of each command ships in the package (``optseek/cli/schemas/<command>.json``,
:func:`schema`, ``optseek schema COMMAND``): each top-level field with its type and what it means.
``tests/cli/test_schemas.py`` validates every command's output against its schema.
"""

from __future__ import annotations

import argparse
import json
from functools import cache
from importlib import resources
from typing import Any

from ..errors import InputError
from ..jsonio import dumps

__all__ = ["SCHEMAS", "SCHEMA_VERSION", "document", "print_json", "schema"]

#: The version of every command's JSON layout (see the module docstring).
SCHEMA_VERSION = 1
#: The commands whose ``--json`` output has a shipped schema (``study run`` and ``study resume`` share one).
SCHEMAS = (
    "adapt",
    "bench",
    "design-inverse",
    "design-inverse orders",
    "export",
    "inverse",
    "min-ks",
    "multirate",
    "reproduce",
    "robustness",
    "study report",
    "study run",
    "study status",
    "tradeoff",
    "verify",
)


def document(command: str, payload: dict[str, Any]) -> dict[str, Any]:
    """``payload`` with the envelope: ``command`` and ``schema_version`` first.

    Parameters
    ----------
    command : str
        The command (one of :data:`SCHEMAS`).
    payload : dict
        What the command reports.

    Returns
    -------
    dict
    """
    return {"command": command, "schema_version": SCHEMA_VERSION} | payload


def print_json(command: str, payload: dict[str, Any]) -> None:
    """Print :func:`document` as strict JSON on standard output, flushed.

    Parameters
    ----------
    command : str
        The command.
    payload : dict
        What it reports.
    """
    print(dumps(document(command, payload)), flush=True)


@cache
def schema(command: str) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of ``command``'s ``--json`` output.

    Parameters
    ----------
    command : str
        One of :data:`SCHEMAS`.

    Returns
    -------
    dict

    Raises
    ------
    InputError
        For a command without a schema.
    """
    if command not in SCHEMAS:
        raise InputError(f"no JSON schema for {command!r}; the commands with one: {', '.join(SCHEMAS)}")
    text = resources.files("optseek.cli").joinpath("schemas", f"{command.replace(' ', '-')}.json").read_text()
    return dict(json.loads(text))


def add_parser(sub: Any) -> None:
    """Add ``schema`` to the top-level subparsers.

    Parameters
    ----------
    sub : Subparsers
        The top-level subparsers.
    """
    q = sub.add_parser(
        "schema",
        help="print the JSON Schema of a command's --json output",
        description="Print the JSON Schema (draft 2020-12) of a command's --json output: every top-level field with "
        "its type and what it means, and which are always there. Validate a document against it with any JSON "
        "Schema validator (python -m jsonschema, check-jsonschema).",
    )
    q.add_argument("name", nargs="+", metavar="COMMAND", help=f"the command: {', '.join(SCHEMAS)}")
    q.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """``optseek schema COMMAND``: print the schema; exit 0.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        The exit status.
    """
    print(json.dumps(schema(" ".join(args.name)), indent=1, ensure_ascii=False))
    return 0
