"""Errors of one format, and the validators that raise them.

Every invalid input is rejected before any computing with a message that names
the parameter, its value and what is allowed, in the style of SciPy::

    The 'speed' parameter must be > 0; got -3.0.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

__all__ = [
    "BridgevibError",
    "InputError",
    "ConvergenceError",
    "StabilityError",
    "Interval",
    "check_positive",
    "check_nonnegative",
    "check_range",
    "check_int",
    "check_at",
    "check_choice",
    "check_finite",
]


class BridgevibError(Exception):
    """Base class of the package's errors."""


class InputError(BridgevibError, ValueError):
    """An input value is invalid; raised before any computing."""

    def __init__(self, parameter: str, value: Any, allowed: str, where: str | None = None):
        self.parameter = parameter
        self.value = value
        self.allowed = allowed
        self.where = where
        prefix = f"{where}: " if where else ""
        super().__init__(f"{prefix}The '{parameter}' parameter must be {allowed}; got {value!r}.")


class StabilityError(InputError):
    """The time step is too long for the stability bound dt <= 0.389 T_min (report eq. 2-82)."""


class ConvergenceError(BridgevibError, RuntimeError):
    """The iteration within an integration step did not converge."""


@dataclass(frozen=True)
class Interval:
    """The numbers an input allows: ``lo`` .. ``hi`` (infinite for no bound), each end closed
    unless ``lo_open`` / ``hi_open``; ``integer`` for an integer-valued input.

    The one description of a range: the case-file schema's checks, the sampler's allowed range
    of a random input and :func:`check_range` are all intervals, and all say what they allow
    in the same words (:attr:`allowed`: ``in [0, 1)``, ``> 0``; :attr:`notation`: ``(0, inf)``).
    """

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False

    def contains(self, v: float) -> bool:
        """Whether the number ``v`` lies in the interval (NaN never does)."""
        if math.isnan(v):
            return False
        return self.lo_ok(v) and self.hi_ok(v)

    def lo_ok(self, lo: float, closed: bool = True) -> bool:
        """Whether a lower end ``lo`` (attained when ``closed``) is allowed."""
        if lo == -math.inf:
            return self.lo == -math.inf
        return lo > self.lo or (lo == self.lo and not (self.lo_open and closed))

    def hi_ok(self, hi: float, closed: bool = True) -> bool:
        """Whether an upper end ``hi`` (attained when ``closed``) is allowed."""
        if hi == math.inf:
            return self.hi == math.inf
        return hi < self.hi or (hi == self.hi and not (self.hi_open and closed))

    def covers(self, lo: float, hi: float, lo_closed: bool = True, hi_closed: bool = True) -> bool:
        """Whether the interval from ``lo`` to ``hi`` (ends closed as told) lies in this one."""
        return self.lo_ok(lo, lo_closed) and self.hi_ok(hi, hi_closed)

    @property
    def bounded(self) -> bool:
        """Whether either end is finite."""
        return math.isfinite(self.lo) or math.isfinite(self.hi)

    @property
    def allowed(self) -> str:
        """What a number must be, in an error's words: ``in [0, 1)``, ``> 0``, ``<= 5``."""
        if math.isfinite(self.lo) and math.isfinite(self.hi):
            return "in " + self._brackets()
        if math.isfinite(self.lo):
            return f"{'>' if self.lo_open else '>='} {_bound(self.lo)}"
        if math.isfinite(self.hi):
            return f"{'<' if self.hi_open else '<='} {_bound(self.hi)}"
        return "a finite number"

    @property
    def notation(self) -> str:
        """The interval in brackets, ``(0, inf)``; ``integers in [0, 10]`` for an integer one."""
        return ("integers in " if self.integer else "") + self._brackets()

    def _brackets(self) -> str:
        lb = "(" if self.lo_open or not math.isfinite(self.lo) else "["
        rb = ")" if self.hi_open or not math.isfinite(self.hi) else "]"
        return f"{lb}{_bound(self.lo)}, {_bound(self.hi)}{rb}"

    def check(self, name: str, value: Any, where: str | None = None) -> Any:
        """``value`` if it lies in the interval: a float, or an int for an integer interval;
        else an :class:`InputError` naming ``name`` (at ``where``), the value and what is
        allowed (:attr:`allowed`, after "an integer" for an integer interval)."""
        if self.integer:
            allowed = "an integer" + (" " + self.allowed if self.bounded else "")
            if isinstance(value, bool) or not (
                isinstance(value, int) or (isinstance(value, float) and float(value).is_integer())
            ):
                raise InputError(name, value, allowed, where)
            if not self.contains(int(value)):
                raise InputError(name, value, allowed, where)
            return int(value)
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise InputError(name, value, "a finite number", where) from None
        if not math.isfinite(v):
            raise InputError(name, value, "a finite number", where)
        if not self.contains(v):
            raise InputError(name, value, self.allowed, where)
        return v


def _bound(x: float) -> str:
    """An interval's end as written: ``inf``, ``1`` for 1.0, ``0.01``."""
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    x = float(x)
    return str(int(x)) if x.is_integer() and abs(x) < 1e16 else repr(x)


def check_finite(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(name, value, "a finite number") from None
    if not math.isfinite(v):
        raise InputError(name, value, "a finite number")
    return v


def check_positive(name: str, value: Any) -> float:
    v = check_finite(name, value)
    if not v > 0.0:
        raise InputError(name, value, "> 0")
    return v


def check_nonnegative(name: str, value: Any, allow_inf: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(name, value, ">= 0" + (" (or inf)" if allow_inf else "")) from None
    if math.isnan(v) or v < 0.0 or (math.isinf(v) and not allow_inf):
        raise InputError(name, value, ">= 0" + (" (or inf)" if allow_inf else ""))
    return v


def check_range(name: str, value: Any, lo: float, hi: float, lo_open: bool = False, hi_open: bool = False) -> float:
    """``value`` as a float if it lies in ``lo`` .. ``hi`` (an :class:`Interval`)."""
    return Interval(lo, hi, lo_open, hi_open).check(name, value)


def check_int(name: str, value: Any, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an int if it is an integer in ``lo`` .. ``hi`` (None: unbounded)."""
    return Interval(-math.inf if lo is None else lo, math.inf if hi is None else hi, integer=True).check(name, value)


def check_at(check: Callable[[str, Any], Any], name: str, value: Any, where: str | None) -> Any:
    """``check(name, value)`` (one of the validators here), its :class:`InputError` reported at
    ``where`` (a model class, say ``"PlateBridge"``)."""
    try:
        return check(name, value)
    except InputError as e:
        raise InputError(e.parameter, e.value, e.allowed, where) from None


def check_choice(name: str, value: Any, choices: Iterable[str]) -> str:
    choices = list(choices)
    if value not in choices:
        raise InputError(name, value, "one of " + ", ".join(repr(c) for c in choices))
    return value
