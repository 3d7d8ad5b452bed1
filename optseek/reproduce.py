"""Reproduction of the paper's Table I and Figs. 9, 13-16.

Everything here is computed; the paper's values come only from the
problem file's ``[reference]`` table and are printed *beside* the results.
"""

from __future__ import annotations

import textwrap
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import inverses as inv
from .errors import SolverNotFound, UnboundedInputWarning
from .family import Sweep, sweep
from .hinf_search import hinf_search
from .inverses.base import passthrough
from .inverses.exact import DEFAULT_GAMMA, Gamma
from .inverses.hinf import classical_hinf, hinf_design
from .plotting import file_figure
from .problem import Problem, load_problem
from .results import Result
from .simulation import SeekResult, simulate
from .trajectories import Trajectory

__all__ = ["TABLE_METHODS", "Reproduction", "TableRow", "reproduce", "write_figures"]

#: Table I rows in the paper's order (the H-infinity row comes with its own issue).
TABLE_METHODS: tuple[str, ...] = ("state_transfer", "x0_zero", "zpetc", "zmetc", "zero_order")
#: The methods whose result depends on the gamma convention of eqs. (30)/(35).
_GAMMA_METHODS: tuple[str, ...] = ("state_transfer", "x0_zero")


#: Table I prints t_s to 0.001 ms: a computed value this close to the paper's is the paper's.
TS_PRINT_ATOL = 5e-4


@dataclass(frozen=True)
class TableRow(Result):
    """One row of Table I: computed values beside the paper's.

    JSON fields ``method``, ``min_ts_ms``, ``min_ks``, ``d``, ``kp``, ``order``, ``paper_ts_ms`` (and the rest).

    Attributes
    ----------
    method, label : str
        The method and its label.
    min_ts_ms, min_ks, d : float, int, int
        The best settle time over the family and where.
    kp, order : int
        Preactuation and order.
    peak_r : float
        The peak loop input there.
    paper_ts_ms, paper_kp : float or None
        The paper's values (``[reference]`` of the problem file), for comparison only.
    gamma : str or None
        The reading of eqs. (30)/(35) (Methods 2 and 5).
    """

    method: str
    label: str
    min_ts_ms: float
    min_ks: int
    d: int | None
    kp: int | None
    order: int
    peak_r: float
    paper_ts_ms: float | None
    paper_kp: int | None
    gamma: str | None = None

    @property
    def differs(self) -> bool:
        """True when the computed ``t_s`` or ``kp`` is not the paper's (to the printed 0.001 ms)."""
        if self.paper_ts_ms is None:
            return False
        return abs(self.min_ts_ms - self.paper_ts_ms) > TS_PRINT_ATOL or (
            self.paper_kp is not None and self.kp != self.paper_kp
        )


@dataclass(frozen=True, eq=False)
class Reproduction:
    """Everything ``optseek reproduce`` reports.

    Attributes
    ----------
    problem : Problem
        The problem reproduced.
    gamma : str
        The reading of eqs. (30)/(35) of ``rows``.
    rows, alternative : tuple of TableRow
        Table I, and the Methods 2 and 5 rows under both readings.
    sweeps : dict
        Each method's :class:`~optseek.Sweep` over the family.
    step : SeekResult
        The step response of ``H_CL``.
    truncated, taylor : tuple
        Fig. 13's points.
    architectures : tuple of dict
        Fig. 9's comparison.
    hinf : dict
        The H-infinity row's design record.
    """

    problem: Problem
    gamma: str
    rows: tuple[TableRow, ...]
    alternative: tuple[TableRow, ...]
    sweeps: dict[str, Sweep]
    step: SeekResult
    truncated: tuple[TableRow, ...]
    taylor: tuple[TableRow, ...]
    architectures: tuple[dict[str, Any], ...] = field(default=())
    hinf: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (``rows`` is Table I)."""
        ref = self.problem.reference.get("hcl_step_ts_ms")
        return {
            "problem": self.problem.name,
            "normalized": self.problem.normalized,
            "gamma": self.gamma,
            "rows": [r.to_dict() for r in self.rows],
            "gamma_alternative": [r.to_dict() for r in self.alternative],
            "hcl_step": {"ks": self.step.ks, "ts_ms": self.step.ts_ms, "paper_ts_ms": ref},
            "fig13": {
                "truncated_preactuation": [r.to_dict() | {"k0": k0} for k0, r in enumerate(self.truncated)],
                "taylor": [r.to_dict() | {"series_order": i} for i, r in enumerate(self.taylor)],
            },
            "architectures": list(self.architectures),
            "hinf": self.hinf,
        }

    def format_table(self) -> str:
        """Table I as text."""
        head = "".join(format(name, spec) for name, spec in _COLUMNS)
        lines = [
            f"Table I - {self.problem.title} ({'DC-normalized' if self.problem.normalized else 'raw'} model, "
            f"gamma={self.gamma})",
            head,
            "-" * len(head),
        ]
        lines += [_fmt(r) for r in self.rows]
        differ = [r.method for r in self.rows if r.differs]
        if differ:
            note = (
                f"* differs from the paper: {', '.join(differ)}. Methods 2 and 5 depend on where the constant gamma "
                "of eqs. (30)/(35) is applied (gamma=own_sample: its own sample, as eq. (30) reads; folded: into the "
                "preloaded state): own_sample gives the paper's Method 5 t_s, folded its Method 2 value (below; "
                "docs/guide/reproduction.md)"
            )
            lines += textwrap.wrap(note, width=len(head), subsequent_indent="  ")
        lines.append("")
        lines.append("The other gamma convention (eqs. 30/35):")
        lines += [_fmt(r) for r in self.alternative]
        ref = self.problem.reference.get("hcl_step_ts_ms")
        lines.append("")
        lines.append(f"H_CL step response: ts = {self.step.ts_ms:.3f} ms ({self.step.ks} samples); paper: {ref} ms")
        y_last_out = self.step.y[self.step.k_settle - 1 - self.step.k[0]]
        b = self.problem.band
        outside = max(b.target - b.below - y_last_out, y_last_out - b.target - b.above)
        lines.append(
            f"  the last sample outside the band is y({self.step.k_settle - 1}) = {y_last_out:.4f}, "
            f"{outside:.4f} beyond the edge; the paper's 1.6 ms is read off Fig. 11b "
            f"and is no multiple of T = {1e3 * self.problem.dt:.3f} ms"
        )
        if not self.problem.normalized:
            lines.append(
                f"  raw model: y settles to its DC gain {self.problem.system.dc_gain:.4f}, leaving less room "
                "in the band"
            )
        lines.append("")
        lines.append("Fig. 13 - min ts vs preactuation tp:")
        lines.append("  truncated preactuation: " + ", ".join(f"kp={r.kp}:{r.min_ts_ms:.3f}" for r in self.truncated))
        lines.append("  Taylor series mT=0..:   " + ", ".join(f"kp={r.kp}:{r.min_ts_ms:.3f}" for r in self.taylor))
        if self.hinf:
            h, c = self.hinf["designed"], self.hinf["classical"]
            n = self.hinf["normalized"]
            lines.append("")
            lines.append(
                f"H-infinity (Method 10): order {h['order']} (minimal {h['minimal_order']}), kp {h['kp']}, "
                f"delta {h['delta']}, W order {h['weight_order']}, bandwidth {h['bandwidth']}, effort {h['effort']}"
            )
            if c["classical_norm"] is None:
                versus = f"classical synthesis skipped ({c['classical_note']})"
                versus += f"; convex FIR-60 {c['fir60_exact_norm']:.6g}"
            else:
                versus = (
                    f"classical synthesis (sb10dd) {c['classical_norm']:.6g}; convex FIR-60 "
                    f"{c['fir60_exact_norm']:.6g} (+{100 * c['fir60_over_classical']:.2f}%)"
                )
            lines.append(f"  error norm: grid {h['grid_norm']:.6g}, exact {h['exact_norm']:.6g}; {versus}")
            lines.append(
                f"  DC normalized to unity: min ts {n['min_ts_ms']:.3f} ms ({n['min_ks']} samples, "
                f"d={n['d']}, peak|r| {n['peak_r']:.3g}, delta {n['delta']}, W order {n['weight_order']})"
            )
        if self.architectures:
            lines.append("")
            lines.append("Fig. 9 - architectures with ZPETC on the IEEJ HDD loop:")
            lines += [
                f"  {a['architecture']:<6} min ts = {a['min_ts_ms']:.3f} ms ({a['min_ks']} samples, d={a['d']})"
                for a in self.architectures
            ]
        return "\n".join(lines)


def _fmt(r: TableRow) -> str:
    def opt(v: Any, f: str) -> str:
        return "-" if v is None else format(v, f)

    values = (
        r.method + (" *" if r.differs else ""),
        r.gamma or "",
        f"{r.min_ts_ms:.3f}",
        r.min_ks,
        opt(r.d, "d"),
        opt(r.kp, "d"),
        r.order,
        f"{r.peak_r:.3g}",
        opt(r.paper_ts_ms, ".3f"),
        opt(r.paper_kp, "d"),
    )
    return "".join(format(str(v), spec) for v, (_, spec) in zip(values, _COLUMNS, strict=True))


_COLUMNS = (
    ("method", "<18"),
    ("gamma", "<12"),
    ("min ts [ms]", ">12"),
    ("ks", ">5"),
    ("d", ">5"),
    ("kp", ">5"),
    ("order", ">7"),
    ("peak|r|", ">9"),
    ("paper ts", ">10"),
    ("paper kp", ">10"),
)


def _row(name: str, s: Sweep, problem: Problem, gamma: str | None = None) -> TableRow:
    ref = problem.reference.get("table1", {}).get(name, {})
    b = s.best
    return TableRow(
        method=name,
        label=s.label,
        min_ts_ms=b.ts_ms,
        min_ks=b.ks,
        d=b.d,
        kp=s.kp,
        order=s.order,
        peak_r=b.peak_r,
        paper_ts_ms=ref.get("ts_ms"),
        paper_kp=ref.get("kp"),
        gamma=gamma,
    )


def _make(name: str, system: Any, gamma: str) -> inv.Inverse:
    if name in _GAMMA_METHODS:
        return inv.METHODS[name](system, gamma=gamma)
    return inv.METHODS[name](system)


def reproduce(
    problem: Problem | str = "stw",
    *,
    gamma: Gamma = DEFAULT_GAMMA,
    architectures: bool = True,
    progress: Callable[[str], None] | None = None,
) -> Reproduction:
    """Compute Table I, the step response, Fig. 13's data and Fig. 9's comparison.

    Parameters
    ----------
    problem : Problem or str
        The problem (default the paper's ``stw``).
    gamma : {"own_sample", "folded"}
        The reading of eqs. (30)/(35) for Table I (both are shown).
    architectures : bool
        Also compare FFCLI, FFPI and FFMPI on ``ieej_hdd`` (Fig. 9).
    progress : callable, optional
        Called with what is computed next (the CLI prints it on standard error).

    Returns
    -------
    Reproduction
        ``format_table()`` prints Table I beside the paper's values.
    """
    pb = load_problem(problem) if isinstance(problem, str) else problem
    H, fam = pb.system, pb.trajectories()
    other = "folded" if gamma == "own_sample" else "own_sample"
    say = progress or (lambda text: None)
    say(f"Table I: {len(TABLE_METHODS)} methods over d = {pb.d_range[0]} .. {pb.d_range[1]}")
    sweeps = {name: sweep(H, _make(name, H, gamma), fam, band=pb.band) for name in TABLE_METHODS}
    rows = tuple(_row(n, s, pb, gamma=gamma if n in _GAMMA_METHODS else None) for n, s in sweeps.items())
    alt = tuple(
        _row(n, sweep(H, _make(n, H, g), fam, band=pb.band), pb, gamma=g)
        for n in _GAMMA_METHODS
        for g in (gamma, other)
    )
    sweeps["none"] = sweep(H, passthrough(H), fam, band=pb.band)
    step = simulate(H, passthrough(H), Trajectory(np.array([0.0, pb.band.target]), name="step"), band=pb.band)
    say("Methods 4/5 at k0 = 0 .. 6 and the Taylor series at orders 0 .. 6")
    trunc = tuple(
        _row("preact_truncated", sweep(H, inv.preact_truncated(H, k0=k), fam, band=pb.band), pb) for k in range(7)
    )
    tay = tuple(_row("taylor", sweep(H, inv.taylor(H, order=m), fam, band=pb.band), pb) for m in range(7))
    say("the H-infinity inverse (an SOCP per d)")
    hinf_row, hinf_info, hinf_sweep = _hinf(pb)
    rows = (*rows, hinf_row)
    sweeps["hinf"] = hinf_sweep
    arch: tuple[dict[str, Any], ...] = ()
    if architectures:
        say("Fig. 9: FFCLI, FFPI and FFMPI on ieej_hdd")
        arch = architecture_comparison()
    return Reproduction(
        problem=pb,
        gamma=gamma,
        rows=rows,
        alternative=alt,
        sweeps=sweeps,
        step=step,
        truncated=trunc,
        taylor=tay,
        architectures=arch,
        hinf=hinf_info,
    )


def _hinf(pb: Problem) -> tuple[TableRow, dict[str, Any], Sweep]:
    """Method 10: the settle-aware H-infinity design (DC as designed and normalized), its norms and the
    classical synthesis with the same weights (compared with a long-FIR convex design)."""

    H, fam = pb.system, pb.trajectories()
    info: dict[str, Any] = {}
    chosen = None
    for normalize in (False, True):
        found = hinf_search(H, fam, normalize_dc=normalize, band=pb.band)
        d = found.design
        info["normalized" if normalize else "designed"] = d.to_dict() | {
            "min_ks": found.ks,
            "min_ts_ms": 1e3 * found.ks * pb.dt,
            "d": found.d,
            "peak_r": found.peak_r,
        }
        if not normalize:
            chosen = (found, d)
    assert chosen is not None
    found, d = chosen
    o = d.options
    weights = {k: o[k] for k in ("delta", "weight_order", "bandwidth", "effort")}
    long_fir = hinf_design(H, **weights, parametrization="fir", order=60)
    try:
        classical: float | None = classical_hinf(H, **weights)
    except SolverNotFound as e:  # SLICOT is optional: the reference is skipped, and the reason kept
        classical, why = None, str(e)
    else:
        why = ""
    info["classical"] = {
        "weights": weights,
        "classical_norm": classical,
        "classical_note": why,
        "fir60_grid_norm": long_fir.grid_norm,
        "fir60_exact_norm": long_fir.exact_norm,
        "fir60_over_classical": None if classical is None else long_fir.exact_norm / classical - 1.0,
        "order13_over_classical": None if classical is None else d.exact_norm / classical - 1.0,
    }
    s = found.sweep
    row = _row("hinf", s, pb)
    return row, info, s


def architecture_comparison(problem: str = "ieej_hdd", method: str = "zpetc") -> tuple[dict[str, Any], ...]:
    """Fig. 9: FFCLI, FFPI and FFMPI with the same approximate inverse on a real loop."""
    pb = load_problem(problem)
    assert pb.loop is not None
    f = inv.METHODS[method]
    out = []
    for arch in ("ffcli", "ffpi", "ffmpi"):
        target = pb.system if arch == "ffcli" else pb.loop.plant
        s = sweep(pb.loop, f(target), pb.trajectories(), band=pb.band, architecture=arch)
        b = s.best
        out.append(
            {"architecture": arch, "method": method, "min_ks": b.ks, "min_ts_ms": b.ts_ms, "d": b.d, "peak_r": b.peak_r}
        )
    return tuple(out)


def write_figures(rep: Reproduction, directory: str | Path) -> list[Path]:
    """Write the PNG figures (Figs. 9, 13, 14a/b, 15a/b, 16) into ``directory`` (the caller's backend is left alone).

    Parameters
    ----------
    rep : Reproduction
        The reproduction.
    directory : str or Path
        Made if missing.

    Returns
    -------
    list of Path
    """
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    pb, H = rep.problem, rep.problem.system
    dt_ms = 1e3 * pb.dt
    paths: list[Path] = []

    def save(fig: Any, name: str) -> None:
        p = out / name
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        paths.append(p)

    def ts_vs_td(names: list[str], title: str, fname: str) -> None:
        fig, ax = file_figure(figsize=(5.5, 4))
        td_max = max(rep.sweeps[names[0]].td) * dt_ms
        ax.plot([0, td_max], [0, td_max], "k:", label="ideal")
        for n in names:
            rep.sweeps[n].plot(ax, label="H_CL (no inverse)" if n == "none" else n)
        ax.set_xlim(0, 2)
        ax.set_ylim(0, 2)
        ax.set_title(title)
        ax.legend()
        save(fig, fname)

    def outputs(names: list[str], title: str, fname: str, signal: str = "y") -> None:
        fig, ax = file_figure(figsize=(5.5, 4))
        yd = min(pb.trajectories(), key=lambda t: t.d or 0)
        for n in names:
            res = (
                rep.sweeps[n].results[0]
                if rep.sweeps[n].results[0].d == yd.d
                else simulate(H, _make(n, H, rep.gamma), yd)
            )
            res.plot(ax, signal=signal, label=n)
        if signal == "y":
            ax.set_ylim(0.8, 1.15)
        ax.set_xlim(-0.7, 1.5)
        ax.set_title(title)
        ax.legend()
        save(fig, fname)

    ts_vs_td(["none", "state_transfer", "x0_zero"], "Fig. 14a: exact inversion", "fig14a_ts_vs_td_exact.png")
    outputs(["state_transfer", "x0_zero"], "Fig. 14b: most aggressive $y_d$", "fig14b_outputs_exact.png")
    ts_vs_td(["zpetc", "zmetc", "zero_order"], "Fig. 15a: stable approximations", "fig15a_ts_vs_td_approx.png")
    outputs(["zpetc", "zmetc", "zero_order"], "Fig. 15b: most aggressive $y_d$", "fig15b_outputs_approx.png")
    outputs(["x0_zero", "zpetc", "zmetc", "zero_order"], "Fig. 16: loop input r", "fig16_inputs.png", signal="r")

    fig, ax = file_figure(figsize=(5.5, 4))
    for rows, lab in ((rep.truncated, "truncated preactuation"), (rep.taylor, "Taylor series")):
        ax.plot([(r.kp or 0) * dt_ms for r in rows], [r.min_ts_ms for r in rows], marker="o", label=lab)
    for r in rep.rows:
        if r.kp is not None:
            ax.plot(r.kp * dt_ms, r.min_ts_ms, "x", ms=9, label=r.method)
    ax.set_xlabel("$t_p$ [ms]")
    ax.set_ylabel("min $t_s$ [ms]")
    ax.set_title("Fig. 13: min settle time vs preactuation")
    ax.legend(fontsize=8)
    save(fig, "fig13_min_ts_vs_tp.png")

    if rep.architectures:
        hdd = load_problem("ieej_hdd")
        assert hdd.loop is not None
        d = min(a["d"] for a in rep.architectures)
        yd = next(t for t in hdd.trajectories() if t.d == d)
        fig, ax = file_figure(figsize=(5.5, 4))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UnboundedInputWarning)
            for arch in ("ffpi", "ffcli", "ffmpi"):
                target = hdd.system if arch == "ffcli" else hdd.loop.plant
                res = simulate(hdd.loop, inv.zpetc(target), yd, architecture=arch)
                res.plot(ax, label=arch.upper(), ls="--" if arch == "ffmpi" else "-")
        ax.set_ylim(0.8, 1.15)
        ax.set_xlim(0, 2)
        ax.set_title(f"Fig. 9: architectures, ZPETC, IEEJ HDD loop (d={d})")
        ax.legend()
        save(fig, "fig09_architectures.png")
    return paths
