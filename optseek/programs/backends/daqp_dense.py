"""DAQP, a dual active-set QP solver, on the condensed program (small horizons).

The condensed program has only ``r`` as variables: band rows ``S_i r``,
rest rows ``E_i r = x_ss,i`` and slew rows ``D r``; for ``"polytope"`` rest
also ``s_i >= |E_i r - x_ss,i|`` (one auxiliary variable per state, with a
tiny weight :data:`AUX_WEIGHT` so that the Hessian stays positive definite).  It is tiny and dense,
which an active-set method solves in microseconds; its matrices are built
once per program.  Over many plants a probe is solved by plant generation
(:meth:`DaqpBackend.solve`): over the plants the last probe needed, then with
those whose rows the answer violates, until it violates none.  Every DAQP call of one probe shares the probe's
``time_limit`` (DAQP's own ``time_limit`` setting, from daqp 0.11): its
iteration limit alone did not bound a solve (a phase 1 over twenty copies of
one plant ran for minutes under daqp 0.11.0).  Its conditioning degrades like ``|z_nmp|^M``, so it is used only up
to :data:`~optseek.programs.backends.DENSE_MAX_HORIZON` and every answer is verified.

An infeasible probe is answered with multipliers from a phase-1 QP (the
least band violation, with a tiny proximal term on ``r``); its optimality
conditions give a Farkas certificate whose residual is the proximal term.
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Sequence
from typing import Any, ClassVar

import daqp
import numpy as np

from ..formulation import BAND_SHRINK, SparseProgram
from ..params import ProbeParams
from ..rows import condensed_offsets, slew_limits
from ..spec import VIBRATION_REG
from .base import Backend, ProbeAnswer

__all__ = ["DaqpBackend"]

if "time_limit" not in inspect.signature(daqp.solve).parameters:  # pragma: no cover (daqp < 0.11)
    # Without a clock a solve is unbounded in time: refuse the backend (the registry says what to install).
    raise ImportError("daqp >= 0.11 is needed (its time_limit setting)")

#: Proximal weight of the phase-1 QP (it bounds the certificate's residual).
PHASE1_PROX = 1e-9
#: Largest number of general rows for which DAQP's own phase 1 certifies an infeasible probe: beyond it
#: the phase 1 (one slack per row) takes seconds while the fallback (Clarabel) certifies in a fraction.
PHASE1_MAX_ROWS = 600
#: A subset certificate (many plants) grows to at most this many plants and rows.
SUBSET_MAX_PLANTS = 12
PHASE1_SUBSET_ROWS = 1200
#: DAQP's primal feasibility tolerance, well inside the band shrink and BOUND_RTOL.
PRIMAL_TOL = 1e-10
_INF = 1e30
#: Hessian weight of the polytope's auxiliary variables (DAQP needs a positive definite Hessian); it only
#: picks, among the inputs that settle, one whose rest errors are small, and every answer is re-simulated.
AUX_WEIGHT = 1e-3
_EQ, _SOFT = 5, 0
#: Plant generation: a plant outside the subset joins when the subset's answer violates one of its rows
#: by more than this (in band units, well below the band shrink), at most ``LAZY_ADD`` plants a solve.
LAZY_TOL = 1e-9
LAZY_ADD = 8
#: DAQP exit flags: optimal, soft-optimal, infeasible (the others, the time limit -7 among them, are unknown).
_OPTIMAL, _INFEASIBLE = (1, 2), -1
#: DAQP's exit flag for a cycle detected among degenerate active sets.
_CYCLING = -2
#: The ``cycle_tol`` of a solve retried after cycling (DAQP's default is 10).  Twenty loop gains of
#: STW at ``k_s = 8``, ``M = 200`` cycle with daqp 0.11 at the default and solve at 100 in 189
#: iterations; without the retry the probe went to Clarabel (0.8 s instead of 0.07 s).
CYCLE_RETRY_TOL = 100


def _padded(A: np.ndarray, nv: int) -> np.ndarray:
    """Rows on ``r`` alone, with zero columns for the auxiliary variables."""
    return A if A.shape[1] == nv else np.hstack([A, np.zeros((A.shape[0], nv - A.shape[1]))])


class DaqpBackend(Backend):
    """Condensed QP ``min ||r - r_ss||^2`` (feasibility and energy) or the vibration objective, by DAQP.

    Parameters
    ----------
    program : SparseProgram
        The compiled program (as :class:`~optseek.programs.backends.Backend`).
    time_limit : float, optional
        Seconds per solve (default ``optseek.defaults``).
    """

    name: ClassVar[str] = "daqp"

    def __init__(self, program: SparseProgram, **kw: Any) -> None:
        super().__init__(program, **kw)
        spec = program.spec
        self.S, self.E, self.xs, self.D = program.condensed
        self.M = M = spec.horizon
        #: Band-row offsets (the held input's response past M for ``"hold"``; zeros otherwise).
        self.c = condensed_offsets(spec)
        self._poly = spec.rest == "polytope"
        H = 2.0 * np.eye(M)
        f = -2.0 * spec.r_ss * np.ones(M)
        if spec.objective == "vibration":  # ||R r + c||^2 + reg ||r - r_ss||^2 (see SparseProgram.objective)
            R, c, _ = spec.vibration_objective
            H = 2.0 * (R.T @ R + VIBRATION_REG * np.eye(M))
            f = 2.0 * (R.T @ c - VIBRATION_REG * spec.r_ss)
        self.Hr, self.fr = H, f
        self._objectives: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        #: Single-plant band and rest rows stacked once: a probe at ``ks`` takes the view ``[ks:]``.
        self._stacked: tuple[np.ndarray, np.ndarray] | None = None
        #: The last probe bounds' full vectors (every band row), keyed by ``(r_max, band, shrink)``.
        self._bounds: tuple[tuple, np.ndarray, np.ndarray] | None = None
        #: The plants the last probe needed (the next one starts from them).
        self.warm_plants: set[int] = set()

    def _nv(self, plants: Sequence[int]) -> int:
        """Variables of the QP over ``plants``: ``r``, then (polytope rest) each plant's ``s_i`` in order."""
        return self.M + (sum(self.xs[i].size for i in plants) if self._poly else 0)

    def _objective(self, nv: int) -> tuple[np.ndarray, np.ndarray]:
        """The Hessian and linear term over ``nv`` variables (the auxiliary ones at :data:`AUX_WEIGHT`).

        Built once per ``nv`` (``daqp.solve`` leaves its arguments as they were; tests/programs check it).
        """
        hit = self._objectives.get(nv)
        if hit is None:
            M = self.M
            H = np.zeros((nv, nv))
            H[:M, :M] = self.Hr
            H[M:, M:] = AUX_WEIGHT * np.eye(nv - M)
            hit = self._objectives[nv] = (H, np.concatenate([self.fr, np.zeros(nv - M)]))
        return hit

    def _rest_rows(self, i: int, box: np.ndarray, margin: float, a: int, nv: int) -> tuple:
        """Plant ``i``'s rest rows ``(A, up, lo, sense)``: the box, or the polytope's ``2 n + 1`` rows.

        Its auxiliary variables ``s_i`` are columns ``a .. a + n`` of the ``nv``.
        """
        E, x = self.E[i], self.xs[i]
        n = x.size
        if not self._poly:
            sense = _EQ if self.program.spec.rest == "exact" else _SOFT
            return _padded(E, nv), x + box, x - box, np.full(n, sense, dtype=np.int32)
        A = np.zeros((2 * n + 1, nv))
        A[:n, : self.M] = E  # E r - s <= x_ss
        A[:n, a : a + n] = -np.eye(n)
        A[n : 2 * n, : self.M] = E  # E r + s >= x_ss
        A[n : 2 * n, a : a + n] = np.eye(n)
        A[2 * n, a : a + n] = self.program.spec.rest_weights[i]  # G's <= margin
        up = np.concatenate([x, np.full(n, _INF), [margin]])
        lo = np.concatenate([np.full(n, -_INF), x, [-_INF]])
        return A, up, lo, np.zeros(2 * n + 1, dtype=np.int32)

    def _daqp(self, deadline: float, *args: object) -> tuple:
        """One ``daqp.solve`` with the time left before ``deadline`` (retried once on cycling); -7 when none is left."""
        left = deadline - time.perf_counter()
        if left <= 0:
            return None, None, -7, {}
        out = daqp.solve(*args, primal_tol=PRIMAL_TOL, time_limit=left)
        left = deadline - time.perf_counter()
        if out[2] == _CYCLING and left > 0:
            out = daqp.solve(*args, primal_tol=PRIMAL_TOL, time_limit=left, cycle_tol=CYCLE_RETRY_TOL)
        return out

    def _rows(
        self, params: ProbeParams, shrink: float, plants: Sequence[int] | None = None, *, stacked: bool = True
    ) -> tuple[Any, ...]:
        """The condensed QP over ``plants`` (default all): ``(H, f, A, bu, bl, sense)``, rows on ``r`` included.

        ``stacked``: one plant with band, rest and ``|r|`` rows only takes :meth:`_single_rows`.
        """
        M, s = self.M, self.program.spec
        ks, band, r_max, slew_max = params.ks, params.band, params.r_max, params.slew_max
        eps = shrink * (band.below + band.above)
        which = list(range(len(self.S)) if plants is None else plants)
        if stacked and len(self.S) == 1 and not self._poly and slew_max is None and s.vibration_rows is None:
            return self._single_rows(params, eps)
        nv = self._nv(which)
        boxes, margins = s.rest_box(band), s.rest_margins(band)
        blocks, up, lo, sense = [], [], [], []
        for i in which:
            blocks.append(_padded(self.S[i][ks:], nv))
            c = self.c[i][ks:]
            up.append(band.target + band.above - eps - c)
            lo.append(band.target - band.below + eps - c)
            sense.append(np.zeros(c.size, dtype=np.int32))
        a = M
        for i in which:
            A_i, u_i, l_i, s_i = self._rest_rows(i, boxes[i], float(margins[i]), a, nv)
            a += self.xs[i].size
            blocks.append(A_i)
            up.append(u_i)
            lo.append(l_i)
            sense.append(s_i)
        if slew_max is not None:
            lw, u = slew_limits(M, slew_max, s.r_ss)
            blocks.append(_padded(self.D, nv))
            up.append(u)
            lo.append(lw)
            sense.append(np.zeros(M + 1, dtype=np.int32))
        if s.vibration_rows is not None:
            Av, vlo, vhi = s.vibration_rows
            blocks.append(_padded(Av, nv))
            up.append(vhi)
            lo.append(vlo)
            sense.append(np.where(vlo == vhi, _EQ, 0).astype(np.int32))
        rb = r_max if r_max is not None else _INF
        A = np.vstack(blocks)
        free = np.full(nv - M, _INF)
        bu = np.concatenate([np.full(M, rb), free, *up])
        bl = np.concatenate([np.full(M, -rb), -free, *lo])
        sn = np.concatenate([np.zeros(nv, dtype=np.int32), *sense])
        return (*self._objective(nv), A, bu, bl, sn)

    def _single_rows(self, params: ProbeParams, eps: float) -> tuple[Any, ...]:
        """:meth:`_rows` for one plant with only band, rest and ``|r|`` rows (the common probe), from one stack.

        The rows ``[S; E]`` are stacked once; the probe at ``ks`` is the view from row ``ks`` on, the
        same rows in the same order as the general path builds (tests/programs check both agree).
        """
        M, s, band, ks = self.M, self.program.spec, params.band, params.ks
        if self._stacked is None:
            sense = _EQ if s.rest == "exact" else _SOFT
            n = self.xs[0].size
            A = np.vstack([self.S[0], self.E[0]])
            sn = np.concatenate([np.zeros(M + self.S[0].shape[0], dtype=np.int32), np.full(n, sense, dtype=np.int32)])
            self._stacked = (A, sn)
        A, sn = self._stacked
        rb = params.r_max if params.r_max is not None else _INF
        key = (rb, band, eps)
        if self._bounds is None or self._bounds[0] != key:
            # [|r| bounds (M), band rows (all of them), rest rows] for these bounds; a search changes only ks
            box, c, x = s.rest_box(band)[0], self.c[0], self.xs[0]
            bu = np.concatenate([np.full(M, rb), band.target + band.above - eps - c, x + box])
            bl = np.concatenate([np.full(M, -rb), band.target - band.below + eps - c, x - box])
            self._bounds = (key, bu, bl)
        _, bu, bl = self._bounds
        # The probe drops band rows 0 .. ks-1: the bounds lose entries M .. M+ks-1 and sn (whose first
        # M + ks entries are all zeros) its first ks.
        return (
            *self._objective(M),
            A[ks:],
            np.concatenate([bu[:M], bu[M + ks :]]),
            np.concatenate([bl[:M], bl[M + ks :]]),
            sn[ks:],
        )

    def solve(self, params: ProbeParams) -> ProbeAnswer:
        """One probe by plant generation; on infeasibility, a phase-1 solve for the certificate.

        The QP is solved over a subset of the plants (the last probe's, or the nominal one) and its
        answer checked on every plant's rows; the plants it violates most (:data:`LAZY_ADD`) join and
        it is solved again.  A subset's answer that holds for every plant solves the whole program
        (up to the auxiliary weights of the plants left out, :data:`AUX_WEIGHT`), and a subset that
        no input settles proves the whole program infeasible: on the 65 lightly damped HDD plants
        of a robust round this is several times faster than one solve over all of them (BENCH.md).
        """
        deadline = time.perf_counter() + self.time_limit
        M = self.M
        chosen = sorted(self.warm_plants) if self.warm_plants else [0]
        while True:
            H, f, A, bu, bl, sn = self._rows(params, BAND_SHRINK, chosen)
            x, fval, flag, _ = self._daqp(deadline, H, f, A, bu, bl, sn)
            if flag in _OPTIMAL:
                r = np.asarray(x)[:M].copy()
                add = self._violators(r, params, chosen)
                if not add:
                    self.warm_plants = set(chosen)
                    return ProbeAnswer("feasible", f"daqp exitflag {flag}", r=r, objective=float(fval))
                chosen = sorted({*chosen, *add})
                continue
            if flag == _INFEASIBLE:
                self.warm_plants = set(chosen)
                return ProbeAnswer(
                    "infeasible",
                    "daqp exitflag -1 (infeasible)",
                    multipliers=self._certify(params, deadline, chosen, A.shape[0]) if self.certify else None,
                )
            if time.perf_counter() >= deadline:
                return ProbeAnswer("unknown", f"time limit ({self.time_limit:g} s) reached (daqp exitflag {flag})")
            return ProbeAnswer("unknown", f"daqp exitflag {flag}")

    def _certify(self, params: ProbeParams, deadline: float, chosen: list[int], rows: int) -> tuple | None:
        """Multipliers proving the program infeasible, from the infeasible subset ``chosen`` if small enough."""
        P = len(self.S)
        mult = None
        if params.r_max is not None and params.slew_max is None and P == 1:
            # A few rows after ks usually decide (the band rows are causal): a QP of ks + W variables,
            # where the full phase 1 has a slack per row (0.4 ms against 1.6 ms on STW at M = 100).
            mult = self._window_certificate(params, deadline)
        if mult is None and rows <= (PHASE1_MAX_ROWS if len(chosen) == P or P == 1 else PHASE1_SUBSET_ROWS):
            mult = self._phase1(params, deadline, None if len(chosen) == P else chosen)
        if mult is None and P > 1 and len(chosen) > 1:  # many plants: a few of them usually suffice
            mult = self._subset_certificate(params, deadline)
        if mult is None and params.r_max is not None and params.slew_max is None and P > 1:
            mult = self._window_certificate(params, deadline)
        return mult

    def _violators(self, r: np.ndarray, params: ProbeParams, chosen: Sequence[int]) -> list[int]:
        """The plants outside ``chosen`` whose band or rest rows ``r`` violates, worst first (at most LAZY_ADD)."""
        spec = self.program.spec
        ks, band = params.ks, params.band
        eps = BAND_SHRINK * (band.below + band.above)
        hi, lo = band.target + band.above - eps, band.target - band.below + eps
        boxes, margins = spec.rest_box(band), spec.rest_margins(band)
        inside = set(chosen)
        worst: list[tuple[float, int]] = []
        for i in range(len(self.S)):
            if i in inside:
                continue
            y = self.S[i][ks:] @ r + self.c[i][ks:]
            e = self.E[i] @ r - self.xs[i]
            v = max(float(np.max(y - hi, initial=0.0)), float(np.max(lo - y, initial=0.0)))
            if spec.rest == "polytope":
                v = max(v, float(spec.rest_weights[i] @ np.abs(e)) - float(margins[i]))
            elif spec.rest == "exact":
                v = max(v, float(np.max(np.abs(e), initial=0.0)))
            else:
                v = max(v, float(np.max(np.abs(e) - boxes[i], initial=0.0)))
            if v > LAZY_TOL:
                worst.append((v, i))
        worst.sort(reverse=True)
        return [i for _, i in worst[:LAZY_ADD]]

    def _window_certificate(self, params: ProbeParams, deadline: float) -> tuple | None:
        """Phase 1 on the first ``W`` band rows only, with ``|r| <= r_max`` kept.

        Dropping constraints relaxes the program, so multipliers proving the
        relaxation infeasible prove the program infeasible; the relaxation
        involves only ``r(0 .. ks + W - 1)`` (the band rows are causal), a QP of
        a few dozen variables.  ``W`` doubles until the window is infeasible.
        """
        M, P = self.M, len(self.S)
        ks, (lo_b, hi_b), r_max = params.ks, params.band_limits, params.r_max
        assert r_max is not None  # only called with a box on r
        W = 8
        while ks + W <= M:
            n = ks + W
            m = P * W
            # min prox ||r - r_ss||^2 + ||s||^2 over |r| <= r_max, s free, lo <= S r - s <= hi
            A1 = np.zeros((m, n + m))
            for i, S in enumerate(self.S):
                A1[i * W : (i + 1) * W, :n] = S[ks:n, :n]
            rows = np.arange(m)
            A1[rows, n + rows] = -1.0  # -I on the slacks
            H1 = np.zeros((n + m, n + m))
            diag = np.arange(n + m)
            H1[diag[:n], diag[:n]] = PHASE1_PROX
            H1[diag[n:], diag[n:]] = 1.0
            f1 = np.zeros(n + m)
            f1[:n] = -PHASE1_PROX * self.program.spec.r_ss
            bu1, bl1 = np.empty(n + 2 * m), np.empty(n + 2 * m)
            bu1[:n], bu1[n : n + m], bu1[n + m :] = r_max, _INF, hi_b
            bl1[:n], bl1[n : n + m], bl1[n + m :] = -r_max, -_INF, lo_b
            _, _, flag, info = self._daqp(deadline, H1, f1, A1, bu1, bl1, np.zeros(n + 2 * m, dtype=np.int32))
            if flag not in _OPTIMAL and flag != _INFEASIBLE:
                return None  # out of time: the probe stays infeasible-uncertified
            lam = np.asarray(info["lam"])[n + m :]
            if flag == 1 and np.max(np.abs(lam)) > 1e-9:
                mus = []
                for i in range(P):
                    mu = np.zeros(M)
                    mu[ks:n] = lam[i * W : (i + 1) * W]
                    mus.append(mu)
                return mus, None, [np.zeros(x.size) for x in self.xs], None
            W *= 2
        return None

    def _subset_certificate(self, params: ProbeParams, deadline: float) -> tuple | None:
        """Multipliers from a few plants: a subset that no input settles proves the whole program infeasible.

        Too many rows for one phase 1 (many plants): starting from the nominal plant, the plant the
        subset's input violates most joins until the subset is infeasible (at most
        :data:`SUBSET_MAX_PLANTS` plants, :data:`PHASE1_SUBSET_ROWS` rows); its phase-1 multipliers,
        zero on the other plants, are checked on the whole program like any others.
        """
        ks, (lo_b, hi_b) = params.ks, params.band_limits
        chosen = [0]
        while len(chosen) <= SUBSET_MAX_PLANTS:
            qp = self._rows(params, BAND_SHRINK, chosen)
            x, _, flag, _ = self._daqp(deadline, *qp)
            if flag == _INFEASIBLE:
                return self._phase1(params, deadline, chosen) if qp[2].shape[0] <= PHASE1_SUBSET_ROWS else None
            if flag not in _OPTIMAL:
                return None
            r = np.asarray(x)[: self.M]
            worst, pick = 0.0, -1
            for i in range(len(self.S)):
                if i in chosen:
                    continue
                y = self.S[i][ks:] @ r + self.c[i][ks:]
                v = float(max(np.max(y - hi_b), np.max(lo_b - y), 0.0))
                if v > worst:
                    worst, pick = v, i
            if pick < 0:
                return None  # the subset's input settles every plant's band rows: its rest rows decide
            chosen.append(pick)
        return None

    def _phase1(self, params: ProbeParams, deadline: float, plants: Sequence[int] | None = None) -> tuple | None:
        """Multipliers of ``min 0.5||v||^2 + 0.5 eps ||r||^2`` s.t. every general row holds up to ``v``.

        With all rows relaxed (the box on ``r`` kept) the phase-1 problem is always feasible, and at its
        optimum the row multipliers equal the violations ``v``: a Farkas certificate up to ``eps``.
        With ``plants``, only their rows (the other plants' multipliers are zero).
        """
        M, P, ks = self.M, len(self.S), params.ks
        which = list(range(P)) if plants is None else list(plants)
        nv = self._nv(which)
        _, _, A, bu, bl, sn = self._rows(params, 0.0, which)
        m = A.shape[0]
        A1 = np.hstack([A, -np.eye(m)])
        H1 = np.diag(np.concatenate([np.full(nv, PHASE1_PROX), np.ones(m)]))
        f1 = np.concatenate([-PHASE1_PROX * self.program.spec.r_ss * np.ones(M), np.zeros(nv - M + m)])
        bu1 = np.concatenate([bu[:nv], np.full(m, _INF), bu[nv:]])
        bl1 = np.concatenate([bl[:nv], np.full(m, -_INF), bl[nv:]])
        sn1 = np.concatenate([sn[:nv], np.zeros(m, dtype=np.int32), sn[nv:]])
        _, _, flag, info = self._daqp(deadline, H1, f1, A1, bu1, bl1, sn1)
        if flag != 1:
            return None
        lam = np.asarray(info["lam"])[nv + m :]  # multipliers of the general rows
        nb = self.S[0].shape[0]
        mus = [np.zeros(nb) for _ in range(P)]
        lams = [np.zeros(x.size) for x in self.xs]
        i = 0
        for j in which:
            mus[j][ks:] = lam[i : i + nb - ks]
            i += nb - ks
        for j in which:
            n = self.xs[j].size
            if self._poly:  # the polytope's rows E r - s <= x_ss and E r + s >= x_ss both carry E r; then G's <= m
                lams[j] = lam[i : i + n] + lam[i + n : i + 2 * n]
                i += 2 * n + 1
            else:
                lams[j] = lam[i : i + n]
                i += n
        v = None
        if params.slew_max is not None:
            v = lam[i : i + M + 1]
            i += M + 1
        vib = self.program.spec.vibration_rows
        nu = lam[i : i + vib[0].shape[0]] if vib is not None else None
        return mus, v, lams, nu
