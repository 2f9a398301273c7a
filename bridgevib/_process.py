"""A child process that never outlives its parent: the sweep's workers and forked copies
(``sweeps.execution``), and a first run's compiling child
(``bridgevib.continuous._kernels.warmup``)."""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time

_WATCHED: dict = {}


def die_with_parent() -> None:
    """Linux: the kernel kills this process when its parent dies (PR_SET_PDEATHSIG); elsewhere
    nothing (see :func:`watch_parent`)."""
    with contextlib.suppress(Exception):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG = 1


def watch_parent(parent_pid: int | None, name: str = "parent-watch") -> None:
    """End this process as soon as ``parent_pid`` is no longer its parent (a SIGKILL of the
    parent included), from a daemon thread polling every 0.2 s; started once per process and
    parent.  Nothing for ``None`` or this process's own pid (not in a child)."""
    if parent_pid is None or parent_pid == os.getpid() or _WATCHED.get("pid") == parent_pid:
        return
    _WATCHED["pid"] = parent_pid

    def watch():
        while True:
            if os.getppid() != parent_pid:
                os._exit(1)
            time.sleep(0.2)

    threading.Thread(target=watch, name=name, daemon=True).start()
