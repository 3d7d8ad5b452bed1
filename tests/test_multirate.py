"""Multirate feedforward: the lifting, the proof between samples and the program, against a brute force.

The brute force here integrates the continuous plant exactly over sub-steps of ``T/64``, each split
where the delayed input changes (``tau`` and ``tau + p T / rate`` all fall at the same point of a
sub-step when ``rate`` divides 64), the plant's input read from its definition ``w(t - tau)`` with
``w = u_fb + u_ff`` and the loop closed sample by sample by the compensator's difference equation.
It shares nothing with :mod:`optseek.multirate` but the plant's ``A, B, C``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import linprog

import optseek
from optseek.errors import InputError
from optseek.intersample import settle_between
from optseek.multirate import feedforward_breaks, multirate_grid, multirate_lift
from optseek.programs.multirate import check_certificate, multirate_settle_time
from optseek.settle import Band
from tests.test_intersample import ROUTES_ATOL

FINE = 64


def brute_force(loop, r, u_fine, rate, samples, fine=FINE):
    """``y`` at ``k T + j T / fine`` for ``k < samples``; ``r`` and ``u_fine`` held at their last values."""
    p = loop.plant
    A, B, C, T, tau = p.A, p.B, p.C, p.dt, p.delay
    n = A.shape[0]
    h = T / fine
    frac = tau - np.floor(tau / h) * h

    def step(dt):
        M = np.zeros((n + 1, n + 1))
        M[:n, :n], M[:n, n] = A, B
        E = sla.expm(M * dt)
        return E[:n, :n], E[:n, n]

    pieces = [(0.0, frac), (frac, h - frac)] if frac > 0 else [(0.0, h)]
    maps = [step(length) for _, length in pieces]
    num, den = loop.compensator.num, loop.compensator.den
    num = np.concatenate([np.zeros(len(den) - len(num)), num]) / den[0]
    den = den / den[0]
    e_hist, u_hist = np.zeros(len(num)), np.zeros(len(den) - 1)
    u_fb: list[float] = []

    def w(t):  # the loop's output to the plant at time t, before the delay
        if t < 0:
            return 0.0
        k = int(np.floor(t / T))
        q = int(np.floor(t / (T / rate)))
        return u_fb[k] + u_fine[min(q, u_fine.size - 1)]

    x = np.zeros(n)
    t_out, y_out = [], []
    for k in range(samples):
        e_hist = np.concatenate([[r[min(k, r.size - 1)] - C @ x], e_hist[:-1]])
        u = float(num @ e_hist - den[1:] @ u_hist)
        u_hist = np.concatenate([[u], u_hist[:-1]])
        u_fb.append(u)
        for j in range(fine):
            a = k * T + j * h
            t_out.append(a)
            y_out.append(C @ x)
            for (start, length), (E, G) in zip(pieces, maps, strict=True):
                x = E @ x + G * w(a + start + length / 2 - tau)  # the input is constant on the piece
    return np.array(t_out), np.array(y_out)


def lifted_output(lift, r, u_fine, rate, samples):
    """The lifting's output at its offsets for ``k < samples`` (inputs held at their last values)."""
    X = np.zeros(lift.A.shape[0])
    out = []
    for k in range(samples):
        v = np.concatenate([[r[min(k, r.size - 1)]], u_fine.reshape(-1, rate)[min(k, u_fine.size // rate - 1)]])
        out.append(lift.C @ X + lift.D @ v)
        X = lift.A @ X + lift.B @ v
    return np.array(out)


@pytest.mark.parametrize("rate", [1, 2, 4])
def test_the_lifting_is_the_brute_force(hdd, rate):
    rng = np.random.default_rng(rate)
    loop = hdd.sampled
    samples = 60
    r = np.concatenate([rng.uniform(-2, 2, 30), [1.0]])
    u = np.concatenate([rng.uniform(-0.03, 0.03, 30 * rate), np.zeros(rate)])
    offs = np.arange(FINE) * (loop.dt / FINE)
    _, y = brute_force(loop, r, u, rate, samples)
    yl = lifted_output(multirate_lift(loop, rate, offs), r, u, rate, samples)
    assert np.max(np.abs(yl.reshape(-1) - y)) <= ROUTES_ATOL * max(1.0, np.max(np.abs(y)))


def test_rate_one_is_the_sampled_loops_lifting(hdd):
    g = hdd.sampled.grid(16)
    a, b = hdd.sampled.lift(g), multirate_lift(hdd.sampled, 1, g)
    for name in "ABCDWV":
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape and np.allclose(x, y, rtol=1e-12, atol=1e-12 * np.max(np.abs(x)))


def test_the_grid_holds_every_break(hdd):
    """The proof between grid points needs a constant input there: every break of the delayed feedforward is a point."""
    loop = hdd.sampled
    T, tau = loop.dt, loop.plant.delay
    for rate in (2, 3, 4, 8):
        brk = feedforward_breaks(loop, rate)
        expect = np.mod(tau + np.arange(rate) * T / rate, T)
        assert all(np.min(np.abs(brk - e)) <= 1e-12 * T for e in expect)
        grid = multirate_grid(loop, 16, rate)
        assert all(np.min(np.abs(grid - b)) <= 1e-12 * T for b in brk)


def test_settle_between_at_rate_two_holds_on_the_brute_force(hdd):
    """A feedforward pulse train: the proved settle instant is no earlier than the brute force's last exit."""
    loop = hdd.sampled
    rng = np.random.default_rng(7)
    r = np.concatenate([np.ones(8) * 1.5, [1.0]])
    u = np.concatenate([rng.uniform(-0.02, 0.02, 16), np.zeros(2)])
    res = settle_between(loop, r, u, rate=2)
    t, y = brute_force(loop, r, u, 2, res.tail_start)
    out = np.nonzero(np.abs(y - 1.0) > 0.05)[0]
    assert out.size and t[out[-1]] <= res.t_s + 1e-15
    assert np.max(np.abs(y[t >= res.ks * loop.dt] - 1.0)) <= 0.05


def test_bad_multirate_input_is_refused(hdd, stw):
    with pytest.raises(InputError, match="feedforward rate"):
        settle_between(hdd, np.ones(3), np.zeros(3), rate=0)
    with pytest.raises(InputError, match="2 values per sample"):
        settle_between(hdd, np.ones(3), np.zeros(3), rate=2)
    with pytest.raises(InputError, match="continuous plant"):
        multirate_settle_time(stw, 2, r_max=3, u_max=0.03)
    with pytest.raises(InputError, match="u_max"):
        multirate_settle_time(hdd, 2, r_max=3, u_max=-1.0)
    with pytest.raises(InputError, match="window"):
        multirate_settle_time(hdd, 2, r_max=3, u_max=0.03, horizon=40, window=30)


def test_rate_one_without_feedforward_is_min_settle_time(hdd):
    """u_max = 0 at rate 1 is min_settle_time's class: the same optimum at the samples and in continuous time."""
    for inter in (False, True):
        a = multirate_settle_time(hdd, 1, r_max=3, u_max=0.0, horizon=100, intersample=inter)
        b = optseek.min_settle_time(hdd, r_max=3, horizon=100, intersample=inter, sensitivity_gains=None)
        assert a.status == "optimal" and a.ks == a.lower_bound == b.ks == b.lower_bound
        assert a.certificate is not None and a.certificate.checked


M_SHORT, WINDOW_SHORT, LP_FINE = 40, 120, 8


@pytest.fixture(scope="module")
def rate_two(hdd):
    return multirate_settle_time(hdd, 2, r_max=3, u_max=0.03, horizon=M_SHORT, window=WINDOW_SHORT)


def _lp_settles(loop, k, rate=2, r_max=3.0, u_max=0.03, band=0.05):
    """An LP from the brute force alone: rows at every T/8 instant of [k T, WINDOW_SHORT T), the program's class."""
    n = WINDOW_SHORT * LP_FINE
    cols = []
    _, h_r = brute_force(loop, np.array([1.0, 0.0]), np.zeros(rate), rate, WINDOW_SHORT, fine=LP_FINE)
    h_u = []
    for q in range(rate):
        u = np.zeros(2 * rate)
        u[q] = 1.0
        h_u.append(brute_force(loop, np.zeros(2), u, rate, WINDOW_SHORT, fine=LP_FINE)[1])
    idx = np.arange(n)
    for j in range(M_SHORT):
        s = idx - j * LP_FINE
        cols.append(np.where(s >= 0, h_r[np.clip(s, 0, None)], 0.0))
    for j in range(M_SHORT):
        s = idx - j * LP_FINE
        for q in range(rate):
            cols.append(np.where(s >= 0, h_u[q][np.clip(s, 0, None)], 0.0))
    G = np.column_stack(cols)
    # r held at r_ss after M: the brute force's response to that step alone.
    r_ss = 1.0 / optseek.load_problem("ieej_hdd").system.dc_gain
    held = brute_force(loop, np.concatenate([np.zeros(M_SHORT), [r_ss]]), np.zeros(rate), rate, WINDOW_SHORT,
                       fine=LP_FINE)[1]  # fmt: skip
    keep = idx >= k * LP_FINE
    A = np.vstack([G[keep], -G[keep]])
    b = np.concatenate([1 + band - held[keep], -(1 - band - held[keep])])
    bounds = [(-r_max, r_max)] * M_SHORT + [(-u_max, u_max)] * (M_SHORT * rate)
    lp = linprog(np.zeros(G.shape[1]), A_ub=A, b_ub=b, bounds=bounds, method="highs")
    assert lp.status in (0, 2), lp.message
    return lp.status == 0


def test_rate_two_is_optimal_and_holds_on_the_brute_force(hdd, rate_two):
    res = rate_two
    assert res.instants == "continuous" and res.status == "optimal" and res.ks == res.lower_bound
    assert res.certificate is not None and res.certificate.checked and res.certificate.ks == res.ks - 1
    r = np.concatenate([res.r, [res.r_ss]])
    u = np.concatenate([res.u_ff, np.zeros(2)])
    t, y = brute_force(hdd.sampled, r, u, 2, res.between.tail_start)
    assert np.max(np.abs(y[t >= res.ks * hdd.dt] - 1.0)) <= 0.05
    assert "every instant" in res.claim and "|u_ff| <= 0.03" in res.claim


def test_rate_two_matches_an_independent_lp(hdd, rate_two):
    """The brute force's LP (rows at T/8) settles by the program's k_s, and not by k_s - 2."""
    assert _lp_settles(hdd.sampled, rate_two.ks)
    assert not _lp_settles(hdd.sampled, rate_two.ks - 2)


def test_a_certificate_checked_against_other_rows_is_refused(hdd, rate_two):
    cert = rate_two.certificate
    assert cert is not None and cert.checked
    from optseek.programs.multirate import _rows

    d = _rows(hdd.sampled, 2, 16, M_SHORT, WINDOW_SHORT, 3.0, 0.03, 1.0)
    lam = cert.multipliers
    n = lam.size // 2
    jj = np.arange(cert.ks, WINDOW_SHORT)
    ii = np.zeros_like(jj)
    rows_ok = cert.rows
    assert check_certificate(
        d.lift, 2, M_SHORT, WINDOW_SHORT, cert.ks, rows_ok, Band.coerce(None), d.bounds, lam
    ).checked
    wider = check_certificate(d.lift, 2, M_SHORT, WINDOW_SHORT, cert.ks, rows_ok, Band.coerce(None), 4 * d.bounds, lam)
    assert not wider.checked  # inputs four times larger reach the band: no proof for them
    loose = check_certificate(d.lift, 2, M_SHORT, WINDOW_SHORT, cert.ks, rows_ok, Band.fraction(0.2), d.bounds, lam)
    assert not loose.checked
    if n != jj.size:  # the certificate rests on rows between samples: at the samples alone it must fail
        lam_s = np.concatenate([lam[: jj.size], lam[n : n + jj.size]])
        assert not check_certificate(
            d.lift, 2, M_SHORT, WINDOW_SHORT, cert.ks, (jj, ii), Band.coerce(None), d.bounds, lam_s
        ).checked
