"""The plots of a study report: t_s against t_d with the population spread, and the k_s distributions."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["write_plots"]

#: Distinct marker per series (colours come from matplotlib's cycle).
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">")


def write_plots(study: Any, directory: Path) -> list[Path]:
    """Write ``ts_vs_td.png`` (median and 10-90 % band per method, Fig. 18 style) and ``ks_distribution.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory.mkdir(parents=True, exist_ok=True)
    df = study.to_pandas()
    out = []
    closed = df[df["d"].notna()]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for n, ((method, _), g) in enumerate(closed.groupby(["method", "params"], sort=False)):
        stats = g.groupby("d")["ks"].agg(
            median="median", lo=lambda x: np.nanpercentile(x, 10), hi=lambda x: np.nanpercentile(x, 90)
        )
        d = stats.index.to_numpy(dtype=float)
        line = ax.plot(d, stats["median"], marker=MARKERS[n % len(MARKERS)], label=method)[0]
        ax.fill_between(d, stats["lo"], stats["hi"], color=line.get_color(), alpha=0.15)
    ax.set_xlabel("d (bang-bang half-duration, samples)")
    ax.set_ylabel("k_s over the population (median, 10-90 %)")
    ax.legend(fontsize=7)
    out.append(directory / "ts_vs_td.png")
    fig.savefig(out[-1], dpi=120, bbox_inches="tight")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    report = study.report()
    for n, m in enumerate(report["methods"]):
        d = m["best"]["d"]
        g = df[(df["method"] == m["method"]) & ((df["d"] == d) if d is not None else df["d"].isna())]
        ks = np.sort(g["ks"].dropna().to_numpy())
        if ks.size:
            frac = np.arange(1, ks.size + 1) / ks.size
            ax.step(
                ks,
                frac,
                where="post",
                marker=MARKERS[n % len(MARKERS)],
                markevery=max(1, ks.size // 8),
                label=f"{m['method']}" + (f" (d = {d})" if d is not None else ""),
            )
    ax.set_xlabel("k_s (samples)")
    ax.set_ylabel("fraction of members settled by k_s")
    ax.legend(fontsize=7)
    out.append(directory / "ks_distribution.png")
    fig.savefig(out[-1], dpi=120, bbox_inches="tight")
    plt.close(fig)
    return out
