"""Minimum-``k_s`` search with verified answers and checked certificates.

Feasibility is monotone in ``k_s`` (an input that settles by ``k`` also
settles by ``k + 1``), so the search brackets the answer between a known
infeasible ``k`` (``p - 1``: the output cannot move before the relative
degree) and a feasible one (from the closed-form inverses' incumbent,
galloping upward if the program cannot reproduce it), then bisects.

Nothing a solver says is taken on its word:

* a *feasible* answer counts only after its input is re-simulated through
  both routes of :func:`optseek.simulate` and settles by ``k_s`` within
  the bounds;
* an *infeasible* answer counts only with a Farkas certificate checked by
  :mod:`optseek.programs.certificates`.

A probe the primary solver cannot settle either way goes to the fallback
solver.  Only the certificate for ``k_s - 1`` is needed in the end, since
infeasibility there implies it for every smaller ``k_s``.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..inverses.base import sequence_input
from ..settle import Band
from ..simulation import SeekResult, simulate
from ..systems import System, as_system
from ..trajectories import Trajectory
from .backends import Backend, get_backend
from .certificates import (
    InfeasibilityCertificate,
    best_of_signs,
    certificate_from_ray,
    condensed_rows,
    trivial_certificate,
)
from .formulation import SparseProgram
from .spec import ProgramError, ProgramSpec

__all__ = ["BOUND_RTOL", "DEFAULT_HORIZON", "Probe", "SettleBound", "SettleSearch", "min_settle_time"]

#: Horizon used when none is given.
DEFAULT_HORIZON = 100
#: Without an explicit horizon, M doubles up to this while the closed-form incumbent settles sooner.
AUTO_HORIZON_MAX = 400
#: Feasibility is tried on this horizon first (its inputs, held at r_ss, fit any longer one).
SHORT_HORIZON = 100
#: Returned inputs may exceed r_max / slew_max by this relative amount (solver tolerance).
BOUND_RTOL = 1e-7


@dataclass(frozen=True)
class Probe:
    """One feasibility question ``can the output settle by ks?`` and how it was answered."""

    ks: int
    verdict: str  # feasible | infeasible | undecided
    solver: str
    status: str
    seconds: float
    proof: str  # "re-simulated", "certificate", "trivial", or why not

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "ks": self.ks,
            "verdict": self.verdict,
            "solver": self.solver,
            "status": self.status,
            "seconds": self.seconds,
            "proof": self.proof,
        }


@dataclass(frozen=True, eq=False)
class SettleBound:
    """The minimum settle time of a program, its input and its proof.

    Attributes
    ----------
    ks : int
        Minimum settle time in samples.
    status : str
        ``"optimal"`` (input verified and ``ks - 1`` certified infeasible),
        ``"unverified"`` (the bound for ``ks - 1`` could not be proved) or
        ``"infeasible"`` (no ``ks <= M`` works; the certificate is for ``M``).
    r : ndarray or None
        The input ``r(0..M-1)``; ``r_final`` afterwards.
    y : ndarray or None
        The nominal plant's re-simulated output.
    seeks : tuple of SeekResult
        The re-simulation for every plant.
    certificate : InfeasibilityCertificate or None
        Proof for ``ks - 1`` (``None`` only when ``ks - 1 < 0``).
    probes : tuple of Probe
    objective, objective_value : str, float or None
    incumbent : dict or None
        The closed-form inverse that seeded the search.
    timings : dict
        Seconds spent in solvers, in verification, and in total.
    """

    spec: ProgramSpec
    ks: int | None
    status: str
    r: np.ndarray | None
    r_final: float
    seeks: tuple[SeekResult, ...]
    certificate: InfeasibilityCertificate | None
    probes: tuple[Probe, ...]
    objective_value: float | None
    incumbent: dict[str, Any] | None
    timings: dict[str, float] = field(default_factory=dict)
    objective_status: str = "none"
    horizons_tried: tuple[int, ...] = ()
    note: str = ""

    @property
    def ts(self) -> float | None:
        """Settle time in seconds."""
        return None if self.ks is None else self.ks * self.spec.dt

    @property
    def y(self) -> np.ndarray | None:
        """Output of the nominal plant (re-simulated)."""
        return self.seeks[0].y if self.seeks else None

    @property
    def peak_r(self) -> float | None:
        """``max |r|`` including the final value."""
        return None if self.r is None else float(max(np.max(np.abs(self.r)), abs(self.r_final)))

    @property
    def certificate_checked(self) -> bool:
        """True when the bound for ``ks - 1`` is proved."""
        return self.certificate is not None and self.certificate.checked

    def to_dict(self) -> dict[str, Any]:
        """JSON fields ``ks``, ``ts``, ``status``, ``r``, ``y``, ``certificate_checked`` and more."""
        s = self.spec
        return {
            "ks": self.ks,
            "ts": self.ts,
            "ts_ms": None if self.ts is None else 1e3 * self.ts,
            "status": self.status,
            "r": None if self.r is None else self.r.tolist(),
            "r_final": self.r_final,
            "y": None if self.y is None else self.y.tolist(),
            "peak_r": self.peak_r,
            "objective": s.objective,
            "objective_value": self.objective_value,
            "objective_status": self.objective_status,
            "horizons_tried": list(self.horizons_tried),
            "note": self.note,
            "certificate_checked": self.certificate_checked,
            "certificate": None if self.certificate is None else self.certificate.to_dict(),
            "horizon": s.horizon,
            "band": {"target": s.band.target, "below": s.band.below, "above": s.band.above},
            "r_max": s.r_max,
            "slew_max": s.slew_max,
            "plants": len(s.plants),
            "incumbent": self.incumbent,
            "probes": [p.to_dict() for p in self.probes],
            "timings": self.timings,
        }


class SettleSearch:
    """A settle program compiled once; ``decide(ks)`` and ``run()`` reuse it.

    Parameters
    ----------
    spec : ProgramSpec
    solver : str
        Primary backend (see :data:`optseek.programs.backends.BACKENDS`).
    fallback : str or None
        Backend asked when the primary cannot prove its answer.
    verify : bool
        Re-simulate feasible answers (always on in :func:`min_settle_time`;
        the benchmark's naive baseline can switch it off to time solvers alone).
    """

    def __init__(
        self,
        spec: ProgramSpec,
        *,
        solver: str | None = None,
        fallback: str | None = "clarabel",
        verify: bool = True,
        short_horizon: bool = True,
    ) -> None:
        self.spec = spec
        feas = spec.with_(objective="feasibility")
        self.program = SparseProgram(feas)
        self._backends: dict[str, Backend] = {}
        self.solver = solver or default_solver(spec.horizon)
        self.fallback, self.verify = fallback, verify
        self._short: SettleSearch | None = None
        self.short_horizon = short_horizon
        self._data: tuple | None = None
        self.solve_seconds = 0.0
        self.verify_seconds = 0.0

    def backend(self, name: str, program: SparseProgram | None = None) -> Backend:
        """The compiled backend ``name`` (built on first use)."""
        key = name if program is None else f"{name}:{program.spec.objective}"
        if key not in self._backends:
            cls = get_backend(name)
            prog = program or self.program
            if prog.spec.objective not in cls.objectives:
                raise ProgramError(f"solver {name!r} cannot minimize {prog.spec.objective!r}")
            self._backends[key] = cls(prog)
        return self._backends[key]

    @property
    def data(self) -> tuple:
        """Condensed constraint data for the certificate check (built once)."""
        if self._data is None:
            self._data = condensed_rows(self.spec)
        return self._data

    # -- verification --------------------------------------------------------
    def check_input(
        self, r: np.ndarray, ks: int, band: Band, r_max: float | None, slew_max: float | None
    ) -> tuple[bool, tuple[SeekResult, ...], str]:
        """Re-simulate ``r`` on every plant; True if it settles by ``ks`` within the bounds."""
        t0 = time.perf_counter()
        try:
            s = self.spec
            if r_max is not None and np.max(np.abs(r)) > r_max * (1 + BOUND_RTOL):
                return False, (), f"|r| = {np.max(np.abs(r)):.6g} exceeds r_max"
            if slew_max is not None:
                dr = np.diff(np.concatenate([[0.0], r, [s.r_ss]]))
                if np.max(np.abs(dr)) > slew_max * (1 + BOUND_RTOL):
                    return False, (), f"|dr| = {np.max(np.abs(dr)):.6g} exceeds slew_max"
            step = Trajectory(np.array([0.0, band.target]))
            seeks = tuple(simulate(p, sequence_input(p, r, r_final=s.r_ss), step, band=band) for p in s.plants)
            bad = [sk.ks for sk in seeks if sk.ks > ks]
            if bad:
                return False, seeks, f"re-simulated settle {max(bad)} > {ks}"
            return True, seeks, "re-simulated"
        finally:
            self.verify_seconds += time.perf_counter() - t0

    # -- one probe -----------------------------------------------------------
    def decide(
        self,
        ks: int,
        band: Band | None = None,
        r_max: float | None = None,
        slew_max: float | None = None,
        verify: bool | None = None,
    ) -> tuple[Probe, np.ndarray | None, InfeasibilityCertificate | None, tuple[SeekResult, ...]]:
        """Answer ``can the output settle by ks?`` with a proof either way (or say it cannot).

        With ``verify=False`` a feasible answer is returned unproved (``proof="deferred"``);
        :meth:`run` proves the one it returns.
        """
        band = band or self.spec.band
        verify = self.verify if verify is None else verify
        trivial = trivial_certificate(self.spec, ks, band, r_max, slew_max)
        if trivial is not None and trivial.checked:
            return Probe(ks, "infeasible", "none", "trivial", 0.0, trivial.kind), None, trivial, ()
        short = self._short_feasible(ks, band, r_max, slew_max)
        if short is not None:
            return short
        names = [self.solver] + ([self.fallback] if self.fallback and self.fallback != self.solver else [])
        notes = []
        best_cert: InfeasibilityCertificate | None = None
        for name in names:
            be = self.backend(name)
            t0 = time.perf_counter()
            ans = be.solve(ks, band, r_max, slew_max)
            dt = time.perf_counter() - t0
            self.solve_seconds += dt
            if ans.verdict == "feasible" and ans.r is not None:
                if not verify:
                    return Probe(ks, "feasible", name, ans.status, dt, "deferred"), ans.r, None, ()
                ok, seeks, why = self.check_input(ans.r, ks, band, r_max, slew_max)
                if ok:
                    return Probe(ks, "feasible", name, ans.status, dt, why), ans.r, None, seeks
                notes.append(f"{name}: {ans.status}, rejected ({why})")
            elif ans.verdict == "infeasible" and be.decides_infeasibility:
                if ans.ray is not None:
                    cert = certificate_from_ray(self.program, ans.ray, ks, band, r_max, slew_max, self.data)
                elif ans.multipliers is not None:
                    cert = best_of_signs(self.spec, ks, band, r_max, slew_max, ans.multipliers, self.data)
                else:
                    notes.append(f"{name}: {ans.status} without a certificate")
                    continue
                if cert.checked:
                    return Probe(ks, "infeasible", name, ans.status, dt, "certificate"), None, cert, ()
                best_cert = cert if best_cert is None or cert.radius > best_cert.radius else best_cert
                notes.append(f"{name}: {ans.status}, certificate failed (radius {cert.radius:.3g})")
            else:
                notes.append(f"{name}: {ans.status}")
        return Probe(ks, "undecided", "+".join(names), "; ".join(notes), 0.0, "none"), None, best_cert, ()

    def _short_feasible(self, ks: int, band: Band, r_max: float | None, slew_max: float | None):
        """Try a short horizon first: its input, held at ``r_ss``, is feasible for every longer one."""
        M = self.spec.horizon
        if not self.short_horizon or M <= SHORT_HORIZON or ks >= SHORT_HORIZON:
            return None
        if self._short is None:
            self._short = SettleSearch(self.spec.with_(horizon=SHORT_HORIZON), fallback=None, verify=False)
        be = self._short.backend(self._short.solver)
        t0 = time.perf_counter()
        ans = be.solve(ks, band, r_max, slew_max)
        dt = time.perf_counter() - t0
        self.solve_seconds += dt
        if ans.verdict != "feasible" or ans.r is None:
            return None
        r = np.concatenate([ans.r, np.full(M - SHORT_HORIZON, self.spec.r_ss)])
        ok, seeks, why = self.check_input(r, ks, band, r_max, slew_max)
        if not ok:
            return None
        probe = Probe(ks, "feasible", f"{be.name}@M={SHORT_HORIZON}", ans.status, dt, why)
        return probe, r, None, seeks

    # -- the search ---------------------------------------------------------
    def run(
        self,
        *,
        band: Band | None = None,
        r_max: float | None = None,
        slew_max: float | None = None,
        upper: int | None = None,
        objective: str = "feasibility",
    ) -> SettleBound:
        """Bracket and bisect the minimum ``k_s`` (see the module docstring); reusable across calls."""
        t0 = time.perf_counter()
        s0, v0 = self.solve_seconds, self.verify_seconds
        spec = self.spec.with_(band=band or self.spec.band, r_max=r_max, slew_max=slew_max, objective=objective)
        band = spec.band
        M = spec.horizon
        probes: list[Probe] = []
        found: dict[int, tuple] = {}
        certs: dict[int, InfeasibilityCertificate] = {}

        def ask(k: int, verify: bool) -> str:
            probe, r, cert, seeks = self.decide(k, band, r_max, slew_max, verify=verify)
            probes.append(probe)
            if probe.verdict == "feasible":
                found[k] = (r, seeks)
            elif cert is not None:
                certs[k] = cert
            return probe.verdict

        def timings() -> dict[str, float]:
            return {
                "solve_s": self.solve_seconds - s0,
                "verify_s": self.verify_seconds - v0,
                "total_s": time.perf_counter() - t0,
            }

        # Feasible verdicts are proved lazily: only the returned input needs re-simulation.
        # If that fails, the search is repeated with every feasible verdict proved.
        for lazy in (True, False) if self.verify else (False,):
            found.clear()
            verify = not lazy and self.verify
            lo = spec.lower_bound - 1  # infeasible: y(p-1) = 0 for every input
            hint = upper if upper is not None else spec.lower_bound
            hi = max(spec.lower_bound, min(hint, M))
            # The incumbent is a hint: the program usually beats it by a little, so gallop down
            # from one sample below it (steps 1, 1, 2, 4, ...) before bisecting.
            step, taken = 1, 0
            while upper is not None and hi - step > lo:
                if ask(hi - step, verify) == "feasible":
                    hi -= step
                    taken += 1
                    step = 1 if taken < 2 else 2 * step
                else:
                    lo = hi - step
                    break
            if hi not in found:
                while ask(hi, verify) != "feasible":  # gallop upward
                    lo = max(lo, hi)
                    if hi >= M:
                        cert = certs.get(hi)
                        status = "infeasible" if cert is not None and cert.checked else "unverified"
                        return SettleBound(
                            spec, None, status, None, spec.r_ss, (), cert, tuple(probes), None, None, timings()
                        )
                    hi = min(M, max(hi + 1, 2 * hi))
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if ask(mid, verify) == "feasible":
                    hi = mid
                else:
                    lo = mid
            r, seeks = found[hi]
            if not seeks and self.verify:
                ok, seeks, why = self.check_input(r, hi, band, r_max, slew_max)
                if not ok:
                    probes.append(Probe(hi, "rejected", probes[-1].solver, why, 0.0, "re-simulation failed"))
                    continue
                found[hi] = (r, seeks)
            break
        ks = hi
        cert = certs.get(ks - 1)
        if cert is None and ks >= 1:
            cert = trivial_certificate(spec, ks - 1, band, r_max, slew_max)
        r, seeks = found[ks]
        value, obj_status = None, "none"
        if objective != "feasibility":
            opt = _optimize(self, spec, ks, band, r_max, slew_max)
            if opt is None:
                # Keep the verified feasible input, and say the objective was not optimized.
                obj_status = "not solved: no solver returned a verified optimum; r is a feasible input"
            else:
                r, seeks, value = opt
                obj_status = "optimal"
        status = "optimal" if ks == 0 or (cert is not None and cert.checked) else "unverified"
        return SettleBound(
            spec, ks, status, r, spec.r_ss, seeks, cert, tuple(probes), value, None, timings(), obj_status
        )


def _incumbent(system: System, band: Band, r_max: float | None) -> dict[str, Any] | None:
    """The best closed-form inverse (zero-order series, ZPETC, ZMETC, x(k0)=0) on short trajectories."""
    from .. import inverses as inv
    from ..trajectories import bang_bang

    best: dict[str, Any] | None = None
    for name in ("zero_order", "zmetc", "x0_zero", "zpetc"):
        try:
            i = inv.METHODS[name](system)
        except Exception:  # an inverse that does not apply (e.g. repeated NMP zeros) is no incumbent
            continue
        for d in range(1, 6):
            res = simulate(system, i, bang_bang(d, final=band.target), band=band)
            if r_max is not None and res.peak_r > r_max:
                continue
            if best is None or res.ks < int(best["ks"]):
                best = {"method": name, "d": d, "ks": res.ks, "peak_r": res.peak_r, "kp": i.kp}
    return best


def min_settle_time(
    system: Any,
    *,
    band: Band | float | None = None,
    r_max: float | None = None,
    slew_max: float | None = None,
    horizon: int | None = None,
    objective: str = "feasibility",
    plants: list[Any] | None = None,
    solver: str | None = None,
    fallback: str | None = "clarabel",
    incumbent: bool | int = True,
) -> SettleBound:
    """The minimum settle time of any input, with the input and a proof (Section VI, extended).

    Parameters
    ----------
    system : System or anything :func:`~optseek.as_system` takes
        The nominal closed loop ``H_CL``.
    band : Band or float, optional
        The band, or its half-width as a fraction of a unit step (default 0.05).
    r_max, slew_max : float, optional
        Bounds on ``|r|`` and ``|r(k) - r(k-1)|``.
    horizon : int, optional
        ``M`` free input samples; rest is required at ``M``.  By default 100,
        doubled up to :data:`AUTO_HORIZON_MAX` while the best closed-form
        inverse settles sooner than the program (see ``SettleBound.note``).
    objective : {"feasibility", "energy", "peak", "slew"}
        What to minimize among the inputs that settle in the minimum time.
    plants : list, optional
        Further closed loops the same input must settle (the robust program).
    solver : str, optional
        Primary backend; by default DAQP on the condensed form for horizons up
        to 200, HiGHS on the sparse form beyond.
    fallback : str or None
        Backend asked when the primary cannot prove its answer (default Clarabel).
    incumbent : bool or int
        ``True``: seed the search with the best closed-form inverse; an int:
        use it as the initial upper bracket; ``False``: gallop from ``p``.

    Returns
    -------
    SettleBound
    """
    t_start = time.perf_counter()
    H = as_system(system)
    band = Band.coerce(band)
    allp = (H, *(as_system(p) for p in plants or ()))
    inc = None
    upper: int | None = None
    if incumbent is True:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            inc = _incumbent(H, band, r_max)
        upper = inc["ks"] if inc else None
    elif incumbent is not False:
        upper = int(incumbent)
    # Rest at k = M is what makes the band hold forever exactly, but an input may need longer
    # to rest than to settle (lightly damped modes).  Without an explicit horizon, M doubles
    # while the program cannot match the closed-form incumbent, up to AUTO_HORIZON_MAX.
    M = DEFAULT_HORIZON if horizon is None else horizon
    tried = []
    while True:
        spec = ProgramSpec(allp, M, band, r_max, slew_max, objective)
        search = SettleSearch(spec, solver=solver or default_solver(M), fallback=fallback)
        res = search.run(band=band, r_max=r_max, slew_max=slew_max, upper=upper, objective=objective)
        tried.append(M)
        behind = upper is not None and (res.ks is None or res.ks > upper)
        if horizon is not None or not behind or M >= AUTO_HORIZON_MAX:
            break
        M *= 2
    note = ""
    if behind and inc is not None:
        note = (
            f"the closed-form incumbent ({inc['method']}, d={inc['d']}) settles in {inc['ks']} samples but does "
            f"not rest by k = {M}; with rest required at M = {M} the minimum is {res.ks}. A longer horizon "
            "may lower it (the certificate covers this horizon only)"
        )
    return dataclasses.replace(
        res,
        incumbent=inc,
        horizons_tried=tuple(tried),
        note=note,
        timings=res.timings | {"total_s": time.perf_counter() - t_start},
    )


def default_solver(horizon: int) -> str:
    """DAQP on the condensed form for short horizons, warm-started HiGHS on the sparse form otherwise."""
    from .backends.daqp_dense import DENSE_MAX_HORIZON

    return "daqp" if horizon <= DENSE_MAX_HORIZON else "highs"


def _optimize(
    search: SettleSearch, spec: ProgramSpec, ks: int, band: Band, r_max: float | None, slew_max: float | None
) -> tuple[np.ndarray, tuple[SeekResult, ...], float] | None:
    """Minimize the objective among the inputs that settle by ``ks`` (verified like any answer).

    Returns ``None`` when no solver returns a verified optimum.
    """
    prog = SparseProgram(spec)
    names = [search.solver, search.fallback, "highs", "clarabel"]
    for name in dict.fromkeys(n for n in names if n):
        if spec.objective not in get_backend(name).objectives:
            continue
        be = search.backend(name, prog)
        t0 = time.perf_counter()
        ans = be.solve(ks, band, r_max, slew_max)
        search.solve_seconds += time.perf_counter() - t0
        if ans.verdict == "feasible" and ans.r is not None:
            ok, seeks, _ = search.check_input(ans.r, ks, band, r_max, slew_max)
            if ok:
                return ans.r, seeks, _objective_value(spec, ans.r)
    return None


def _objective_value(spec: ProgramSpec, r: np.ndarray) -> float:
    """The objective recomputed from the input itself (not the solver's number)."""
    if spec.objective == "energy":
        return float(np.linalg.norm(r - spec.r_ss))
    if spec.objective == "peak":
        return float(max(np.max(np.abs(r)), abs(spec.r_ss)))
    if spec.objective == "slew":
        return float(np.linalg.norm(np.diff(np.concatenate([[0.0], r, [spec.r_ss]]))))
    return 0.0


def _timings(search: SettleSearch, t0: float) -> dict[str, float]:
    return {"solve_s": search.solve_seconds, "verify_s": search.verify_seconds, "total_s": time.perf_counter() - t0}
