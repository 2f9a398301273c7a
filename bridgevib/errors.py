"""Errors of one format, and the validators that raise them.

Every invalid input is rejected before any computing with a message that names
the parameter, its value and what is allowed, in the style of SciPy::

    The 'speed' parameter must be > 0; got -3.0.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

__all__ = [
    "BridgevibError",
    "InputError",
    "ConvergenceError",
    "StabilityError",
    "check_positive",
    "check_nonnegative",
    "check_range",
    "check_int",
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
    v = check_finite(name, value)
    ok_lo = v > lo if lo_open else v >= lo
    ok_hi = v < hi if hi_open else v <= hi
    if not (ok_lo and ok_hi):
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise InputError(name, value, f"in {lb}{lo}, {hi}{rb}")
    return v


def check_int(name: str, value: Any, lo: int | None = None, hi: int | None = None) -> int:
    if isinstance(value, bool) or not (
        isinstance(value, int) or (isinstance(value, float) and float(value).is_integer())
    ):
        raise InputError(name, value, "an integer" + _int_bounds(lo, hi))
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise InputError(name, value, "an integer" + _int_bounds(lo, hi))
    return v


def _int_bounds(lo, hi) -> str:
    if lo is not None and hi is not None:
        return f" in [{lo}, {hi}]"
    if lo is not None:
        return f" >= {lo}"
    if hi is not None:
        return f" <= {hi}"
    return ""


def check_choice(name: str, value: Any, choices: Iterable[str]) -> str:
    choices = list(choices)
    if value not in choices:
        raise InputError(name, value, "one of " + ", ".join(repr(c) for c in choices))
    return value
