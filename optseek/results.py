"""One base for optseek's results: ``to_dict()`` derived from the fields, strict JSON, ``to_pandas()``.

Every result is a frozen dataclass deriving from :class:`Result`.  Its
:meth:`~Result.to_dict` is built from its fields (minus the ones a class
excludes, e.g. the system it was computed for), renamed where the JSON
interface keeps an older name, plus the derived quantities a class adds
(``ts_ms`` from ``ks``, ...).  Values are converted by :func:`jsonable`:
arrays to lists, non-finite floats to ``null``, nested results and
dataclasses to dicts, so :func:`optseek.jsonio.dumps` never meets a value
JSON cannot hold.

One vocabulary across results: ``ks`` (samples) and ``ts``/``ts_ms``;
``r_ss`` for the final input; ``method`` for the registry name of an
inverse (``"zero_order"``) and ``label`` for its descriptive label;
``peak_r`` for ``max |r|``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from .jsonio import dumps, finite_or_none

__all__ = ["Result", "jsonable"]


def jsonable(v: Any) -> Any:
    """``v`` as plain JSON data: ``None``/bool/int/str, finite floats (else ``None``), lists and dicts.

    Parameters
    ----------
    v : object
        A field's value.

    Returns
    -------
    object

    Raises
    ------
    TypeError
        For a value with no JSON form (a defect in the result's declaration, not bad input).
    """
    if v is None or isinstance(v, (bool, str)):
        return v
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return finite_or_none(float(v))
    if isinstance(v, np.ndarray):
        if v.dtype.kind in "biu" or (v.dtype.kind == "f" and np.all(np.isfinite(v))):
            return v.tolist()
        return [jsonable(x) for x in v]  # row by row: nested arrays and non-finite scalars recurse
    if isinstance(v, Mapping):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    to_dict = getattr(v, "to_dict", None)
    if callable(to_dict):
        return to_dict()
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return {f.name: jsonable(getattr(v, f.name)) for f in dataclasses.fields(v)}
    raise TypeError(f"{type(v).__name__} has no JSON form; exclude the field or give the class a to_dict()")


class Result:
    """Base of the frozen result dataclasses (see the module docstring).

    A subclass sets :attr:`_exclude` (fields that are not data, or too large
    to write), :attr:`_rename` (field -> JSON key, where the interface keeps
    an older key) and overrides :meth:`_derived` to add computed entries.

    Attributes
    ----------
    (each subclass's fields)
        ``to_dict()`` writes them, plus what ``_derived`` adds, as strict JSON.
    """

    _exclude: ClassVar[frozenset[str]] = frozenset()
    _rename: ClassVar[Mapping[str, str]] = {}

    def _derived(self) -> dict[str, Any]:
        """Entries computed from the fields (``ts_ms`` from ``ks`` ...); none by default."""
        return {}

    def to_dict(self) -> dict[str, Any]:
        """The fields (as JSON data) and the derived entries; strict JSON (no NaN or infinity)."""
        assert dataclasses.is_dataclass(self)
        out = {
            self._rename.get(f.name, f.name): jsonable(getattr(self, f.name))
            for f in dataclasses.fields(self)
            if f.name not in self._exclude
        }
        out.update({k: jsonable(v) for k, v in self._derived().items()})
        return out

    def to_json(self, **kw: Any) -> str:
        """:meth:`to_dict` as strict JSON text."""
        return dumps(self.to_dict(), **kw)

    def to_pandas(self) -> Any:
        """The scalar entries of :meth:`to_dict` as a one-row ``pandas.DataFrame`` (tables override this)."""
        import pandas as pd

        row = {k: v for k, v in self.to_dict().items() if v is None or isinstance(v, (bool, int, float, str))}
        return pd.DataFrame([row])
