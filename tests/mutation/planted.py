"""Plant known regressions in a copy of optseek and check that the test suite catches each one.

Every regression below once passed the whole suite unnoticed.  For each, the
repository is copied to a temporary directory, one exact text replacement is
applied, and ``pytest -x`` runs there: the regression is *caught* when the
suite fails.  Run from the repository root::

    python -m tests.mutation.planted            # all regressions
    python -m tests.mutation.planted --list
    python -m tests.mutation.planted tail_dropped taylor_reversed

Exit status 0 when every regression is caught, 1 otherwise.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: Seconds one mutated suite may run before it counts as "not caught" (a hang is not a failure).
SUITE_TIMEOUT = 900


@dataclass(frozen=True)
class Regression:
    """One planted bug: replace ``old`` by ``new`` in ``path`` (exactly one occurrence)."""

    name: str
    path: str
    old: str
    new: str
    what: str


REGRESSIONS = (
    Regression(
        "fragile_inverted",
        "optseek/programs/result.py",
        "return any(s.ks is None or s.ks > limit for s in self.sensitivity)",
        "return any(s.ks is None or s.ks < limit for s in self.sensitivity)",
        "the fragile threshold inverted (every answer with a nearby k_s below the limit flagged)",
    ),
    Regression(
        "check_tolerance_sign",
        "optseek/programs/certificates.py",
        "margin_l = phi_l - CHECK_RTOL * (scale + float(np.sum(np.abs(lam_all))))",
        "margin_l = phi_l + CHECK_RTOL * (scale + float(np.sum(np.abs(lam_all))))",
        "the Farkas check's tolerance with its sign flipped (a combination with no margin accepted)",
    ),
    Regression(
        "json_allow_nan",
        "optseek/jsonio.py",
        "return json.dumps(obj, allow_nan=False, **kw)",
        "return json.dumps(obj, allow_nan=True, **kw)",
        "the JSON writer accepting NaN and Infinity (unreadable documents)",
    ),
    Regression(
        "worst_over_design_set",
        "optseek/fixed_order/design.py",
        "w = worst(ks) if von is None else (NEVER if von.worst_ks is None else von.worst_ks)",
        "w = design_ks",
        "a design's worst case taken over the design set instead of the whole verification set",
    ),
    Regression(
        "tail_dropped",
        "optseek/simulation.py",
        "if cert.holds and i_a < a.r.size:",
        "if i_a < a.r.size:",
        "the infinite-tail certificate dropped from the settle decision",
    ),
    Regression(
        "tail_one_sample",
        "optseek/settle.py",
        "win = np.maximum.accumulate(norms[::-1])[::-1][: N - J0 + 1]",
        "win = norms[: norms.size - J0 + 1]",
        "the tail bound taken at one future sample instead of the maximum over the remaining horizon",
    ),
    Regression(
        "taylor_reversed",
        "optseek/inverses/series.py",
        "alpha[i - m : i][::-1]",
        "alpha[i - m : i]",
        "the Taylor coefficient recursion reversed",
    ),
    Regression(
        "taylor_sign",
        "optseek/inverses/series.py",
        "alpha[i] = -np.dot(",
        "alpha[i] = np.dot(",
        "the Taylor coefficient recursion with its sign flipped",
    ),
    Regression(
        "window_early",
        "optseek/inverses/exact.py",
        "k_start, r = 1 - k0, np.concatenate([kept, body])",
        "k_start, r = -k0, np.concatenate([kept, body])",
        "the Method 4/5 window starting one sample early",
    ),
    Regression(
        "dc_gain_ignored",
        "optseek/programs/spec.py",
        "return self.band.target / self.plants[0].dc_gain",
        "return self.band.target",
        "the programs' steady-state input ignoring the DC gain",
    ),
    Regression(
        "tail_box_no_sqrt",
        "optseek/programs/spec.py",
        "out.append(float(np.sqrt(ss.order) * np.max(",
        "out.append(float(np.max(",
        "the tail rest box sized as if |e|_2 <= |e|_inf (the sqrt(n) dropped)",
    ),
    Regression(
        "upper_edge",
        "optseek/settle.py",
        "(y <= self.target + self.above + BAND_ATOL)",
        "(y <= self.target + self.below + BAND_ATOL)",
        "the upper band edge using the lower half-width",
    ),
    Regression(
        "strict_edges",
        "optseek/settle.py",
        "(y >= self.target - self.below - BAND_ATOL) & (y <= self.target + self.above + BAND_ATOL)",
        "(y > self.target - self.below) & (y < self.target + self.above)",
        "band edges strict instead of inclusive, the tolerance removed",
    ),
    Regression(
        "beyond_energy",
        "optseek/tradeoff.py",
        "if p.peak_r < self.peak_frontier[i] * (1 - FRONTIER_RTOL) or p.energy < self.energy_frontier[i] * (\n"
        "                1 - FRONTIER_RTOL\n"
        "            ):",
        "if p.peak_r < self.peak_frontier[i] * (1 - FRONTIER_RTOL):",
        "the trade-off beyond() check ignoring the energy frontier",
    ),
    Regression(
        "sections_unstable",
        "optseek/fixed_order/shape.py",
        "a1 = rho * (1 + c2) * tanh(theta[2 * s])",
        "a1 = 2 * rho * tanh(theta[2 * s])",
        "a fixed-order section's a1 no longer confined to the stability triangle (poles may leave rho)",
    ),
    Regression(
        "farkas_sign",
        "optseek/fixed_order/lp.py",
        "phi = float(np.sum(np.where(mu > 0, mu * L, mu * U)))",
        "phi = float(np.sum(np.abs(mu) * np.maximum(L, U)))",
        "the LP certificate check taking the wrong bound for negative multipliers",
    ),
    Regression(
        "basis_shift",
        "optseek/fixed_order/design_set.py",
        "Phi[j:, j] = v[: M - j]",
        "Phi[: M - j, j] = v[j:]",
        "the fixed-denominator basis shifted the wrong way (a non-causal filter)",
    ),
    Regression(
        "spectral_shift_sign",
        "optseek/vibration.py",
        "return C[:, :M] - C[:, 1:], C[:, M] * r_ss",
        "return C[:, :M] - C[:, 1:], -C[:, M] * r_ss",
        "the vibration rows' offset from the final increment with its sign flipped (the wrong spectrum bounded)",
    ),
    Regression(
        "spectral_increment_sign",
        "optseek/vibration.py",
        "return C[:, :M] - C[:, 1:], C[:, M] * r_ss",
        "return C[:, 1:] - C[:, :M], C[:, M] * r_ss",
        "the vibration rows built on -dr(k) for the input's part (a sign error in the spectral rows)",
    ),
    Regression(
        "vibration_multipliers_dropped",
        "optseek/programs/certificates.py",
        "        w = w + V.T @ nu\n",
        "",
        "the vibration rows' multipliers left out of the Farkas check (a valid certificate lost)",
    ),
    Regression(
        "filter_vibration_rows_dropped",
        "optseek/fixed_order/lp.py",
        "        if vib is not None:  # a design choice",
        "        if vib is not None and False:  # a design choice",
        "the filter LP's vibration rows never added (its output spectrum unbounded)",
    ),
)

_IGNORE = shutil.ignore_patterns(
    ".git",
    ".venv",
    "__pycache__",
    ".pytest_cache",
    ".mypy_cache",
    ".ruff_cache",
    ".hypothesis",
    "mutants",
    "figures",
    "build",
    "dist",
    "*.egg-info",
)


def plant(reg: Regression, dest: Path) -> None:
    """Copy the repository to ``dest`` and apply ``reg`` there."""
    shutil.copytree(ROOT, dest, ignore=_IGNORE, symlinks=True)
    f = dest / reg.path
    text = f.read_text()
    count = text.count(reg.old)
    if count != 1:
        raise SystemExit(f"{reg.name}: expected one occurrence of the original text in {reg.path}, found {count}")
    f.write_text(text.replace(reg.old, reg.new))


def run(reg: Regression, pytest_args: list[str]) -> tuple[Regression, bool, float, str]:
    """Plant ``reg`` and run the suite; caught means the suite failed (not crashed on import, not timed out)."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix=f"planted-{reg.name}-") as tmp:
        dest = Path(tmp) / "repo"
        plant(reg, dest)
        env = os.environ | {"PYTHONPATH": str(dest), "PYTHONDONTWRITEBYTECODE": "1"}
        check = subprocess.run(
            [sys.executable, "-c", "import optseek; print(optseek.__file__)"],
            cwd=dest,
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
        if not check.stdout.strip().startswith(str(dest)):
            return reg, False, 0.0, f"the mutated copy was not imported ({check.stdout.strip()} {check.stderr[-200:]})"
        try:
            proc = subprocess.run(
                [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *pytest_args],
                cwd=dest,
                env=env,
                capture_output=True,
                text=True,
                timeout=SUITE_TIMEOUT,
                check=False,
            )
        except subprocess.TimeoutExpired:
            return reg, False, time.perf_counter() - t0, "timed out"
    tail = [ln for ln in proc.stdout.splitlines() if ln.startswith(("FAILED", "ERROR"))]
    # pytest exit 1: tests failed (caught); 0: survived; anything else: the run itself broke.
    caught = proc.returncode == 1
    return reg, caught, time.perf_counter() - t0, (tail[0] if tail else proc.stdout.strip().splitlines()[-1:] or "")


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*", help="regressions to plant (default: all)")
    ap.add_argument("--list", action="store_true", help="list the regressions and exit")
    ap.add_argument("--jobs", type=int, default=2, help="suites run in parallel (default 2)")
    args, pytest_args = ap.parse_known_args(argv)
    if args.list:
        for r in REGRESSIONS:
            print(f"{r.name:<16} {r.path:<28} {r.what}")
        return 0
    chosen = [r for r in REGRESSIONS if not args.names or r.name in args.names]
    unknown = set(args.names) - {r.name for r in REGRESSIONS}
    if unknown:
        print(f"unknown regressions: {sorted(unknown)}", file=sys.stderr)
        return 2
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        results = list(pool.map(lambda r: run(r, pytest_args), chosen))
    missed = 0
    for reg, caught, secs, detail in results:
        missed += not caught
        print(f"{'caught  ' if caught else 'SURVIVED'} {reg.name:<16} {secs:6.1f} s  {reg.what}\n         {detail}")
    print(f"{len(results) - missed} of {len(results)} planted regressions caught")
    return 0 if missed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
