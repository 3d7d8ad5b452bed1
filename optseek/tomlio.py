"""Reading TOML given as a path or as text, with errors that say which file and what is wrong."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from .errors import InputError

__all__ = ["read_toml"]


def read_toml(source: str | Path, what: str) -> dict[str, Any]:
    """The table in ``source``: a path to a TOML file, or TOML text (anything with a newline).

    Parameters
    ----------
    source : str or Path
        A file path or TOML text.
    what : str
        What the file is (``"study spec"``, ``"population file"``), for the messages.

    Returns
    -------
    dict
        The parsed top-level table.

    Raises
    ------
    InputError
        For a ``.toml`` path that does not exist, a file that cannot be read, or text that is not TOML.

    Examples
    --------
    >>> read_toml('name = "x"\\n', "study spec")
    {'name': 'x'}
    """
    text = str(source)
    path = Path(text)
    try:
        if "\n" not in text and path.exists():
            text = path.read_text()
        elif "\n" not in text and text.endswith(".toml"):
            raise InputError(f"{what} {text!r} not found")
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"the {what} is not valid TOML: {e}") from None
    except OSError as e:
        raise InputError(f"cannot read the {what} {text!r}: {e}") from None
