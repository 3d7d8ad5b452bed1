"""Every closed-form NMP inversion method of Fig. 12 / Section V.

One function per method, each returning an :class:`Inverse`:

====================  ======  ==========================================
function              method  reference
====================  ======  ==========================================
:func:`exact`         1       eq. (22), unbounded ``r``
:func:`state_transfer`  2     eqs. (24)-(35), ``kp = n + p``
:func:`preact_infinite` 3     eq. (36), infinite preactuation
:func:`preact_truncated` 4    eq. (36) truncated to ``k0`` samples
:func:`x0_zero`       5       eq. (30) with the loop left at rest
:func:`zpetc`         6       eq. (38)
:func:`zmetc`         7       eq. (40)
:func:`taylor`        8       eq. (42)
:func:`zero_order`    9       eq. (44)
:func:`hinf`          10      H-infinity model matching (SOCP)
====================  ======  ==========================================

:data:`METHODS` maps each CLI name to its function.
"""

from __future__ import annotations

from collections.abc import Callable

from .base import FilterInverse, Inverse
from .exact import PreloadedInverse, exact, preact_infinite, preact_truncated, state_transfer, x0_zero
from .hinf import hinf
from .series import taylor, zero_order
from .zmetc import zmetc
from .zpetc import zpetc

__all__ = [
    "METHODS",
    "FilterInverse",
    "Inverse",
    "PreloadedInverse",
    "exact",
    "preact_infinite",
    "preact_truncated",
    "state_transfer",
    "taylor",
    "x0_zero",
    "zero_order",
    "zmetc",
    "zpetc",
]

#: CLI name -> method function.
METHODS: dict[str, Callable[..., Inverse]] = {
    "exact": exact,
    "state_transfer": state_transfer,
    "preact_infinite": preact_infinite,
    "preact_truncated": preact_truncated,
    "x0_zero": x0_zero,
    "zpetc": zpetc,
    "zmetc": zmetc,
    "taylor": taylor,
    "zero_order": zero_order,
    "hinf": hinf,
}
