"""The generated C compiled with warnings as errors, and compared with the Python model bit for bit."""

from __future__ import annotations

import pytest

from optseek.embedded import C_FLAGS, compile_check, compiler, emit_c, quantize
from optseek.errors import InputError

needs_cc = pytest.mark.skipif(compiler() is None, reason="no C compiler (cc, gcc or clang) on PATH: install one")

#: Every design the issue exports, in the formats and structures it runs.
EXPORTS = [
    ("zero_order", "q15", "sos"),
    ("zero_order", "q31", "sos"),
    ("zero_order", "q31", "sos32x64"),
    ("zero_order", "f32", "sos"),
    ("zero_order", "q15", "fir"),
    ("hdd_order21", "q31", "sos"),
    ("hdd_order21", "q31", "sos32x64"),
    ("hdd_order21", "q15", "sos"),
    ("hdd_input", "q31", "fir"),
    ("hdd_input", "f32", "fir"),
]


@needs_cc
@pytest.mark.parametrize(("which", "fmt", "structure"), EXPORTS)
def test_the_c_is_the_model_bit_for_bit(request, tmp_path, which, fmt, structure):
    """A whole seek to its hold and 10,000 random words through the cascade (overflow included)."""
    design = request.getfixturevalue(which)
    src = design.inverse if which == "hdd_input" else design
    q = quantize(src, format=fmt, structure=structure, d=getattr(design, "d", None))
    chk = compile_check(q, tmp_path, samples=10_000)
    assert chk.flags == C_FLAGS and "-Werror" in chk.flags
    assert chk.seek_match and chk.random_match and chk.passed, f"first mismatch at {chk.first_mismatch}"


@needs_cc
def test_an_off_by_one_in_the_state_update_is_caught(zero_order, tmp_path, monkeypatch):
    """The planted defect: x[n-2] takes the new input instead of x[n-1]; the comparison must fail."""
    import optseek.embedded.codegen as codegen

    good = codegen._cascade_body

    def shifted(*args):
        return good(*args).replace("s->x2[i] = s->x1[i]; s->x1[i] = x;", "s->x2[i] = x; s->x1[i] = x;")

    monkeypatch.setattr(codegen, "_cascade_body", shifted)
    chk = compile_check(quantize(zero_order, format="q31"), tmp_path, samples=500)
    assert not chk.passed and chk.first_mismatch is not None


def test_the_files_name_the_design_and_its_numbers(zero_order):
    q = quantize(zero_order, format="q15")
    files = emit_c(q, "ff")
    assert set(files) == {"ff.h", "ff.c"}
    h = files["ff.h"]
    for text in ("FF_SECTIONS 4", f"FF_KP {q.kp}", f"FF_HOLD_AT {q.hold_at}u", "FF_R_SS", "ff_step", "ff_seek"):
        assert text in h
    assert "#include" in files["ff.c"] and "int16_t" in h


@pytest.mark.parametrize("name", ["9lives", "a-b", "x" * 60])
def test_a_name_that_is_not_a_c_identifier_is_refused(zero_order, name):
    with pytest.raises(InputError, match="C name"):
        emit_c(quantize(zero_order, format="q31"), name)


def test_no_c_for_a_generic_word_length(zero_order):
    with pytest.raises(InputError, match="q15, q31 and f32"):
        emit_c(quantize(zero_order, format="q20"))
