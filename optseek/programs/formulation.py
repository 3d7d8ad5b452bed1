"""The sparse formulation: states as variables, dynamics as equalities.

In a balanced realization this is well conditioned and its size grows
linearly with the horizon; the condensed form ``y = G r`` is not (its
Toeplitz ``G`` has condition number about ``|z_nmp|^M``).  Rows are stored
once; a probe only changes row bounds (:meth:`SparseProgram.bounds`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .params import ProbeParams
from .rows import condensed_rows, slew_limits, slew_matrix
from .spec import VIBRATION_REG, ProgramSpec

__all__ = ["BAND_SHRINK", "SparseProgram", "owners"]

#: Solvers see the band shrunk by this fraction of its width, so that their
#: feasibility tolerance cannot push a returned output outside the true band.
BAND_SHRINK = 1e-6


def row_kinds(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Masks of equality rows (``lo == hi``), finite upper sides and finite lower sides of ``lo <= A z <= hi``."""
    eq = np.isfinite(lo) & (lo == hi)
    return eq, np.isfinite(hi) & ~eq, np.isfinite(lo) & ~eq


@dataclass(frozen=True)
class Layout:
    """Where each variable block and row block of a :class:`SparseProgram` starts."""

    ncol: int
    nrow: int
    xcols: tuple[int, ...]  # first state column of each plant
    dyn: tuple[int, ...]  # first dynamics row of each plant
    term: tuple[int, ...]  # first rest row (x(M) = x_ss, or within the tail box) of each plant
    band: tuple[int, ...]  # first band row of each plant
    slew: int  # first slew row
    peak: int  # first peak row
    vib: int = 0  # first vibration row
    nvib: int = 0  # vibration rows
    #: ``"polytope"`` rest only: first auxiliary column ``s >= |x(M) - x_ss|`` and first polytope row of
    #: each plant (``n`` rows ``x(M) + s >= x_ss``, then ``G's <= margin``; the rest rows hold ``x(M) - s``)
    aux: tuple[int, ...] = ()
    poly: tuple[int, ...] = ()
    #: The plant whose states each plant's rows read: itself, or (``"hold"`` rest) an earlier plant whose
    #: realization has the same ``A`` and ``B`` arrays (:func:`owners`), which then has no states, dynamics
    #: or rest rows of its own.
    owner: tuple[int, ...] = ()


def owners(spec: ProgramSpec) -> tuple[int, ...]:
    """For each plant, the plant whose states its rows read (itself unless it shares an earlier one's).

    A plant shares when its realization's ``A`` and ``B`` are the very arrays of an earlier plant's (an
    instant's output on the loop's state: :meth:`optseek.sampled.SampledLoop.instant_systems` with
    ``like``) and the rest is ``"hold"``: its band rows are then ``C_i x(k) + D_i r(k)`` on the owner's
    states, exactly the rows a copy of those states would give, and the copy's dynamics, which repeat the
    owner's, are left out.  Other rests keep a state block per plant (their rest rows are per plant).

    Parameters
    ----------
    spec : ProgramSpec
        The program.

    Returns
    -------
    tuple of int
    """
    out: list[int] = []
    seen: dict[tuple[int, int], int] = {}
    for i, p in enumerate(spec.plants):
        ss = p.realization
        key = (id(ss.A), id(ss.B))
        j = seen.get(key) if spec.rest == "hold" else None
        out.append(i if j is None else j)
        seen.setdefault(key, i)
    return tuple(out)


@dataclass(frozen=True, eq=False)
class SparseProgram:
    """Rows ``lo <= A z <= hi`` and column bounds for one :class:`ProgramSpec`.

    Variables ``z = [r(0..M-1), (t), x^1(1..M), ..., x^P(1..M)]`` where ``t``
    is the peak variable of the ``"peak"`` objective, then for ``"polytope"``
    rest ``s^1, ..., s^P`` with ``s^i >= |x^i(M) - x_ss,i|``; the vibration
    rows (:mod:`optseek.vibration`), dense in ``r``, come after the plants'
    rows, the polytope rows last.  A plant that shares an earlier plant's
    realization (:func:`owners`: an instant between samples on its loop's
    state) has band rows on that plant's states and no states of its own.  For ``"hold"`` rest a plant has no rest
    rows and ``M + W`` band rows, the last ``W`` dense on ``x(M)`` (``C A^j``).

    Parameters
    ----------
    spec : ProgramSpec
        What to compile.
    """

    spec: ProgramSpec

    @cached_property
    def layout(self) -> Layout:
        """Index ranges of variables and row blocks."""
        s = self.spec
        M = s.horizon
        col = M + (1 if s.objective == "peak" else 0)
        xcols: list[int] = []
        row = 0
        dyn, term, band = [], [], []
        owner = owners(s)
        for i, p in enumerate(s.plants):
            own = owner[i] == i
            n = p.realization.order if own else 0  # a sharing plant reads its owner's states
            xcols.append(col if own else xcols[owner[i]])
            col += n * M
            dyn.append(row)
            row += n * M
            term.append(row)
            row += 0 if s.rest == "hold" else n
            band.append(row)
            row += s.band_rows
        slew = row
        row += M + 1
        peak = row
        if s.objective == "peak":
            row += 2 * M
        vib = row
        nvib = 0 if s.vibration_rows is None else s.vibration_rows[0].shape[0]
        row += nvib
        aux, poly = [], []
        if s.rest == "polytope":
            for p in s.plants:
                n = p.realization.order
                aux.append(col)
                col += n
                poly.append(row)
                row += n + 1
        return Layout(
            ncol=col,
            nrow=row,
            xcols=tuple(xcols),
            dyn=tuple(dyn),
            term=tuple(term),
            band=tuple(band),
            slew=slew,
            peak=peak,
            vib=vib,
            nvib=nvib,
            aux=tuple(aux),
            poly=tuple(poly),
            owner=owner,
        )

    @cached_property
    def matrix(self) -> sp.csc_matrix:
        """The constraint matrix (built once per spec)."""
        s, L = self.spec, self.layout
        M = s.horizon
        rows, cols, vals = [], [], []

        def put(r: np.ndarray, c: np.ndarray, v: np.ndarray) -> None:
            rows.append(np.ravel(r))
            cols.append(np.ravel(c))
            vals.append(np.ravel(v))

        for i, p in enumerate(s.plants):
            ss = p.realization
            n, A, B, C, D = ss.order, ss.A, ss.B[:, 0], ss.C[0], ss.D
            x0, d0, b0 = L.xcols[i], L.dyn[i], L.band[i]
            j, k1 = np.arange(n), np.arange(1, M)[:, None]
            if L.owner[i] == i:
                # x_{k+1} - A x_k - B r_k = 0 for k = 0 .. M-1, all samples at once (a Python loop over k was
                # half of a cold M = 1000 call): row d0 + k n + a holds x_{k+1}[a], -A[a, :] on x_k, -B[a] on r_k.
                put(d0 + np.arange(M * n), x0 + np.arange(M * n), np.ones(M * n))
                put(d0 + k1 * n + np.repeat(j, n), x0 + (k1 - 1) * n + np.tile(j, n), np.tile(-A.ravel(), (M - 1, 1)))
                put(d0 + np.arange(M)[:, None] * n + j, np.repeat(np.arange(M), n), np.tile(-B, M))
            xM = x0 + (M - 1) * n + np.arange(n)
            if s.rest == "hold":  # y(M + j) = C A^j x(M) + offset: W dense rows on x(M), no rest rows
                W = s.hold_window
                put(np.repeat(b0 + M + np.arange(W), n), np.tile(xM, W), s.hold_powers(p))
            else:
                put(L.term[i] + np.arange(n), xM, np.ones(n))
            if L.aux:  # x(M) - s <= x_ss, x(M) + s >= x_ss, G's <= margin
                sc = L.aux[i] + np.arange(n)
                put(L.term[i] + np.arange(n), sc, -np.ones(n))
                put(L.poly[i] + np.arange(n), xM, np.ones(n))
                put(L.poly[i] + np.arange(n), sc, np.ones(n))
                put(np.full(n, L.poly[i] + n), sc, s.rest_weights[i])
            # y_k = C x_k + D r_k (x_0 = 0, so row b0 has C on no state)
            put(np.repeat(b0 + np.arange(1, M), n), x0 + (k1 - 1) * n + j, np.tile(C, M - 1))
            if D != 0.0:
                put(b0 + np.arange(M), np.arange(M), np.full(M, D))
        Dc = slew_matrix(M).tocoo()
        put(L.slew + Dc.row, Dc.col, Dc.data)
        if s.objective == "peak":
            pk, t = L.peak, M
            put(pk + np.arange(M), np.arange(M), np.ones(M))  # t + r_k >= 0
            put(pk + np.arange(M), np.full(M, t), np.ones(M))
            put(pk + M + np.arange(M), np.arange(M), -np.ones(M))  # t - r_k >= 0
            put(pk + M + np.arange(M), np.full(M, t), np.ones(M))
        if s.vibration_rows is not None:  # rows on r only
            Vc = sp.coo_matrix(s.vibration_rows[0])
            put(L.vib + Vc.row, Vc.col, Vc.data)
        return sp.csc_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(L.nrow, L.ncol)
        )

    @cached_property
    def condensed(self) -> tuple:
        """The condensed rows ``(S_i, E_i, x_ss_i, D)`` (built once; see :func:`~.rows.condensed_rows`)."""

        return condensed_rows(self.spec)

    def sibling(self, spec: ProgramSpec) -> SparseProgram:
        """The program of ``spec``, sharing this one's condensed rows when they are the same (another objective).

        Parameters
        ----------
        spec : ProgramSpec
            The other program (e.g. ``self.spec.with_(objective="energy")``).

        Returns
        -------
        SparseProgram
        """
        out = SparseProgram(spec)
        if "condensed" in self.__dict__ and self.spec.same_rows(spec):
            out.__dict__["condensed"] = self.condensed
        return out

    def bounds(
        self, params: ProbeParams, *, shrink: float = BAND_SHRINK
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(row_lo, row_hi, col_lo, col_hi)`` for the probe ``params``."""
        s, L = self.spec, self.layout
        M = s.horizon
        ks, band, r_max, slew_max = params.ks, params.band, params.r_max, params.slew_max
        lo = np.full(L.nrow, -np.inf)
        hi = np.full(L.nrow, np.inf)
        eps = shrink * (band.below + band.above)
        box = s.rest_box(band)
        margins = s.rest_margins(band)
        nb = s.band_rows
        for i, p in enumerate(s.plants):
            n = p.realization.order
            d0 = L.dyn[i]
            if L.owner[i] == i:  # a sharing plant has no dynamics rows
                lo[d0 : d0 + n * M] = 0.0
                hi[d0 : d0 + n * M] = 0.0
            t0 = L.term[i]
            b0 = L.band[i]
            if s.rest == "hold":  # rows past M carry the held input's response (hold_offsets)
                c = s.hold_offsets[i][ks:]
                lo[b0 + ks : b0 + nb] = band.target - band.below + eps - c
                hi[b0 + ks : b0 + nb] = band.target + band.above - eps - c
                continue
            if L.aux:
                hi[t0 : t0 + n] = s.x_ss[i]
                q0 = L.poly[i]
                lo[q0 : q0 + n] = s.x_ss[i]
                hi[q0 + n] = margins[i]
            else:
                lo[t0 : t0 + n] = s.x_ss[i] - box[i]
                hi[t0 : t0 + n] = s.x_ss[i] + box[i]
            lo[b0 + ks : b0 + M] = band.target - band.below + eps
            hi[b0 + ks : b0 + M] = band.target + band.above - eps
        if slew_max is not None:
            lo[L.slew : L.slew + M + 1], hi[L.slew : L.slew + M + 1] = slew_limits(M, slew_max, s.r_ss)
        if s.objective == "peak":
            pk = L.peak
            lo[pk : pk + 2 * M] = 0.0
        if s.vibration_rows is not None:
            _, vlo, vhi = s.vibration_rows
            lo[L.vib : L.vib + L.nvib], hi[L.vib : L.vib + L.nvib] = vlo, vhi
        col_lo = np.full(L.ncol, -np.inf)
        col_hi = np.full(L.ncol, np.inf)
        if r_max is not None:
            col_lo[:M] = -r_max  # not shrunk: r_max = r_ss is a common, feasible choice
            col_hi[:M] = r_max
        if s.objective == "peak":
            col_lo[M] = abs(s.r_ss)  # the input holds r_ss forever
        return lo, hi, col_lo, col_hi

    def objective(self) -> tuple[sp.csc_matrix | None, np.ndarray]:
        """``(P, q)`` of ``0.5 z'Pz + q'z`` (``P`` is ``None`` for an LP)."""
        s, L = self.spec, self.layout
        M, N = s.horizon, L.ncol
        q = np.zeros(N)
        if s.objective == "feasibility":
            return None, q
        if s.objective == "peak":
            q[M] = 1.0
            return None, q
        if s.objective == "energy":
            P = sp.diags(np.concatenate([2.0 * np.ones(M), np.zeros(N - M)]), format="csc")
            q[:M] = -2.0 * s.r_ss
            return P, q
        if s.objective == "vibration":  # ||R r + c||^2 + reg ||r - r_ss||^2
            R, c, _ = s.vibration_objective
            Pr = 2.0 * (R.T @ R + VIBRATION_REG * np.eye(M))
            P = sp.block_diag([sp.csc_matrix(Pr), sp.csc_matrix((N - M, N - M))], format="csc")
            q[:M] = 2.0 * (R.T @ c - VIBRATION_REG * s.r_ss)
            return P, q
        # slew: sum_k (r_k - r_{k-1})^2 with r_{-1} = 0 and r_M = r_ss
        Dm = slew_matrix(M)
        P = sp.block_diag([2.0 * (Dm.T @ Dm), sp.csc_matrix((N - M, N - M))], format="csc")
        q[M - 1] = -2.0 * s.r_ss
        return P, q
