"""Modules of your own that register inverse methods, backends, population kinds or study methods.

The registries (:data:`optseek.inverses.INVERSE_METHODS`,
:data:`optseek.programs.backends.BACKENDS`, :data:`optseek.population_kinds.POPULATIONS`,
:data:`optseek.studies.STUDY_METHODS`) are filled when a module calls their ``register_*``
function.  In a script, importing the module is enough.  For the ``optseek`` command and for a
study's worker processes, name it:

* in the environment variable :data:`PLUGINS_ENV` (``OPTSEEK_PLUGINS=mypkg.inverses,other``), or
* as an entry point of the group :data:`ENTRY_POINT_GROUP` in your package's metadata::

      [project.entry-points."optseek.plugins"]
      mine = "mypkg.optseek_plugin"

:func:`load_plugins` imports each once per process; the command line calls it before it builds
its parser (so a registered method has its flags), and a study task before it runs.
"""

from __future__ import annotations

import importlib
import os
from importlib import metadata

from .errors import InputError

__all__ = ["ENTRY_POINT_GROUP", "PLUGINS_ENV", "PluginError", "load_plugins"]

#: Comma-separated module names to import.
PLUGINS_ENV = "OPTSEEK_PLUGINS"
#: The entry-point group whose entries are imported.
ENTRY_POINT_GROUP = "optseek.plugins"

_LOADED: set[str] = set()
#: The installed distributions are scanned for entry points once per process (a scan reads every
#: package's metadata, some milliseconds, and a study calls :func:`load_plugins` once per task).
_ENTRY_POINTS_SCANNED = False


class PluginError(InputError):
    """A plugin module that cannot be imported (the message names it and where it was named)."""


def load_plugins() -> tuple[str, ...]:
    """Import every plugin module named in :data:`PLUGINS_ENV` and the :data:`ENTRY_POINT_GROUP` entry points.

    Returns
    -------
    tuple of str
        The plugins imported so far in this process (each is imported once).

    Raises
    ------
    PluginError
        For a module that fails to import, with the error it raised.
    """
    for name in (n.strip() for n in os.environ.get(PLUGINS_ENV, "").split(",")):
        if name and name not in _LOADED:
            try:
                importlib.import_module(name)
            except (Exception, SystemExit) as e:  # any failure of the user's module (sys.exit too) is named
                raise PluginError(
                    f"cannot import plugin {name!r} named in {PLUGINS_ENV}: {type(e).__name__}: {e}; check that it "
                    "is on the Python path (PYTHONPATH) and imports on its own"
                ) from None
            _LOADED.add(name)
    global _ENTRY_POINTS_SCANNED
    if _ENTRY_POINTS_SCANNED:
        return tuple(sorted(_LOADED))
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        key = f"{ep.name}={ep.value}"
        if key not in _LOADED:
            try:
                ep.load()
            except (Exception, SystemExit) as e:  # as above, for an installed package's entry point
                raise PluginError(
                    f"cannot load the {ENTRY_POINT_GROUP} entry point {key!r}: {type(e).__name__}: {e}; reinstall "
                    "the package that declares it, or uninstall it"
                ) from None
            _LOADED.add(key)
    _ENTRY_POINTS_SCANNED = True  # after every one loaded: a failure is raised again on the next call
    return tuple(sorted(_LOADED))
