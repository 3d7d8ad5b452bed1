"""Discrete SISO systems and their factorization (paper eqs. 7, 10-15).

:class:`System` is the one LTI object of optseek: a transfer function
``num(z)/den(z)`` with a sample time.  :func:`as_system` turns what users
already have (python-control, scipy, arrays) into one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, TypeAlias, Union

import numpy as np

from .errors import (
    ContinuousTimeError,
    ImproperSystemError,
    InvalidSystemError,
    NonFiniteError,
    NotSISOError,
    UnitCircleZeroError,
    UnstableSystemError,
)
from .lti import StateSpace, filter_tf, markov, poly_from_roots, poly_roots, poly_trim, realize

if TYPE_CHECKING:
    import control
    import scipy.signal

__all__ = [
    "COEFF_RANGE",
    "DC_GAIN_RANGE",
    "REALIZATION_RTOL",
    "STABILITY_TOL",
    "UNIT_CIRCLE_TOL",
    "Factorization",
    "System",
    "SystemLike",
    "as_system",
]

#: What a function that takes a model accepts: a :class:`System`, a python-control
#: ``TransferFunction``/``StateSpace``, a SciPy ``dlti``, or a ``(num, den)``/``(num, den, dt)``
#: tuple (:func:`as_system` turns each into a :class:`System`).
SystemLike: TypeAlias = Union[  # string parts: control and SciPy are imported only when checking
    "System", "control.TransferFunction", "control.StateSpace", "scipy.signal.dlti", tuple[Any, ...]
]

#: A zero with ``| |z| - 1 | <= UNIT_CIRCLE_TOL`` counts as on the unit circle.
UNIT_CIRCLE_TOL = 1e-6
#: A pole counts as stable when ``|z| < 1 - STABILITY_TOL``.
STABILITY_TOL = 1e-9
#: With the denominator monic, the largest coefficient magnitude of num and of den must lie in
#: ``[1/COEFF_RANGE, COEFF_RANGE]``; beyond it Gramians (squares) and their products overflow float64.
COEFF_RANGE = 1e50
#: A closed loop driven to a set-point must have ``1/DC_GAIN_RANGE <= |H(1)| <= DC_GAIN_RANGE``: its
#: input is the set-point over ``H(1)``, and the settle metric's change and route tolerances assume
#: signals of moderate size.  A tracking loop has ``H(1)`` near 1.
DC_GAIN_RANGE = 1e6
#: :meth:`System.with_realization` accepts a realization whose first ``2 n + 1`` impulse-response
#: samples match the transfer function's within this fraction of the largest (rounding in each).
REALIZATION_RTOL = 1e-9


def _as_coeffs(x: Any, what: str) -> np.ndarray:
    try:
        raw = np.asarray(x)
    except (TypeError, ValueError) as e:  # ragged nested lists
        raise InvalidSystemError(f"{what} must be a 1-D array of real numbers; got {x!r} ({e})") from None
    if np.iscomplexobj(raw):
        if np.any(np.imag(raw) != 0):
            raise InvalidSystemError(
                f"{what} has complex coefficients; optseek handles real systems: give real coefficients "
                "(a complex zero needs its conjugate, which makes the polynomial real)"
            )
        raw = np.real(raw)
    if raw.dtype.kind not in "biuf":
        raise InvalidSystemError(f"{what} must be an array of real numbers, got dtype {raw.dtype} ({x!r})")
    arr = np.atleast_1d(raw.astype(float))  # a scalar is a constant polynomial
    if arr.ndim == 2 and 1 in arr.shape:
        arr = arr.ravel()
    if arr.ndim != 1:
        raise NotSISOError(f"{what} must be a 1-D coefficient array (SISO); got shape {arr.shape}")
    if arr.size == 0:
        raise InvalidSystemError(f"{what} is empty; give coefficients in descending powers of z")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{what} has NaN or infinite coefficients: {arr.tolist()}")
    return arr


@dataclass(frozen=True, eq=False)
class Factorization:
    """``H = gain * Bm * Bn / A`` with ``Bm``, ``Bn``, ``A`` monic (eqs. 7, 10, 14-15).

    Attributes
    ----------
    gain : float
        Leading coefficient of the numerator.
    bm : ndarray
        Monic minimum-phase numerator part (zeros with ``|z| < 1``).
    bn : ndarray
        Monic nonminimum-phase part (zeros with ``|z| > 1``), eq. (37).
    a : ndarray
        Monic denominator ``A`` (``A_CL`` for a closed loop).
    n, p, mn : int
        Order, relative degree and number of NMP zeros.
    """

    gain: float
    bm: np.ndarray
    bn: np.ndarray
    a: np.ndarray
    n: int
    p: int
    mn: int
    nmp_zeros: np.ndarray
    mp_zeros: np.ndarray

    @property
    def bm_with_gain(self) -> np.ndarray:
        """``B_m`` including the gain, as the paper writes it."""
        return self.gain * self.bm

    @property
    def bn_at_one(self) -> float:
        """``B_n(1)``, the DC value used by the approximate inverses."""
        return float(np.polyval(self.bn, 1.0))


@dataclass(frozen=True, eq=False)
class System:
    """A discrete-time SISO transfer function ``num(z)/den(z)``.

    Parameters
    ----------
    num, den : array_like
        Coefficients in descending powers of ``z``.  ``den`` is made monic.
    dt : float
        Sample time in seconds (must be positive: continuous-time systems are
        rejected).
    name : str, optional
        A label used in reports.

    Raises
    ------
    ContinuousTimeError, ImproperSystemError, NonFiniteError, NotSISOError
        For the corresponding bad input.

    Examples
    --------
    >>> sys = System([0.5], [1.0, -0.5], dt=1e-3)
    >>> sys.dc_gain
    1.0
    """

    num: np.ndarray
    den: np.ndarray
    dt: float
    name: str = field(default="")

    def __post_init__(self) -> None:
        num = poly_trim(_as_coeffs(self.num, "num"))
        den = poly_trim(_as_coeffs(self.den, "den"))
        if self.dt is None or isinstance(self.dt, bool):
            raise ContinuousTimeError("a sample time dt is required (optseek handles discrete-time systems only)")
        try:
            dt = float(self.dt)
        except (TypeError, ValueError):
            raise ContinuousTimeError(f"dt must be a positive number of seconds, got {self.dt!r}") from None
        if not np.isfinite(dt) or dt <= 0:
            raise ContinuousTimeError(
                f"dt must be a positive, finite sample time in seconds, got {self.dt!r}; "
                "discretize continuous-time models first (e.g. control.sample_system)"
            )
        if den[0] == 0.0:
            raise InvalidSystemError("the denominator is identically zero")
        if num[0] == 0.0:
            raise InvalidSystemError(
                "the numerator is identically zero: the output never moves, so there is nothing to settle; check num"
            )
        if len(num) > len(den):
            raise ImproperSystemError(
                f"improper (non-causal) transfer function: numerator degree {len(num) - 1} exceeds "
                f"denominator degree {len(den) - 1}; add delay z^-{len(num) - len(den)} to make it causal"
            )
        lead = den[0]
        with np.errstate(over="ignore", under="ignore", invalid="ignore", divide="ignore"):
            num, den = num / lead, den / lead
        if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))) or num[0] == 0.0:
            raise NonFiniteError(
                "the coefficients overflow or underflow when the denominator is made monic (leading "
                f"coefficient {lead:g}); rescale num and den to moderate magnitudes"
            )
        for what, c in (("numerator", num), ("denominator", den)):
            scale = float(np.max(np.abs(c)))
            if not (1.0 / COEFF_RANGE <= scale <= COEFF_RANGE):
                raise NonFiniteError(
                    f"the {what} coefficients have magnitude {scale:.3g} once the denominator is monic, outside "
                    f"[{1 / COEFF_RANGE:g}, {COEFF_RANGE:g}]: the realizations would overflow or lose every digit; "
                    "rescale the model (e.g. normalize its DC gain)"
                )
        object.__setattr__(self, "num", num)
        object.__setattr__(self, "den", den)
        object.__setattr__(self, "dt", dt)

    # -- construction ---------------------------------------------------
    @classmethod
    def from_lti(cls, obj: Any, *, dt: float | None = None, name: str = "") -> System:
        """Build a :class:`System` from a python-control or scipy LTI object.

        Accepts ``control.TransferFunction``, ``control.StateSpace``,
        ``scipy.signal.dlti`` (any of its forms) and another :class:`System`.
        """
        if isinstance(obj, System):
            return obj
        try:
            import control
        except ImportError:  # pragma: no cover - control is a required dependency
            control = None
        import scipy.signal as sig

        if control is not None and isinstance(obj, (control.TransferFunction, control.StateSpace)):
            if obj.ninputs != 1 or obj.noutputs != 1:
                raise NotSISOError(
                    f"optseek handles SISO systems; this one has {obj.ninputs} inputs and {obj.noutputs} outputs"
                )
            sdt = obj.dt
            if sdt is None or sdt is True or sdt == 0:
                sdt = dt
            if sdt in (None, 0, True):
                raise ContinuousTimeError(
                    "this python-control system is continuous-time or has no numeric dt; "
                    "sample it first (control.sample_system) or pass dt="
                )
            tf = control.tf(obj) if isinstance(obj, control.StateSpace) else obj
            num = np.asarray(tf.num[0][0], dtype=float)
            den = np.asarray(tf.den[0][0], dtype=float)
            return cls(num, den, float(sdt), name=name)
        if isinstance(obj, sig.dlti):
            tf = obj.to_tf()
            num = np.atleast_2d(tf.num)
            if num.shape[0] != 1:
                raise NotSISOError(f"optseek handles SISO systems; this dlti has {num.shape[0]} outputs")
            sdt = obj.dt if obj.dt not in (None, True) else dt
            if sdt in (None, True):
                raise ContinuousTimeError("this scipy dlti has no numeric dt; pass dt=")
            return cls(num[0], tf.den, float(sdt), name=name)
        if isinstance(obj, sig.lti):
            raise ContinuousTimeError(
                "scipy continuous-time lti given; discretize it first (scipy.signal.cont2discrete)"
            )
        raise InvalidSystemError(
            f"cannot make a System from {type(obj).__name__}; pass num, den, dt arrays, "
            "a python-control TransferFunction/StateSpace or a scipy dlti"
        )

    # -- basic properties -------------------------------------------------
    @property
    def order(self) -> int:
        """Order ``n`` (degree of the denominator)."""
        return len(self.den) - 1

    @property
    def relative_degree(self) -> int:
        """Relative degree ``p`` = deg den - deg num."""
        return len(self.den) - len(self.num)

    @cached_property
    def poles(self) -> np.ndarray:
        """Roots of the denominator."""
        return poly_roots(self.den)

    @cached_property
    def zeros(self) -> np.ndarray:
        """Roots of the numerator."""
        return poly_roots(self.num) if len(self.num) > 1 else np.zeros(0, dtype=complex)

    @property
    def is_stable(self) -> bool:
        """True when every pole lies strictly inside the unit circle."""
        return bool(np.all(np.abs(self.poles) < 1.0 - STABILITY_TOL))

    @cached_property
    def dc_gain(self) -> float:
        """``H(1)``; infinite for a pole at ``z = 1``."""
        # Horner at z = 1 is the sum in order (y * 1 + c is exact in y): numpy's polyval without its
        # generic set-up, the same numbers.
        d = 0.0
        for c in self.den.tolist():
            d += c
        if d == 0.0:
            return float("inf")
        n = 0.0
        for c in self.num.tolist():
            n += c
        return n / d

    def require_stable(self, what: str = "closed loop") -> System:
        """Return ``self`` or raise :class:`UnstableSystemError` naming the bad poles."""
        if not self.is_stable:
            bad = self.poles[np.abs(self.poles) >= 1.0 - STABILITY_TOL]
            raise UnstableSystemError(
                f"the {what} {self.name or ''} is not stable: poles {np.round(bad, 6).tolist()} lie on or "
                "outside the unit circle; optseek needs a stabilized loop (close the loop with a stabilizing "
                "compensator first)"
            )
        return self

    def require_moderate_gain(self, what: str = "closed loop") -> System:
        """Return ``self`` or raise :class:`InvalidSystemError` when ``|H(1)|`` is outside the range a seek needs.

        See :data:`DC_GAIN_RANGE`; a (numerically) zero DC gain means a zero at ``z = 1``, which no
        constant input can hold at a set-point.
        """
        g = abs(self.dc_gain)
        if g < 1.0 / DC_GAIN_RANGE:
            raise InvalidSystemError(
                f"the {what} {self.name or ''} has DC gain {self.dc_gain:.3g}: (numerically) a zero at z = 1, so no "
                "constant input holds the output at the set-point; remove the zero at z = 1, or rescale the model "
                f"(optseek needs 1/{DC_GAIN_RANGE:g} <= |H(1)| <= {DC_GAIN_RANGE:g})"
            )
        if g > DC_GAIN_RANGE:
            raise InvalidSystemError(
                f"the {what} {self.name or ''} has DC gain {self.dc_gain:.3g}, beyond {DC_GAIN_RANGE:g}: a tracking "
                "loop has H(1) near 1; normalize it (normalize_dc = true, or System.normalized())"
            )
        return self

    # -- factorization (eqs. 7, 10-15) -------------------------------------
    def factor(self, *, unit_circle_tol: float = UNIT_CIRCLE_TOL) -> Factorization:
        """Split the numerator into minimum-phase and NMP parts (eq. 7 / eqs. 10-15).

        Raises
        ------
        UnitCircleZeroError
            If a zero lies within ``unit_circle_tol`` of the unit circle: the
            exact inverse would then have a marginally stable pole, and none of
            the inversion formulas of Section V is defined.
        """
        z = self.zeros
        on = np.abs(np.abs(z) - 1.0) <= unit_circle_tol
        if np.any(on):
            raise UnitCircleZeroError(
                f"zeros {np.round(z[on], 8).tolist()} lie on the unit circle (within {unit_circle_tol:g}); "
                "exact inversion is undefined there (the inverse has an undamped pole). Move or remove "
                "these zeros from the model before inverting it"
            )
        nmp = z[np.abs(z) > 1.0]
        mp = z[np.abs(z) < 1.0]
        return Factorization(
            gain=float(self.num[0]),
            bm=poly_from_roots(mp),
            bn=poly_from_roots(nmp),
            a=self.den.copy(),
            n=self.order,
            p=self.relative_degree,
            mn=len(nmp),
            nmp_zeros=nmp,
            mp_zeros=mp,
        )

    # -- conversions ------------------------------------------------------
    def normalized(self) -> System:
        """The same system scaled to unity DC gain."""
        g = self.dc_gain
        if not np.isfinite(g) or g == 0.0:
            raise InvalidSystemError(f"cannot normalize the DC gain of {self.name or 'this system'}: it is {g}")
        return System(self.num / g, self.den, self.dt, name=self.name)

    @cached_property
    def realization(self) -> StateSpace:
        """A well-conditioned state-space realization (balanced when stable)."""
        return realize(self.num, self.den, balanced=True, poles=self.poles)

    def with_realization(self, ss: StateSpace) -> System:
        """This transfer function with a realization the caller built, checked.

        For a structure the caller knows better than a balancing of the companion form, e.g. a
        nominal loop's realization beside the shift register of an FIR deviation
        (:func:`optseek.lti.parallel`, :func:`optseek.lti.fir`): balancing it again would cost two
        Lyapunov solves of the whole order.

        Parameters
        ----------
        ss : StateSpace
            A realization of ``num/den``: its first ``2 n + 1`` impulse-response samples must match
            (within :data:`REALIZATION_RTOL`), which for order ``n`` makes the two the same map.

        Returns
        -------
        System
            A new system with the same ``num``, ``den``, ``dt`` and name, whose :attr:`realization` is ``ss``.

        Raises
        ------
        InvalidSystemError
            When ``ss`` is not a realization of this transfer function.
        """
        if ss.order < self.order:
            raise InvalidSystemError(f"a realization of order {ss.order} cannot realize this order-{self.order} system")
        count = 2 * ss.order + 1
        impulse = np.zeros(count)
        impulse[0] = 1.0
        want = filter_tf(self.num, self.den, impulse)
        scale = max(float(np.max(np.abs(want))), 1e-300)
        gap = float(np.max(np.abs(markov(ss, count) - want)))
        if not gap <= REALIZATION_RTOL * scale:  # (a NaN fails too)
            raise InvalidSystemError(
                f"the realization's impulse response differs from this transfer function's by {gap:.3g} "
                f"(of {scale:.3g}): it realizes another system"
            )
        out = System(self.num, self.den, self.dt, name=self.name)
        object.__setattr__(out, "realization", ss)  # the cached property's slot
        return out

    def to_control(self) -> Any:
        """The system as a ``control.TransferFunction``."""
        import control

        return control.tf(self.num, self.den, self.dt)

    def __repr__(self) -> str:
        return (
            f"System(name={self.name!r}, order={self.order}, relative_degree={self.relative_degree}, "
            f"dt={self.dt:g}, dc_gain={self.dc_gain:.6g})"
        )


def as_system(obj: SystemLike, *, dt: float | None = None, name: str = "") -> System:
    """Coerce ``obj`` to a :class:`System` (the model every optseek function works on).

    Parameters
    ----------
    obj : SystemLike
        A :class:`System` (returned as it is), a python-control ``TransferFunction`` or
        ``StateSpace``, a SciPy ``dlti``, a ``(num, den)`` / ``(num, den, dt)`` tuple of
        coefficients in descending powers of ``z``, or an optseek ``Problem`` (its closed loop,
        so a problem is taken wherever a system is).
    dt : float, optional
        The sample time, for a tuple without one or an LTI object without its own.
    name : str
        A name for the result.

    Returns
    -------
    System
        The discrete SISO transfer function, checked.

    Raises
    ------
    InvalidSystemError
        For something that is not a discrete, proper, finite SISO system (the subclass says which:
        ``ContinuousTimeError``, ``ImproperSystemError``, ``NotSISOError``, ...).

    Examples
    --------
    >>> import optseek
    >>> optseek.as_system(([0.3, 0.6], [1.0, -0.6, 0.1], 1e-4))
    System(name='', order=2, relative_degree=1, dt=0.0001, dc_gain=1.8)
    """
    if isinstance(getattr(obj, "system", None), System):  # an optseek Problem: its closed loop H_CL
        return obj.system  # type: ignore[union-attr]
    if isinstance(obj, tuple):
        if len(obj) == 3:
            return System(obj[0], obj[1], obj[2], name=name)
        if len(obj) == 2:
            return System(obj[0], obj[1], dt, name=name)  # type: ignore[arg-type]
        raise InvalidSystemError("a tuple system must be (num, den) or (num, den, dt)")
    return System.from_lti(obj, dt=dt, name=name)
