"""Model-based identification from seeks: the population's parameters by constrained, regularised least squares.

The model structure is the population's (:meth:`~optseek.population.Population.member_at`): its
parameters (the loop gain for ``loop_gain``; every mode's frequency, damping and gain for
``resonance``) are estimated from the seeks' ``(r, y)`` by

``min_u  sum_i ||y_i - H(u) r_i||^2 + lambda^2 ||u - u_0||^2``,  ``0 <= u <= 1``,

in the unit coordinates ``u`` of the population's :class:`~optseek.uncertainty.UncertaintySet`
(``u_0`` the nominal), by a trust-region Gauss-Newton method (``scipy.optimize.least_squares``,
``"trf"``, the box as bounds; a warm start from the last estimate).  The constraint is the range
the population states; the regulariser keeps parameters the seeks do not excite (a mode a
smooth input never rings) at their nominal values instead of wandering.

The noise is the drive's: the law estimates its level from the residuals,
``sigma^2 = RSS / (N - p)``, and the parameters' covariance as ``sigma^2 (J^T J + lambda^2 I)^-1``
(the Cramér-Rao bound of the linearised model at the estimate, for white Gaussian noise).  An
estimate is consistent when the loop is excited (a seek excites the gain at every sample of the
transient) and its standard deviation falls as ``1 / sqrt(seeks)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize as so

from ..errors import InputError
from ..lti import filter_tf
from ..population import NominalLike, Population
from ..results import Result
from ..systems import System
from ..uncertainty import Point

__all__ = ["MAX_MEMORY", "REGULARIZATION", "Estimate", "estimate"]

#: Weight ``lambda`` of the pull towards the nominal parameters (unit coordinates; a parameter
#: moved over its whole range costs as much as one residual of ``lambda`` times the step).
REGULARIZATION = 1e-2
#: Most recent seeks an estimate uses (older ones add little and cost a filter each).
MAX_MEMORY = 40
#: Relative step of the finite-difference Jacobian in unit coordinates.
FD_STEP = 1e-6
#: The solver's step and cost tolerances (``xtol``, ``ftol``): 1e-6 of the range, far below any
#: estimate's standard deviation from seeks with noise (1 % noise on one ``stw`` seek: ~7e-3), and it
#: saves an iteration or two of the solver's default 1e-8 on each adaptation step.
SOLVER_TOL = 1e-6


@dataclass(frozen=True, eq=False)
class Estimate(Result):
    """The identified parameters of one drive, their uncertainty and the noise level.

    Attributes
    ----------
    params : dict
        The estimate (the population's parameter names).
    std : dict
        Each parameter's standard deviation (linearised, at the estimated noise level).
    noise : float
        The measurement noise's estimated standard deviation (the step's fraction).
    residual : float
        The RMS of the data residuals.
    seeks : int
        Seeks used.
    iterations : int
        Function evaluations of the solver.
    success : bool
        The solver's convergence flag.
    system : System
        The estimated closed loop.
    unit, covariance : ndarray
        The estimate in unit coordinates and its covariance there.
    """

    params: dict[str, float]
    std: dict[str, float]
    noise: float
    residual: float
    seeks: int
    iterations: int
    success: bool
    system: System = field(repr=False)
    unit: np.ndarray = field(repr=False)
    covariance: np.ndarray = field(repr=False)
    _exclude = frozenset({"system", "unit", "covariance"})


def _data(seeks: Sequence[tuple[np.ndarray, np.ndarray]]) -> list[tuple[np.ndarray, np.ndarray]]:
    out = []
    for r, y in seeks[-MAX_MEMORY:]:
        r, y = np.asarray(r, float).ravel(), np.asarray(y, float).ravel()
        if r.size != y.size or r.size == 0 or not (np.all(np.isfinite(r)) and np.all(np.isfinite(y))):
            raise InputError("each seek must give finite r and y of the same length")
        out.append((r, y))
    if not out:
        raise InputError("an estimate needs at least one seek")
    return out


def estimate(
    population: Population,
    nominal: NominalLike,
    seeks: Sequence[tuple[np.ndarray, np.ndarray]],
    *,
    start: Point | None = None,
    regularization: float = REGULARIZATION,
) -> Estimate:
    """Estimate a drive's parameters from its seeks (constrained, regularised least squares).

    Parameters
    ----------
    population : Population
        The model structure and the range the parameters are constrained to.
    nominal : Problem or System
        The nominal the population is built around.
    seeks : sequence of (r, y)
        Each seek's loop input and measured output, sample 0 the first change of ``r``.
    start : dict, optional
        Where to start (the last estimate); default the nominal parameters.
    regularization : float
        ``lambda``, the pull towards the nominal (unit coordinates).

    Returns
    -------
    Estimate

    Raises
    ------
    InputError
        For no seeks, seeks of mismatched lengths or non-finite data, or a negative weight.

    Examples
    --------
    >>> import numpy as np, optseek
    >>> from optseek.population import LoopGainPopulation, loop_gain
    >>> pb = optseek.load_problem("stw")
    >>> r = np.ones(200)
    >>> y = optseek.lti.filter_tf(*(lambda s: (s.num, s.den))(loop_gain(pb.system, 1.1)), r)
    >>> round(estimate(LoopGainPopulation(), pb, [(r, y)]).params["gain"], 4)
    1.1
    """
    if not np.isfinite(regularization) or regularization < 0:
        raise InputError(f"regularization must be a non-negative number, got {regularization!r}")
    data = _data(seeks)
    U = population.uncertainty
    u0 = U.to_unit(U.nominal)
    x0 = np.clip(U.to_unit(U.check(start)) if start is not None else u0, 0.0, 1.0)
    ys = np.concatenate([y for _, y in data])

    def predict(u: np.ndarray) -> np.ndarray:
        sys = population.member_at(nominal, U.from_unit(u), origin="point").system
        with np.errstate(all="ignore"):
            out = np.concatenate([filter_tf(sys.num, sys.den, r) for r, _ in data])
        return np.nan_to_num(out, nan=1e6, posinf=1e6, neginf=-1e6)

    def residuals(u: np.ndarray) -> np.ndarray:
        return np.concatenate([predict(u) - ys, regularization * (u - u0)])

    sol = so.least_squares(
        residuals,
        x0,
        bounds=(0.0, 1.0),
        method="trf",
        diff_step=FD_STEP,
        x_scale=1.0,
        xtol=SOLVER_TOL,
        ftol=SOLVER_TOL,
        max_nfev=50 * (x0.size + 1),
    )
    u = np.asarray(sol.x, float)
    n, p = ys.size, u.size
    res = sol.fun[:n]
    rss = float(res @ res)
    sigma = float(np.sqrt(rss / max(n - p, 1)))
    J = np.asarray(sol.jac, float)
    info = J.T @ J  # includes the regulariser's rows (lambda^2 I)
    cov = sigma**2 * np.linalg.solve(info + 1e-15 * np.eye(p), np.eye(p))
    point = U.from_unit(u)
    std = {}
    for k, par in enumerate(U.parameters):
        span = par.width if par.scale != "log" else point[par.name] * np.log(par.high / par.low)
        std[par.name] = float(abs(span) * np.sqrt(max(cov[k, k], 0.0)))
    return Estimate(
        params=point,
        std=std,
        noise=sigma / max(abs(_target(nominal)), 1e-300),
        residual=float(np.sqrt(rss / n)),
        seeks=len(data),
        iterations=int(sol.nfev),
        success=bool(sol.success),
        system=population.member_at(nominal, point, origin="point").system,
        unit=u,
        covariance=cov,
    )


def _target(nominal: NominalLike) -> float:
    band = getattr(nominal, "band", None)
    return 1.0 if band is None else float(band.target)
