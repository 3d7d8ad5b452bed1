"""Population runs: the statistics by seek, workers that change nothing, JSON, pandas, plots, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from optseek.adapt import adapt_population, ks_statistic
from optseek.cli.main import main
from optseek.errors import InputError
from optseek.population import LoopGainPopulation

POP_TOML = """[population]
kind = "loop_gain"
low = 0.85
high = 1.15
count = 1000
seed = 1
"""


@pytest.fixture(scope="module")
def report(stw):
    pop = LoopGainPopulation(low=0.85, high=1.15, count=1000, seed=1)
    return adapt_population(stw, pop, "ilc", seeks=4, r_max=2.0, members=range(6), evaluation_seeks=2)


def test_the_statistics_are_over_the_drives_by_seek(report):
    assert len(report.drives) == 6 and len(report.median_ks_by_seek) == 5
    for j in range(5):
        ks = [d.ks_by_seek[j] for d in report.drives]
        assert report.median_ks_by_seek[j] == np.median(ks)
        assert report.worst_ks_by_seek[j] == max(ks)
    assert report.own_optimum["worst"] == max(d.own_optimum for d in report.drives)


def test_workers_change_nothing(stw, report):
    pop = LoopGainPopulation(low=0.85, high=1.15, count=1000, seed=1)
    again = adapt_population(stw, pop, "ilc", seeks=4, r_max=2.0, members=range(6), evaluation_seeks=2, workers=2)

    def timeless(rep):
        return [{k: v for k, v in d.to_dict().items() if k != "time_s"} for d in rep.drives]

    assert timeless(again) == timeless(report)
    assert again.worst_ks_by_seek == report.worst_ks_by_seek


def test_report_outputs(report):
    d = report.to_dict()
    assert {"median_ks_by_seek", "worst_ks_by_seek", "own_optimum", "law", "noise"} <= set(d)
    json.dumps(d, allow_nan=False)
    df = report.to_pandas()
    assert list(df["member"]) == list(range(6)) and "gain" in df
    assert len(report.drives[0].to_pandas()) == 5


def test_plots_draw(report):
    import matplotlib

    matplotlib.use("Agg")
    from optseek.adapt import plot_measured

    assert report.plot().get_title()
    assert report.drives[0].plot().get_ylabel()
    assert plot_measured(report).get_xlabel() == "gain"


def test_runs_at_several_start_d_are_fig_18(stw, report):
    """Each run starts from the zero-order series at its own d; the figure has a point per run and series."""
    import matplotlib

    matplotlib.use("Agg")
    from optseek import bang_bang, trajectory_settle
    from optseek.adapt import FilterInput, plot_measured_by_td, true_ks
    from optseek.inverses import zero_order

    pop = LoopGainPopulation(low=0.85, high=1.15, count=1000, seed=1)
    late = adapt_population(stw, pop, "ilc", seeks=4, r_max=2.0, members=range(6), evaluation_seeks=2, start_d=3)
    assert late.start_d == 3 and report.start_d != 3
    inv = zero_order(stw.system)
    for d in late.drives:
        assert d.start_ks == true_ks(FilterInput(inv, 3), pop.member(stw, d.member).system, stw.band)
    ax = plot_measured_by_td([late, report])
    assert ax.get_xlabel() == "$t_d$ [ms]" and len(ax.containers) == 2
    xs = sorted(ax.containers[0].lines[0].get_xdata())
    tds = [trajectory_settle(bang_bang(d), stw.band) for d in (report.start_d, 3)]
    assert tds[0] < tds[1] and xs == pytest.approx([1e3 * stw.dt * t for t in tds])
    with pytest.raises(InputError):
        plot_measured_by_td([])


@pytest.mark.parametrize("d", [0, 1.5, 101])
def test_a_start_d_outside_the_horizon_is_a_clear_error(stw, d):
    with pytest.raises(InputError, match="start_d"):
        adapt_population(stw, LoopGainPopulation(count=2), "ilc", start_d=d)


def test_ks_statistic_counts_an_unsettled_drive_as_infinite():
    assert ks_statistic([3, None, 5], "worst") is None
    assert ks_statistic([3, None, 5], "median") == 5
    assert ks_statistic([], "median") is None


@pytest.mark.parametrize(
    "kw",
    [{"members": [1000]}, {"members": [-1]}, {"members": []}, {"workers": 0}, {"noise": 3.0}, {"seeks": 0}],
)
def test_bad_population_arguments_fail_before_any_drive_runs(stw, kw):
    with pytest.raises(InputError):
        adapt_population(stw, LoopGainPopulation(count=10), "ilc", **kw)


def test_an_unknown_law_is_a_clear_error(stw):
    with pytest.raises(InputError, match="unknown adaptation law"):
        adapt_population(stw, LoopGainPopulation(count=2), "magic")


@pytest.fixture
def pop_file(tmp_path):
    p = tmp_path / "pop.toml"
    p.write_text(POP_TOML)
    return str(p)


def test_the_cli_json_has_the_issue_fields(pop_file, capsys):
    code = main(
        [
            "adapt",
            "--problem",
            "stw",
            "--population",
            pop_file,
            "--law",
            "ilc",
            "--seeks",
            "3",
            "--noise",
            "0.01",
            "--r-max",
            "2",
            "--count",
            "2",
            "--seed",
            "4",
            "--json",
        ]
    )
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["median_ks_by_seek"]) == len(out["worst_ks_by_seek"]) == 4
    d = out["drives"][0]
    assert {"member", "gain", "ks_by_seek", "own_optimum", "r", "r_ss"} <= set(d)
    assert len(d["ks_by_seek"]) == 4


def test_the_cli_text_and_plot(pop_file, tmp_path, capsys):
    png = tmp_path / "c.png"
    assert (
        main(
            [
                "adapt",
                "--problem",
                "stw",
                "--population",
                pop_file,
                "--law",
                "inverse",
                "--seeks",
                "2",
                "--members",
                "0,5",
                "--no-optimum",
                "--plot",
                str(png),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "median k_s" in out and png.stat().st_size > 1000


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--noise", "2"], "fraction"),
        (["--law", "nope"], "invalid choice"),
        (["--law", "ilc", "--redesign", "inverse"], "ident law"),
        (["--law", "inverse", "--robust", "corners"], "ident law"),
        (["--robust", "box"], "invalid choice"),
        (["--law", "ilc", "--order", "4"], "ident law"),
        (["--order", "4"], "fixed_order"),
        (["--start-d", "0"], "positive"),
        (["--start-d", "150"], "start_d"),
        (["--window", "100"], "horizon must be"),
        (["--window", "8", "--horizon", "4"], "seek window"),
        (["--count", "2", "--members", "1"], "not both"),
        (["--members", "5000"], "members must be"),
        (["--seeks", "0"], "positive"),
        (["--law", "ilc", "--taps", "40"], "kernel law"),
        (["--law", "kernel", "--kernel", "ss"], "invalid choice"),
        (["--law", "kernel", "--taps", "5000"], "taps must be"),
        (["--law", "kernel", "--no-model-check"], "ident law"),
        (["--law", "ident", "--probe", "0.1"], "kernel law"),
        (["--law", "kernel", "--probe", "1.5"], "probe must be"),
        (["--law", "kernel", "--probe", "nan"], "probe must be"),
        (["--r-max", "1.005"], "r_max"),  # every zero-order start needs more (1.01 at d >= 3)
    ],
)
def test_cli_bad_input_is_a_clear_error(pop_file, capsys, extra, message):
    try:
        code = main(["adapt", "--problem", "stw", "--population", pop_file, "--no-optimum", *extra])
    except SystemExit as e:  # argparse's usage errors
        code = e.code
    assert code in (1, 2)
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_cli_missing_population_file_is_a_clear_error(capsys):
    assert main(["adapt", "--problem", "stw", "--population", "/nonexistent.toml"]) == 1
    assert "nonexistent" in capsys.readouterr().err


def test_the_cli_passes_the_window_and_robust_flags(pop_file, capsys):
    argv = ["adapt", "--problem", "stw", "--population", pop_file, "--seeks", "2", "--count", "1"]
    assert main([*argv, "--robust", "corners", "--window", "300", "--horizon", "120", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)["drives"][0]
    assert len(d["r"]) == 120 and d["own_optimum"] is not None


def test_the_worst_own_optimum_is_the_maximum_over_drives_whose_optima_differ(stw):
    """Loop gains 0.4 .. 1.6: the slow drives' own optima are later than the others', so min, median and max differ
    from one another, and the report's worst is the maximum (a statistic taken as the min or a mean would not be)."""
    pop = LoopGainPopulation(low=0.4, high=1.6, count=50, seed=3)
    rep = adapt_population(stw, pop, "ilc", seeks=1, r_max=2.0, members=range(5), evaluation_seeks=0)
    own = [d.own_optimum for d in rep.drives]
    assert None not in own and len(set(own)) > 1
    assert rep.own_optimum["worst"] == max(own) > min(own)
    assert rep.own_optimum["median"] == np.median(own)
    assert rep.to_dict()["own_optimum"]["worst"] == max(own)


def test_the_own_optimum_on_the_lightly_damped_loop_is_the_drives(hdd):
    """ieej_hdd members, |r| <= 3, M = 100: each drive's own optimum is the held class's, the independent LP's.

    (Resting by M made it 52-54 on these drives, where an input held after M settles in 5 or 6.)
    """
    from optseek.adapt import AdaptContext, own_optimum
    from optseek.population_kinds import load_population

    from ..programs.test_hold import independent_min_ks

    pop = load_population("problems/populations/hdd-resonance-1000.toml")
    ctx = AdaptContext(hdd, pop, hdd.band, r_max=3.0, horizon=100)
    for i in (0, 1, 2):
        H = pop.member(hdd, i).system
        own = own_optimum(ctx, H)
        assert own is not None and own <= 6
        assert abs(own - independent_min_ks(H, 100, 3.0)[0]) <= 1


def test_the_cli_passes_the_probe_to_the_kernel_law(pop_file, capsys):
    argv = ["adapt", "--problem", "stw", "--population", pop_file, "--seeks", "3", "--count", "1", "--r-max", "2"]
    assert main([*argv, "--law", "kernel", "--probe", "0.2", "--no-optimum", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)["drives"][0]
    probes = d["info"]["probe_by_step"]  # one per proposal, each a fraction of r_max no larger than asked
    assert len(probes) == len(d["measured_ks_by_seek"]) - 1 and all(0 <= p <= 0.2 for p in probes)


def test_the_cli_runs_the_kernel_law_and_reports_gaps_and_repeats(pop_file, capsys):
    argv = ["adapt", "--problem", "stw", "--population", pop_file, "--seeks", "3", "--count", "2", "--r-max", "2"]
    assert main([*argv, "--law", "kernel", "--taps", "40", "--kernel", "dc", "--noise", "0.02", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["law"] == "kernel" and {"median", "worst"} <= set(out["gap"]) and out["worse_than_start"] == 0
    d = out["drives"][0]
    assert d["info"]["kernel"] == "dc" and d["info"]["taps"] == 40
    # The default budget of 1000 physical seeks (20 set aside for the evaluation) may end a drive before step 3.
    steps = len(d["measured_ks_by_seek"])
    assert len(d["repeats_by_seek"]) == steps and d["seeks_total"] == steps + d["repeat_seeks"]
    assert d["physical_seeks"] == d["seeks_total"] + 2 * 10 <= out["max_seeks"] == 1000
    assert steps == 3 or d["seeks_total"] == 1000 - 20  # a step not made: no seek was left for it
    assert out["repeat_seeks"]["total"] == sum(x["repeat_seeks"] for x in out["drives"])
    assert out["physical_seeks"]["total"] == sum(x["physical_seeks"] for x in out["drives"])
    assert main([*argv, "--law", "ident", "--no-model-check"]) == 0
    text = capsys.readouterr().out
    assert "gap to the own optimum" in text and "repeated seeks" in text


def test_a_model_narrower_than_the_drives_is_what_the_laws_are_told(stw, gain_pop):
    """Drives across 0.7 .. 1.3, the model's +-15 %: ident hands the far drives over, and none end worse."""
    wide = LoopGainPopulation(low=0.7, high=1.3, count=50, seed=3)
    members = [i for i in range(50) if not 0.8 <= wide.member(stw, i).params["gain"] <= 1.2][:2]
    rep = adapt_population(stw, wide, "ident", seeks=3, r_max=2.0, members=members, evaluation_seeks=0, model=gain_pop)
    assert rep.handovers == 2 and rep.worse_than_start == 0
    assert all(d.info["estimate"]["params"]["gain"] <= 1.15 + 1e-12 for d in rep.drives)  # the model's range
    with pytest.raises(InputError, match="model must be a Population"):
        adapt_population(stw, wide, "ident", members=[0], model="stw-gain.toml")


def test_the_cli_model_flag_and_the_extra_pole_population(tmp_path, capsys):
    drives = tmp_path / "poles.toml"
    drives.write_text('[population]\nkind = "extra_pole"\ncount = 4\nseed = 1\npole_low = 0.3\npole_high = 0.4\n')
    model = tmp_path / "model.toml"
    model.write_text(POP_TOML)
    argv = ["adapt", "--problem", "stw", "--population", str(drives), "--model", str(model), "--count", "1"]
    assert main([*argv, "--seeks", "3", "--r-max", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    d = out["drives"][0]
    assert {"gain", "pole"} <= set(d) and 0.3 <= d["pole"] <= 0.4
    assert out["handovers"] == 1 and d["final_ks"] < d["ks_by_seek"][0]


def test_hdd_drives_report_the_head_between_samples(hdd):
    """On drives that carry their continuous plants the report says where the head is: the final design and the own
    optimum for every instant, each at least the samples' (the samples are instants), the final design's on the
    brute force of the intersample tests."""
    from optseek.population_kinds import load_population
    from tests.test_intersample import brute_force

    pop = load_population("problems/populations/hdd-resonance-1000.toml")
    rep = adapt_population(hdd, pop, "kernel", seeks=10, r_max=3.0, horizon=100, members=[0, 1], evaluation_seeks=0)
    for d in rep.drives:
        assert d.final_ks_between is not None and d.own_optimum_between is not None
        assert d.final_ks_between >= d.final_ks and d.own_optimum_between >= d.own_optimum
        assert d.gap_between == d.final_ks_between - d.own_optimum_between
        m = pop.member(hdd, d.member)
        assert hasattr(d.final, "r")  # ten seeks: the kernel law's own input sequence, held after its window
        r = np.concatenate([d.final.r, [d.final.r_ss]])
        t, y = brute_force(m.sampled, r, r.size + 200)
        k0 = int(np.nonzero(np.abs(r) > 0)[0][0])
        assert np.max(np.abs(y[t >= (k0 + d.final_ks_between) * hdd.dt - 1e-15] - 1.0)) <= 0.05
    assert rep.gap_between["worst"] == max(d.gap_between for d in rep.drives)
    assert "gap_between" in rep.to_dict() and "final_ks_between" in rep.to_pandas()


def test_ident_for_every_instant_ends_within_one_of_each_hdd_drives_own_optimum_there(hdd):
    """The issue's adaptation claim on two resonance drives: ``ident`` redesigning for every instant on the member at
    its estimate, robust along the covariance's widest axes, ends within 1 sample of each drive's certified minimum
    for every instant; the final design re-simulated on the T/64 brute force settles there.  At the samples the
    same law leaves member 5 ringing between them far longer (11 against 5 when measured)."""
    from optseek.population_kinds import load_population
    from tests.test_intersample import brute_force

    pop = load_population("problems/populations/hdd-resonance-1000.toml")
    kw = {"seeks": 6, "r_max": 3.0, "horizon": 100, "evaluation_seeks": 0}
    opts = {"model_check": False, "robust": "axes"}
    rep = adapt_population(hdd, pop, "ident", members=[5, 8], law_options=opts, **kw)
    for d in rep.drives:
        assert d.own_optimum_between is not None and d.final_ks_between is not None
        assert d.gap_between <= 1, (d.member, d.final_ks_between, d.own_optimum_between)
        m = pop.member(hdd, d.member)
        r = np.concatenate([d.final.r, [d.final.r_ss]])
        t, y = brute_force(m.sampled, r, r.size + 200)
        k0 = int(np.nonzero(np.abs(r) > 0)[0][0])
        assert np.max(np.abs(y[t >= (k0 + d.final_ks_between) * hdd.dt - 1e-15] - 1.0)) <= 0.05
    at_samples = adapt_population(
        hdd, pop, "ident", members=[5], law_options={"model_check": False, "intersample": False}, **kw
    ).drives[0]
    assert at_samples.gap_between is not None and at_samples.gap_between > 1
