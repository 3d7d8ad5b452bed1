"""Method 7: the Zero Magnitude Error Tracking Controller (eqs. 40-41)."""

from __future__ import annotations

from ..lti import reverse_poly
from ..systems import System, as_system
from .base import FilterInverse, bn_inverse

__all__ = ["zmetc"]


def zmetc(system: System) -> FilterInverse:
    """ZMETC inverse of ``system`` (Method 7).

    ``Btilde_n^-1 = 1 / (b_0 z^mn + ... + b_mn)`` (eq. 40): the NMP zeros become
    poles reflected inside the unit circle, so ``|y/y_d| = 1`` on the circle
    (eq. 41) and ``kp = p``.  The reflected poles can ring (Fig. 15b).

    Parameters
    ----------
    system : System
        The system to invert (``H_CL`` for FFCLI, the plant for FFPI/FFMPI).

    Returns
    -------
    FilterInverse
        Order ``n`` (Table I), ``kp = p``.

    Examples
    --------
    >>> import optseek
    >>> H = optseek.load_problem("stw").system
    >>> optseek.inverses.zmetc(H).kp
    2
    """
    system = as_system(system)
    f = system.factor()
    return bn_inverse(system, name="zmetc", method=7, n_tilde=[1.0], d_tilde=reverse_poly(f.bn), kp=f.p)
