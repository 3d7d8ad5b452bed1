"""The head between samples: the sampled-data loop, the proof between grid points and the continuous tail.

The independent route here is a brute-force simulation written apart from optseek: the continuous
plant integrated exactly over sub-steps of ``T/64`` (the matrix exponential of each sub-step, the
sub-step holding the delay instant split there), closed sample by sample by the compensator's own
difference equation.  It shares nothing with :mod:`optseek.sampled` but the plant's ``A, B, C``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

import optseek
from optseek.errors import InputError, InvalidSystemError, SettleNotCertifiedError
from optseek.hdd import HDDPlantParams, hdd_plant, hdd_sampled_loop, hdd_sampled_plant
from optseek.intersample import settle_between
from optseek.lti import filter_tf
from optseek.sampled import SampledLoop, SampledPlant

#: The brute force's sub-steps per sample period.
FINE = 64
#: Two exact routes (the lifting, the brute force) agree to this fraction of the output's scale: both are
#: matrix exponentials of the same plant, summed in different orders over some 1,000 samples.
ROUTES_ATOL = 1e-9


def brute_force(loop: SampledLoop, r: np.ndarray, samples: int, fine: int = FINE) -> tuple[np.ndarray, np.ndarray]:
    """``y`` at ``k T + j T / fine`` for ``k < samples``: the plant integrated exactly, the loop closed per sample."""
    p = loop.plant
    A, B, C, T, tau = p.A, p.B[:, None], p.C, p.dt, p.delay
    n = A.shape[0]

    def step(h: float) -> tuple[np.ndarray, np.ndarray]:
        M = np.zeros((n + 1, n + 1))
        M[:n, :n], M[:n, n:] = A, B
        E = sla.expm(M * h)
        return E[:n, :n], E[:n, n]

    h = T / fine
    full = step(h)
    j_tau = int(np.floor(tau / h))  # the sub-step the delay instant falls in
    pre, post = step(tau - j_tau * h), step((j_tau + 1) * h - tau)
    num, den = loop.compensator.num, loop.compensator.den
    num = np.concatenate([np.zeros(len(den) - len(num)), num]) / den[0]
    den = den / den[0]
    e_hist = np.zeros(len(num))  # e(k), e(k-1), ...
    u_hist = np.zeros(len(den) - 1)  # u(k-1), u(k-2), ...
    x = np.zeros(n)
    u_prev = 0.0
    t, y = [], []
    for k in range(samples):
        rk = r[min(k, r.size - 1)]
        e_hist = np.concatenate([[rk - C @ x], e_hist[:-1]])
        u = float(num @ e_hist - den[1:] @ u_hist)  # the compensator's difference equation
        u_hist = np.concatenate([[u], u_hist[:-1]])
        for j in range(fine):
            t.append(k * T + j * h)
            y.append(C @ x)
            if j == j_tau:
                E1, G1 = pre
                x = E1 @ x + G1 * u_prev
                E2, G2 = post
                x = E2 @ x + G2 * u
            else:
                E, G = full
                x = E @ x + G * (u_prev if (j + 1) * h <= tau else u)
        u_prev = u
    return np.array(t), np.array(y)


@pytest.fixture(scope="module")
def sampled_optimum(hdd):
    """optseek's input that settles ieej_hdd at the samples in 5 (|r| <= 3, M = 100, held after)."""
    res = optseek.min_settle_time(hdd, r_max=3, horizon=100, intersample=False, sensitivity_gains=None)
    return np.concatenate([res.r, [res.r_ss]]), res


def test_hdd_plant_is_the_discretized_continuous_plant(hdd):
    # The discrete plant every program used is derived from the continuous one.
    sp = hdd_sampled_plant()
    P = hdd_plant()
    assert np.allclose(sp.discrete().num, P.num, rtol=0, atol=0) and np.allclose(
        sp.discrete().den, P.den, rtol=0, atol=0
    )
    assert hdd.sampled is not None and hdd.sampled.closed_loop.den.tolist() == hdd.system.den.tolist()


def test_lifting_agrees_with_the_discrete_loop_at_the_samples(hdd):
    """A delay or hold off by one sub-step changes y(kT): the samples of the lifting must equal H_CL's."""
    loop = hdd.sampled
    r = np.concatenate([np.linspace(0, 2, 7), np.ones(3)])
    res = settle_between(loop, r, points=8)
    n = res.y.size // res.offsets.size
    y_samples = res.y.reshape(n, -1)[:, 0]
    y_hcl = filter_tf(hdd.system.num, hdd.system.den, np.concatenate([r, np.full(n - r.size, r[-1])]))
    assert np.max(np.abs(y_samples - y_hcl)) < ROUTES_ATOL


def test_instant_systems_agree_with_the_lifting(hdd):
    loop = hdd.sampled
    offs = loop.grid(4)
    systems = loop.instant_systems(offs)
    L = loop.lift(offs)
    r = np.ones(300)
    X = np.zeros(L.A.shape[0])
    Y = []
    for k in range(r.size):
        v = np.array([r[k], 0.0])
        Y.append(L.C @ X + L.D @ v)
        X = L.A @ X + L.B @ v
    Y = np.array(Y)
    for i, h in enumerate(systems):
        assert np.max(np.abs(filter_tf(h.num, h.den, r) - Y[:, i])) < ROUTES_ATOL
        assert h.dc_gain == pytest.approx(1.0, abs=1e-9)  # every instant settles where the samples do


def test_grid_agrees_with_the_brute_force(hdd, sampled_optimum):
    r, _ = sampled_optimum
    res = settle_between(hdd.sampled, r, points=16)
    _, y_bf = brute_force(hdd.sampled, r, 200)
    # The grid's offsets j T/16 are the brute force's 4 j T/64.
    n = 200
    grid = res.y.reshape(-1, res.offsets.size)[:n]
    on = np.isclose(res.offsets / hdd.dt * FINE, np.round(res.offsets / hdd.dt * FINE))
    bf = y_bf.reshape(n, FINE)[:, np.round(res.offsets[on] / hdd.dt * FINE).astype(int)]
    assert np.max(np.abs(grid[:, on] - bf)) < ROUTES_ATOL


@pytest.mark.parametrize("points", [2, 4, 16])
def test_proved_settle_time_holds_on_the_brute_force(hdd, sampled_optimum, points):
    """A dropped or too small bound between grid points claims a t_s the fine grid refutes (coarse grids worst)."""
    r, _ = sampled_optimum
    res = settle_between(hdd.sampled, r, points=points)
    t_bf, y_bf = brute_force(hdd.sampled, r, res.tail_start)
    out = np.nonzero(np.abs(y_bf - 1.0) > 0.05 + 1e-12)[0]
    last_exit = t_bf[out[-1]]
    assert last_exit <= res.t_s + 1e-12, "the brute force leaves the band after the proved settle instant"
    assert res.t_s_lower <= last_exit + 1e-12  # the grid's last exit is an exit
    # The figures: 5 at the samples, out of the band between them until sample 50.
    assert res.ks_samples == 5
    assert res.ks >= int(np.floor(last_exit / hdd.dt)) + 1


def test_sampled_optimum_rings_between_samples(hdd, sampled_optimum):
    """Expected values from the issue's outside simulation: out of the band until sample 50, peak 0.068
    after sample 5 (tolerance: the grid points per period, 16 here, resolve the peak to 1e-3)."""
    r, _ = sampled_optimum
    res = settle_between(hdd.sampled, r)
    assert res.ks == 50
    assert res.peak_after_samples == pytest.approx(0.068, abs=1e-3)
    assert "continuous time" in res.claim and "at the samples k_s is 5" in res.claim


def test_tail_is_proved_for_every_later_instant(hdd, sampled_optimum):
    r, _ = sampled_optimum
    res = settle_between(hdd.sampled, r)
    assert res.tail_bound <= res.tail_margin
    # The brute force twice as long as the proof's window stays in the band after it.
    _, y_bf = brute_force(hdd.sampled, r, 2 * res.tail_start, fine=4)
    assert np.max(np.abs(y_bf[res.tail_start * 4 :] - 1.0)) <= 0.05


def test_bad_input():
    with pytest.raises(InputError, match="continuous plant"):
        settle_between(optseek.load_problem("stw"), np.ones(5))
    loop = hdd_sampled_loop()
    with pytest.raises(InputError, match="points"):
        settle_between(loop, np.ones(5), points=0)
    with pytest.raises(InputError, match="finite"):
        settle_between(loop, [1.0, np.nan])
    with pytest.raises(SettleNotCertifiedError, match="never change"):
        settle_between(loop, np.zeros(5))
    with pytest.raises(InvalidSystemError, match="delay"):
        SampledPlant(np.eye(1) * -1.0, [1.0], [1.0], dt=1e-3, delay=1e-3)
    with pytest.raises(InvalidSystemError, match="A \\(n, n\\)"):
        SampledPlant(np.eye(2), [1.0], [1.0], dt=1e-3)


def test_python_control_plant_matches_the_hdd_plant():
    """A continuous python-control StateSpace gives the same sampled plant as the HDD builder."""
    import control

    sp = hdd_sampled_plant(HDDPlantParams())
    cs = control.ss(sp.A, sp.B[:, None], sp.C[None, :], 0)
    other = SampledPlant.from_lti(cs, sp.dt, delay=sp.delay)
    assert np.allclose(other.discrete().num, sp.discrete().num, rtol=1e-12, atol=0)
    with pytest.raises(optseek.errors.ContinuousTimeError):
        SampledPlant.from_lti(control.c2d(cs, sp.dt), sp.dt)
    with pytest.raises(InvalidSystemError, match="strictly proper"):
        SampledPlant.from_lti(control.tf([1.0, 1.0], [1.0, 2.0]), 1e-3)


def test_simulate_reports_the_head_between_samples(hdd, stw):
    inv = optseek.inverses.zmetc(hdd.system)
    seek = optseek.simulate(hdd, inv, optseek.bang_bang(3))
    assert seek.between is not None and seek.between.ks_samples == seek.ks and seek.between.ks >= seek.ks
    # The same inputs by the brute force up to the proof's tail (the filter's output written out that far: y before
    # it depends on r before it only, so the brute force is exact there): out of the band no later than the
    # proved instant.
    n = seek.between.tail_start
    inp = inv.apply(optseek.bang_bang(3), n + int(seek.k[0]))
    assert inp.r.size >= n
    t, y = brute_force(hdd.sampled, inp.r, n, fine=16)
    out = np.nonzero(np.abs(y - 1.0) > 0.05)[0]
    k0 = seek.between.first_change
    assert out.size > 0 and t[out[-1]] - k0 * hdd.dt <= seek.between.t_s + 1e-12
    assert optseek.simulate(hdd.system, inv, optseek.bang_bang(3)).between is None  # a closed loop alone
    assert optseek.simulate(hdd, inv, optseek.bang_bang(3), intersample=False).between is None
    with pytest.raises(optseek.errors.InverseError, match="continuous plant"):
        optseek.simulate(stw, optseek.inverses.zmetc(stw.system), optseek.bang_bang(3), intersample=True)


def test_inverse_command_reports_the_best_d_between_samples(capsys):
    from optseek.cli import main

    assert main(["inverse", "--problem", "ieej_hdd", "zmetc", "--d", "1"]) == 0
    out = capsys.readouterr().out
    assert "(at the samples)" in out and "between samples: ks=" in out


def test_plot_shows_both_settle_times(hdd, sampled_optimum):
    import matplotlib

    matplotlib.use("Agg")
    r, _ = sampled_optimum
    ax = settle_between(hdd.sampled, r).plot()
    labels = [h.get_label() for h in ax.get_legend().legend_handles]
    assert "k_s = 5 at the samples" in labels and "k_s = 50 for every instant" in labels
    assert "since the first change" in ax.get_xlabel() and "fraction of the step" in ax.get_ylabel()


MY_DRIVE = """
name = "mydrive"
[loop]
builder = "sampled"
dt = 1e-4
delay = 2e-5
plant_num = [1e6]
plant_den = [1.0, 300.0, 0.0]
compensator_num = [0.6, -0.5]
compensator_den = [1.0, -0.2]
"""


def test_a_problem_file_carries_a_continuous_plant_of_your_own(tmp_path):
    import control

    f = tmp_path / "mydrive.toml"
    f.write_text(MY_DRIVE)
    pb = optseek.load_problem(f)
    assert pb.sampled is not None and pb.sampled.plant.delay == 2e-5
    # The same plant from python-control, discretized by the same hold: the same closed loop at the samples.
    other = SampledLoop(SampledPlant.from_lti(control.tf([1e6], [1.0, 300.0, 0.0]), 1e-4, delay=2e-5),
                        pb.sampled.compensator)  # fmt: skip
    y1 = filter_tf(pb.system.num, pb.system.den, np.ones(200))
    y2 = filter_tf(other.closed_loop.num, other.closed_loop.den, np.ones(200))
    assert np.max(np.abs(y1 - y2)) < ROUTES_ATOL
    res = optseek.min_settle_time(pb, r_max=3.0, sensitivity_gains=None)
    assert res.instants == "continuous" and res.between is not None and res.lower_bound is not None
    r = np.concatenate([res.r, [res.r_ss]])
    t, y = brute_force(pb.sampled, r, res.between.tail_start)
    assert np.max(np.abs(y[t >= res.ks * pb.dt - 1e-15] - 1.0)) <= 0.05
    f.write_text(MY_DRIVE.replace("delay = 2e-5", "delay = 2e-5\ngain = 3"))
    with pytest.raises(optseek.errors.ProblemFileError, match="unknown \\['gain'\\]"):
        optseek.load_problem(f)
    f.write_text(MY_DRIVE.replace("plant_num = [1e6]\n", ""))
    with pytest.raises(optseek.errors.ProblemFileError, match="missing \\['plant_num'\\]"):
        optseek.load_problem(f)


def test_verify_proves_a_design_between_samples_on_each_member(tmp_path, capsys, hdd):
    import json

    from optseek.cli import main
    from optseek.designs import load_design
    from optseek.hdd_populations import ResonancePopulation
    from optseek.members_between import verify_between

    pop = tmp_path / "pop.toml"
    pop.write_text('[population]\nkind = "resonance"\ncount = 3\nseed = 11\n')
    design = "problems/designs/hdd-resonance-robust-input.json"
    args = ["verify", "--problem", "ieej_hdd", "--population", str(pop), "--design", design, "--no-search"]
    assert main([*args, "--grid", "2", "--intersample", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    b = doc["between"]
    assert len(b["ks"]) == 3 and all(k >= s for k, s in zip(b["ks"], b["ks_samples"], strict=True))
    # The same numbers by the library, and each member's own settle_between (the brute force checks that one).
    f = load_design(design, hdd)
    step = optseek.Trajectory(np.array([0.0, 1.0]))
    lib = verify_between(hdd, ResonancePopulation(count=3, seed=11), f.inverse, step)
    assert list(lib.ks) == b["ks"] and lib.worst_ks == b["worst_ks"] and "a sample of the set" in lib.claim
    assert main(["verify", "--problem", "stw", "--population", "problems/populations/stw-gain.toml", "--design",
                 "problems/designs/stw-robust-order8.json", "--intersample"]) != 0  # fmt: skip
    assert "continuous plant" in capsys.readouterr().err


def test_verify_and_design_inverse_prove_every_instant_by_default_on_plants(tmp_path, capsys):
    """Without --intersample, a problem and population with plants get the claim for every instant."""
    import json

    from optseek.cli import main

    pop = tmp_path / "pop.toml"
    pop.write_text('[population]\nkind = "resonance"\ncount = 2\nseed = 11\n')
    design = "problems/designs/hdd-resonance-robust-input.json"
    base = [
        "verify",
        "--problem",
        "ieej_hdd",
        "--population",
        str(pop),
        "--design",
        design,
        "--no-search",
        "--grid",
        "2",
    ]
    assert main([*base, "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["between"]["ks"]) == 2
    assert main([*base, "--json", "--no-intersample"]) == 0
    assert "between" not in json.loads(capsys.readouterr().out)
    fo = ["design-inverse", "--problem", "ieej_hdd", "--population", str(pop), "--order", "12", "--d", "4",
          "--method", "lp", "--max-rounds", "1", "--no-search", "--grid", "2", "--no-vertices"]  # fmt: skip
    main(fo)  # exit 0 or 1 (no agreement is a warning): the report is what is checked
    out = capsys.readouterr().out
    assert "at the samples on 2 members" in out and "for every instant (proved on each of the 2 members" in out
    main([*fo, "--no-intersample"])
    assert "for every instant" not in capsys.readouterr().out
