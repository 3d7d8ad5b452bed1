"""Shared fixtures: the paper's model and a deterministic hypothesis profile."""

from __future__ import annotations

import os
import sys

# One BLAS thread per pytest-xdist worker: OpenBLAS starts a thread per core in each process, and two
# workers on two cores then fight over them (the two far-drive tests of tests/adapt/test_tail.py took
# 37 s and 36 s side by side, 4.4 s and 18 s with one thread each).  Set before numpy loads.
if os.environ.get("PYTEST_XDIST_WORKER") and "numpy" not in sys.modules:
    for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

import warnings

import pytest
from hypothesis import HealthCheck, settings

import optseek

# Deterministic: the same examples on every run and machine, no deadline on a shared box.
settings.register_profile(
    "optseek", derandomize=True, max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("optseek")


@pytest.fixture(scope="session")
def stw() -> optseek.Problem:
    """The STW closed loop of eq. (21), DC-normalized (the reproduction's default)."""
    return optseek.load_problem("stw")


@pytest.fixture(scope="session")
def stw_raw() -> optseek.Problem:
    """The STW closed loop with the printed coefficients (DC gain 0.9838)."""
    return optseek.load_problem("stw", normalize_dc=False)


@pytest.fixture(scope="session")
def hdd() -> optseek.Problem:
    """The IEEJ HDD benchmark loop with optseek's compensator."""
    return optseek.load_problem("ieej_hdd")


@pytest.fixture(autouse=True)
def _no_unbounded_noise():
    # Method 1 warns by design; tests that care assert the warning explicitly.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optseek.UnboundedInputWarning)
        yield


@pytest.fixture(scope="session")
def planted(stw):
    """An input that settles its five design gains (0.85, 0.95, 1, 1.05, 1.15) in 6 samples and a gain near 1.096
    in about 32: a cliff between two members (the robust program without r_max on a sparse design set)."""
    from optseek.inverses.base import sequence_input
    from optseek.population import loop_gain
    from optseek.programs import min_settle_time

    design = [loop_gain(stw.system, k) for k in (0.85, 0.95, 1.05, 1.15)]
    res = min_settle_time(stw.system, plants=design, horizon=200, sensitivity_gains=None)
    return sequence_input(stw.system, res.r, r_final=res.r_ss), res
