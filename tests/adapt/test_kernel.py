"""Kernel-based identification of a drive's deviation from its nominal response (issue 31, in progress)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

import optseek
from optseek.adapt.kernel import (
    DECAY_OPTIONS,
    WARM_STEP,
    _parabola_step,
    _toeplitz,
    estimate_response,
    kernel_matrix,
)
from optseek.adapt.kernel_likelihood import _neg_log_likelihood
from optseek.adapt.kernel_prior import _factor
from optseek.errors import InputError
from optseek.lti import filter_tf
from optseek.population import loop_gain

N = 300


def seeks_of(true: optseek.System, count: int, sigma: float, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """Steps with a decaying kick of random sign (an excitation a seek's input has), with white noise."""
    rng = np.random.default_rng(seed)
    k = np.arange(N)
    out = []
    for _ in range(count):
        r = (k >= 3) * (1.0 + 0.3 * np.sign(rng.normal()) * np.exp(-k / 5.0))
        out.append((r, filter_tf(true.num, true.den, r) + sigma * rng.normal(size=N)))
    return out


def true_deviation(true: optseek.System, nominal: optseek.System, taps: int) -> np.ndarray:
    imp = np.zeros(taps)
    imp[0] = 1.0
    return filter_tf(true.num, true.den, imp) - filter_tf(nominal.num, nominal.den, imp)


@pytest.mark.parametrize("kernel", ["tc", "dc"])
@pytest.mark.parametrize("gain", [0.75, 1.25])
def test_a_drive_off_the_model_is_recovered_with_its_noise_level(stw, kernel, gain):
    """Gains outside the declared +-15 %: the deviation is found to a tenth of its size, sigma to 10 %."""
    H = stw.system
    true = loop_gain(H, gain)
    est = estimate_response(H, seeks_of(true, 10, 0.01), taps=80, kernel=kernel)
    d = true_deviation(true, H, 80)
    assert np.linalg.norm(est.deviation - d) <= 0.1 * np.linalg.norm(d)
    assert est.hyper["sigma"] == pytest.approx(0.01, rel=0.1)


def test_the_posterior_narrows_with_more_seeks(stw):
    H = stw.system
    true = loop_gain(H, 1.2)
    few = estimate_response(H, seeks_of(true, 2, 0.01), taps=60)
    many = estimate_response(H, seeks_of(true, 20, 0.01), taps=60)
    assert np.trace(many.covariance) < 0.5 * np.trace(few.covariance)


def test_the_nominal_drive_has_a_deviation_within_its_uncertainty(stw):
    H = stw.system
    est = estimate_response(H, seeks_of(H, 10, 0.01), taps=60)
    assert np.max(np.abs(est.deviation) - 3.0 * est.std) <= 0.0


def test_the_small_likelihood_is_the_full_one(stw):
    """The n-dimensional marginal likelihood against the N-dimensional Gaussian density, computed directly."""
    rng = np.random.default_rng(3)
    n, Ns = 12, 40
    r = rng.normal(size=Ns)
    z = rng.normal(size=Ns)
    Phi = _toeplitz(r, n)
    lam, sigma2, beta = 0.3, 0.05, 0.8
    L = _factor("tc", n, beta, 0.0)
    val, _ = _neg_log_likelihood(lam, sigma2, L, Phi.T @ Phi, Phi.T @ z, float(z @ z), Ns)
    Sigma = sigma2 * np.eye(Ns) + lam * Phi @ (L @ L.T) @ Phi.T
    c = sla.cho_factor(Sigma)
    direct = 0.5 * (2 * np.sum(np.log(np.diag(c[0]))) + z @ sla.cho_solve(c, z))
    assert val == pytest.approx(direct, rel=1e-9)


@pytest.mark.parametrize(
    ("kind", "beta", "rho"), [("tc", 0.5, 0.0), ("tc", 0.9, 0.0), ("tc", 0.9999, 0.0), ("dc", 0.9, 0.6)]
)
def test_the_factor_is_a_square_root_of_the_kernel(kind, beta, rho):
    """``L L' = K``: exactly for TC (its closed-form factor, no jitter), to the jitter for DC."""
    K = kernel_matrix(kind, 40, beta, rho)
    L = _factor(kind, 40, beta, rho)
    np.testing.assert_allclose(L @ L.T, K, rtol=0, atol=1e-9 if kind == "dc" else 1e-14)


def test_the_kernels_are_positive_semidefinite():
    for kind, rho in (("tc", 0.0), ("dc", 0.9), ("dc", -0.5)):
        K = kernel_matrix(kind, 50, 0.9, rho)
        assert np.allclose(K, K.T)
        assert np.linalg.eigvalsh(K).min() >= -1e-12


@pytest.mark.parametrize(
    ("seeks", "kw", "match"),
    [
        ([], {}, "at least one seek"),
        ([(np.ones(5), np.ones(4))], {}, "same length"),
        ([(np.ones(5), np.full(5, np.nan))], {}, "finite"),
        ([(np.ones(50), np.ones(50))], {"taps": 0}, "taps"),
        ([(np.ones(50), np.ones(50))], {"kernel": "rbf"}, "kernel"),
        ([(np.ones(20), np.ones(20))], {"taps": 30}, "cannot estimate"),
        ([(np.ones(50), np.ones(50), 0)], {}, "count"),
        ([(np.ones(50), np.ones(50), 1.5)], {}, "count"),
    ],
)
def test_bad_input_gets_a_clear_error(stw, seeks, kw, match):
    with pytest.raises(InputError, match=match):
        estimate_response(stw.system, seeks, **kw)


def test_a_mean_of_n_seeks_weighs_as_n_seeks_and_the_cache_changes_nothing(stw):
    """``(r, mean, n)`` is the pooled ``(sqrt(n) r, sqrt(n) mean)``; cached products give the same estimate."""
    true = loop_gain(stw.system, 1.2)
    (r0, _), (r1, y1) = seeks_of(true, 2, 0.01, seed=3)
    rng = np.random.default_rng(4)
    mean0 = np.mean([filter_tf(true.num, true.den, r0) + 0.01 * rng.normal(size=N) for _ in range(4)], axis=0)
    designs = [(r0, mean0, 4), (r1, y1, 1)]  # four seeks of one input, one of another
    pooled = [(np.sqrt(n) * r, np.sqrt(n) * m) for r, m, n in designs]
    cache: dict = {}
    ref = estimate_response(stw.system, pooled, taps=40)
    for _ in range(2):  # the second call reads every product from the cache
        est = estimate_response(stw.system, designs, taps=40, cache=cache)
        np.testing.assert_allclose(est.deviation, ref.deviation, rtol=1e-7, atol=1e-9)
        assert est.hyper == pytest.approx(ref.hyper, rel=1e-6)
    assert len(cache) == 2


def _nll(est, seeks, kernel):
    """``-log p(z)`` at ``est``'s hyperparameters, by the n-dimensional formula from the raw seeks."""
    n = est.taps
    G, b, zz, N = np.zeros((n, n)), np.zeros(n), 0.0, 0
    for r, y in seeks:
        z = y - filter_tf(est.nominal.num, est.nominal.den, r)
        Phi = _toeplitz(r, n)
        G, b, zz, N = G + Phi.T @ Phi, b + Phi.T @ z, zz + float(z @ z), N + z.size
    h = est.hyper
    L = _factor(kernel, n, h["beta"], h.get("rho", 0.0))
    return _neg_log_likelihood(h["lambda"], h["sigma"] ** 2, L, G, b, zz, N)[0]


@pytest.mark.parametrize("kernel", ["tc", "dc"])
def test_the_hyperparameters_are_a_maximum_of_the_likelihood(stw, kernel):
    """Moving any hyperparameter by 5 % lowers the marginal likelihood: the profiled search ends at a maximum."""
    seeks = seeks_of(loop_gain(stw.system, 1.2), 3, 0.01)
    est = estimate_response(stw.system, seeks, taps=60, kernel=kernel)
    best = _nll(est, seeks, kernel)
    assert best == pytest.approx(-est.log_likelihood - 0.5 * est.samples * np.log(2 * np.pi), rel=1e-9)
    for name in est.hyper:
        for f in (0.95, 1.05):
            h = dict(est.hyper)
            h[name] = min(h[name] * f, 0.99989) if name == "beta" else h[name] * f
            moved = type(est)(est.nominal, est.deviation, est.covariance, est.kernel, h, 0.0, est.samples)
            assert _nll(moved, seeks, kernel) >= best - 1e-9 * abs(best), (name, f)


def test_a_warm_start_finds_the_cold_maximum(stw):
    seeks = seeks_of(loop_gain(stw.system, 0.8), 3, 0.01)
    cold = estimate_response(stw.system, seeks, taps=60)
    warm = estimate_response(stw.system, seeks, taps=60, start=dict(cold.hyper, beta=cold.hyper["beta"] * 0.99))
    assert warm.log_likelihood == pytest.approx(cold.log_likelihood, abs=1e-3)
    np.testing.assert_allclose(warm.deviation, cold.deviation, atol=1e-3 * np.max(np.abs(cold.deviation)))


@pytest.mark.parametrize("which", ["gain 0.75", "gain 1.25", "extra pole 0.3"])
@pytest.mark.parametrize("seed", [0, 1])
def test_the_true_response_lies_within_the_posterior(stw, which, seed):
    """Off-model drives: the squared error of the deviation within twice the posterior's total variance.

    Under the posterior, ``E ||d_hat - d||^2 = trace(Cov)``; measured over these drives and seeds the ratio is
    0.5 - 0.95, so a factor 2 is the sampling room.  (Tap by tap the posterior is overconfident near the
    last taps, where the deviation beyond them is not modelled: noticed, and left to the docs.)
    """
    from optseek.extra_pole import extra_pole

    H = stw.system
    true = {"gain 0.75": loop_gain(H, 0.75), "gain 1.25": loop_gain(H, 1.25), "extra pole 0.3": extra_pole(H, 0.3)}[
        which
    ]
    est = estimate_response(H, seeks_of(true, 10, 0.01, seed=seed), taps=80)
    e = est.deviation - true_deviation(true, H, 80)
    assert float(e @ e) <= 2.0 * float(np.trace(est.covariance))


@pytest.mark.parametrize("vertex", [-0.04, 0.0, 0.03, 0.049])
def test_the_warm_step_lands_on_a_quadratics_vertex(vertex):
    """Three points a step apart and one parabola: the vertex of a quadratic, in four evaluations."""
    calls = []

    def f(t):
        calls.append(t)
        return 2.0 * (t - vertex) ** 2 + 1.0

    t = _parabola_step(f, 0.0, -10.0, 10.0)
    assert t == pytest.approx(vertex, abs=1e-12)
    assert len(calls) == 4


def test_the_warm_step_hands_back_a_minimum_beyond_its_step():
    """A minimum outside ``t0 +- WARM_STEP``: ``None`` (the caller's bracket search takes over), as at an edge."""
    assert _parabola_step(lambda t: (t - 5 * WARM_STEP) ** 2, 0.0, -10.0, 10.0) is None
    assert _parabola_step(lambda t: t**2, 0.0, -WARM_STEP / 2, 10.0) is None


@pytest.mark.parametrize(("offset", "parabola"), [(0.04, True), (np.log(2.0), False)])
def test_a_warm_start_lands_on_the_cold_decay(stw, offset, parabola):
    """From a decay whose ``log(1 - beta)`` is ``offset`` off, the warm search ends where the cold one did.

    Within the parabola's step it takes four likelihood evaluations; beyond it, the bracket search.
    """
    seeks = seeks_of(loop_gain(stw.system, 0.8), 3, 0.01)
    cold = estimate_response(stw.system, seeks, taps=60)
    t_cold = np.log1p(-cold.hyper["beta"])
    warm = estimate_response(stw.system, seeks, taps=60, start=dict(cold.hyper, beta=-np.expm1(t_cold + offset)))
    assert abs(np.log1p(-warm.hyper["beta"]) - t_cold) <= 2 * DECAY_OPTIONS["xatol"]
    assert (warm.evaluations <= 4) == parabola


@pytest.mark.parametrize("kernel", ["tc", "dc"])
def test_the_posterior_is_the_textbook_gaussian_one(stw, kernel):
    """Mean, covariance, std and predicted std against the Gaussian posterior written out here.

    With ``K = lambda K_beta`` and noise ``sigma^2``: ``C = K - K Phi' (Phi K Phi' + sigma^2 I)^-1 Phi K`` and
    ``m = K Phi' (Phi K Phi' + sigma^2 I)^-1 z``, by ``solve`` at the estimate's own hyperparameters (the
    eigenbasis route of the module is not used). The covariance's sigma^2 factor and the std's square root
    are each a line of it.
    """
    true = loop_gain(stw.system, 1.2)
    taps = 25
    data = seeks_of(true, 2, 0.02, seed=4)
    est = estimate_response(stw.system, data, taps=taps, kernel=kernel)
    h = est.hyper
    K = h["lambda"] * kernel_matrix(kernel, taps, h["beta"], h.get("rho", 0.0))
    Phi = np.vstack([_toeplitz(r, taps) for r, _ in data])
    z = np.concatenate([y - filter_tf(stw.system.num, stw.system.den, r) for r, y in data])
    S = Phi @ K @ Phi.T + h["sigma"] ** 2 * np.eye(Phi.shape[0])
    C = K - K @ Phi.T @ np.linalg.solve(S, Phi @ K)
    m = K @ Phi.T @ np.linalg.solve(S, z)
    scale = float(np.max(np.abs(np.diag(C))))
    np.testing.assert_allclose(est.covariance, C, rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(est.deviation, m, rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(est.std, np.sqrt(np.diag(C)), rtol=1e-4)
    r = data[0][0]
    mean, sd = est.predict(r)
    P = _toeplitz(r, taps)
    np.testing.assert_allclose(sd, np.sqrt(np.maximum(np.diag(P @ C @ P.T), 0.0)), rtol=1e-4, atol=1e-12)
    np.testing.assert_allclose(mean, filter_tf(stw.system.num, stw.system.den, r) + P @ m, rtol=1e-6, atol=1e-9)
