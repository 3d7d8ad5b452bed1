"""Low-order robust inverse filters (paper Sections VII-VIII).

:func:`design_inverse` designs one filter ``r = Q(z) y_d`` of a chosen order for a
population of plants and verifies it on every member: a convex fixed-denominator
LP (:mod:`.lp`, with checked certificates) and a CasADi + IPOPT NLP with free poles
inside a radius ``rho`` (:mod:`.nlp`), warm-started from the LP or from a
closed-form inverse fitted to the order (:mod:`.warm`).
"""

from .design import CLOSED_FORM, METHODS, design_inverse
from .result import FixedOrderDesign, SolverReport, StartReport, filter_inverse
from .shape import DEFAULT_RHO, FilterShape

__all__ = [
    "CLOSED_FORM",
    "DEFAULT_RHO",
    "METHODS",
    "FilterShape",
    "FixedOrderDesign",
    "SolverReport",
    "StartReport",
    "design_inverse",
    "filter_inverse",
]
