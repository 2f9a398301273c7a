"""A first run's compiling of the continuous engine's kernels, on two cores.

With Numba's cache empty (a first run, or a first run after the source changed), a continuous
crossing compiles eleven kernels one after another, seconds each, most of it Numba's own typing
and lowering.  :func:`start` and :meth:`WarmUp.finish`
(:func:`warm_up`: both at once) compile them before the first crossing, in two processes at
once: this one, and a child that compiles the step kernels (:data:`CHILD_KERNELS`) into the
same cache, from which this process then loads them.  The command lines start it before they
build the cases (``bridgevib.cli.first_run``).  The
child is a fresh interpreter that ends with this process (SIGKILL when its parent dies, on
Linux; elsewhere it watches its parent), prints nothing, and can only save work: a kernel it
did not compile (it failed, or was stopped) compiles at its first call, as without it.

Each kernel is compiled for the one type signature a crossing calls it with (every array
float64 or int64, C-contiguous, writable), described here by one-element arrays of the same
types (:func:`continuous_signatures`); ``tests/test_warmup.py`` checks that a crossing after
:func:`warm_up` compiles nothing.

Numba's interfaces used: ``numba.typeof`` and ``Dispatcher.compile(signature)`` (public), and
one private name, ``Dispatcher._cache._cache_file._load_index`` (whether a kernel is in the
cache: :func:`bridgevib._kernels.compiled`).  Should a Numba release drop or rename it, the
check answers "compiled": no warm-up starts, no notice is printed, and each kernel compiles
lazily at its first call (``tests/test_warmup.py`` runs a crossing so).
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from ..._process import die_with_parent, watch_parent

#: The continuous kernels the child compiles (the step side and the peaks: about half of the
#: compiling when the moment distribution compiles here while the cases are built).
CHILD_KERNELS = ("modal_step_matrices", "integrate_crossing_modal", "half_sine_elevation", "signed_peaks")
#: The most seconds this process waits for the child once its own kernels are compiled; the
#: child is then stopped (its kernels compile at their first call).
CHILD_TIMEOUT_S = 600.0
#: Set to ``0`` to compile lazily, one kernel after another at its first call.
PARALLEL_ENV = "BRIDGEVIB_PARALLEL_COMPILE"


def _a(ndim: int, dtype=np.float64) -> np.ndarray:
    return np.zeros((1,) * ndim, dtype=dtype)


def continuous_signatures() -> dict:
    """``{name: (dispatcher, arguments)}``: every kernel of a continuous crossing (direct step
    solution), its peaks included, with arguments of the types a crossing passes."""
    import numba

    from ..._kernels import peaks, surface
    from . import moment_distribution as md
    from . import step as cs

    f1, f2, f3, i1 = _a(1), _a(2), _a(3), _a(1, np.int64)
    calls = {
        "effective_coefficients": (md.effective_coefficients, (f1,) * 6),
        "moment_deflection_coefficients": (md.moment_deflection_coefficients, (f1,) * 4 + (f2,)),
        "reaction_deflection_coefficients": (md.reaction_deflection_coefficients, (f1, f2, f2)),
        "panel_end_moment_responses": (md.panel_end_moment_responses, (f1,) * 4 + (f2,) * 4),
        "crossing_axle_coefficients": (
            md.crossing_axle_coefficients,
            (
                md.Panels(f1, f1),
                md.PanelResponses(f2, f2, f2, f2),
                md.Basis(f2, f2, f2, f2),
                f2,
                True,
                md.AxleCoefficients(f3, f3, f3, f3, f3),
            ),
        ),
        "half_sine_elevation": (surface.half_sine_elevation, (f2, f1, 0.0, 0.0, f2)),
        "modal_step_matrices": (
            cs.modal_step_matrices,
            (0.0, cs.ModalBridge(f1, f1), cs.Coupling(f3, f3, f3, f2), f2, f3, f3),
        ),
        "integrate_crossing_modal": (
            cs.integrate_crossing_modal,
            (
                cs.Stepping(0.0, 0.0, 0),
                cs.ModalBridge(f1, f1),
                cs.ModalSteps(f3, f3, f3, f2),
                cs.Axles(f2, f1, f1, f1, f1, False, f1, f1, False),
                cs.Start(f1, f1, f1, f1, f1, f1, f1),
                cs.BridgeHistories(f2, f2, f2),
                cs.AxleHistories(f2, f2, f2, f2, f2, i1, f2),
            ),
        ),
        "modal_to_nodal": (cs.modal_to_nodal, (f2, f2, f2)),
        "crossing_statics": (
            cs.crossing_statics,
            (cs.StaticCoefficients(f3, f3, i1, i1, f2, f2, f2), f2, f2, f1, cs.Statics(f2, f2, f2, f2, f2), True),
        ),
        "signed_peaks": (peaks.signed_peaks, (f2, f1, i1)),
    }
    return {k: (d, tuple(numba.typeof(a) for a in args)) for k, (d, args) in calls.items()}


def _compile(names, signatures: dict) -> None:
    for name in names:
        dispatcher, sig = signatures[name]
        dispatcher.compile(sig)  # loads it from the cache where it is there


def _cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _child_code(parent_pid: int) -> str:
    """The child's program: it asks the kernel for its parent's death signal and checks that
    the parent is still there before it imports anything heavy (importing NumPy and Numba
    takes seconds on a loaded machine, and a parent killed meanwhile must take the child
    with it), then compiles (:func:`_child_main`)."""
    root = str(Path(__file__).resolve().parents[3])
    return (
        "import os, signal, sys\n"
        "try:\n"
        "    import ctypes\n"
        "    ctypes.CDLL(None).prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG\n"
        "except Exception:\n"
        "    pass\n"
        f"if os.getppid() != {parent_pid}:\n"
        "    os._exit(1)\n"
        f"sys.path.insert(0, {root!r})\n"
        "from bridgevib.continuous._kernels import warmup\n"
        f"warmup._child_main({parent_pid})\n"
    )


def _child_main(parent_pid: int) -> None:
    """In the child: end with the parent (the kernel's signal on Linux, a watching thread
    everywhere; and at once if it has gone already), then compile."""
    die_with_parent()
    watch_parent(parent_pid, name="warm-up-parent-watch")
    if os.getppid() != parent_pid:
        os._exit(1)
    _compile(CHILD_KERNELS, continuous_signatures())


class WarmUp:
    """A first run's compiling under way (:func:`start`): the child compiling the step kernels.
    :meth:`finish` compiles the other kernels here, then waits for the child; :meth:`cancel`
    stops the child (the kernels then compile at their first call)."""

    def __init__(self, signatures: dict, child: subprocess.Popen | None):
        self.signatures, self.child = signatures, child

    def finish(self) -> None:
        """Compile this process's share of the kernels, then wait for the child (at most
        :data:`CHILD_TIMEOUT_S`)."""
        try:
            own = [k for k in self.signatures if self.child is None or k not in CHILD_KERNELS]
            with contextlib.suppress(Exception):  # a failing kernel compiles (and raises) at its first call
                _compile(own, self.signatures)
            if self.child is not None:
                with contextlib.suppress(subprocess.TimeoutExpired):
                    self.child.wait(timeout=CHILD_TIMEOUT_S)
        finally:
            self.cancel()

    def cancel(self) -> None:
        """Stop the child if it still runs (nothing else to undo)."""
        if self.child is not None and self.child.poll() is None:
            self.child.kill()
            self.child.wait()


def start() -> WarmUp | None:
    """Start a first run's compiling of a continuous crossing's kernels (direct step
    solution), when Numba's cache lacks them: the child that compiles the step kernels starts
    now, and this process compiles the rest at :meth:`WarmUp.finish`.  Started early (before
    the cases are built: the moment distribution compiles then), the child's work overlaps
    theirs.  None when there is nothing to do: the kernels are in the cache, one core, or
    ``BRIDGEVIB_PARALLEL_COMPILE=0``.
    """
    if os.environ.get(PARALLEL_ENV, "1") == "0" or _cpus() < 2:
        return None
    from ..._kernels import compiled

    signatures = continuous_signatures()
    if compiled(*(d for d, _ in signatures.values())):
        return None
    child = None
    if not compiled(*(signatures[k][0] for k in CHILD_KERNELS)):
        try:
            child = subprocess.Popen(
                [sys.executable, "-c", _child_code(os.getpid())],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        except OSError:
            child = None
    return WarmUp(signatures, child)


def warm_up() -> bool:
    """Compile the kernels of a continuous crossing (direct step solution) now, on two cores,
    when Numba's cache lacks them (a first run): :func:`start`, then :meth:`WarmUp.finish`.
    Returns whether there was anything to compile.  A kernel that fails to compile here
    raises at its first call, as it would have.
    """
    w = start()
    if w is None:
        return False
    w.finish()
    return True
