"""Every public object is documented in numpydoc (issue 18): its sections, not just a summary line.

A public object is a function or class in some module's ``__all__``, defined in optseek.  A function
has its sections when it has Parameters (if it takes any) and Returns (or Yields, or returns None); a
class when it has Parameters or Attributes; an exception or warning needs neither.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import optseek


def _public() -> dict[str, object]:
    out: dict[str, object] = {}
    for info in pkgutil.walk_packages(optseek.__path__, "optseek."):
        if info.name.endswith("__main__"):
            continue
        mod = importlib.import_module(info.name)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name, None)
            ours = getattr(obj, "__module__", "").startswith("optseek")
            if (inspect.isfunction(obj) or inspect.isclass(obj)) and ours:
                out.setdefault(f"{obj.__module__}.{obj.__qualname__}", obj)
    return out


def _has_sections(obj: object) -> bool:
    doc = "\n" + (inspect.getdoc(obj) or "")
    has = lambda s: f"\n{s}\n---" in doc  # noqa: E731
    if inspect.isclass(obj):
        return issubclass(obj, (Exception, Warning)) or has("Parameters") or has("Attributes")
    sig = inspect.signature(obj)  # type: ignore[arg-type]
    params = [p for p in sig.parameters if p not in ("self", "cls")]
    returns_none = sig.return_annotation in (None, "None")
    return (has("Parameters") or not params) and (has("Returns") or has("Yields") or returns_none)


PUBLIC = _public()


def test_every_public_object_has_a_docstring():
    assert [k for k, obj in PUBLIC.items() if not (inspect.getdoc(obj) or "").strip()] == []


def test_every_public_object_has_its_numpydoc_sections():
    assert len(PUBLIC) > 300  # the walk found the package
    assert [k for k, obj in PUBLIC.items() if not _has_sections(obj)] == []


def test_a_function_without_sections_is_caught():
    def undocumented(x: int) -> int:
        """A summary only."""
        return x

    assert not _has_sections(undocumented)


#: numpydoc's order of the sections used here.
ORDER = ("Parameters", "Attributes", "Returns", "Yields", "Raises", "Examples")


def _sections_in_order(obj: object) -> list[str]:
    lines = (inspect.getdoc(obj) or "").splitlines()
    return [lines[i] for i in range(len(lines) - 1) if lines[i] in ORDER and lines[i + 1].startswith("---")]


def test_sections_come_once_each_in_numpydocs_order():
    bad = {k: s for k, obj in PUBLIC.items() if (s := _sections_in_order(obj)) != sorted(set(s), key=ORDER.index)}
    assert bad == {}


def test_every_public_module_has_an_api_page():
    """Every module of the package (but the private ``_version`` and the ``__main__`` entry points) is documented
    on one of the site's API pages (docs/api/*.rst)."""
    import pkgutil
    import re
    from pathlib import Path

    import optseek

    root = Path(__file__).parents[1]
    documented = set()
    for page in (root / "docs" / "api").glob("*.rst"):
        documented |= set(re.findall(r"\.\. automodule:: ([\w.]+)", page.read_text()))
    public = {
        m.name
        for m in pkgutil.walk_packages(optseek.__path__, "optseek.")
        if not any(part.startswith("_") for part in m.name.split("."))
    }
    assert sorted(public - documented) == []
