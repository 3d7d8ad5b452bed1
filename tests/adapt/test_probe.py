"""The probing step of the kernel law (issue 42, item 3), checked by routes written here.

The probed design's settle on the estimate is re-checked by the estimate's own prediction (the
nominal filter plus the taps' convolution: not the estimated loop's realization the LP used), over
the window and three times its length, and what it teaches by a convolution written here.
"""

from __future__ import annotations

import numpy as np
import pytest

from optseek.adapt import AdaptContext, Drive, adapt_drive
from optseek.adapt.feedforward import true_ks
from optseek.adapt.kernel import estimate_response
from optseek.adapt.kernel_law import KernelLaw, estimated_loop
from optseek.adapt.laws import start_design
from optseek.adapt.probe import PROBE_ROOM, check_probe, probed
from optseek.adapt.redesign import settle_redesign
from optseek.errors import InputError
from optseek.extra_pole import series_pole
from optseek.programs.program import margin_band

#: The LP's feasibility tolerance, with room (HiGHS' primal feasibility tolerance is 1e-7).
LP_TOL = 1e-6
#: The drive's noise (1 % of the track, the issue's first level).
NOISE = 0.01


@pytest.fixture(scope="module")
def estimate(stw, ctx):
    """A posterior from four seeks of the start on a drive with an unmodelled series pole of 0.45, and its design."""
    drive = Drive(series_pole(stw.system, 0.45), stw.band, noise=NOISE, seed=3)
    r = start_design(stw).sequence(ctx.window)
    est = estimate_response(stw.system, [(r, drive.seek(start_design(stw))) for _ in range(4)], taps=80)
    system = estimated_loop(est)
    out = settle_redesign(ctx, system, (0.2,), rest="hold")
    assert out is not None
    return est, system, *out


def _widest_direction(est, r, ks):
    """``C phi_t*`` at the design's widest prediction after its settle, the regressor row built by hand."""
    _, std = est.predict(r)
    t = ks + int(np.argmax(std[ks:]))
    row = np.array([r[t - j] if t - j >= 0 else 0.0 for j in range(est.taps)])
    return est.covariance @ row


def test_a_probe_keeps_the_designs_settle_on_the_estimate_and_teaches_more(ctx, estimate):
    est, system, design, ks, margin = estimate
    out = probed(ctx, est, system, design, ks, margin, 0.2)
    assert out is not None, "no probe kept on a drive whose posterior is still wide"
    trial, size = out
    assert 0 < size <= 0.2
    delta = trial.r - design.r
    assert np.max(np.abs(delta)) <= size * ctx.r_max * (1 + LP_TOL) and np.any(delta != 0)
    assert np.max(np.abs(trial.r)) <= ctx.r_max * (1 + LP_TOL)
    assert trial.r_ss == design.r_ss  # the rest kept
    band = margin_band(ctx.band, margin)
    for length in (ctx.window, 3 * ctx.window):  # the window, and the tail past it
        mean, _ = est.predict(trial.sequence(length))
        base, _ = est.predict(design.sequence(length))
        after = slice(ks, length)
        assert np.all(mean[after] >= band.lower - LP_TOL) and np.all(mean[after] <= band.upper + LP_TOL)
        # the design's room to each edge, of which the probe uses at most PROBE_ROOM (in the LP's window)
        if length == ctx.window:
            room_up, room_down = band.upper - base[after], base[after] - band.lower
            move = mean[after] - base[after]
            assert np.all(move <= PROBE_ROOM * room_up + LP_TOL) and np.all(-move <= PROBE_ROOM * room_down + LP_TOL)
    g = _widest_direction(est, design.sequence(ctx.window), ks)
    taught = lambda r: float(np.sum(np.convolve(g, r)[: ctx.window] ** 2))  # noqa: E731
    assert taught(trial.sequence(ctx.window)) > taught(design.sequence(ctx.window))


def test_no_probe_is_the_design_itself(ctx, estimate):
    est, system, design, ks, margin = estimate
    assert probed(ctx, est, system, design, ks, margin, 0.0) is None


@pytest.mark.parametrize("bad", [-0.1, 1.5, float("nan"), "0.1", None])
def test_a_bad_probe_is_a_clear_error(ctx, bad):
    with pytest.raises(InputError, match="probe must be"):
        check_probe(bad)
    with pytest.raises(InputError, match="probe must be"):
        KernelLaw(ctx, probe=bad)


def test_a_probe_needs_r_max(stw, gain_pop):
    with pytest.raises(InputError, match="r_max"):
        KernelLaw(AdaptContext(stw, gain_pop, stw.band), probe=0.1)


def test_a_probing_drive_ends_at_its_own_optimum_within_its_budget(stw, ctx):
    """The series pole of 0.45 at 1 %: the probed designs re-simulated on the true loop, the budget kept."""
    true = series_pole(stw.system, 0.45)  # kept here: the drive hides it from the law
    drive = Drive(true, stw.band, noise=NOISE, seed=101)
    res = adapt_drive(drive, "kernel", ctx, steps=10, evaluation_seeks=0, max_seeks=200, probe=0.2)
    assert drive.count == res.physical_seeks <= 200
    probes = res.info["probe_by_step"]
    assert len(probes) == res.steps - 1 and any(p > 0 for p in probes)  # one per proposal, some kept
    assert res.own_optimum is not None
    assert true_ks(res.final, true, stw.band) == res.final_ks <= res.own_optimum + 1
