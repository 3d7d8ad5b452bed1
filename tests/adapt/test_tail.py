"""The slow mode beside the kernel's taps (optseek.adapt.tail): drives far from the model (issue 42, item 4).

The joint posterior and the profiled likelihood are checked against a dense generalised least-squares
fit built here in ``N`` dimensions (``Sigma = sigma^2 I + lambda Phi K Phi'``, the kernel written out
from its definition); the far drives' own optimum is the LP of tests/programs/test_hold.py and their
final designs are re-simulated there by ``lfilter``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.signal as ss

from optseek.adapt import Drive, adapt_drive, make_law
from optseek.adapt.kernel import estimate_response
from optseek.adapt.kernel_law import estimated_loop
from optseek.adapt.tail import (
    TAIL_EVIDENCE,
    TAIL_RADIUS,
    mode_den,
    profile_fixed,
    regressors,
    search_pole,
    tail_posterior,
    tail_start,
    truncated,
)
from optseek.extra_pole import extra_pole, series_pole
from optseek.lti import filter_tf
from optseek.population import loop_gain

from ..programs.test_hold import independent_min_ks, lfilter_ks
from .test_kernel import seeks_of
from .test_seeks import WORST_SEEKS

TAPS = 80
#: Agreement of the eigenbasis forms with the dense N-dimensional ones: both are exact, the dense one
#: solves a 900 x 900 system whose condition (sigma^2 against lambda |Phi|^2) is about 1e6.
DENSE_RTOL = 1e-6


def dense_tail_fit(nominal, seeks, den, lam, beta, sigma2):
    """The GLS fit of the mode and the taps' posterior, written out in N dimensions (TC kernel)."""
    i = np.arange(TAPS)
    K = lam * beta ** np.maximum.outer(i, i).astype(float)  # K_ij = lambda beta^max(i, j)
    Phi = np.vstack([sla.toeplitz(r, np.zeros(TAPS)) for r, _ in seeks])
    Psi = np.vstack([np.column_stack([ss.lfilter([0, 1], den, r), ss.lfilter([0, 0, 1], den, r)]) for r, _ in seeks])
    z = np.concatenate([y - filter_tf(nominal.num, nominal.den, r) for r, y in seeks])
    Sigma = sigma2 * np.eye(z.size) + Phi @ K @ Phi.T
    cho = sla.cho_factor(Sigma)
    SiPsi, SiZ = sla.cho_solve(cho, Psi), sla.cho_solve(cho, z)
    Cc = np.linalg.solve(Psi.T @ SiPsi, np.eye(2))
    c = Cc @ (Psi.T @ SiZ)
    e = z - Psi @ c
    d = K @ Phi.T @ sla.cho_solve(cho, e)
    KPhi = K @ Phi.T
    Cdd = K - KPhi @ sla.cho_solve(cho, KPhi.T) + KPhi @ SiPsi @ Cc @ SiPsi.T @ KPhi.T
    Cdc = -KPhi @ SiPsi @ Cc
    nll = 0.5 * (2 * np.sum(np.log(np.diag(cho[0]))) + e @ sla.cho_solve(cho, e) + z.size * np.log(2 * np.pi))
    return d, c, np.block([[Cdd, Cdc], [Cdc.T, Cc]]), -nll, (Phi, Psi, z, K)


@pytest.fixture(scope="module")
def far(stw):
    """Three noisy seeks of the drive with an open-loop pole of 0.6: its deviation rings past 80 taps."""
    return extra_pole(stw.system, 0.6), seeks_of(extra_pole(stw.system, 0.6), 3, 0.01, seed=3)


def test_the_joint_posterior_and_likelihood_are_the_dense_gls_fit(stw, far):
    _, seeks = far
    den = mode_den(0.985, 0.1)
    est = estimate_response(stw.system, seeks, taps=TAPS, tail=den)
    lam, beta, sigma2 = est.hyper["lambda"], est.hyper["beta"], est.hyper["sigma"] ** 2
    d, c, cov, loglik, _ = dense_tail_fit(stw.system, seeks, den, lam, beta, sigma2)
    scale = np.max(np.abs(d))
    np.testing.assert_allclose(est.deviation, d, rtol=0, atol=DENSE_RTOL * 1e3 * scale)
    np.testing.assert_allclose(est.tail_gain, c, rtol=DENSE_RTOL * 1e3)
    np.testing.assert_allclose(est.joint_covariance, cov, rtol=0, atol=DENSE_RTOL * np.max(np.abs(cov)) * 1e3)
    np.testing.assert_allclose(est.covariance, cov[:TAPS, :TAPS], rtol=0, atol=DENSE_RTOL * np.max(np.abs(cov)) * 1e3)
    assert est.log_likelihood == pytest.approx(loglik, abs=1e-6 * abs(loglik))


def test_profile_fixed_is_the_gls_residual_at_every_ratio(stw, far):
    _, seeks = far
    den = mode_den(0.97, 0.2)
    _, _, _, _, (Phi, Psi, z, K) = dense_tail_fit(stw.system, seeks, den, 1.0, 0.9, 1.0)
    L = np.linalg.cholesky(K + 1e-12 * np.eye(TAPS))  # any square root of K will do
    ev, V = np.linalg.eigh(L.T @ Phi.T @ Phi @ L)
    cb, cp = V.T @ L.T @ Phi.T @ z, V.T @ L.T @ Phi.T @ Psi
    g = np.array([[1e-3], [1.0], [30.0]])
    got = z @ z - np.sum(g * cb**2 / (1 + g * ev), axis=1) - profile_fixed(g, ev, cb, cp, Psi.T @ Psi, Psi.T @ z)
    for k, gamma in enumerate(g[:, 0]):
        W = np.eye(z.size) + gamma * Phi @ K @ Phi.T  # (sigma^2 I + lambda Phi K Phi') / sigma^2
        cw = sla.cholesky(W, lower=True)
        coef, *_ = np.linalg.lstsq(sla.solve_triangular(cw, Psi, lower=True), sla.solve_triangular(cw, z, lower=True))
        e = sla.solve_triangular(cw, z - Psi @ coef, lower=True)
        assert got[k] == pytest.approx(e @ e, rel=1e-7), gamma


def test_tail_posterior_reduces_to_the_taps_without_a_mode_signal():
    """A mode orthogonal to the data leaves the taps' posterior as it was (c = 0, no correlation)."""
    rng = np.random.default_rng(0)
    n = 6
    LV = np.linalg.qr(rng.normal(size=(n, n)))[0]
    ev, cb = rng.uniform(0.5, 2.0, n), rng.normal(size=n)
    d, c, cov = tail_posterior(LV, ev, cb, np.zeros((n, 2)), np.eye(2), np.zeros(2), 2.0, 0.5)
    D = ev + 0.5 / 2.0
    np.testing.assert_allclose(c, 0.0)
    np.testing.assert_allclose(d, LV @ (cb / D))
    np.testing.assert_allclose(cov[:n, :n], 0.5 * (LV / D) @ LV.T)
    np.testing.assert_allclose(cov[n:, n:], 0.5 * np.eye(2))
    np.testing.assert_allclose(cov[:n, n:], 0.0)


@pytest.mark.parametrize(
    ("make", "rings"),
    [
        (lambda H: extra_pole(H, 0.6), True),
        (lambda H: extra_pole(H, 0.45), True),  # its deviation's last 20 taps: rms 0.02, four times their std
        (lambda H: loop_gain(H, 1.3), False),
        (lambda H: series_pole(H, 0.45), False),
    ],
)
def test_a_truncated_deviation_is_told_from_a_decayed_one(stw, make, rings):
    H = make(stw.system)
    imp = np.zeros(TAPS)
    imp[0] = 1.0
    true = filter_tf(H.num, H.den, imp) - filter_tf(stw.system.num, stw.system.den, imp)
    est = estimate_response(stw.system, seeks_of(H, 3, 0.01, seed=3), taps=TAPS)
    k = TAPS // 4
    # the drive itself: a ringing deviation's last taps are still a tenth of the band's half-width, a
    # decayed one's below a fiftieth
    size = np.sqrt(np.mean(true[-k:] ** 2)) / stw.band.above
    assert size > 0.1 if rings else size < 0.02
    assert truncated(est.deviation, est.std) == rings


def test_the_pole_search_finds_the_drives_slow_pair(stw, far):
    H, seeks = far
    plain = estimate_response(stw.system, seeks, taps=TAPS)
    radius, angle = tail_start(plain.deviation)
    assert TAIL_RADIUS[0] <= radius <= TAIL_RADIUS[1]
    fit = search_pole(
        lambda den: -estimate_response(stw.system, seeks, taps=TAPS, tail=den).log_likelihood, radius, angle
    )
    slow = np.roots(H.den)
    slow = slow[np.argmax(np.abs(slow))]  # the pair the pole of 0.6 moved out to radius 0.984
    assert fit.radius == pytest.approx(abs(slow), abs=0.01)
    assert fit.angle == pytest.approx(abs(np.angle(slow)), abs=0.03)
    assert fit.value <= -estimate_response(stw.system, seeks, taps=TAPS, tail=mode_den(radius, angle)).log_likelihood
    # kept by the law's rule: the gain is well past TAIL_EVIDENCE log N, and the ring no longer reads as noise
    best = estimate_response(stw.system, seeks, taps=TAPS, tail=mode_den(fit.radius, fit.angle))
    assert best.log_likelihood - plain.log_likelihood > TAIL_EVIDENCE * np.log(plain.samples)
    assert best.hyper["sigma"] < plain.hyper["sigma"]


def test_the_estimated_loop_carries_the_mode_as_predict_does(stw, far):
    _, seeks = far
    est = estimate_response(stw.system, seeks, taps=TAPS, tail=mode_den(0.984, 0.1))
    r = np.concatenate([np.zeros(3), np.ones(600)])
    loop = estimated_loop(est)
    np.testing.assert_allclose(filter_tf(loop.num, loop.den, r), est.predict(r)[0], atol=1e-9)
    y = np.zeros(r.size)
    x = np.zeros(loop.realization.A.shape[0])
    ss_ = loop.realization
    A, B, C, D = (np.atleast_2d(m) for m in (ss_.A, ss_.B, ss_.C, ss_.D))
    for k, rk in enumerate(r):  # the realization the redesign simulates, step by step
        y[k] = (C @ x)[0] + D[0, 0] * rk
        x = A @ x + B[:, 0] * rk
    np.testing.assert_allclose(y, est.predict(r)[0], atol=1e-9)
    std = est.predict(r)[1]
    assert std.shape == r.shape and np.all(std[:3] == 0) and np.all(std[3:] > 0)  # no spread before r moves


def test_regressors_are_the_modes_two_delayed_responses():
    den = mode_den(0.9, 0.3)
    r = np.random.default_rng(1).normal(size=50)
    Psi = regressors(den, r)
    np.testing.assert_allclose(Psi[:, 0], ss.lfilter([0, 1], den, r))
    np.testing.assert_allclose(Psi[:, 1], ss.lfilter([0, 0, 1], den, r))
    np.testing.assert_allclose(np.roots(den), [0.9 * np.exp(0.3j), 0.9 * np.exp(-0.3j)], atol=1e-12)


@pytest.mark.parametrize(("pole", "law"), [(0.6, "kernel"), (0.65, "ident")])
def test_a_drive_far_from_the_model_reaches_its_own_optimum(stw, ctx, pole, law):
    """Issue 42's drive: before the mode, 182 -> 84 against its own 6 in 601 seeks (0.6) and 420 -> 107 (0.65)."""
    H = extra_pole(stw.system, pole)
    drive = Drive(H, stw.band, noise=0.01, seed=101)
    res = adapt_drive(drive, law, ctx, steps=10, evaluation_seeks=0, optimum=False)
    own = independent_min_ks(H, ctx.horizon, ctx.r_max)[0]
    r = res.final.sequence(ctx.window)
    final = lfilter_ks(H, r, r[-1])
    assert final == res.final_ks  # the true loop's k_s, by a second route
    assert final - own <= 1, (res.ks_by_seek, own)
    assert final <= res.start_ks
    assert drive.count == res.physical_seeks <= WORST_SEEKS[0.01]
    if law == "ident":
        assert res.info.get("handover")  # ident's model check fails and hands the drive to kernel


def test_a_step_that_sought_a_mode_counts_every_estimate_of_its_search(stw, ctx, monkeypatch):
    """The update's multiply-adds sum the decays of all the search's estimates, counted here by a spy."""
    import optseek.adapt.kernel_law as kernel_law

    calls = []

    def spy(*args, **kwargs):
        est = estimate_response(*args, **kwargs)
        calls.append((est.evaluations, kwargs.get("tail") is not None, len(args[1])))
        return est

    step = kernel_law.KernelLaw._estimate

    def each_step(self, seeks):
        calls.clear()  # what the last step's estimates cost, alone
        return step(self, seeks)

    monkeypatch.setattr(kernel_law, "estimate_response", spy)
    monkeypatch.setattr(kernel_law.KernelLaw, "_estimate", each_step)
    law = make_law("kernel", ctx)
    drive = Drive(extra_pole(stw.system, 0.6), stw.band, noise=0.01, seed=101, window=ctx.window)
    adapt_drive(drive, law, ctx, steps=3, evaluation_seeks=0, optimum=False)
    assert law.last.tail_den is not None  # the step kept a mode
    n, N = law.last.taps, ctx.window
    last = list(calls)
    assert len(last) > 10  # the plain estimate, the pole search's, the kept one
    decays = sum(c[0] for c in last)
    moded = sum(c[1] for c in last)
    expected = (
        decays * (9 * n**3 + n * n) + N * n * n + 2 * n**3 + moded * (last[0][2] * (2 * N * n + 2 * N) + 2 * n**3)
    )
    assert law.update_cost().multiply_adds == expected
    assert expected > 10 * (law.last.evaluations * (9 * n**3 + n * n))  # far more than one estimate's
