"""Problems as data: the shipped TOML files and user files."""

from __future__ import annotations

import numpy as np
import pytest

import optseek
from optseek.errors import ContinuousTimeError, ImproperSystemError, ProblemFileError


def test_shipped_problems():
    assert set(optseek.list_problems()) >= {"stw", "ieej_hdd"}


def test_stw_fields(stw):
    assert stw.dt == 68e-6 and stw.d_range == (1, 50) and stw.name == "stw"
    assert stw.band == optseek.Band(1.0, 0.05, 0.05)
    assert stw.reference["table1"]["zpetc"]["ts_ms"] == 0.408  # kept for comparison only
    assert len(stw.trajectories()) == 50


def test_user_file_with_num_den_dt(tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text("num = [0.5]\nden = [1.0, -0.5]\ndt = 1e-4\nband = 0.02\nd_range = [1, 4]\n")
    pb = optseek.load_problem(p)
    assert pb.name == "mine" and pb.band.below == pytest.approx(0.02) and pb.d_range == (1, 4)
    np.testing.assert_allclose(pb.system.den, [1.0, -0.5])


def test_asymmetric_band(tmp_path):
    p = tmp_path / "asym.toml"
    p.write_text("num = [0.5]\nden = [1.0, -0.5]\ndt = 1e-4\nband_below = 0.01\nband_above = 0.1\n")
    assert optseek.load_problem(p).band == optseek.Band(1.0, 0.01, 0.1)


@pytest.mark.parametrize(
    ("text", "error", "match"),
    [
        ("num = [1.0]\nden = [1.0, -0.5]\n", ProblemFileError, "dt"),
        ("num = [1.0]\ndt = 1e-3\n", ProblemFileError, "both num and den"),
        ("dt = 1e-3\n", ProblemFileError, "define the system"),
        ("num = [1.0]\nden = [1.0, -0.5]\ndt = 1e-3\nbandd = 0.1\n", ProblemFileError, "unknown keys"),
        ("num = [1.0]\nden = [1.0, -0.5]\ndt = 1e-3\nd_range = [3, 1]\n", ProblemFileError, "d_range"),
        ("num = ['a']\nden = [1.0, -0.5]\ndt = 1e-3\n", ProblemFileError, "numbers"),
        ("num = [1.0\n", ProblemFileError, "TOML"),
        ("num = [1.0, 2.0, 3.0]\nden = [1.0, -0.5]\ndt = 1e-3\n", ImproperSystemError, "improper"),
        ("num = [1.0]\nden = [1.0, -0.5]\ndt = 0\n", ContinuousTimeError, "dt"),
    ],
)
def test_bad_files(tmp_path, text, error, match):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(error, match=match):
        optseek.load_problem(p)


def test_unknown_name_lists_the_choices():
    with pytest.raises(ProblemFileError, match="stw"):
        optseek.load_problem("nope")
    with pytest.raises(ProblemFileError, match="does not exist"):
        optseek.load_problem("missing/file.toml")
