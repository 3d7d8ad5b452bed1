"""Compile the generated C and compare it with the Python model, bit for bit.

:func:`compile_check` writes :func:`~.codegen.emit_c`'s files and the test driver
(:func:`~.codegen.harness_c`) to a directory, compiles them with the system C compiler and
:data:`~.codegen.C_FLAGS` (warnings are errors), and runs two comparisons: a whole seek (the
``y_d`` table through the cascade to its hold) and the cascade on random input words (every
word of the format, overflow included), against :meth:`FixedPointDesign.run` and
:meth:`FixedPointDesign.cascade`.
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, LimitError
from ..results import Result
from .codegen import C_FLAGS, emit_c, harness_c
from .quantized import FixedPointDesign

__all__ = ["COMPILE_TIMEOUT", "CCheck", "compile_check", "compiler"]

#: Seconds a compile or a harness run may take.
COMPILE_TIMEOUT = 120


@dataclass(frozen=True, eq=False)
class CCheck(Result):
    """What the compiled C did against the Python model.

    Attributes
    ----------
    compiler : str
        The compiler run.
    flags : tuple of str
        Its flags.
    seek_samples, random_samples : int
        Samples compared on the seek and on random inputs.
    seek_match, random_match : bool
        Whether every word agreed.
    first_mismatch : int or None
        The first sample that differed: in the seek when it differs, else in the random run
        (``None`` when all agree).
    """

    compiler: str
    flags: tuple[str, ...]
    seek_samples: int
    random_samples: int
    seek_match: bool
    random_match: bool
    first_mismatch: int | None

    @property
    def passed(self) -> bool:
        """Both comparisons agreed bit for bit."""
        return self.seek_match and self.random_match


def compiler() -> str | None:
    """The system C compiler (``cc``, else ``gcc``, else ``clang``), or ``None``.

    Returns
    -------
    str or None
        Its path.
    """
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    return None


def _run(cmd: list[str], stdin: str = "") -> subprocess.CompletedProcess[str]:
    try:
        return subprocess.run(cmd, input=stdin, capture_output=True, text=True, timeout=COMPILE_TIMEOUT, check=False)
    except subprocess.TimeoutExpired as e:
        raise LimitError(f"{cmd[0]} took more than {COMPILE_TIMEOUT} s") from e


def _words(text: str, fmt: str) -> np.ndarray:
    items = text.split()
    if fmt == "f32":
        return np.array([int(x, 16) for x in items], dtype=np.uint32)
    return np.array([int(x) for x in items], dtype=np.int64)


def _bits(words: np.ndarray, fmt: str) -> np.ndarray:
    return np.asarray(words, dtype=np.float32).view(np.uint32) if fmt == "f32" else np.asarray(words, dtype=np.int64)


def compile_check(
    design: FixedPointDesign, directory: str | Path, *, name: str = "optseek_ff", samples: int = 10_000, seed: int = 0
) -> CCheck:
    """Write, compile and run the C of ``design`` in ``directory``; compare with the Python model.

    Parameters
    ----------
    design : FixedPointDesign
        The quantized design.
    directory : str or Path
        Where the files and the executable go (created if missing).
    name : str
        The C prefix.
    samples : int
        Random input words compared (the seek is compared to its hold and 100 samples past it).
    seed : int
        The random words' seed.

    Returns
    -------
    CCheck

    Raises
    ------
    InputError
        When no C compiler is found, or the code does not compile cleanly (the compiler's message
        is in the error).
    """
    cc = compiler()
    if cc is None:
        raise InputError("no C compiler (cc, gcc or clang) on PATH: install one to compile and check the C")
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    for fname, text in emit_c(design, name).items():
        (out / fname).write_text(text)
    (out / "harness.c").write_text(harness_c(design, name))
    exe = out / f"{name}_harness"
    built = _run([cc, *C_FLAGS, "-o", str(exe), str(out / f"{name}.c"), str(out / "harness.c")])
    if built.returncode != 0:
        raise InputError(f"the generated C does not compile cleanly with {' '.join(C_FLAGS)}:\n{built.stderr[-4000:]}")
    n = int(design.hold_at or 0) + 100
    ref, _ = design.run(n)
    got = _words(_run([str(exe)], f"seek {n}\n").stdout, design.format)
    seek_ok = got.shape == (n,) and np.array_equal(got, _bits(ref, design.format))
    rng = np.random.default_rng(seed)
    xs: np.ndarray
    if design.format == "f32":
        xs = rng.uniform(-1.0, 1.0, samples).astype(np.float32)
        text = " ".join(f"{v:08x}" for v in xs.view(np.uint32))
    else:
        xs = rng.integers(-(2 ** (design.bits - 1)), 2 ** (design.bits - 1), samples)
        text = " ".join(map(str, xs))
    ref2, _, _ = design.cascade(xs)
    got2 = _words(_run([str(exe)], f"cascade {samples}\n{text}\n").stdout, design.format)
    rand_ok = got2.shape == (samples,) and np.array_equal(got2, _bits(ref2, design.format))
    first = None  # the seek's first differing sample, else the random run's
    for ok, a, b in ((seek_ok, got, _bits(ref, design.format)), (rand_ok, got2, _bits(ref2, design.format))):
        if not ok:
            m = min(a.size, b.size)
            diff = np.flatnonzero(a[:m] != b[:m])
            first = int(diff[0]) if diff.size else m
            break
    return CCheck(cc, C_FLAGS, n, samples, bool(seek_ok), bool(rand_ok), first)
