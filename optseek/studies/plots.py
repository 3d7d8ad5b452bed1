"""The plots of a study report (Figs. 18 and 20 of the paper, for a whole population).

* ``ts_vs_td.png``: ``t_s`` against ``t_d`` per method, the median with a
  10-90 % band over the members (Fig. 18 style);
* ``ks_distribution.png``: the fraction of members settled by each ``k_s``,
  per method at its best ``d`` (the robust program's input included);
* ``robust_tradeoff.png``: worst-case ``t_s`` over the population against
  the largest ``|r|`` it takes, one point per method and ``d`` (the robust
  program's input as a star): what each method's robustness costs in effort;
* ``worst_member.png``: the output of every closed-form method (at its best
  ``d``, designed on the nominal model) on the member where the first method
  does worst, beside the nominal loop (Fig. 20's +15 % case for a loop-gain
  population), drawn as steps since the signals are discrete, with the robust
  program's one input on the same two loops (FFCLI);
* ``adapt.png`` (a study with ``adapt`` methods): the median and worst true ``t_s`` after each
  seek beside the worst own optimum, and each member's average measured ``t_s`` (Fig. 18's
  quantity) with the nominal start and with the adapted design, against its parameter, and
  Fig. 18 itself: that average over the members against the start's ``t_d``, one point per
  ``adapt`` method's ``start_d``.

Every figure has a title, and every series its own colour, line style and marker
(:func:`optseek.plotting.style`: distinct for up to 40 series).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..adapt.plots import measured_errorbar
from ..inverses.base import sequence_input
from ..plotting import file_figure, style
from ..simulation import simulate
from ..trajectories import Trajectory, trajectory_settle
from .tasks import prepare

__all__ = ["write_plots"]


def write_plots(study: Any, directory: Path) -> list[Path]:
    """Write the report's figures into ``directory``; returns their paths.

    Parameters
    ----------
    study : Study
        The study.
    directory : Path
        Made if missing.

    Returns
    -------
    list of Path
    """
    directory.mkdir(parents=True, exist_ok=True)
    prep = prepare(study.spec)
    dt_ms = 1e3 * prep.problem.dt
    td = {d: dt_ms * trajectory_settle(t, prep.band) for d, t in zip(study.spec.d, prep.trajectories, strict=True)}
    df = study.to_pandas()
    report = study.report()
    out = []

    fig, ax = file_figure(figsize=(7.5, 4.5))
    closed = df[df["d"].notna()]
    top = []
    for n, ((method, _), g) in enumerate(closed.groupby(["method", "params"], sort=False)):
        stats = g.groupby("d")["ks"].agg(
            median="median", lo=lambda x: np.nanpercentile(x, 10), hi=lambda x: np.nanpercentile(x, 90)
        )
        x = np.array([td[int(d)] for d in stats.index])
        line = ax.plot(x, dt_ms * stats["median"], **style(n), label=method)[0]
        ax.fill_between(x, dt_ms * stats["lo"], dt_ms * stats["hi"], color=line.get_color(), alpha=0.15)
        top.append(float(np.nanmax(stats["hi"])))
    if top:
        ax.set_ylim(0, dt_ms * 1.1 * float(np.nanpercentile(top, 75)))  # zoom to where the methods are
    ax.set_title(f"{study.spec.name}: settle time against trajectory time, {study.spec.population.count} members")
    ax.set_xlabel("$t_d$ [ms]")
    ax.set_ylabel("$t_s$ over the population [ms] (median, 10-90 %)")
    ax.legend(fontsize=7)
    out.append(_save(fig, directory / "ts_vs_td.png"))

    fig, ax = file_figure(figsize=(7.5, 4.5))
    for n, m in enumerate(report["methods"]):
        d = m["best"]["d"]
        g = df[(df["method"] == m["method"]) & ((df["d"] == d) if d is not None else df["d"].isna())]
        ks = np.sort(g["ks"].dropna().to_numpy())
        if ks.size:
            frac = np.arange(1, ks.size + 1) / ks.size
            label = m["method"] + (f" (d = {d})" if d is not None else "")
            ax.step(dt_ms * ks, frac, where="post", **style(n), markevery=max(1, ks.size // 8), label=label)
    ax.set_title(f"{study.spec.name}: settle-time distribution at each method's best d")
    ax.set_xlabel("$t_s$ [ms]")
    ax.set_ylabel("fraction of members settled")
    ax.legend(fontsize=7)
    out.append(_save(fig, directory / "ks_distribution.png"))

    out.append(_tradeoff(study, df, dt_ms, directory))
    if prep.designs:
        out.append(_worst_member(study, prep, report, df, directory))
    if report.get("adapt"):
        out.append(_adapt(study, df, report, dt_ms, directory))
    return out


def _adapt(study: Any, df: Any, report: dict, dt_ms: float, directory: Path) -> Path:
    """Convergence by seek, and the average measured ``t_s`` per member before and after (Fig. 18's quantity)."""
    fig, (ax, bx, cx) = file_figure(1, 3, figsize=(18, 4.5))
    for n, a in enumerate(report["adapt"]):
        label = a["params"].get("law", "ident")
        seeks = np.arange(len(a["median_ks_by_seek"]))
        med = [np.nan if v is None else v for v in a["median_ks_by_seek"]]
        worst = [np.nan if v is None else v for v in a["worst_ks_by_seek"]]
        ax.plot(seeks, dt_ms * np.array(med, float), **style(2 * n), label=f"{label}: median")
        ax.plot(seeks, dt_ms * np.array(worst, float), **style(2 * n + 1), label=f"{label}: worst")
        own = a["own_optimum"]["worst"]
        if own is not None:
            ax.axhline(dt_ms * own, color=style(2 * n + 1)["color"], linestyle=":", label=f"{label}: worst own optimum")
    ax.set_title(f"{study.spec.name}: true $t_s$ by seek, {report['members']} members")
    ax.set_xlabel("seek (0: the nominal start)")
    ax.set_ylabel("$t_s$ [ms]")
    ax.legend(fontsize=7)
    col = study.spec.population.columns[0] if study.spec.population.columns else "member"
    rows = df[(df["method"] == "adapt") & df["series"].notna()]
    for n, (params, g) in enumerate(rows.groupby("params", sort=False)):
        series = [json.loads(x) for x in g["series"]]
        x = g[col].to_numpy(dtype=float)
        order = np.argsort(x)
        for k, key in enumerate(("measured_before", "measured_after")):
            y = np.array([np.nan if v[key] is None else v[key] for v in series], float)
            law = json.loads(params).get("law", "ident")
            bx.plot(x[order], dt_ms * y[order], **style(2 * n + k), label=f"{law}: {key.split('_')[1]}")
    bx.set_title("average measured $t_s$ per member (Fig. 18)")
    bx.set_xlabel(col)
    bx.set_ylabel("average measured $t_s$ [ms]")
    bx.legend(fontsize=7)
    _adapt_by_td(cx, rows, dt_ms)
    return _save(fig, directory / "adapt.png")


def _adapt_by_td(ax: Any, rows: Any, dt_ms: float) -> None:
    """Fig. 18: per law, the average measured ``t_s`` over the members against the start's ``t_d``.

    Each ``adapt`` method of the spec starts from the zero-order series at its ``start_d``; methods
    that differ only in it are one curve.  Bars: one standard deviation over the members.
    """
    curves: dict[str, list[tuple[float, list[dict[str, Any]]]]] = {}
    for params, g in rows.groupby("params", sort=False):
        series = [json.loads(x) for x in g["series"]]
        td = series[0].get("start_td")  # stores from before the start's t_d was recorded have none
        if td is None:
            continue
        others = {k: v for k, v in json.loads(params).items() if k != "start_d"}
        curves.setdefault(json.dumps(others, sort_keys=True), []).append((td * dt_ms, series))
    for n, (curve, points) in enumerate(curves.items()):
        points.sort(key=lambda p: p[0])
        law = json.loads(curve).get("law", "ident")
        for k, key in enumerate(("measured_before", "measured_after")):
            groups = [[dt_ms * s[key] for s in series if s[key] is not None] for _, series in points]
            label = f"{law}: {key.split('_')[1]}"
            measured_errorbar(ax, [p[0] for p in points], groups, **style(2 * n + k), label=label)
    ax.set_title("average measured $t_s$ against $t_d$ (Fig. 18)")
    ax.set_xlabel("$t_d$ of the start [ms]")
    ax.set_ylabel("average measured $t_s$ [ms]")
    ax.legend(fontsize=7)


def _save(fig: Any, path: Path) -> Path:
    fig.savefig(path, dpi=120, bbox_inches="tight")
    return path


def _tradeoff(study: Any, df: Any, dt_ms: float, directory: Path) -> Path:
    fig, ax = file_figure(figsize=(7.5, 4.5))
    for n, ((method, _), g) in enumerate(df.groupby(["method", "params"], sort=False)):
        by = g.groupby(g["d"].fillna(-1)).agg(
            worst=("ks", "max"), failed=("ks", lambda x: x.isna().sum()), peak=("peak_r", "max")
        )
        by = by[by["failed"] == 0]
        if by.empty:
            continue
        star = method.startswith("min_ks")
        s = style(n)
        ax.plot(
            by["peak"],
            dt_ms * by["worst"],
            ls="none",
            marker="*" if star else s["marker"],
            color=s["color"],
            ms=12 if star else 6,
            label=method,
        )
        for d, row in by.iterrows():  # each point is one d of the method: say which
            if d >= 0:
                ax.annotate(f"d={int(d)}", (row["peak"], dt_ms * row["worst"]), fontsize=6, xytext=(3, 3),
                            textcoords="offset points")  # fmt: skip
    ax.set_title(f"{study.spec.name}: worst settle time against the largest input over the population")
    ax.set_xlabel("largest |r| over the population")
    ax.set_ylabel("worst-case $t_s$ over the population [ms]")
    ax.legend(fontsize=7)
    return _save(fig, directory / "robust_tradeoff.png")


def _worst_member(study: Any, prep: Any, report: dict, df: Any, directory: Path) -> Path:

    first_label = prep.designs[0][1].label
    best_d = {m["method"]: m["best"]["d"] for m in report["methods"]}
    g = df[(df["method"] == first_label) & (df["d"] == best_d.get(first_label))].dropna(subset=["ks"])
    worst = int(g.loc[g["ks"].idxmax(), "member"]) if len(g) else 0
    member = study.spec.population.member(prep.problem, worst)
    arch = study.spec.architecture
    target = member.system if arch == "ffcli" else member.loop
    nominal = prep.problem.system if arch == "ffcli" else prep.problem.loop
    # The robust program's input (one for every member) runs on an FFCLI loop only, from rest to one step.
    inputs = {}
    if arch == "ffcli":
        labels = {str(j): m.name + " (robust input)" for j, m in enumerate(study.spec.methods)}
        inputs = {labels.get(j, j): v for j, v in study.store.meta().get("inputs", {}).items()}
    step = Trajectory(np.array([0.0, prep.band.target]))
    fig, axes = file_figure(1, 2, figsize=(11, 4), sharey=True)
    for ax, tgt, title in (
        (axes[0], nominal, "nominal"),
        (
            axes[1],
            target,
            f"member {worst}: " + ", ".join(f"{k} = {v:.4g}" for k, v in list(member.params.items())[:3]),
        ),
    ):
        for name, inp in inputs.items():  # the robust program's one input, on the same loops
            seq = sequence_input(prep.problem.system, np.asarray(inp["r"]), r_final=float(inp["r_ss"]))
            try:
                s = simulate(tgt, seq, step, band=prep.band, allow_mismatch=True)
            except Exception:  # as for a method below: left out of the figure
                continue
            ax.step(1e3 * s.k * s.dt, s.y, where="post", color="k", lw=1.6, label=f"{name} ($k_s$ = {s.ks})")
        for n, (_, design) in enumerate(prep.designs):
            d = best_d.get(design.label)
            if d is None:
                continue
            try:
                s = simulate(
                    tgt,
                    design,
                    prep.trajectories[study.spec.d.index(d)],
                    band=prep.band,
                    architecture=arch,
                    allow_mismatch=True,
                )
            except Exception:  # a method that cannot be evaluated there is left out of the figure
                continue
            ax.step(
                1e3 * s.k * s.dt,
                s.y,
                where="post",
                **style(n),
                markevery=4,
                label=f"{design.label} (d = {d}, $k_s$ = {s.ks})",
            )
        for edge in (prep.band.target - prep.band.below, prep.band.target + prep.band.above):
            ax.axhline(edge, color="k", lw=0.6, ls="--")
        ax.set_xlim(0, 1e3 * prep.problem.dt * 60)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("time [ms]")
        ax.legend(fontsize=6)
    axes[0].set_ylabel("y")
    fig.suptitle(f"{study.spec.name}: the nominal loop and the worst member of {first_label}", fontsize=10)
    return _save(fig, directory / "worst_member.png")
