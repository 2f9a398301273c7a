"""The errors of the sweep engine: a bad grid (:class:`GridError`, before any computing) and a
sweep that cannot start or finish (:class:`SweepError`; a case that fails is not an error of
the sweep: it is recorded in the dataset)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from bridgevib.errors import BridgevibError, InputError

__all__ = ["GridError", "SweepError"]


class GridError(InputError):
    """A grid is invalid; raised before any computing.

    The message names the grid file and the offending key; ``.file`` and
    ``.parameter`` (the key) are attributes, as is the underlying error in
    ``.__cause__`` when a case was rejected by the case builder.
    """

    def __init__(
        self,
        file: str | Path,
        parameter: str,
        value: Any = None,
        allowed: str = "",
        context: str | None = None,
        message: str | None = None,
    ):
        self.file = str(file)
        self.parameter = parameter
        self.value = value
        self.allowed = allowed
        self.where = f"{file}" + (f": {context}" if context else "")
        if message is None:
            message = f"The '{parameter}' parameter must be {allowed}; got {value!r}."
        BridgevibError.__init__(self, f"{self.where}: {message}")


class SweepError(BridgevibError, RuntimeError):
    """The sweep cannot start or finish (not a case failure: those are recorded)."""
