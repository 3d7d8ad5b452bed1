"""Fuzz: every input a user can give is a clean answer or a clean error.

Each case is a CLI command line (run in-process) or an API call.  The rules,
checked on every case: exit status 0, 1 or 2 (never 3, ``internal error``),
no traceback on standard error, at most MAX_SECONDS, strict JSON where JSON
is printed, and no negative ``k_s`` or ``t_s`` anywhere in it.  API calls
either return or raise an :class:`~optseek.OptseekError`.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import optseek
from optseek import inverses as inv
from optseek.cli import main
from optseek.hdd_populations import ResonancePopulation, SpreadPopulation
from optseek.programs import min_settle_time
from optseek.vibration import ModeRange, VibrationLimit, residual_vibration

#: The issue's limit for any single case.
MAX_SECONDS = 60.0

STW_NUM = optseek.load_problem("stw", normalize_dc=False).raw_system.num.tolist()
STW_DEN = optseek.load_problem("stw", normalize_dc=False).raw_system.den.tolist()

#: Problem files written for the CLI cases: name -> TOML text.
FILES = {
    "zero_num": "num = [0.0, 0.0]\nden = [1.0, -0.5]\ndt = 1e-3\n",
    "const_num": "num = [0.5]\nden = [1.0, -0.5]\ndt = 1e-3\n",
    "dc_zero": "num = [1.0, -1.0]\nden = [1.0, -0.6, 0.08]\ndt = 1e-3\n",
    "huge": "num = [3e300, 6e300]\nden = [1e300, -6e299, 1e299]\ndt = 1e-4\n",
    "tiny": "num = [3e-300, 6e-300]\nden = [1e-300, -6e-301, 1e-301]\ndt = 1e-4\n",
    "overflow": "num = [1e308, 1e308]\nden = [1e-10, -0.6e-10, 0.1e-10]\ndt = 1e-4\n",
    "unstable": "num = [1.0]\nden = [1.0, -1.5]\ndt = 1e-3\n",
    "improper": "num = [1.0, 0.0, 0.0]\nden = [1.0, -0.5]\ndt = 1e-3\n",
    "no_dt": "num = [0.5]\nden = [1.0, -0.5]\n",
    "zero_dt": "num = [0.5]\nden = [1.0, -0.5]\ndt = 0.0\n",
    "bad_toml": "num = [0.5\n",
    "unknown_key": "num = [0.5]\nden = [1.0, -0.5]\ndt = 1e-3\nspeed = 3\n",
    "matrix_num": "num = [[1.0, 2.0], [3.0, 4.0]]\nden = [1.0, -0.5]\ndt = 1e-3\n",
    "string_num": 'num = ["a", "b"]\nden = [1.0, -0.5]\ndt = 1e-3\n',
    "wide_band": "num = [0.5]\nden = [1.0, -0.5]\ndt = 1e-3\nband = 1.5\n",
    "negative_band": "num = [0.5]\nden = [1.0, -0.5]\ndt = 1e-3\nband = -0.1\n",
    "bad_d_range": "num = [0.5]\nden = [1.0, -0.5]\ndt = 1e-3\nd_range = [0, 5]\n",
    # NMP zero at 1.002: the closed-form incumbents need very long windows; the program does not.
    "near_circle": "num = [-0.25, 0.2505]\nden = [1.0, -0.6, 0.1]\ndt = 1e-4\nnormalize_dc = true\n",
    # A slow loop (poles 0.98, 0.97) with an NMP zero: |r| <= 2 needs more than the first horizon.
    "slow": "num = [-0.0006, 0.00156]\nden = [1.0, -1.95, 0.9506]\ndt = 1e-4\nnormalize_dc = true\n",
    "zero_step": "num = [0.5]\nden = [1.0, -0.5]\ndt = 1e-3\nstep = 0\n",
    "negative_step": "num = [0.5]\nden = [1.0, -0.5]\ndt = 1e-3\nstep = -1\n",
    "normalize_text": 'num = [0.5]\nden = [1.0, -0.5]\ndt = 1e-3\nnormalize_dc = "yes"\n',
    "scalar_num": "num = 0.5\nden = [1.0, -0.5]\ndt = 1e-3\n",
    "loop_not_table": '[loop]\nbuilder = "ieej_hdd"\nplant = 5\n',
    "loop_unknown": '[loop]\nbuilder = "ieej_hdd"\n[loop.plant]\nresonances = [[1, 2]]\n',
    "d_range_three": "num = [0.5]\nden = [1.0, -0.5]\ndt = 1e-3\nd_range = [1, 2, 3]\n",
    "big_num": "num = [1e300]\nden = [1.0, -0.5]\ndt = 1e-3\n",
    "small_num": "num = [1e-300]\nden = [1.0, -0.5]\ndt = 1e-3\n",
    "num_1e99": "num = [-2e99, 3e99]\nden = [1.0, -0.5, 0.06]\ndt = 1e-3\n",
    "gain_1e7": "num = [1e7]\nden = [1.0, -0.5]\ndt = 1e-3\n",
    "gain_1e-5": "num = [1e-5]\nden = [1.0, -0.5]\ndt = 1e-3\n",
    "stw_copy": f"num = {STW_NUM}\nden = {STW_DEN}\ndt = 6.8e-5\nnormalize_dc = true\n",
}

_STUDY = """name = "fuzz"
problem = "stw"
chunk = 3
[population]
kind = "loop_gain"
count = 4
seed = 1
[trajectories]
d = [1, 2]
[[methods]]
name = "zpetc"
"""
STUDY_FILES = {
    "study_ok": _STUDY,
    "study_magic": _STUDY.replace('name = "zpetc"', 'name = "magic"'),
    "study_low_high": _STUDY.replace("seed = 1", "seed = 1\nlow = 1.2\nhigh = 0.8"),
    "study_d_zero": _STUDY.replace("d = [1, 2]", "d = [0]"),
    "study_unknown_key": _STUDY + "colour = 3\n",
    "study_ffpi_stw": 'architecture = "ffpi"\n' + _STUDY,
    "study_not_toml": "name = \n[",
    "pop_resonance": '[population]\nkind = "resonance"\ncount = 3\n',
}

CLI_CASES: list[tuple[str, list[str]]] = [
    ("horizon_1", ["min-ks", "--problem", "stw", "--horizon", "1"]),
    ("horizon_5", ["min-ks", "--problem", "stw", "--horizon", "5"]),
    ("horizon_0", ["min-ks", "--problem", "stw", "--horizon", "0"]),
    ("horizon_huge", ["min-ks", "--problem", "stw", "--horizon", "100000"]),
    ("horizon_min", ["min-ks", "--problem", "stw", "--horizon", "7", "--json"]),
    ("daqp_long", ["min-ks", "--problem", "stw", "--solver", "daqp", "--horizon", "300"]),
    ("band_one", ["min-ks", "--problem", "stw", "--band", "1.0", "--json"]),
    ("band_two", ["min-ks", "--problem", "stw", "--band", "2"]),
    ("band_zero", ["min-ks", "--problem", "stw", "--band", "0"]),
    ("band_text", ["min-ks", "--problem", "stw", "--band", "wide"]),
    ("r_max_zero", ["min-ks", "--problem", "stw", "--r-max", "0"]),
    ("r_max_inf", ["min-ks", "--problem", "stw", "--r-max", "inf"]),
    ("r_max_nan", ["min-ks", "--problem", "stw", "--r-max", "nan"]),
    ("r_max_huge", ["min-ks", "--problem", "stw", "--r-max", "1e300", "--json"]),
    ("r_max_below_r_ss", ["min-ks", "--problem", "stw", "--r-max", "0.5", "--json"]),
    ("slew_tiny", ["min-ks", "--problem", "stw", "--slew-max", "1e-9", "--horizon", "40", "--json"]),
    ("time_limit_zero", ["min-ks", "--problem", "stw", "--time-limit", "0"]),
    ("time_limit_tiny", ["min-ks", "--problem", "stw", "--r-max", "2", "--time-limit", "1e-6", "--json"]),
    ("no_incumbent", ["min-ks", "--problem", "stw", "--r-max", "2", "--no-incumbent", "--json"]),
    ("max_window_small", ["min-ks", "--problem", "stw", "--max-window", "3"]),
    ("max_window_huge", ["min-ks", "--problem", "stw", "--max-window", "100000000"]),
    ("band_margin_big", ["min-ks", "--problem", "stw", "--band-margin", "5"]),
    ("band_margin", ["min-ks", "--problem", "stw", "--r-max", "2", "--band-margin", "0.2", "--json"]),
    ("sensitivity_text", ["min-ks", "--problem", "stw", "--sensitivity", "abc"]),
    ("sensitivity_off", ["min-ks", "--problem", "stw", "--sensitivity", "off", "--json"]),
    ("objective_bad", ["min-ks", "--problem", "stw", "--objective", "speed"]),
    ("objective_peak", ["min-ks", "--problem", "stw", "--objective", "peak", "--json"]),
    ("objective_slew", ["min-ks", "--problem", "stw", "--r-max", "1.0", "--objective", "slew", "--json"]),
    ("solver_unknown", ["min-ks", "--problem", "stw", "--solver", "gurobi"]),
    ("solver_clarabel", ["min-ks", "--problem", "stw", "--solver", "clarabel", "--r-max", "2", "--json"]),
    ("zero_num", ["min-ks", "--problem", "{zero_num}"]),
    ("const_num", ["min-ks", "--problem", "{const_num}", "--json"]),
    ("const_num_inverse", ["inverse", "zero_order", "--problem", "{const_num}", "--json"]),
    ("dc_zero", ["min-ks", "--problem", "{dc_zero}"]),
    ("dc_zero_inverse", ["inverse", "zpetc", "--problem", "{dc_zero}"]),
    ("huge", ["min-ks", "--problem", "{huge}", "--json"]),
    ("tiny", ["min-ks", "--problem", "{tiny}", "--json"]),
    ("overflow", ["min-ks", "--problem", "{overflow}"]),
    ("unstable", ["min-ks", "--problem", "{unstable}"]),
    ("improper", ["inverse", "zero_order", "--problem", "{improper}"]),
    ("no_dt", ["inverse", "zero_order", "--problem", "{no_dt}"]),
    ("zero_dt", ["inverse", "zero_order", "--problem", "{zero_dt}"]),
    ("bad_toml", ["inverse", "zero_order", "--problem", "{bad_toml}"]),
    ("unknown_key", ["inverse", "zero_order", "--problem", "{unknown_key}"]),
    ("matrix_num", ["inverse", "zero_order", "--problem", "{matrix_num}"]),
    ("string_num", ["inverse", "zero_order", "--problem", "{string_num}"]),
    ("wide_band_file", ["inverse", "zero_order", "--problem", "{wide_band}"]),
    ("negative_band_file", ["inverse", "zero_order", "--problem", "{negative_band}"]),
    ("bad_d_range", ["inverse", "zero_order", "--problem", "{bad_d_range}"]),
    ("near_circle", ["min-ks", "--problem", "{near_circle}", "--r-max", "3", "--json"]),
    ("near_circle_no_incumbent", ["min-ks", "--problem", "{near_circle}", "--no-incumbent", "--json"]),
    ("slow_default_horizon", ["min-ks", "--problem", "{slow}", "--r-max", "2", "--json"]),
    ("slow_short_horizon", ["min-ks", "--problem", "{slow}", "--r-max", "2", "--horizon", "30", "--json"]),
    ("stw_copy", ["min-ks", "--problem", "{stw_copy}", "--r-max", "2", "--json"]),
    ("zero_step", ["min-ks", "--problem", "{zero_step}"]),
    ("negative_step", ["min-ks", "--problem", "{negative_step}", "--json"]),
    ("negative_step_inverse", ["inverse", "zpetc", "--problem", "{negative_step}", "--d", "2", "--json"]),
    ("normalize_text", ["min-ks", "--problem", "{normalize_text}"]),
    ("scalar_num", ["min-ks", "--problem", "{scalar_num}", "--json"]),
    ("loop_not_table", ["inverse", "zpetc", "--problem", "{loop_not_table}"]),
    ("loop_unknown", ["inverse", "zpetc", "--problem", "{loop_unknown}"]),
    ("d_range_three", ["inverse", "zpetc", "--problem", "{d_range_three}"]),
    ("robustness_bad_objective", ["robustness", "--problem", "stw", "--objectives", "speed"]),
    ("robustness_bad_margin", ["robustness", "--problem", "stw", "--band-margins", "2"]),
    ("big_num", ["min-ks", "--problem", "{big_num}"]),
    ("big_num_inverse", ["inverse", "zpetc", "--problem", "{big_num}", "--d", "2"]),
    ("small_num", ["min-ks", "--problem", "{small_num}"]),
    ("num_1e99", ["inverse", "x0_zero", "--problem", "{num_1e99}", "--d", "2"]),
    ("gain_1e7", ["min-ks", "--problem", "{gain_1e7}"]),
    ("gain_1e-5", ["min-ks", "--problem", "{gain_1e-5}", "--json"]),
    ("gain_1e-5_inverse", ["inverse", "x0_zero", "--problem", "{gain_1e-5}", "--d", "2", "--json"]),
    ("missing_file", ["inverse", "zero_order", "--problem", "missing.toml"]),
    ("unknown_problem", ["inverse", "zero_order", "--problem", "123"]),
    ("k0_huge", ["inverse", "preact_truncated", "--k0", "100000", "--problem", "stw"]),
    ("k0_negative", ["inverse", "preact_truncated", "--k0", "-1", "--problem", "stw"]),
    ("taylor_huge", ["inverse", "taylor", "--order", "1000", "--problem", "stw"]),
    ("taylor_no_order", ["inverse", "taylor", "--problem", "stw"]),
    ("d_huge", ["inverse", "zero_order", "--d", "1000000000", "--problem", "stw"]),
    ("d_zero", ["inverse", "zero_order", "--d", "0", "--problem", "stw"]),
    ("hinf_order_huge", ["inverse", "hinf", "--order", "1000", "--delta", "3", "--problem", "stw"]),
    ("hinf_delta_huge", ["inverse", "hinf", "--order", "13", "--delta", "100000", "--problem", "stw"]),
    ("exact_unbounded", ["inverse", "exact", "--problem", "stw", "--d", "3", "--json"]),
    ("ffpi_without_loop", ["inverse", "zpetc", "--architecture", "ffpi", "--problem", "stw"]),
    ("max_window_inverse", ["inverse", "zero_order", "--problem", "stw", "--max-window", "3"]),
    ("unknown_method", ["inverse", "magic", "--problem", "stw"]),
    ("tradeoff_short", ["tradeoff", "--problem", "stw", "--horizon", "5"]),
    ("problems", ["problems"]),
    ("no_command", []),
    ("study_ok", ["study", "run", "{study_ok}", "--out", "{study_ok}.out", "--json"]),
    ("study_magic", ["study", "run", "{study_magic}", "--out", "{study_magic}.out"]),
    ("study_low_high", ["study", "run", "{study_low_high}", "--out", "{study_low_high}.out"]),
    ("study_d_zero", ["study", "run", "{study_d_zero}", "--out", "{study_d_zero}.out"]),
    ("study_unknown_key", ["study", "run", "{study_unknown_key}", "--out", "{study_unknown_key}.out"]),
    ("study_ffpi_stw", ["study", "run", "{study_ffpi_stw}", "--out", "{study_ffpi_stw}.out"]),
    ("study_not_toml", ["study", "run", "{study_not_toml}", "--out", "{study_not_toml}.out"]),
    ("study_missing_spec", ["study", "run", "missing.toml", "--out", "missing.out"]),
    ("study_status_missing", ["study", "status", "no/such/study", "--json"]),
    ("study_export_missing", ["study", "export", "no/such/study", "--to", "x.csv"]),
    ("study_workers_zero", ["study", "run", "{study_ok}", "--out", "{study_ok}.out", "--workers", "0"]),
    ("study_two_executors", ["study", "resume", "x", "--workers", "2", "--local-cluster", "2"]),
    (
        "design_ok",
        [
            "design-inverse",
            "--problem",
            "stw",
            "--population",
            "{study_ok}",
            "--order",
            "4",
            "--method",
            "lp",
            "--json",
        ],
    ),
    (
        "design_kp_too_big",
        ["design-inverse", "--problem", "stw", "--population", "{study_ok}", "--order", "3", "--kp", "5"],
    ),
    (
        "design_rho_big",
        ["design-inverse", "--problem", "stw", "--population", "{study_ok}", "--order", "3", "--rho", "1.5"],
    ),
    (
        "design_band_margin_big",
        ["design-inverse", "--problem", "stw", "--population", "{study_ok}", "--order", "3", "--band-margin", "2"],
    ),
    ("design_orders_bad", ["design-inverse", "--problem", "stw", "--population", "{study_ok}", "--orders", "a,b"]),
    ("design_no_order", ["design-inverse", "--problem", "stw", "--population", "{study_ok}"]),
    ("design_not_toml", ["design-inverse", "--problem", "stw", "--population", "{study_not_toml}", "--order", "3"]),
    ("design_unstable", ["design-inverse", "--problem", "{unstable}", "--population", "{study_ok}", "--order", "3"]),
    (
        "design_resonance_on_stw",
        ["design-inverse", "--problem", "stw", "--population", "{pop_resonance}", "--order", "3"],
    ),
    (
        "design_impossible",
        [
            "design-inverse",
            "--problem",
            "stw",
            "--population",
            "{study_ok}",
            "--order",
            "2",
            "--method",
            "nlp",
            "--k-target",
            "1",
            "--max-rounds",
            "1",
            "--json",
        ],
    ),
]


def _strict(text: str) -> Any:
    def refuse(token: str) -> None:
        raise AssertionError(f"non-JSON constant {token} in output")

    return json.loads(text, parse_constant=refuse)


def _no_negative_settle(obj: Any, where: str = "") -> None:
    if isinstance(obj, dict):
        for k, v in obj.items():
            if k in ("ks", "ts", "ts_ms", "min_ks") and isinstance(v, (int, float)):
                assert v >= 0, f"negative {k} at {where}/{k}: {v}"
            _no_negative_settle(v, f"{where}/{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _no_negative_settle(v, f"{where}[{i}]")


@pytest.fixture(scope="module")
def problem_files(tmp_path_factory) -> dict[str, str]:
    d = tmp_path_factory.mktemp("problems")
    out = {}
    for name, text in (FILES | STUDY_FILES).items():
        p = Path(d) / f"{name}.toml"
        p.write_text(text)
        out[name] = str(p)
    return out


@pytest.mark.parametrize(("case", "argv"), CLI_CASES, ids=[c for c, _ in CLI_CASES])
def test_cli_case(case, argv, problem_files, capsys):
    argv = [a.format(**problem_files) for a in argv]
    t0 = time.perf_counter()
    try:
        code = main(argv)
    except SystemExit as e:  # argparse usage errors
        code = e.code
    seconds = time.perf_counter() - t0
    out, err = capsys.readouterr()
    assert code in (0, 1, 2), f"exit {code}: {err}"
    assert "Traceback" not in err and "internal error" not in err, err
    assert seconds < MAX_SECONDS
    if code == 1:
        assert err.startswith(("optseek: error:", "optseek: warning:", "optseek: hint:")), err
    if code == 2:
        assert "usage:" in err
    if "--json" in argv and code in (0, 1) and out.strip():
        _no_negative_settle(_strict(out))


#: One valid mode range for the vibration-limit cases.
_MODES = (ModeRange(100.0, 200.0),)


def _H() -> optseek.System:
    return optseek.load_problem("stw").system


API_CASES: list[tuple[str, Any]] = [
    ("complex_num", lambda: optseek.System([1 + 1j, 2], [1, -0.5], 1.0)),
    ("complex_real_valued", lambda: optseek.System(np.array([0.5 + 0j]), [1, -0.5], 1.0)),
    ("matrix_num", lambda: optseek.System([[1, 2], [3, 4]], [1, -0.5], 1.0)),
    ("ragged_num", lambda: optseek.System([[1, 2], [3]], [1, -0.5], 1.0)),
    ("string_num", lambda: optseek.System(["a"], [1, -0.5], 1.0)),
    ("none_num", lambda: optseek.System(None, [1, -0.5], 1.0)),
    ("nan_den", lambda: optseek.System([1], [1, float("nan")], 1.0)),
    ("zero_num", lambda: optseek.System([0, 0], [1, -0.5], 1.0)),
    ("dt_none", lambda: optseek.System([1], [1, -0.5], None)),
    ("dt_text", lambda: optseek.System([1], [1, -0.5], "fast")),
    ("overflow", lambda: optseek.System([1e308, 1e308], [1e-10, 1e-11], 1.0)),
    ("band_negative", lambda: optseek.Band(below=-1)),
    ("band_contains_start", lambda: optseek.Band(1.0, 1.0, 0.1)),
    ("band_fraction_one", lambda: optseek.Band.fraction(1.0)),
    ("band_coerce_text", lambda: optseek.Band.coerce("0.05")),
    ("load_problem_int", lambda: optseek.load_problem(123)),
    ("load_problem_none", lambda: optseek.load_problem(None)),
    ("load_problem_missing", lambda: optseek.load_problem("nope")),
    ("simulate_band_float", lambda: optseek.simulate(_H(), inv.zero_order(_H()), optseek.bang_bang(1), band=0.05)),
    ("simulate_band_wide", lambda: optseek.simulate(_H(), inv.zero_order(_H()), optseek.bang_bang(1), band=1.2)),
    ("simulate_not_inverse", lambda: optseek.simulate(_H(), "zpetc", optseek.bang_bang(1))),
    ("simulate_list_yd", lambda: optseek.simulate(_H(), inv.zero_order(_H()), [0.0, 1.0])),
    ("simulate_window_small", lambda: optseek.simulate(_H(), inv.zero_order(_H()), optseek.bang_bang(1), max_window=2)),
    ("horizon_1", lambda: min_settle_time(_H(), horizon=1)),
    ("horizon_float", lambda: min_settle_time(_H(), horizon=20.5)),
    ("horizon_bool", lambda: min_settle_time(_H(), horizon=True)),
    ("horizon_memory", lambda: min_settle_time(_H(), horizon=100_000)),
    ("plants_too_many_for_horizon", lambda: min_settle_time(_H(), plants=[_H()] * 20, horizon=100)),
    ("plants_not_list", lambda: min_settle_time(_H(), plants="abc")),
    ("plants_unstable", lambda: min_settle_time(_H(), plants=[optseek.System([1], [1, -1.2], _H().dt)])),
    ("plants_other_dt", lambda: min_settle_time(_H(), plants=[optseek.System([0.5], [1, -0.5], 1.0)])),
    ("r_max_negative", lambda: min_settle_time(_H(), r_max=-1.0)),
    ("r_max_inf", lambda: min_settle_time(_H(), r_max=float("inf"))),
    ("r_max_text", lambda: min_settle_time(_H(), r_max="2")),
    ("r_max_huge", lambda: min_settle_time(_H(), r_max=1e30)),
    ("slew_zero", lambda: min_settle_time(_H(), slew_max=0.0)),
    ("objective_none", lambda: min_settle_time(_H(), objective=None)),
    ("solver_missing", lambda: min_settle_time(_H(), solver="gurobi")),
    ("solver_daqp_long", lambda: min_settle_time(_H(), solver="daqp", horizon=300)),
    ("time_limit_negative", lambda: min_settle_time(_H(), time_limit=-1)),
    ("band_margin_one", lambda: min_settle_time(_H(), band_margin=1.0)),
    ("incumbent_negative", lambda: min_settle_time(_H(), incumbent=-3)),
    ("dc_zero", lambda: min_settle_time(optseek.System([1.0, -1.0], [1.0, -0.6, 0.08], 1e-3))),
    ("taylor_1000", lambda: inv.taylor(_H(), order=1000)),
    ("taylor_float", lambda: inv.taylor(_H(), order=2.5)),
    ("k0_huge", lambda: inv.preact_truncated(_H(), k0=100_000)),
    ("bang_bang_huge", lambda: optseek.bang_bang(10**9)),
    ("bang_bang_float", lambda: optseek.bang_bang(1.5)),
    ("trajectory_nan", lambda: optseek.Trajectory(np.array([0.0, np.nan]))),
    ("trajectory_not_at_rest", lambda: optseek.Trajectory(np.array([1.0, 1.0]))),
    ("loop_gain_zero", lambda: optseek.population.loop_gain(_H(), 0.0)),
    ("sweep_empty", lambda: optseek.sweep(_H(), inv.zero_order(_H()), [])),
    ("hinf_order_huge", lambda: inv.hinf(_H(), delta=3, order=1000)),
    ("solver_registry", lambda: optseek.programs.backends.get_backend("nope")),
    # The vibration limits and the HDD populations: every bad value a clear error.
    ("mode_negative", lambda: ModeRange(-1, 2)),
    ("mode_reversed", lambda: ModeRange(2, 1)),
    ("mode_text", lambda: ModeRange("a", 2)),
    ("mode_bool", lambda: ModeRange(True, 2)),
    ("vibration_no_modes", lambda: VibrationLimit((), level=0.1)),
    ("vibration_modes_text", lambda: VibrationLimit("abc", level=0.1)),
    ("vibration_level_nan", lambda: VibrationLimit(_MODES, level=float("nan"))),
    ("vibration_kind", lambda: VibrationLimit(_MODES, kind="cone")),
    ("vibration_sides_odd", lambda: VibrationLimit(_MODES, level=0.1, sides=3)),
    ("vibration_points_huge", lambda: VibrationLimit(_MODES, level=0.1, points=10**9)),
    ("vibration_not_a_limit", lambda: min_settle_time(_H(), vibration=5)),
    ("vibration_objective_no_modes", lambda: min_settle_time(_H(), objective="vibration")),
    ("residual_text", lambda: residual_vibration("abc", 1.0, np.array([100.0]), 1e-4)),
    ("residual_nan", lambda: residual_vibration(np.array([np.nan]), 1.0, np.array([100.0]), 1e-4)),
    ("residual_r_ss_zero", lambda: residual_vibration(np.ones(3), 0.0, np.array([100.0]), 1e-4)),
    ("spread_count_zero", lambda: SpreadPopulation(count=0)),
    ("spread_extra_float", lambda: SpreadPopulation(extra_modes=1.5)),
    ("spread_extra_reversed", lambda: SpreadPopulation(extra_low_hz=13000, extra_high_hz=7000)),
    ("spread_gain_text", lambda: SpreadPopulation(gain_spread="x")),
    ("spread_on_a_loopless_problem", lambda: SpreadPopulation(count=3).member(optseek.load_problem("stw"), 0)),
    ("spread_modes_loopless", lambda: SpreadPopulation(count=3).mode_ranges(optseek.load_problem("stw"))),
    ("resonance_member_huge", lambda: ResonancePopulation(count=3).member(optseek.load_problem("ieej_hdd"), 10**12)),
    ("resonance_member_text", lambda: ResonancePopulation(count=3).member(optseek.load_problem("ieej_hdd"), "a")),
]


@pytest.mark.parametrize(("case", "call"), API_CASES, ids=[c for c, _ in API_CASES])
def test_api_case(case, call):
    t0 = time.perf_counter()
    try:
        out = call()
    except optseek.OptseekError as e:
        assert str(e), "an error must say what was wrong"
        out = None
    assert time.perf_counter() - t0 < MAX_SECONDS
    if isinstance(out, optseek.SettleBound):
        assert out.ks is None or out.ks >= 0
        _strict(optseek.jsonio.dumps(out.to_dict()))
    if isinstance(out, optseek.SeekResult):
        assert out.ks >= 0 and out.ts >= 0


def test_at_least_sixty_cases():
    assert len(CLI_CASES) + len(API_CASES) >= 60
