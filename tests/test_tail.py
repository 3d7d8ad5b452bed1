"""The infinite-future part of the settle metric, checked against brute-force simulation.

Expected values come from ``scipy.signal.lfilter`` run for tens of thousands of
samples, a route that shares no code with optseek's window-and-certificate
logic.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as sig

import optseek
from optseek.inverses.base import passthrough
from optseek.settle import Band, certify_tail

STEP = optseek.Trajectory(np.array([0.0, 1.0]))
#: Brute-force length: every deviation below has decayed by many orders of magnitude by then.
BRUTE = 40_000


def late_bump(rho: float = 0.985, peak: float = 0.1) -> optseek.System:
    """``H = 0.5/(z-0.5) + a z^2 (z-1)/(z-rho)^4``: settled by k = 5, then a slow bump to ``peak`` near k = 300.

    The slow part has zero DC gain, so ``H(1) = 1``; its step response grows like
    ``k^3 rho^k`` and is still inside the band when optseek's first window ends.
    """
    sd = np.real(np.poly([rho - 0.006, rho - 0.002, rho + 0.002, rho + 0.005]))  # distinct poles

    def make(a: float) -> tuple[np.ndarray, np.ndarray]:
        sn = a * np.polymul([1.0, -1.0], [1.0, 0.0, 0.0])
        return np.polyadd(np.polymul([0.5], sd), np.polymul(sn, [1.0, -0.5])), np.polymul([1.0, -0.5], sd)

    u = np.ones(BRUTE)
    u[0] = 0.0
    num, den = make(1.0)
    a = peak / np.max(np.abs(sig.lfilter(num, den, u)[30:] - 1.0))  # equal degrees: no delay to pad
    return optseek.System(*make(a), 1.0)


def lfilter_z(H: optseek.System, u: np.ndarray) -> np.ndarray:
    """``y = H u`` for ``H`` in descending powers of z (scipy's lfilter reads z^-1: pad the delay)."""
    b = np.concatenate([np.zeros(len(H.den) - len(H.num)), H.num])
    return sig.lfilter(b, H.den, u)


def brute_ks(H: optseek.System, r: np.ndarray, band: Band, k_first: int) -> int:
    """Settle time by filtering ``r`` (held at its last value) for BRUTE samples."""
    y = lfilter_z(H, np.concatenate([r, np.full(BRUTE - r.size, r[-1])]))
    out = np.nonzero(~band.inside(y))[0]
    return int(out[-1] + 1 - k_first)


# Four clustered slow poles make scipy's Lyapunov solve (inside the balancing) warn about conditioning;
# the answer is checked against brute force below, which is the point of the test.
@pytest.mark.filterwarnings("ignore::scipy.linalg.LinAlgWarning")
def test_output_inside_at_the_window_end_that_leaves_later():
    H = late_bump()
    band = Band.fraction(0.05)
    u = np.ones(BRUTE)
    u[0] = 0.0
    y = lfilter_z(H, u)
    # The premise: inside the band from k = 5 to well past the first window, out again later.
    assert band.inside(y[6:80]).all()
    expected = brute_ks(H, np.array([0.0, 1.0]), band, k_first=1)
    assert expected > 300  # far past the first window (last change + 64 samples)
    res = optseek.simulate(H, passthrough(H), STEP, band=band)
    assert res.ks == expected
    assert res.certificate.holds


def rotation_like(s: float, rho: float, theta: float) -> np.ndarray:
    """``rho`` times a rotation by ``theta`` seen through ``diag(1, s)``: ``||C A^j||`` swings by ``s``."""
    c, d = np.cos(theta), np.sin(theta)
    return rho * np.array([[c, -s * d], [d / s, c]])


@pytest.mark.parametrize(
    ("s", "rho", "theta", "scale"),
    [(50.0, 0.995, 0.05, 2e-3), (200.0, 0.99, 0.02, 1e-3), (20.0, 0.998, 0.2, 4e-3), (100.0, 0.997, 0.01, 1e-3)],
)
def test_tail_certificate_finds_the_last_exit_of_a_non_normal_tail(s, rho, theta, scale):
    """The bound must cover the maximum over the whole future, not one sample: ``||C A^j||`` is not monotone."""
    A = rotation_like(s, rho, theta)
    C = np.array([[1.0, 0.0]])
    e = np.array([0.0, scale])  # starts small in y, swings through the first coordinate later
    band = Band.fraction(0.05)
    cert = certify_tail(A, C, e, np.zeros(2), 1.0, band, start=0)
    dev = np.empty(BRUTE)
    x = e.copy()
    for j in range(BRUTE):
        dev[j] = C[0] @ x
        x = A @ x
    out = np.nonzero(np.abs(dev) > 0.05 + 1e-12)[0]
    assert out.size, "premise: the tail leaves the band"
    assert cert.exit_at == int(out[-1])
    assert cert.horizon > out[-1]
    # The reported bound covers everything after the evaluated horizon.
    assert np.max(np.abs(dev[cert.horizon :])) <= cert.bound


def test_transient_growth_loop_against_brute_force():
    """A non-normal stable loop whose step response swings out long after it first enters the band."""
    A = rotation_like(80.0, 0.996, 0.03)
    # Closed loop with these poles plus a fast one; zeros chosen so the slow mode is excited weakly.
    poles = np.concatenate([np.linalg.eigvals(A), [0.3]])
    den = np.real(np.poly(poles))
    num = np.real(np.poly([0.9, -0.2]))
    H = optseek.System(num, den, 1.0).normalized()
    band = Band.fraction(0.05)
    expected = brute_ks(H, np.array([0.0, 1.0]), band, k_first=1)
    res = optseek.simulate(H, passthrough(H), STEP, band=band)
    assert res.ks == expected


@pytest.mark.parametrize(("a", "e"), [(0.9, 0.2), (0.9, 1.0), (-0.8, 0.5), (0.99, -0.3)])
def test_first_order_tail_exit_is_the_brute_force_one(a, e):
    """One mode: the deviation e a^j leaves the band until |e| |a|^j <= margin, counted sample by sample."""
    band = Band.fraction(0.05)
    cert = certify_tail(np.array([[a]]), np.array([[1.0]]), np.array([e]), np.zeros(1), 1.0, band, start=100)
    j = np.arange(5000)
    out = np.nonzero(np.abs(e * a**j) > 0.05 + 1e-12)[0]
    assert cert.exit_at == 100 + int(out[-1])
    assert cert.horizon > out[-1] and cert.bound <= cert.margin  # what follows the horizon is covered


@pytest.mark.parametrize("seed", range(8))
def test_tail_horizons_bounds_hold_by_brute_force(seed):
    """Both bounds of tail_horizons (state norm x envelope; propagated state x sup) against the recursion."""
    from optseek.settle import tail_horizons

    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    # A stable, strongly non-normal A: slow modes behind a large coupling.
    T = rng.normal(size=(n, n)) * np.logspace(0, 2, n)
    lam = rng.uniform(0.6, 0.995, n)
    A = T @ np.diag(lam) @ np.linalg.inv(T)
    C = rng.normal(size=n)
    E = rng.normal(size=(n, 5)) * np.logspace(-4, 0, 5)  # cases from barely to strongly excited
    margin = np.full(5, 0.05)
    fits, h, bound, rows = tail_horizons(A, C, E, margin)
    for c in range(5):
        if not fits[c]:
            continue
        x = np.linalg.matrix_power(A, int(h[c])) @ E[:, c]
        worst = 0.0
        for _ in range(20_000):
            worst = max(worst, abs(float(C @ x)))
            x = A @ x
        assert worst <= bound[c] <= margin[c]
        np.testing.assert_allclose(
            rows[: h[c]] @ E[:, c],
            [C @ np.linalg.matrix_power(A, i) @ E[:, c] for i in range(h[c])],
            rtol=1e-6,
            atol=1e-9,
        )


@pytest.mark.parametrize("seed", range(6))
def test_a_contraction_is_certified_from_its_output_map_norm_and_by_brute_force(seed):
    """certify_tail's shortcut for ``||A|| <= 1``: ``|y - y_ss| <= ||e|| ||C||``, with ``C`` large and ``e`` small.

    The deviation ``e`` is scaled so that ``||e||`` fits the margin while ``||e|| ||C||`` may not: the
    certificate must then look at the samples (and find an exit where brute force finds one).
    """
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 6))
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    A = Q @ np.diag(rng.uniform(0.3, 0.97, n)) @ Q.T  # symmetric, ||A||_2 < 1
    C = rng.normal(size=(1, n)) * 40.0
    band = Band.fraction(0.05)
    for scale in (1e-5, 1e-3, 3e-3, 1e-2):
        e = rng.normal(size=n)
        e *= scale / np.linalg.norm(e)
        cert = certify_tail(A, C, e, np.zeros(n), 1.0, band, start=10)
        dev, x = [], e.copy()
        for _ in range(3000):
            dev.append(float(C[0] @ x))
            x = A @ x
        out = np.nonzero(np.abs(dev) > 0.05)[0]
        if out.size:
            assert not cert.holds and cert.exit_at == 10 + int(out[-1])
        elif cert.holds:
            assert np.max(np.abs(dev[cert.horizon :])) <= cert.bound <= cert.margin
        if cert.horizon == 0 and cert.holds:  # the shortcut: its bound is the norm bound
            assert cert.bound >= np.linalg.norm(e) * np.linalg.norm(C)


def test_a_small_deviation_through_a_large_output_map_leaves_the_band():
    """``||e|| = 1e-3`` is well inside a margin of 0.05, but ``C e = 0.1`` is not: the first sample is out."""
    A = 0.5 * np.eye(2)
    cert = certify_tail(A, np.array([[100.0, 0.0]]), np.array([1e-3, 0.0]), np.zeros(2), 1.0, Band.fraction(0.05), 7)
    assert not cert.holds
    assert cert.exit_at == 7
