"""FFCLI, FFPI and FFMPI (Section III) on the IEEJ HDD loop, and the loop itself."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import optseek
from optseek import inverses as inv
from optseek.errors import InverseError

from .strategies import stable_nmp_systems


def test_compensator_stabilizes_with_margins(hdd):
    m = optseek.margins(hdd.loop)
    assert m.phase_margin_deg > 40 and m.gain_margin_db > 6 and m.peak_sensitivity_db < 6.5
    assert hdd.system.is_stable


@pytest.mark.parametrize("method", ["zpetc", "zero_order"])
def test_fig9_ffpi_excites_the_loop_and_ffmpi_matches_ffcli(hdd, method):
    f = inv.METHODS[method]
    yd = optseek.bang_bang(1)
    cli = optseek.simulate(hdd.loop, f(hdd.system), yd, architecture="ffcli")
    pi = optseek.simulate(hdd.loop, f(hdd.loop.plant), yd, architecture="ffpi")
    mpi = optseek.simulate(hdd.loop, f(hdd.loop.plant), yd, architecture="ffmpi")
    assert pi.ks > cli.ks + 10  # the closed-loop mode rings in FFPI (eq. 9)
    assert mpi.ks == cli.ks
    n = min(cli.y.size, mpi.y.size)
    np.testing.assert_allclose(mpi.y[:n], cli.y[:n], atol=1e-8)  # eq. (20): same y/y_d


@settings(max_examples=6)
@given(st.integers(1, 30))
def test_ffmpi_equals_ffcli_for_any_d(hdd, d):
    yd = optseek.bang_bang(d)
    a = optseek.simulate(hdd.loop, inv.zmetc(hdd.system), yd, architecture="ffcli")
    b = optseek.simulate(hdd.loop, inv.zmetc(hdd.loop.plant), yd, architecture="ffmpi")
    n = min(a.y.size, b.y.size)
    np.testing.assert_allclose(a.y[:n], b.y[:n], atol=1e-8)


def test_ffpi_needs_a_loop(stw):
    with pytest.raises(InverseError, match="needs a Loop"):
        optseek.simulate(stw.system, inv.zpetc(stw.system), optseek.bang_bang(2), architecture="ffpi")


def test_ffpi_refuses_preloaded_inverses(hdd):
    with pytest.raises(InverseError, match="LTI plant inverse"):
        optseek.simulate(hdd.loop, inv.x0_zero(hdd.loop.plant), optseek.bang_bang(2), architecture="ffpi")


def test_unknown_architecture(stw):
    with pytest.raises(InverseError, match="unknown architecture"):
        optseek.simulate(stw.system, inv.zpetc(stw.system), optseek.bang_bang(2), architecture="ff")


def test_an_inverse_of_another_system_is_refused(stw, hdd):
    with pytest.raises(InverseError, match="designed for"):
        optseek.simulate(hdd.loop, inv.zpetc(hdd.system), optseek.bang_bang(2), architecture="ffpi")
    with pytest.raises(InverseError, match="designed for"):
        optseek.simulate(stw.system, inv.zpetc(hdd.system), optseek.bang_bang(2))


@st.composite
def small_gain_loops(draw):
    """A stable NMP plant closed by a static gain small enough for stability (small-gain theorem)."""
    H = draw(stable_nmp_systems())
    z = np.exp(1j * np.linspace(0, np.pi, 2048))
    peak = float(np.max(np.abs(np.polyval(H.num, z) / np.polyval(H.den, z))))
    k = draw(st.floats(0.1, 0.9)) / peak
    return optseek.Loop(H, optseek.System([k], [1.0], H.dt))


@given(small_gain_loops())
def test_ffmpi_equals_ffcli_over_random_loops(loop):
    yd = optseek.bang_bang(3)
    for method in ("zero_order", "zpetc", "zmetc"):
        f = inv.METHODS[method]
        a = optseek.simulate(loop, f(loop.closed_loop), yd, architecture="ffcli")
        b = optseek.simulate(loop, f(loop.plant), yd, architecture="ffmpi")
        n = min(a.y.size, b.y.size)
        np.testing.assert_allclose(a.y[:n], b.y[:n], atol=1e-8)
        assert a.ks == b.ks
