"""The ``optseek`` command line.

``optseek inverse METHOD --problem NAME|PATH`` evaluates one inversion method
over a problem's trajectory family; ``optseek reproduce`` prints the paper's
Table I and writes its figures; ``optseek min-ks`` certifies the minimum settle
time of any input; ``optseek robustness`` and ``optseek tradeoff`` study its
answers; ``optseek study`` runs design studies over plant populations;
``optseek design-inverse`` designs a low-order inverse filter for a population;
``optseek verify`` re-verifies any design over a population's uncertainty set;
``optseek bench`` times what users call; ``optseek problems`` lists shipped problems.
Results go to standard output (``--json`` for machines, strict JSON);
messages go to standard error.  Exit status: 0 success, 1 an optseek error
(bad input, verification failure, an unproved bound), 2 a usage error,
3 an internal error (a bug: please report it).

The package holds the parser and entry point (:mod:`.main`), the argument types
and flag groups the commands share (:mod:`.args`), one module per command group
(:mod:`.inverse`, :mod:`.programs`, :mod:`.study`, :mod:`.design`, :mod:`.verify`)
and the benchmarks (:mod:`.bench`).  The library never imports it.
"""

from .args import EXIT_ERROR, EXIT_INTERNAL, EXIT_OK, EXIT_USAGE
from .main import build_parser, main

__all__ = ["EXIT_ERROR", "EXIT_INTERNAL", "EXIT_OK", "EXIT_USAGE", "build_parser", "main"]
