"""Design studies: populations of plants, every method on every member, resumable and parallel.

See :mod:`optseek.studies.spec` for the TOML format, :class:`Study` for the
Python interface and ``optseek study --help`` for the command line.
"""

from .executors import Executor
from .spec import MethodSpec, StudyError, StudySpec, load_population, load_spec
from .study import Study

__all__ = ["Executor", "MethodSpec", "Study", "StudyError", "StudySpec", "load_population", "load_spec"]
