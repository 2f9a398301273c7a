"""The errors of the sweep engine: a bad grid (:class:`GridError`, before any computing), a
sweep that cannot start or finish (:class:`SweepError`; a case that fails is not an error of
the sweep: it is recorded in the dataset), a fault of the machine (:class:`EnvironmentFault`)
and a sweep stopped by a signal (:class:`SweepInterrupted`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from bridgevib.errors import BridgevibError, InputError

__all__ = ["GridError", "SweepError", "EnvironmentFault", "SweepInterrupted"]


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


class EnvironmentFault(SweepError):
    """The machine, not the grid, stopped the sweep: a full disk, a folder that cannot be
    written, an ``--out`` that is a file, a scheduler that cannot be reached, a lock held or
    unreadable, a damaged file.  ``.path`` is the path (or address) concerned and ``.cause``
    the reason; the message ends with how to recover.  ``sweep`` exits with status 3."""

    def __init__(self, path: str | Path, cause: str, recovery: str | None = None):
        self.path = str(path)
        self.cause = cause
        self.recovery = recovery
        super().__init__(f"{path}: {cause}" + (f"; {recovery}" if recovery else ""))


class SweepInterrupted(KeyboardInterrupt):
    """The sweep was stopped by a signal (SIGINT, SIGTERM or SIGHUP): its workers are stopped,
    its finished batches kept, its lock released; ``sweep run --resume`` finishes it.
    ``.signum`` is the signal; ``sweep`` exits with status 128 + signum."""

    def __init__(self, signum: int):
        import signal

        self.signum = int(signum)
        try:
            self.name = signal.Signals(signum).name
        except ValueError:  # pragma: no cover
            self.name = f"signal {signum}"
        super().__init__(f"interrupted by {self.name}")
