"""Every closed-form NMP inversion method of Fig. 12 / Section V.

One function per method, each returning an :class:`Inverse`:

========================  ======  ========================================
function                  method  reference
========================  ======  ========================================
:func:`exact`             1       eq. (22), unbounded ``r``
:func:`state_transfer`    2       eqs. (24)-(35), ``kp = n + p``
:func:`preact_infinite`   3       eq. (36), infinite preactuation
:func:`preact_truncated`  4       eq. (36) truncated to ``k0`` samples
:func:`x0_zero`           5       eq. (30) with the loop left at rest
:func:`zpetc`             6       eq. (38)
:func:`zmetc`             7       eq. (40)
:func:`taylor`            8       eq. (42)
:func:`zero_order`        9       eq. (44)
:func:`hinf`              10      H-infinity model matching (SOCP)
========================  ======  ========================================

:data:`INVERSE_METHODS` declares each method's options (:mod:`.registry`: the command line's
flags are built from it) and :data:`METHODS` maps each name to its function.
"""

from __future__ import annotations

from .base import FilterInverse, Inverse
from .exact import DEFAULT_GAMMA, PreloadedInverse, exact, preact_infinite, preact_truncated, state_transfer, x0_zero
from .hinf import hinf
from .registry import INVERSE_METHODS, METHODS, InverseMethod, Option, register_inverse
from .series import taylor, zero_order
from .zmetc import zmetc
from .zpetc import zpetc

__all__ = [
    "INVERSE_METHODS",
    "METHODS",
    "FilterInverse",
    "Inverse",
    "InverseMethod",
    "Option",
    "PreloadedInverse",
    "exact",
    "preact_infinite",
    "preact_truncated",
    "register_inverse",
    "state_transfer",
    "taylor",
    "x0_zero",
    "zero_order",
    "zmetc",
    "zpetc",
]

_GAMMA = Option("gamma", "choice", f"gamma convention (default {DEFAULT_GAMMA})", choices=("own_sample", "folded"))
for _m in (
    InverseMethod("exact", exact, summary="Method 1, eq. (22): unbounded r"),
    InverseMethod("state_transfer", state_transfer, (_GAMMA,), "Method 2, eqs. (24)-(35): kp = n + p"),
    InverseMethod("preact_infinite", preact_infinite, summary="Method 3, eq. (36): infinite preactuation"),
    InverseMethod(
        "preact_truncated",
        preact_truncated,
        (Option("k0", "count", "preactuation samples", required=True),),
        "Method 4, eq. (36) truncated to k0 samples",
    ),
    InverseMethod("x0_zero", x0_zero, (_GAMMA,), "Method 5, eq. (30) with the loop left at rest"),
    InverseMethod("zpetc", zpetc, summary="Method 6, eq. (38)"),
    InverseMethod("zmetc", zmetc, summary="Method 7, eq. (40)"),
    InverseMethod(
        "taylor", taylor, (Option("order", "count", "series order mT", required=True),), "Method 8, eq. (42)"
    ),
    InverseMethod("zero_order", zero_order, summary="Method 9, eq. (44)"),
    InverseMethod(
        "hinf",
        hinf,
        (
            Option("delta", "count", "target delay (without it a settle-aware search picks it)"),
            Option("order", "count", "filter order (default 13)", default=13),
            Option("normalize_dc", "flag", "scale the design to unity DC gain"),
        ),
        "Method 10: H-infinity model matching (SOCP)",
        design="optseek.hinf_search:settle_aware_hinf",  # imported when used: it evaluates seeks
    ),
):
    register_inverse(_m)
