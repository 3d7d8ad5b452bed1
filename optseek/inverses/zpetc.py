"""Method 6: the Zero Phase Error Tracking Controller (eqs. 38-39)."""

from __future__ import annotations

from ..lti import reverse_poly
from ..systems import System, as_system
from .base import FilterInverse, bn_inverse

__all__ = ["zpetc"]


def zpetc(system: System) -> FilterInverse:
    """ZPETC inverse of ``system`` (Method 6).

    ``Btilde_n^-1 = (b_0 z^mn + ... + b_mn) / B_n(1)^2`` (eq. 38): the NMP zeros
    reflected about the unit circle, so the ``y_d -> y`` map (eq. 39) is a
    zero-phase FIR filter with unity DC gain; ``kp = p + 2 mn``.

    Parameters
    ----------
    system : System
        The system to invert (``H_CL`` or a plant).

    Returns
    -------
    FilterInverse
        Order ``n + mn`` (Table I).

    Examples
    --------
    >>> import optseek
    >>> H = optseek.load_problem("stw").system
    >>> optseek.inverses.zpetc(H).kp
    6
    """
    system = as_system(system)
    f = system.factor()
    return bn_inverse(
        system, name="zpetc", method=6, n_tilde=reverse_poly(f.bn) / f.bn_at_one**2, d_tilde=[1.0], kp=f.p + 2 * f.mn
    )
