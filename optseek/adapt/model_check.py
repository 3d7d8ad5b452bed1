"""Model checks: does the drive fit the model class and the declared range?

The model-based law (:mod:`.ident`) is only as good as its model: a drive outside the declared
range is estimated on the range's edge, and a drive with dynamics the model lacks leaves a
residual that no parameter explains.  Three tests, on the seeks alone (never the true loop):

* **fit against the noise level**: the residual's RMS against the noise level the seeks' tails
  show (:func:`~.safeguard.noise_level`, independent of the model).  Under the model the ratio is
  1 up to the two estimates' sampling errors; it fails when it exceeds ``1 + FIT_Z`` standard errors.
* **whiteness**: the Ljung-Box statistic of the residual over :data:`WHITENESS_LAGS` lags, per
  seek, summed (chi-square with ``seeks * lags`` degrees of freedom under the model); it fails
  beyond the ``1 - WHITENESS_ALPHA`` quantile.  Unmodelled dynamics leave a residual shaped like
  the input's transient: correlated.
* **the range's boundary**: a parameter within :data:`BOUNDARY_TOL` of its range's edge (unit
  coordinates).  Reported always; it fails the check only with one of the others (a drive *on*
  the edge fits; one beyond it leaves a residual the edge cannot explain).

References: G. M. Ljung and G. E. P. Box, "On a measure of lack of fit in time series models",
Biometrika 65 (1978); L. Ljung, *System Identification*, 2nd ed., Prentice Hall (1999), Sec. 16.6
(residual analysis).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.stats as ss

from ..lti import filter_tf
from ..results import Result
from ..settle import Band
from .estimation import Estimate
from .safeguard import MAD_EFFICIENCY, TAIL_FRACTION, noise_level

__all__ = ["BOUNDARY_TOL", "FIT_Z", "NOISE_FLOOR", "WHITENESS_ALPHA", "WHITENESS_LAGS", "ModelCheck", "check_model"]

#: Standard errors by which the residual's RMS may exceed the tails' noise level (one-sided 0.1 %).
FIT_Z = 3.09
#: Lags of the whiteness test.
WHITENESS_LAGS = 10
#: Level of the whiteness test.
WHITENESS_ALPHA = 1e-3
#: A unit coordinate this close to 0 or 1 is on the declared range's edge.
BOUNDARY_TOL = 1e-3
#: Noise level assumed when the tails show less (noise-free seeks), a fraction of the step: the
#: estimator stops at 1e-6 of each parameter's range (``estimation.SOLVER_TOL``), which leaves a
#: residual of about that order on an exact model.
NOISE_FLOOR = 1e-5


@dataclass(frozen=True)
class ModelCheck(Result):
    """The three model checks on one estimate (see the module).

    Attributes
    ----------
    fit_ratio : float
        Residual RMS over the tails' noise level.
    fit_limit : float
        The ratio's limit under the model.
    whiteness : float
        The Ljung-Box statistic, summed over seeks.
    whiteness_limit : float
        Its ``1 - WHITENESS_ALPHA`` quantile.
    on_boundary : tuple of str
        The parameters on their range's edge.
    passed : bool
        Whether the fit and the whiteness hold.
    reason : str
        What failed ('' when none did).
    """

    fit_ratio: float
    fit_limit: float
    whiteness: float
    whiteness_limit: float
    on_boundary: tuple[str, ...]
    passed: bool
    reason: str


def check_model(est: Estimate, seeks: Sequence[tuple[np.ndarray, np.ndarray]], band: Band) -> ModelCheck:
    """Test an estimate against its seeks: fit against the noise, whiteness, the range's edge.

    Parameters
    ----------
    est : Estimate
        The model-based estimate (:func:`~.estimation.estimate`).
    seeks : sequence of (r, y)
        The individual seeks it came from (not pooled: the tails' noise level is one seek's).
    band : Band
        The band (its target scales the noise floor).

    Returns
    -------
    ModelCheck
    """
    H = est.system
    res = [np.asarray(y, float) - filter_tf(H.num, H.den, np.asarray(r, float)) for r, y in seeks]
    ys = [np.asarray(y, float) for _, y in seeks]
    floor = NOISE_FLOOR * max(abs(band.target), 1e-300)
    sigma = max(noise_level(ys, band), floor)
    n = sum(e.size for e in res)
    m = sum(y.size - int(y.size * (1 - TAIL_FRACTION)) for y in ys)
    rms = float(np.sqrt(sum(float(e @ e) for e in res) / max(n, 1)))
    ratio = rms / sigma
    # Relative standard errors: the RMS of n samples (1 / sqrt(2 n)), the MAD of m (1 / sqrt(2 eff m)).
    limit = 1.0 + FIT_Z * float(np.sqrt(1.0 / (2.0 * n) + 1.0 / (2.0 * MAD_EFFICIENCY * max(m, 1))))
    q = 0.0
    for e in res if rms > floor else ():  # an exact model's residual is the solver's: nothing to test
        e = e - np.mean(e)
        N = e.size
        den = float(e @ e)
        if den <= 0 or N <= WHITENESS_LAGS + 1:
            continue
        rho = np.array([float(e[k:] @ e[:-k]) / den for k in range(1, WHITENESS_LAGS + 1)])
        q += N * (N + 2) * float(np.sum(rho**2 / (N - np.arange(1, WHITENESS_LAGS + 1))))
    q_limit = float(ss.chi2.ppf(1.0 - WHITENESS_ALPHA, WHITENESS_LAGS * max(len(res), 1)))
    names = [p for p, u in zip(est.params, est.unit, strict=True) if u <= BOUNDARY_TOL or u >= 1 - BOUNDARY_TOL]
    why = []
    if ratio > limit:
        why.append(f"the residual is {ratio:.2f} times the noise level (limit {limit:.2f})")
    if q > q_limit:
        why.append(f"the residual is not white (Ljung-Box {q:.0f} > {q_limit:.0f})")
    failed = bool(why)
    if names and failed:  # an estimate on the edge that fits is a drive on the edge; one that does not is beyond
        why.append(f"{', '.join(names)} on the declared range's edge")
    return ModelCheck(
        fit_ratio=ratio,
        fit_limit=limit,
        whiteness=q,
        whiteness_limit=q_limit,
        on_boundary=tuple(names),
        passed=not failed,
        reason="; ".join(why),
    )
