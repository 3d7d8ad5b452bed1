"""Fixtures of the embedded tests: the designs the issue exports."""

from __future__ import annotations

from pathlib import Path

import pytest

from optseek.adapt.laws import start_design
from optseek.designs import load_design

#: The repository's shipped designs.
DESIGNS = Path(__file__).resolve().parents[2] / "problems" / "designs"
#: The line that installs the reference the bit-exact tests compare with.
CMSIS_INSTALL = "pip install 'optseek[embedded]' (CMSIS-DSP's Python API, cmsisdsp)"


@pytest.fixture(scope="session")
def zero_order(stw):
    """Method 9 (the zero-order series) of the STW loop at its best d: the paper's cheap inverse."""
    return start_design(stw)


@pytest.fixture(scope="session")
def hdd_order21(hdd):
    """The shipped order-21 robust filter of the ieej_hdd resonance population."""
    return load_design(DESIGNS / "hdd-resonance-order21.json", hdd)


@pytest.fixture(scope="session")
def hdd_input(hdd):
    """The shipped robust input table of the ieej_hdd resonance population."""
    return load_design(DESIGNS / "hdd-resonance-robust-input.json", hdd)


@pytest.fixture(scope="session")
def cmsis():
    """CMSIS-DSP's Python API, or a skip that says how to install it."""
    return pytest.importorskip("cmsisdsp", reason=f"the bit-exact reference is not installed: {CMSIS_INSTALL}")
