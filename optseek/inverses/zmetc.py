"""Method 7: the Zero Magnitude Error Tracking Controller (eqs. 40-41)."""

from __future__ import annotations

from ..lti import reverse_poly
from ..systems import System, as_system
from .base import FilterInverse, filter_from_bn_inverse

__all__ = ["zmetc"]


def zmetc(system: System) -> FilterInverse:
    """ZMETC inverse of ``system`` (Method 7).

    ``Btilde_n^-1 = 1 / (b_0 z^mn + ... + b_mn)`` (eq. 40): the NMP zeros become
    poles reflected inside the unit circle, so ``|y/y_d| = 1`` on the circle
    (eq. 41) and ``kp = p``.  The reflected poles can ring (Fig. 15b).
    """
    system = as_system(system)
    f = system.factor()
    kp = f.p
    num, den, tn, td = filter_from_bn_inverse(f, [1.0], reverse_poly(f.bn), kp)
    return FilterInverse(
        name="zmetc",
        method=7,
        system=system,
        num=num,
        den=den,
        kp=kp,
        order=len(den) - 1,
        track_num=tn,
        track_den=td,
    )
