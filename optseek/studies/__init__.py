"""Design studies: populations of plants, every method on every member, resumable and parallel.

See :mod:`optseek.studies.spec` for the TOML format, :class:`Study` for the
Python interface, :mod:`optseek.studies.registry` for adding a study method and
``optseek study --help`` for the command line.
"""

from . import adapt_method, methods  # register min_ks, fixed_order and adapt in STUDY_METHODS
from .executors import Executor
from .registry import STUDY_METHODS, StudyMethod, register_study_method
from .spec import MethodSpec, StudyError, StudySpec, load_population, load_spec
from .study import Study

__all__ = [
    "STUDY_METHODS",
    "Executor",
    "MethodSpec",
    "Study",
    "StudyError",
    "StudyMethod",
    "StudySpec",
    "adapt_method",
    "load_population",
    "load_spec",
    "methods",
    "register_study_method",
]
