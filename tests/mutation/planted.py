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
import re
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
#: The exit status of a suite whose copy of optseek was not the one imported, or did not import.
NOT_IMPORTED = 97
#: The suite's interpreter: optseek from the copy (``argv[1]``), then pytest on the rest of ``argv``.
_SUITE = (
    "import sys\n"
    "try:\n"
    "    import optseek\n"
    "    where = optseek.__file__\n"
    "except BaseException as e:\n"
    "    print(f'import failed: {e!r}')\n"
    f"    sys.exit({NOT_IMPORTED})\n"
    "if not where.startswith(sys.argv[1]):\n"
    "    print(where)\n"
    f"    sys.exit({NOT_IMPORTED})\n"
    "import pytest\n"
    "sys.exit(pytest.main(sys.argv[2:]))\n"
)


@dataclass(frozen=True)
class Regression:
    """One planted bug: replace ``old`` by ``new`` in ``path`` (exactly one occurrence).

    ``tests``: test files run besides those that name the module (:func:`tests_for`).
    """

    name: str
    path: str
    old: str
    new: str
    what: str
    tests: tuple[str, ...] = ()


def tests_for(reg: Regression, root: Path = ROOT) -> list[str]:
    """The test files a regression runs: those that name its module, and its own ``tests``.

    A file names ``optseek/adapt/run.py`` when it is ``test_run*.py``, contains ``optseek.adapt.run``, or
    imports ``run`` from ``optseek.adapt`` on one line.  Running only these keeps ``make planted`` within
    CI's time on two cores; a regression they miss names the file that catches it in ``tests``.

    The regression's own ``tests`` come first, in the order given (the files of the single tests named there
    right after them), then the rest sorted: the suite stops at its first failure (``-x``), and the test
    written to catch the regression is the likeliest to fail first.
    """
    mod = reg.path.removesuffix(".py").replace("/", ".")
    pkg, _, stem = mod.rpartition(".")
    named = re.compile(
        "|".join(
            [
                rf"{re.escape(mod)}\b",
                rf"from {re.escape(pkg)} import [^\n]*\b{re.escape(stem)}\b",
                rf"^from \. import [^\n]*\b{re.escape(stem)}\b",
            ]
        ),
        re.M,
    )
    found = set()
    for f in sorted((root / "tests").rglob("test_*.py")):
        rel = f.relative_to(root).as_posix()
        if f.stem.startswith(f"test_{stem}") or named.search(f.read_text()):
            found.add(rel)
    own = list(dict.fromkeys(reg.tests))
    # pytest runs a file given whole where the file stands among its arguments, a test of it named before
    # included: a named test's file follows it at once, so that the named test runs among the first.
    nodes = [t.partition("::")[0] for t in own if "::" in t]
    after = [f for f in dict.fromkeys(nodes) if f in found and f not in own]
    return own + after + sorted(found - set(own) - set(after))


REGRESSIONS = (
    Regression(
        "fragile_inverted",
        "optseek/programs/result.py",
        "return any(s.ks is None or s.ks > limit for s in self.sensitivity)",
        "return any(s.ks is None or s.ks < limit for s in self.sensitivity)",
        "the fragile threshold inverted (every answer with a nearby k_s below the limit flagged)",
        tests=("tests/programs/test_settle_time.py",),
    ),
    Regression(
        "check_tolerance_sign",
        "optseek/programs/certificates.py",
        "margin_l = phi_l - CHECK_RTOL * (scale + float(np.sum(np.abs(lam_all))))",
        "margin_l = phi_l + CHECK_RTOL * (scale + float(np.sum(np.abs(lam_all))))",
        "the Farkas check's tolerance with its sign flipped (a combination with no margin accepted)",
        tests=("tests/programs/test_certificates.py::test_a_combination_with_no_margin_proves_nothing",),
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
        tests=("tests/fixed_order/test_design.py::test_an_unstable_vertex_is_named_not_dropped",),
    ),
    Regression(
        "tail_dropped",
        "optseek/simulation.py",
        "if cert.holds and i_a < a.r.size:",
        "if i_a < a.r.size:",
        "the infinite-tail certificate dropped from the settle decision",
        tests=(
            "tests/test_settle.py",
            "tests/test_tail.py",
            "tests/inverses/test_table1.py",
        ),
    ),
    Regression(
        "tail_one_sample",
        "optseek/settle.py",
        "win = np.maximum.accumulate(norms[::-1])[::-1][: N - J0 + 1]",
        "win = norms[: norms.size - J0 + 1]",
        "the tail bound taken at one future sample instead of the maximum over the remaining horizon",
        tests=(
            "tests/test_tail.py::test_tail_certificate_finds_the_last_exit_of_a_non_normal_tail[50.0-0.995-0.05-0.002]",
        ),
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
        tests=(
            "tests/inverses/test_table1.py",
            "tests/inverses/test_properties.py",
        ),
    ),
    Regression(
        "dc_gain_ignored",
        "optseek/programs/spec.py",
        "return self.band.target / self.plants[0].dc_gain",
        "return self.band.target",
        "the programs' steady-state input ignoring the DC gain",
        tests=(
            "tests/programs/test_settle_time.py::test_steady_state_input_follows_the_dc_gain",
            "tests/programs/test_settle_time.py",
            "tests/programs/test_search.py",
        ),
    ),
    Regression(
        "tail_box_no_sqrt",
        "optseek/programs/spec.py",
        "out.append(float(np.sqrt(ss.order) * np.max(",
        "out.append(float(np.max(",
        "the tail rest box sized as if |e|_2 <= |e|_inf (the sqrt(n) dropped)",
        tests=("tests/programs/test_rest.py::test_the_tail_box_keeps_every_free_response_in_the_band",),
    ),
    Regression(
        "upper_edge",
        "optseek/settle.py",
        "(y <= self.target + self.above + BAND_ATOL)",
        "(y <= self.target + self.below + BAND_ATOL)",
        "the upper band edge using the lower half-width",
        tests=("tests/test_settle.py::test_band_edges[band0-1.08-True]",),
    ),
    Regression(
        "strict_edges",
        "optseek/settle.py",
        "(y >= self.target - self.below - BAND_ATOL) & (y <= self.target + self.above + BAND_ATOL)",
        "(y > self.target - self.below) & (y < self.target + self.above)",
        "band edges strict instead of inclusive, the tolerance removed",
        tests=("tests/test_settle.py::test_band_edges[band1-1.1-True]",),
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
        tests=("tests/fixed_order/test_lp.py::test_vibration_rows_bound_the_filters_output_spectrum",),
    ),
    Regression(
        "spectral_increment_sign",
        "optseek/vibration.py",
        "return C[:, :M] - C[:, 1:], C[:, M] * r_ss",
        "return C[:, 1:] - C[:, :M], C[:, M] * r_ss",
        "the vibration rows built on -dr(k) for the input's part (a sign error in the spectral rows)",
        tests=("tests/fixed_order/test_lp.py::test_vibration_rows_bound_the_filters_output_spectrum",),
    ),
    Regression(
        "vibration_multipliers_dropped",
        "optseek/programs/certificates.py",
        "        w = w + V.T @ nu\n",
        "",
        "the vibration rows' multipliers left out of the Farkas check (a valid certificate lost)",
        tests=(
            "tests/test_vibration.py::test_infeasibility_with_vibration_rows_is_certified[daqp]",
            "tests/programs/test_robust.py",
            "tests/test_vibration.py",
        ),
    ),
    Regression(
        "filter_vibration_rows_dropped",
        "optseek/fixed_order/lp.py",
        "        if vib is not None:  # a design choice",
        "        if vib is not None and False:  # a design choice",
        "the filter LP's vibration rows never added (its output spectrum unbounded)",
    ),
    Regression(
        "gain_tail_lower_edge",
        "optseek/gain_certificate.py",
        "tail_ok = y_ss + Yb + MT <= up and y_ss - Yb - MT >= lo",
        "tail_ok = y_ss + Yb + MT <= up",
        "the loop-gain proof's tail bound checked against the upper band edge only",
    ),
    Regression(
        "gain_tail_upper_edge",
        "optseek/gain_certificate.py",
        "tail_ok = y_ss + Yb + MT <= up and y_ss - Yb - MT >= lo",
        "tail_ok = y_ss - Yb - MT >= lo",
        "the loop-gain proof's tail bound checked against the lower band edge only",
    ),
    Regression(
        "undecided_certified",
        "optseek/verification.py",
        'guarantee = "certified" if cert is not None and cert.proved else "sampled"',
        'guarantee = "certified" if cert is not None and cert.status != "refuted" else "sampled"',
        "an undecided loop-gain proof reported as certified (anything not refuted taken as proved)",
        tests=("tests/test_verification.py::test_an_undecided_proof_is_never_reported_as_certified",),
    ),
    Regression(
        "search_minimises_1d",
        "optseek/adversarial.py",
        "        if fc >= fd:\n",
        "        if fc <= fd:\n",
        "the golden-section search keeping the worse half (it minimises the violation)",
    ),
    Regression(
        "search_minimises_nd",
        "optseek/adversarial.py",
        "            raise _Found\n        return -v\n",
        "            raise _Found\n        return v\n",
        "the Nelder-Mead search minimising the violation instead of maximising it",
    ),
    Regression(
        "violation_window_late",
        "optseek/adversarial.py",
        "start = res.k_first + K - int(res.k[0])",
        "start = res.k_first + K + 1 - int(res.k[0])",
        "the violation window starting one sample after the claimed settle sample",
    ),
    Regression(
        "violation_window_early",
        "optseek/adversarial.py",
        "start = res.k_first + K - int(res.k[0])",
        "start = res.k_first + K - 1 - int(res.k[0])",
        "the violation window starting one sample before the claimed settle sample",
    ),
    Regression(
        "vertices_limit",
        "optseek/uncertainty.py",
        "if len(params) <= FULL_VERTICES_MAX:",
        "if len(params) < FULL_VERTICES_MAX:",
        "a box with exactly FULL_VERTICES_MAX parameters given the group rule instead of every corner",
    ),
    Regression(
        "robust_first_vertex_dropped",
        "optseek/programs/robust.py",
        "design += [m.system for m in corners]",
        "design += [m.system for m in corners[1:]]",
        "the robust program's first design set missing a vertex",
    ),
    Regression(
        "daqp_settle_sample_skipped",
        "optseek/programs/backends/daqp_dense.py",
        "            y = self.S[i][ks:] @ r + self.c[i][ks:]\n            e = self.E[i] @ r - self.xs[i]\n",
        "            y = self.S[i][ks + 1 :] @ r + self.c[i][ks + 1 :]\n            e = self.E[i] @ r - self.xs[i]\n",
        "DAQP plant generation reading the band rows from k_s + 1 (a plant out at the settle sample only is missed)",
    ),
    Regression(
        "agree_strict",
        "optseek/fixed_order/design.py",
        "agree = w <= cand.k_target",
        "agree = w < cand.k_target",
        "a fixed-order design whose verified worst case equals its target reported as disagreeing",
        tests=(
            "tests/test_verification.py::test_the_order_8_filter_holds_on_every_gain[None-7]",
            "tests/test_verification.py",
        ),
    ),
    Regression(
        "noise_dof",
        "optseek/adapt/estimation.py",
        "sigma = float(np.sqrt(rss / max(n - p, 1)))",
        "sigma = float(np.sqrt(rss / n))",
        "the noise estimate ignoring the parameters' degrees of freedom (biased low)",
        tests=("tests/adapt/test_estimate.py",),
    ),
    Regression(
        "safeguard_reads_truth",
        "optseek/adapt/run.py",
        '        keep = verdict == "keep"\n',
        '        keep = verdict == "keep" or (drive.true_ks(trial) or 10**9) < (ks[-1] or 10**9)\n',
        "the safeguard consulting the drive's hidden true loop",
    ),
    Regression(
        "bracket_swapped",
        "optseek/adapt/safeguard.py",
        "return _settle(self.snapshot, band, slack), _settle(self.snapshot, band, -slack)",
        "return _settle(self.snapshot, band, -slack), _settle(self.snapshot, band, slack)",
        "a design's bracket upside down (the narrowed band's settle taken as the lower bound)",
    ),
    Regression(
        "keep_on_lower_bound",
        "optseek/adapt/safeguard.py",
        "return hi_t < trial.window and hi_t <= lo_a",
        "return hi_t < trial.window and bounds[0] <= lo_a",
        "an update kept when its lower bound, not its upper, is no later than the accepted design's",
    ),
    Regression(
        "repeats_not_counted",
        "optseek/adapt/run.py",
        "        repeats.append(len(step) - 1)\n",
        "        repeats.append(0)\n",
        "the safeguard's repeated seeks left out of the report",
    ),
    Regression(
        "model_check_always_passes",
        "optseek/adapt/model_check.py",
        "        passed=not failed,\n",
        "        passed=True,\n",
        "the model checks passing every drive (a drive outside the model stays with ident)",
    ),
    Regression(
        "handover_ignored",
        "optseek/adapt/ident.py",
        "            if not self.check.passed:\n",
        "            if False and not self.check.passed:\n",
        "ident keeping its model after a failed model check",
        tests=("tests/adapt/test_model_check.py",),
    ),
    Regression(
        "ident_no_margin_fallback",
        "optseek/adapt/ident.py",
        "        margins = (self._margin(est, accepted, plants), self.ctx.band_margin)\n",
        "        margins = (self._margin(est, accepted, plants),)\n",
        "ident proposing nothing when its sized margin leaves no input (a drive stuck at its start)",
        tests=("tests/adapt/test_offmodel.py", "tests/adapt/test_laws.py"),
    ),
    Regression(
        "kernel_profile_drops_logdet",
        "optseek/adapt/kernel_likelihood.py",
        "        return 0.5 * (N * np.log(sig2) + np.sum(np.log1p(g * ev), axis=1) + N)\n",
        "        return 0.5 * (N * np.log(sig2) + N)\n",
        "the kernel likelihood's refinement without its log-determinant (the search walks to no regularisation)",
        tests=("tests/adapt/test_kernel.py",),
    ),
    Regression(
        "tc_factor_last_weight",
        "optseek/adapt/kernel_prior.py",
        "    w[:-1] *= 1.0 - beta\n",
        "    w *= 1.0 - beta\n",
        "the TC kernel's closed-form factor with its last lag's weight wrong (L L' is not the kernel)",
        tests=("tests/adapt/test_kernel.py",),
    ),
    Regression(
        "warm_parabola_wrong_way",
        "optseek/adapt/kernel.py",
        "    t = t0 + 0.5 * h * (f0 - f2) / curv\n",
        "    t = t0 - 0.5 * h * (f0 - f2) / curv\n",
        "the warm decay search stepping away from the parabola's vertex (the likelihood short of its maximum)",
    ),
    Regression(
        "realization_unchecked",
        "optseek/systems.py",
        "        if not gap <= REALIZATION_RTOL * scale:  # (a NaN fails too)\n",
        "        if False:\n",
        "a caller's realization of another system accepted as this one's",
    ),
    Regression(
        "fir_shift_reversed",
        "optseek/lti.py",
        "    return StateSpace(np.eye(n, k=-1), B, taps[None, 1:].copy(), float(taps[0]))\n",
        "    return StateSpace(np.eye(n, k=1), B, taps[None, 1:].copy(), float(taps[0]))\n",
        "the FIR delay line shifting the wrong way (the estimated loop's deviation is not the one estimated)",
        tests=("tests/test_systems.py",),
    ),
    Regression(
        "ilc_learns_one_seek",
        "optseek/adapt/ilc.py",
        "        ys = np.array([h.y for h in history if h.ff is last.ff])\n",
        "        ys = np.array([last.y])\n",
        "the ILC learning from the last seek alone, its repeats ignored (at 3 % noise it learns the noise)",
    ),
    Regression(
        "sigma_limit_lower",
        "optseek/adapt/safeguard.py",
        "chi2.ppf(SIGMA_MISS, spread.dof)",
        "chi2.ppf(1 - SIGMA_MISS, spread.dof)",
        "the repeats' noise limit taken at its lower confidence limit (the brackets too narrow)",
    ),
    Regression(
        "welford_update_dropped",
        "optseek/adapt/safeguard.py",
        "self.ss + float(dev @ dev) * (n - 1) / n",
        "self.ss + float(dev @ dev)",
        "the running scatter of a design's seeks without Welford's factor (the noise read high)",
    ),
    Regression(
        "kernel_count_ignored",
        "optseek/adapt/kernel.py",
        "        G += count * gram\n",
        "        G += gram\n",
        "the kernel estimate weighing a mean of n seeks as one seek in its Gram matrix",
    ),
    Regression(
        "sos_scaling_removed",
        "optseek/embedded/sections.py",
        "            target = FULL_SCALE / raw[j] if raw[j] > 0 else 1.0\n",
        "            target = 1.0\n",
        "the second-order sections left unscaled (a node may overflow the number range)",
    ),
    Regression(
        "c_state_off_by_one",
        "optseek/embedded/codegen.py",
        "(31 - {design.post_shift}));\n        s->x2[i] = s->x1[i]; s->x1[i] = x;",
        "(31 - {design.post_shift}));\n        s->x2[i] = x; s->x1[i] = x;",
        "the generated Q31 C shifting its input history by one sample too many",
    ),
    Regression(
        "quantized_loss_kept",
        "optseek/embedded/verify.py",
        "    keeps = _no_worse(ks_q, ks_float) and (population is None or _no_worse(worst, worst_f))\n",
        "    keeps = True\n",
        "a quantized design that loses its settle time reported as keeping it",
        tests=(
            "tests/embedded/test_fixed.py::test_a_design_that_loses_its_settle_time_is_reported_so",
            "tests/embedded/test_fixed.py",
        ),
    ),
    Regression(
        "start_cache_by_name",
        "optseek/adapt/laws.py",
        "    key = (problem.name, np.asarray(H.num).tobytes(), np.asarray(H.den).tobytes(), band.target, band.below, "
        "band.above)\n",
        "    key = (problem.name,)\n",
        "the start design's cache keyed by the problem's name alone (a variant gets the first loop's design)",
        tests=("tests/adapt/test_laws.py::test_the_start_designs_cache_key_includes_the_system",),
    ),
    Regression(
        "own_optimum_worst_median",
        "optseek/adapt/report.py",
        '"worst": ks_statistic(own, "worst")',
        '"worst": ks_statistic(own, "median")',
        "the report's worst own optimum taken as the median",
    ),
    Regression(
        "measured_after_is_start",
        "optseek/adapt/run.py",
        "before, after = average(start), average(accepted)",
        "before, after = average(start), average(start)",
        "the measured average after adaptation taken on the starting design",
        tests=(
            "tests/studies/test_adapt_method.py::test_the_measured_series_are_the_start_and_the_final_design",
            "tests/studies/test_adapt_method.py",
            "tests/adapt/test_report.py",
        ),
    ),
    Regression(
        "verify_d_ignored",
        "optseek/cli/verify.py",
        "d = args.d if args.d is not None else f.d",
        "d = f.d",
        "optseek verify ignoring --d",
    ),
    Regression(
        "search_default_off",
        "optseek/cli/args.py",
        '"grid": DEFAULT_GRID, "search": True,',
        '"grid": DEFAULT_GRID, "search": False,',
        "the --search flag off by default while the help says on",
        tests=("tests/cli/test_verify.py",),
    ),
    Regression(
        "golden_added_key",
        "tests/golden.py",
        "for k in sorted(set(ref) ^ set(new))",
        "for k in sorted(set(ref) - set(new))",
        "the golden comparator blind to a key added on the new side",
    ),
    Regression(
        "golden_absolute_floor",
        "tests/golden.py",
        "atol=RTOL * scale",
        "atol=RTOL * max(scale, 1.0)",
        "the golden comparator's float tolerance with a hidden absolute floor",
    ),
    Regression(
        "hold_offsets_dropped",
        "optseek/programs/certificates.py",
        "offs = condensed_offsets(spec) if nb > M else [np.zeros(nb)] * len(Ss)",
        "offs = [np.zeros(nb)] * len(Ss)",
        "the certificate check ignores the held input's response on the rows past M",
        tests=(
            "tests/programs/test_hold.py::test_a_planted_certificate_wrong_on_the_window_is_refused",
            "tests/programs/test_hold.py",
        ),
    ),
    Regression(
        "hold_sparse_offsets_dropped",
        "optseek/programs/formulation.py",
        "                c = s.hold_offsets[i][ks:]",
        "                c = 0.0 * s.hold_offsets[i][ks:]",
        "the sparse hold rows without the held input's response",
        tests=(
            "tests/programs/test_between.py::test_the_peak_objective_is_solved_for_every_instant",
            "tests/programs/test_hold.py",
        ),
    ),
    Regression(
        "hold_window_never_grows",
        "optseek/programs/search.py",
        'if self.spec.rest != "hold" or W >= MAX_HOLD_WINDOW:',
        "if True:",
        "a hold answer that leaves the band after the window is not asked again on a longer one",
        tests=(
            "tests/programs/test_hold.py::test_the_window_grows_until_the_tail_is_proved",
            "tests/programs/test_hold.py",
        ),
    ),
    Regression(
        "tail_quick_drops_output_norm",
        "optseek/settle.py",
        "quick = enorm * float(np.linalg.norm(C)) * (1.0 + CERT_RTOL) + CERT_RTOL",
        "quick = enorm * (1.0 + CERT_RTOL) + CERT_RTOL",
        "the contraction shortcut of the tail certificate bounds |y - y_ss| by ||e|| without the output map",
        tests=("tests/test_tail.py::test_a_contraction_is_certified_from_its_output_map_norm_and_by_brute_force[0]",),
    ),
    Regression(
        "tail_quick_not_contractive",
        "optseek/settle.py",
        "if quick <= margin and _contractive_power(A) == 1:",
        "if quick <= margin:",
        "the tail certificate's ||e|| ||C|| shortcut is taken for a tail that is not a contraction",
        tests=(
            "tests/test_tail.py::test_tail_certificate_finds_the_last_exit_of_a_non_normal_tail[50.0-0.995-0.05-0.002]",
        ),
    ),
    Regression(
        "least_energy_no_dual_check",
        "optseek/programs/least_energy.py",
        "if mu.size == 0 or mu.min() >= -DUAL_TOL * scale:",
        "if True:",
        "the active-set least-energy solve stops at a working set whose multipliers have the wrong sign",
    ),
    Regression(
        "boxed_probe_too_small",
        "optseek/programs/search.py",
        "box = MIN_RADIUS * max(1.0, abs(self.spec.r_ss)) * (1.0 + BOX_ROOM)",
        "box = 1e3 * max(1.0, abs(self.spec.r_ss))",
        "an unbounded probe is certified through a box smaller than the radius its certificate must reach",
        tests=(
            "tests/programs/test_hold.py::test_without_r_max_the_bound_is_proved_through_a_boxed_probe",
            "tests/programs/test_hold.py",
        ),
    ),
    Regression(
        "verify_ignores_late_exit",
        "optseek/programs/verify.py",
        "bad = [sk.ks for sk in seeks if sk.ks > params.ks]",
        "bad = []",
        "a re-simulated input that leaves the band after the program's window is still verified",
        tests=(
            "tests/programs/test_hold.py::test_a_planted_tail_that_leaves_the_band_after_the_window_is_caught",
            "tests/programs/test_hold.py",
        ),
    ),
    Regression(
        "hold_daqp_offsets_dropped",
        "optseek/programs/backends/daqp_dense.py",
        "            c = self.c[i][ks:]",
        "            c = 0.0 * self.c[i][ks:]",
        "DAQP's band rows past M without the held input's response",
        tests=("tests/programs/test_hold.py",),
    ),
    Regression(
        "hold_daqp_stacked_offsets_dropped",
        "optseek/programs/backends/daqp_dense.py",
        "box, c, x = s.rest_box(band)[0], self.c[0], self.xs[0]",
        "box, c, x = s.rest_box(band)[0], 0.0 * self.c[0], self.xs[0]",
        "DAQP's stacked single-plant rows past M without the held input's response",
        tests=("tests/programs/test_hold.py",),
    ),
    # Issue 40: the properties a round of planted bugs broke unnoticed, each with the test that now catches it.
    Regression(
        "to_fixed_top_code_counted",
        "optseek/embedded/quantized.py",
        "clipped = int(np.sum((scaled > half - 1) | (scaled < -half)))",
        "clipped = int(np.sum((scaled >= half - 1) | (scaled < -half)))",
        "a value that rounds exactly to the top code is counted as saturated",
        tests=("tests/embedded/test_fixed.py",),
    ),
    Regression(
        "post_shift_lets_one_saturate",
        "optseek/embedded/quantized.py",
        "while top * 2.0**-post >= 1.0 - 2.0 ** -(bits - 1):",
        "while top * 2.0**-post >= 1.0:",
        "postShift stops below 1, so a coefficient just below 1 rounds past the top code and saturates",
        tests=("tests/embedded/test_fixed.py",),
    ),
    Regression(
        "posterior_std_as_variance",
        "optseek/adapt/kernel.py",
        'object.__setattr__(self, "std", np.sqrt(np.maximum(np.diag(self.covariance), 0.0)))',
        'object.__setattr__(self, "std", np.maximum(np.diag(self.covariance), 0.0))',
        "the posterior's standard deviation is its variance",
        tests=("tests/adapt/test_kernel.py",),
    ),
    Regression(
        "predicted_std_as_variance",
        "optseek/adapt/kernel.py",
        "return mean, np.sqrt(np.maximum(var, 0.0))",
        "return mean, np.maximum(var, 0.0)",
        "the predicted output's standard deviation is its variance",
        tests=("tests/adapt/test_kernel.py",),
    ),
    Regression(
        "posterior_cov_without_sigma2",
        "optseek/adapt/kernel.py",
        "cov = sigma2 * lam * ((LV * w) @ LV.T)",
        "cov = lam * ((LV * w) @ LV.T)",
        "the posterior covariance loses its sigma^2 factor",
        tests=("tests/adapt/test_kernel.py",),
    ),
    Regression(
        "ident_redesigns_at_the_samples",
        "optseek/adapt/ident.py",
        "target = self._member(est) if self.intersample else None",
        "target = None",
        "the ident law's program redesign claims at the samples though its drives carry their plants",
        tests=(
            "tests/adapt/test_report.py::test_ident_for_every_instant_ends_within_one_of_each_hdd_drives_own_optimum_there",
            "tests/adapt/test_report.py",
        ),
    ),
    Regression(
        "tie_break_not_passed_on",
        "optseek/adapt/run.py",
        "refine_ties=bool(prefers))",
        "refine_ties=False)",
        "the loop asks the law about a tie at the samples and drops its answer",
        tests=("tests/adapt/test_safeguard.py",),
    ),
    Regression(
        "instant_rows_stop_at_a_wide_problem_margin",
        "optseek/programs/between.py",
        "if margin > MAX_MARGIN or problem.band_margin + margin > MAX_BAND_MARGIN:",
        "if problem.band_margin + margin > MAX_MARGIN:",
        "the rows between samples are never tightened on a problem whose own band margin passes 0.1",
        tests=("tests/programs/test_between.py",),
    ),
    Regression(
        "axes_along_the_narrowest",
        "optseek/adapt/ident.py",
        "for i in np.argsort(w)[::-1][:AXES]:",
        "for i in np.argsort(w)[:AXES]:",
        "the ident law's robust axes are the ones the seeks pinned down best, not least",
        tests=("tests/adapt/test_laws.py",),
    ),
    Regression(
        "set_vertices_not_verified",
        "optseek/programs/robust_continuous.py",
        "    if vertices or grid:\n",
        "    if grid:\n",
        "robust_between(vertices=True) proves nothing on the uncertainty set's vertices",
        tests=("tests/programs/test_robust_continuous.py",),
    ),
    Regression(
        "violation_between_drops_the_gaps",
        "optseek/members_between.py",
        "np.maximum((Y + g - up) / b.above, (lo - Y + g) / b.below)",
        "np.maximum((Y - up) / b.above, (lo - Y) / b.below)",
        "the search's measure for every instant forgets the proved bound between grid points",
        tests=(
            "tests/programs/test_robust_continuous.py::test_the_violation_for_every_instant_bounds_the_brute_force[0]",
            "tests/programs/test_robust_continuous.py",
        ),
    ),
    Regression(
        "study_min_ks_between_at_the_samples",
        "optseek/studies/methods.py",
        "res = min_settle_time(member, **_program_kw(prep, j), intersample=prep.spec.intersample)",
        "res = min_settle_time(member.system, **_program_kw(prep, j))",
        "a study's min_ks rows report the samples' minimum as the one for every instant",
        tests=(
            "tests/studies/test_study.py::test_min_ks_rows_carry_each_members_own_minimum_for_every_instant",
            "tests/studies/test_study.py",
        ),
    ),
    Regression(
        "robust_between_keeps_the_last_round",
        "optseek/programs/robust_continuous.py",
        "                if cand[1] != rounds:",
        "                if cand[1] != rounds and False:",
        "the every-instant cutting planes return the last round's input when an earlier one verified better",
        tests=("tests/programs/test_robust_continuous.py",),
    ),
    Regression(
        "kernel_margin_forgets_context",
        "optseek/adapt/kernel_law.py",
        "return min(MAX_MARGIN, self.ctx.band_margin + sized)",
        "return min(MAX_MARGIN, sized)",
        "the kernel law's band margin forgets the context's own",
        tests=("tests/adapt/test_kernel_law.py",),
    ),
    Regression(
        "sized_margin_skips_settle_sample",
        "optseek/adapt/redesign.py",
        "np.max(spread[ks:], initial=0.0)",
        "np.max(spread[ks + 1 :], initial=0.0)",
        "the sized margin ignores the spread at the settle sample itself",
        tests=("tests/adapt/test_kernel_law.py",),
    ),
    Regression(
        "scan_drops_last_power",
        "optseek/lti.py",
        "    while m <= N:",
        "    while m < N:",
        "the prefix scan misses A^N x0 in x(N) when N is a power of two",
        tests=(
            "tests/test_simulation.py::test_the_state_scan_is_the_recursion_with_the_initial_state[16]",
            "tests/test_simulation.py",
        ),
    ),
    Regression(
        "auto_hold_needs_every_plant",
        "optseek/programs/spec.py",
        "radius = max((float(np.max(np.abs(p.poles), initial=0.0)) for p in plants), default=0.0)",
        "radius = min((float(np.max(np.abs(p.poles), initial=0.0)) for p in plants), default=0.0)",
        'rest="auto" chooses the hold condition only when every plant rings past M',
        tests=(
            "tests/programs/test_rest.py::test_auto_holds_when_any_plant_rings_past_m",
            "tests/programs/test_rest.py",
        ),
    ),
    # Issue 40's own lines: the real band's bound, the certificates' band, the word min_bits builds, export's refusals.
    Regression(
        "margin_always_optimal",
        "optseek/programs/band_bound.py",
        "    elif own is not None and own <= lower:",
        "    elif own is not None:",
        "a program solved on a tightened band is called optimal on the real band whatever the real bound",
        tests=("tests/programs/test_band_bound.py",),
    ),
    Regression(
        "margin_bound_on_tight_band",
        "optseek/programs/band_bound.py",
        "band=res.band, r_max=p.r_max",
        "band=res.solve_band, r_max=p.r_max",
        "the 'real band' lower bound is proved on the tightened band again",
        tests=("tests/programs/test_band_bound.py",),
    ),
    Regression(
        "certificate_band_unset",
        "optseek/programs/certificates.py",
        "        band=params.band,\n        plants=len(spec.plants),",
        "        band=None,\n        plants=len(spec.plants),",
        "a Farkas certificate does not say which band it proves on",
        tests=("tests/programs/test_band_bound.py",),
    ),
    Regression(
        "min_bits_cmsis_words",
        "optseek/embedded/verify.py",
        "q_inv = quantize(design, format=formats[b],",
        'q_inv = quantize(design, format=f"q{b}",',
        "min_bits asked for 15 or 31 bits builds CMSIS's 16- or 32-bit format",
        tests=("tests/embedded/test_fixed.py",),
    ),
    Regression(
        "export_never_settling",
        "optseek/cli/export.py",
        "    if chk.ks_float is None:",
        "    if False:",
        "a design that never settles, even in float64, is exported",
        tests=("tests/cli/test_export.py",),
    ),
    Regression(
        "design_typos_ignored",
        "optseek/designs.py",
        "    _refuse_typos(data, where)",
        "    pass",
        "a misspelled key in a design file (k_p, nmu) is silently ignored",
        tests=(
            "tests/test_edge_cases.py::test_a_misspelled_key_in_a_design_file_is_refused[nmu-num]",
            "tests/test_edge_cases.py",
        ),
    ),
    Regression(
        "gap_dropped",
        "optseek/intersample.py",
        "    gap_coef = h**2 / 8 * c_hat",
        "    gap_coef = 0 * h**2 / 8 * c_hat",
        "the bound between grid points dropped: the head's settle time claimed from the grid alone",
        tests=(
            "tests/studies/test_study.py::test_min_ks_rows_carry_each_members_own_minimum_for_every_instant",
            "tests/test_intersample.py",
        ),
    ),
    Regression(
        "gap_too_small",
        "optseek/intersample.py",
        "    gap_coef = h**2 / 8 * c_hat",
        "    gap_coef = h**2 / 800 * c_hat",
        "the bound between grid points a hundred times too small",
        tests=(
            "tests/studies/test_study.py::test_min_ks_rows_carry_each_members_own_minimum_for_every_instant",
            "tests/test_intersample.py",
        ),
    ),
    Regression(
        "delay_off_by_substep",
        "optseek/sampled.py",
        "        n, tau = self.order, self.delay\n",
        "        n, tau = self.order, self.delay + self.dt / 64\n",
        "the input delay between samples off by one T/64 sub-step",
        tests=("tests/test_intersample.py",),
    ),
    Regression(
        "instant_rows_dropped",
        "optseek/programs/between.py",
        "            later.with_(plants=(*problem.plants, *rows_between()), band_margin=problem.band_margin + margin)",
        "            later.with_(plants=problem.plants, band_margin=problem.band_margin + margin)",
        "the every-instant program never adds its rows between samples (only tightens the samples')",
        tests=("tests/programs/test_between.py",),
    ),
    Regression(
        "design_set_proved_on_the_nominal_loop_only",
        "optseek/programs/between.py",
        "max_window=problem.max_window) for lp in loops\n",
        "max_window=problem.max_window) for lp in (loops[0],) * len(loops)\n",
        "the every-instant program over several drives proves its input on the nominal drive alone",
        tests=(
            "tests/programs/test_robust_continuous.py::test_the_design_set_is_settled_and_its_bound_certified",
            "tests/programs/test_robust_continuous.py",
        ),
    ),
    Regression(
        "robust_between_adds_no_member",
        "optseek/programs/robust_continuous.py",
        "        if agree or not new or rounds >= max_rounds:",
        "        if True:",
        "the continuous-time cutting planes stop after the first round, whatever the members say",
        tests=("tests/programs/test_robust_continuous.py",),
    ),
    Regression(
        "feedforward_phase_swapped",
        "optseek/multirate.py",
        "            row[N + 1 + q] += 1.0\n",
        "            row[N + 1 + (rate - 1 - q)] += 1.0\n",
        "the multirate lifting feeds the feedforward's sub-periods in reverse order",
        tests=("tests/test_multirate.py",),
    ),
    Regression(
        "feedforward_delay_off",
        "optseek/multirate.py",
        "    t = sigma - tau\n",
        "    t = sigma - tau * 1.01\n",
        "the multirate lifting's delay 1 % long (the feedforward's breaks in the wrong place)",
        tests=("tests/test_multirate.py",),
    ),
    Regression(
        "multirate_certificate_reach_dropped",
        "optseek/programs/multirate.py",
        "    psi = lam_b + reach\n",
        "    psi = lam_b\n",
        "the multirate certificate ignores how far the inputs' bounds reach (any multipliers prove anything)",
        tests=("tests/test_multirate.py",),
    ),
    Regression(
        "population_paths_stay_at_the_samples",
        "optseek/members_between.py",
        "        return DEFAULT_POINTS if carry else None",
        "        return None",
        "verify, design-inverse and export claim at the samples on members that carry their plants",
        tests=("tests/fixed_order/test_between.py",),
    ),
    Regression(
        "design_between_dropped",
        "optseek/fixed_order/design.py",
        "between=between_of(nominal, pop, out.inverse, ds0, points)) if success else out",
        "between=None) if success else out",
        "a fixed-order design on members with plants is evaluated at the samples alone",
        tests=("tests/fixed_order/test_between.py",),
    ),
    Regression(
        "export_members_between_not_weighed",
        "optseek/embedded/verify.py",
        "members_q is None or members_f is None or _no_worse(members_q.worst_ks, members_f.worst_ks)",
        "True",
        "the export keeps k_s between samples though the quantized design settles a member later than float64",
        tests=("tests/cli/test_export.py",),
    ),
    Regression(
        "shared_instants_read_the_nominal",
        "optseek/programs/formulation.py",
        "xcols.append(col if own else xcols[owner[i]])",
        "xcols.append(col if own else xcols[0])",
        "a design-set member's rows at instants read the nominal loop's states",
        tests=("tests/programs/test_between.py::test_a_members_instants_read_the_members_states",),
    ),
    Regression(
        "instants_share_any_rest",
        "optseek/programs/formulation.py",
        '        j = seen.get(key) if spec.rest == "hold" else None',
        "        j = seen.get(key)",
        "plants share states under a rest whose rows are per plant",
        tests=(
            "tests/programs/test_between.py::test_rows_at_instants_on_the_loops_state_are_the_rows_of_their_own_states",
        ),
    ),
    Regression(
        "basis_fit_on_the_transposed_state",
        "optseek/basis.py",
        "    G = np.array([np.linalg.solve(zj * eye_n - like.A, b) for zj in z])  # (points, n)",
        "    G = np.array([np.linalg.solve(zj * eye_n - like.A.T, b) for zj in z])  # (points, n)",
        "the rows on the program's states are fitted on another realization's response",
        tests=("tests/test_basis.py",),
    ),
    Regression(
        "exponential_chain_forgets_the_walk",
        "optseek/sampled.py",
        "            E, G = E @ Ei, E @ Gi[:, 0] + G  # e^{M(prev + inc)} = e^{M prev} e^{M inc}",
        "            E, G = Ei, Gi[:, 0]",
        "each offset's exponential is its last increment's alone",
        tests=("tests/test_intersample.py",),
    ),
    Regression(
        "compiled_program_claims_at_the_samples",
        "optseek/programs/compiled.py",
        "        continuous = intersample is not False and self.has_plant and len(loops) == len(self.loops)",
        "        continuous = False",
        "SettleProgram on a problem with a plant claims at the samples by default",
        tests=(
            "tests/programs/test_between.py::test_a_compiled_program_on_a_problem_with_a_plant_claims_for_every_instant",
        ),
    ),
    Regression(
        "verify_defaults_to_the_samples",
        "optseek/cli/verify.py",
        "    points = between_points(pb, pop, args.intersample)",
        "    points = between_points(pb, pop, args.intersample or False)",
        "optseek verify claims at the samples unless asked, on members that carry their plants",
        tests=("tests/test_intersample.py",),
    ),
    Regression(
        "repeat_not_drawn_from_the_budget",
        "optseek/adapt/run.py",
        "        budget.take()\n        r = ff.sequence(drive.window)",
        "        budget.take() if budget.used == 0 else None\n        r = ff.sequence(drive.window)",
        "every seek of the adaptation, repeats included, is drawn from the budget of physical seeks",
        tests=("tests/adapt/test_budget.py",),
    ),
    Regression(
        "step_spends_the_whole_budget",
        "optseek/adapt/run.py",
        "budget.step_remaining(step_cap(ctx.band, sigma, ctx.window, ctx.band_margin))",
        "budget.remaining",
        "a step's proof is cut at its share of the budget and its cap, so later steps keep seeks",
        tests=(
            "tests/adapt/test_seeks.py::test_each_drive_ends_within_one_of_its_own_optimum_within_its_seeks",
            "tests/adapt/test_seeks.py",
        ),
    ),
    Regression(
        "mode_fit_ignores_the_taps",
        "optseek/adapt/tail.py",
        "    c = np.linalg.solve(S, pz - Dcp.T @ cb)",
        "    c = np.linalg.solve(S, pz)",
        "the slow mode's gains are fitted jointly with the taps (generalised least squares), not alone",
        tests=("tests/adapt/test_tail.py",),
    ),
    Regression(
        "mode_left_out_of_the_estimated_loop",
        "optseek/adapt/kernel_law.py",
        "        real = parallel(real, mode.realization)",
        "        pass",
        "the loop a redesign proves its settle on carries the estimate's slow mode",
        tests=("tests/adapt/test_tail.py",),
    ),
    Regression(
        "probe_takes_the_whole_room",
        "optseek/adapt/probe.py",
        "    lo, hi = PROBE_ROOM * (band.lower - base[ks:]), PROBE_ROOM * (band.upper - base[ks:])",
        "    lo, hi = band.lower - base[ks:], band.upper - base[ks:]",
        "a probe's output keeps to PROBE_ROOM of the design's room to each band edge after its settle",
        tests=("tests/adapt/test_probe.py",),
    ),
    Regression(
        "probe_step_ignores_the_band",
        "optseek/adapt/probe.py",
        "        A_ub=np.vstack([rows, -rows]),",
        "        A_ub=0 * np.vstack([rows, -rows]),",
        "a probe keeps the design's settle on the estimate",
        tests=("tests/adapt/test_probe.py",),
    ),
)

_IGNORE = shutil.ignore_patterns(
    ".git",
    ".venv",
    ".wheel-venv",
    "_build",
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
        # One BLAS thread per suite: the suites run side by side on the cores (as tests/conftest.py does for
        # pytest-xdist's workers), unless the caller chose a count.
        threads = {v: os.environ.get(v, "1") for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
        env = os.environ | threads | {"PYTHONPATH": str(dest), "PYTHONDONTWRITEBYTECODE": "1"}
        # One interpreter for the import check and the suite (a second start and import of optseek cost about
        # a second per regression): the copy's optseek must be the one imported, and a copy that does not
        # import is not caught, it is broken (exit NOT_IMPORTED, not pytest's 1).  In the order of
        # :func:`tests_for`: the regression's own tests first, and ``-x`` stops at the first failure.
        try:
            proc = subprocess.run(
                [sys.executable, "-c", _SUITE, str(dest), "-x", "-q", "-p", "no:cacheprovider", *tests_for(reg),
                 *pytest_args],
                cwd=dest,
                env=env,
                capture_output=True,
                text=True,
                timeout=SUITE_TIMEOUT,
                check=False,
            )  # fmt: skip
        except subprocess.TimeoutExpired:
            return reg, False, time.perf_counter() - t0, "timed out"
        if proc.returncode == NOT_IMPORTED:
            why = (proc.stdout.strip().splitlines() or [""])[-1]
            return reg, False, 0.0, f"the mutated copy was not imported ({why} {proc.stderr[-200:]})"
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
