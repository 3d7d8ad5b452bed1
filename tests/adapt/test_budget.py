"""The budget of physical seeks (issue 42): every law, the safeguard and the evaluation seeks stay within it.

A physical seek is one call to ``Drive.seek``; the drives here count their calls themselves
(:class:`CountingDrive`), apart from the loop's own count, so a seek the loop forgets to count fails.
"""

from __future__ import annotations

import numpy as np
import pytest

from optseek.adapt import Drive, adapt_drive
from optseek.adapt.budget import SeekBudget, check_budget, choose, keep_cost
from optseek.adapt.laws import LAWS
from optseek.adapt.safeguard import Evidence, decide, noise_threshold
from optseek.errors import InputError
from optseek.population import loop_gain
from optseek.settle import Band


class CountingDrive(Drive):
    """A drive that counts the seeks asked of it, independently of ``Drive.count``."""

    calls = 0

    def seek(self, ff):
        self.calls += 1
        return super().seek(ff)


@pytest.mark.parametrize("law", sorted(LAWS))
@pytest.mark.parametrize("budget", [20, 50, 100])
def test_no_law_seeks_beyond_its_budget(stw, ctx, law, budget):
    # Off the model at 3 % noise: the safeguard asks for many repeats, so the budget binds.
    drive = CountingDrive(loop_gain(stw.system, 1.3), stw.band, noise=0.03, seed=5)
    res = adapt_drive(drive, law, ctx, steps=10, evaluation_seeks=2, optimum=False, max_seeks=budget)
    assert drive.calls == res.physical_seeks == res.seeks_total + 4 <= budget
    assert list(res.seeks_by_step) == sorted(res.seeks_by_step) and res.seeks_by_step[-1] == res.seeks_total
    assert len(res.ks_by_seek) == res.steps + 1 and res.steps <= 10
    if res.steps < 10:  # a step not made: no seek was left for it
        assert res.budget_exhausted
    # Exhausted means every seek of the budget was spent.
    assert not res.budget_exhausted or res.seeks_total == budget - 4
    # What the report reads at a budget is the design accepted by then.
    assert res.ks_at_seeks(0) == res.start_ks and res.ks_at_seeks(budget) == res.final_ks


def test_a_budget_of_one_seek_runs_the_start_alone(stw, ctx):
    drive = CountingDrive(loop_gain(stw.system, 1.1), stw.band, noise=0.01, seed=2)
    res = adapt_drive(drive, "kernel", ctx, steps=5, evaluation_seeks=0, optimum=False, max_seeks=1)
    assert drive.calls == 1 and res.steps == 1 and res.budget_exhausted and res.final_ks == res.start_ks


def test_without_a_budget_every_step_is_made(stw, ctx):
    drive = CountingDrive(loop_gain(stw.system, 1.1), stw.band, noise=0.01, seed=2)
    res = adapt_drive(drive, "ilc", ctx, steps=4, evaluation_seeks=1, optimum=False, max_seeks=None)
    assert res.steps == 4 and not res.budget_exhausted and drive.calls == res.physical_seeks == res.seeks_total + 2


@pytest.mark.parametrize(
    ("max_seeks", "evaluation", "says"),
    [(0, 0, "max_seeks must be"), (2.5, 0, "max_seeks must be"), (20, 10, "leaves no seek"), ("20", 0, "must be")],
)
def test_a_bad_budget_is_refused_with_what_to_do(max_seeks, evaluation, says):
    with pytest.raises(InputError, match=says):
        check_budget(max_seeks, evaluation)


def test_steps_and_its_former_name_seeks_are_one(stw, ctx):
    drive = Drive(stw.system, stw.band, noise=0.01, seed=1)
    with pytest.raises(InputError, match="not both"):
        adapt_drive(drive, "ilc", ctx, steps=3, seeks=3, optimum=False)
    assert adapt_drive(drive, "ilc", ctx, seeks=2, evaluation_seeks=0, optimum=False).steps == 2


def test_the_budget_refuses_a_seek_beyond_it():
    b = SeekBudget(2)
    b.take()
    b.take()
    assert b.remaining == 0
    with pytest.raises(RuntimeError, match="beyond the budget"):
        b.take()
    assert SeekBudget(None).remaining == float("inf")


BAND = Band(1.0, 0.05, 0.05)


def _evidence(mean: np.ndarray, n: int) -> Evidence:
    """``n`` noise-free seeks of ``mean``: the average is the mean at every size."""
    return Evidence.of([mean] * n)


#: How far inside the band's edge the update stays from sample 3 on.
INSIDE = 0.005


def _means() -> tuple[np.ndarray, np.ndarray]:
    """An update inside the band by INSIDE from sample 3 on; an accepted design far outside it until sample 5."""
    trial = np.full(200, 1.0)
    trial[:3] = 0.5
    trial[3:] = 1.05 - INSIDE
    accepted = np.full(200, 1.0)
    accepted[:5] = 0.5  # 0.45 outside: any slack of these sizes leaves it outside
    return trial, accepted


def test_keep_cost_agrees_with_the_safeguard_on_noise_free_seeks():
    # An independent reading: the size at which decide() first keeps, found by doubling.
    trial, accepted = _means()
    sigma = 0.01
    n = 1
    while decide(_evidence(trial, n), _evidence(accepted, n), BAND, sigma) != "keep":
        n *= 2
        assert n <= 1024
    # The slack z sigma / sqrt(n) must fall below the update's distance inside: n >= (z sigma / INSIDE)^2.
    z = noise_threshold(200, 11, 1e-3)
    assert n == 2 ** int(np.ceil(np.log2((z * sigma / INSIDE) ** 2))) == 128
    # keep_cost without its excursion allowance would say n - 1 more of each; with it, fewer, never more.
    cost = keep_cost(_evidence(trial, 1), _evidence(accepted, 1), BAND, sigma)
    assert 0 <= cost <= 2 * (n - 1)
    assert keep_cost(_evidence(trial, n), _evidence(accepted, n), BAND, sigma) == 0


def test_choose_reverts_what_the_budget_cannot_prove_and_never_reseeks_a_closed_bracket():
    trial, accepted = _means()
    t, a = _evidence(trial, 1), _evidence(accepted, 1)
    sigma = 0.01
    assert choose("repeat_trial", t, a, BAND, sigma, 0) == ("revert", "budget")
    assert choose("repeat_trial", t, a, BAND, sigma, 1) == ("revert", "unprovable")  # it needs more than one
    assert choose("repeat_trial", t, a, BAND, sigma, float("inf")) == ("repeat_trial", "")
    assert choose("keep", t, a, BAND, sigma, 0) == ("keep", "")
    # The accepted design's bracket has closed (noise-free, far from the band's edges): seek the update instead.
    closed = np.full(200, 1.0)
    closed[:6] = 0.0
    assert _evidence(closed, 4).bounds(BAND, sigma)[0] == _evidence(closed, 4).bounds(BAND, sigma)[1] == 6
    assert choose("repeat_accepted", t, _evidence(closed, 4), BAND, sigma, 10_000) == ("repeat_trial", "")
    # Without a budget the safeguard's own order stands (the guide's tables were run so).
    assert choose("repeat_accepted", t, _evidence(closed, 4), BAND, sigma, float("inf")) == ("repeat_accepted", "")


@pytest.mark.parametrize(
    ("flag", "says"),
    [("0", "expected a number of seeks"), ("ten", "expected a number of seeks"), ("20", "leaves no seek")],
)
def test_the_cli_refuses_a_bad_budget_with_what_to_do(capsys, flag, says):
    from optseek.cli import main

    argv = ["adapt", "--problem", "stw", "--population", "problems/populations/stw-gain.toml", "--count", "1"]
    code = None
    try:
        code = main([*argv, "--max-seeks", flag, "--evaluation-seeks", "10"])
    except SystemExit as e:  # argparse's own refusal
        code = e.code
    err = capsys.readouterr().err
    assert code in (1, 2) and says in err and "Traceback" not in err


def test_the_cli_runs_without_a_budget_and_within_one(capsys):
    import json

    from optseek.cli import main

    argv = ["adapt", "--problem", "stw", "--population", "problems/populations/stw-gain.toml", "--count", "1"]
    argv += ["--law", "ilc", "--steps", "3", "--evaluation-seeks", "0", "--no-optimum", "--json"]
    assert main([*argv, "--max-seeks", "none"]) == 0
    free = json.loads(capsys.readouterr().out)
    assert free["max_seeks"] is None and free["steps"] == 3
    assert main([*argv, "--max-seeks", "5"]) == 0
    cut = json.loads(capsys.readouterr().out)
    assert cut["max_seeks"] == 5 and cut["physical_seeks"]["worst"] <= 5
    assert free["drives"][0]["physical_seeks"] == free["drives"][0]["seeks_total"]
