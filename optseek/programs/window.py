"""Infeasibility from a short window: certificates that hold for every horizon.

The band rows are causal: row ``k`` involves only ``r(0 .. k)``.  Keeping
the first ``W`` band rows after ``k_s`` (every plant), the box ``|r| <= r_max``
and the slew rows on ``r(0 .. k_s + W - 1)``, and dropping everything else
(rest at ``M``, later rows), relaxes the program; multipliers proving the
relaxation infeasible prove it for the full program, whatever ``M >= k_s + W``.
The relaxation is a linear program of ``k_s + W`` variables, solved by
Clarabel in a millisecond where the full program at ``M = 1000`` takes a
solver seconds.  ``W`` doubles from :data:`FIRST_WINDOW` until the window is
infeasible or reaches ``M``.  Every certificate is checked by
:func:`~optseek.programs.certificates.best_of_signs` on the full program.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .backends import get_backend
from .certificates import InfeasibilityCertificate, best_of_signs
from .formulation import SparseProgram
from .params import ProbeParams
from .policy import polyhedron_solver
from .rows import slew_matrix

__all__ = ["FIRST_WINDOW", "window_certificate"]

#: Band rows kept in the first relaxation (doubled while the relaxation is feasible).
FIRST_WINDOW = 8
#: Largest window tried: beyond it the relaxation is as costly as the program.
MAX_WINDOW_ROWS = 64


def window_certificate(
    program: SparseProgram, params: ProbeParams, *, time_limit: float = 5.0, box: float | None = None
) -> InfeasibilityCertificate | None:
    """A checked certificate that no input settles by ``params.ks``, from a window relaxation, or ``None``.

    Needs ``r_max``, or ``box``: without a box, huge inputs make almost every window feasible.  With
    ``params.r_max`` None, ``box`` bounds the relaxation's inputs instead, and the certificate (checked
    on ``params``, without a bound) excludes every input up to its radius, which is at least ``box``.
    The relaxation is solved by a backend that declares ``polyhedra``
    (:func:`~optseek.programs.policy.polyhedron_solver`; ``None`` when none is installed).

    Parameters
    ----------
    program : SparseProgram
        The program.
    params : ProbeParams
        The probe.
    time_limit : float
        Seconds for the polyhedron solver.

    Returns
    -------
    InfeasibilityCertificate or None
    """
    spec = program.spec
    M, ks, r_max, slew_max = spec.horizon, params.ks, params.r_max, params.slew_max
    r_max = box if r_max is None else r_max
    solver = polyhedron_solver()
    if r_max is None or ks >= M or solver is None:
        return None
    empty_polyhedron = get_backend(solver).empty_polyhedron
    Ss = program.condensed[0]
    lo_b, hi_b = params.band_limits
    W = FIRST_WINDOW
    while True:
        n = min(M, ks + W)
        rows = [S[ks:n, :n] for S in Ss]
        B = np.vstack(rows)
        m = B.shape[0]
        blocks = [B, -B, np.eye(n), -np.eye(n)]
        rhs = [np.full(m, hi_b), np.full(m, -lo_b), np.full(n, r_max), np.full(n, r_max)]
        if slew_max is not None:
            Dw = slew_matrix(n).toarray()[:n]  # r_k - r_{k-1}, r_{-1} = 0
            blocks += [Dw, -Dw]
            rhs += [np.full(n, slew_max), np.full(n, slew_max)]
        A = sp.csc_matrix(np.vstack(blocks))
        z = empty_polyhedron(A, np.concatenate(rhs), time_limit=time_limit)
        if z is not None:
            lam = z[m : 2 * m] - z[:m]  # S r >= lo gets a positive multiplier, S r <= hi a negative one
            mus = []
            for i in range(len(Ss)):
                mu = np.zeros(M)
                mu[ks:n] = lam[i * (n - ks) : (i + 1) * (n - ks)]
                mus.append(mu)
            v = None
            if slew_max is not None:
                off = 2 * m + 2 * n
                v = np.zeros(M + 1)
                v[:n] = z[off + n : off + 2 * n] - z[off : off + n]
            lam_rest = [np.zeros(x.size) for x in program.condensed[2]]
            cert = best_of_signs(spec, params, (mus, v, lam_rest), program.condensed)
            if cert.checked:
                return cert
            return None
        if n >= M or W >= MAX_WINDOW_ROWS:
            return None
        W *= 2
