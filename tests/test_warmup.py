"""A first run's compiling on two cores (bridgevib.continuous._kernels.warmup): the signatures it compiles
are those a crossing calls, a crossing after it compiles nothing, and its child process never
outlives its parent."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_the_warm_up_signatures_are_those_of_a_crossing():
    """Each kernel's signature in warm_up is the one a continuous crossing, and its peaks,
    call it with (compiled in this process by the crossing itself, never by warm_up)."""
    from bridgevib.case import build_case
    from bridgevib.continuous._kernels.warmup import continuous_signatures

    case = {
        "engine": "continuous",
        "bridge": {"preset": "three-span 64-80-64"},
        "vehicle": {"preset": "HS20-44", "speed_mph": 60.0},
        "surface": {"type": "half_sine", "waves_per_span": 3, "amplitude_in": 0.5},
        "solver": {"n_steps": 2000},
    }
    res = build_case(case).run()
    res.peak_columns("si")
    for name, (dispatcher, sig) in continuous_signatures().items():
        assert sig in dispatcher.signatures, (name, sig, dispatcher.signatures)


WARM = textwrap.dedent(
    """
    import os, sys
    sys.path.insert(0, {root!r})
    from bridgevib.continuous._kernels.warmup import warm_up

    print("warmed", warm_up(), flush=True)
    try:
        os.waitpid(-1, os.WNOHANG)
        print("a child is left", flush=True)
    except ChildProcessError:
        print("no child left", flush=True)
    """
)

CROSSING = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {root!r})
    from numba.core import event
    compiled = []

    class Listener(event.Listener):
        def on_start(self, ev):
            compiled.append(ev.data["dispatcher"].py_func.__qualname__)

        def on_end(self, ev):
            pass

    event.register("numba:compile", Listener())
    from bridgevib.case import build_case
    from bridgevib.continuous._kernels.warmup import warm_up

    res = build_case({{
        "engine": "continuous",
        "bridge": {{"preset": "two-span 80-80"}},
        "vehicle": {{"preset": "HS20-44", "speed_mph": 50.0}},
        "surface": {{"type": "half_sine", "waves_per_span": 2, "amplitude_in": 0.3}},
        "solver": {{"n_steps": 2000}},
    }}).run()
    res.peak_columns("si")
    print("compiled:", compiled, flush=True)
    print("warmed again", warm_up(), flush=True)
    """
)


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2 if hasattr(os, "sched_getaffinity") else True, reason="one core")
def test_a_crossing_after_the_warm_up_compiles_nothing(tmp_path):
    """With an empty Numba cache: warm_up compiles (in two processes) and leaves no child; a
    crossing in a fresh process then loads every kernel from the cache (the ones this process
    compiled and the child's), and a second warm_up has nothing to do."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("BRIDGEVIB_PARALLEL_COMPILE", None)
    outs = []
    for script in (WARM, CROSSING):
        out = subprocess.run(
            [sys.executable, "-c", script.format(root=str(ROOT))], env=env, capture_output=True, text=True, timeout=600
        )
        assert out.returncode == 0, out.stderr
        outs += out.stdout.splitlines()
    assert outs == ["warmed True", "no child left", "compiled: []", "warmed again False"], outs


NO_PRIVATE_NAME = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {root!r})
    from numba.core import event
    from bridgevib.continuous._kernels.warmup import continuous_signatures, warm_up

    class WithoutCacheFile:
        # a Numba whose cache no longer has the private _cache_file (the rest as it is)
        def __init__(self, cache):
            object.__setattr__(self, "inner", cache)

        def __getattr__(self, name):
            if name == "_cache_file":
                raise AttributeError(name)
            return getattr(self.inner, name)

    for dispatcher, _ in continuous_signatures().values():
        dispatcher._cache = WithoutCacheFile(dispatcher._cache)
    compiled = []

    class Listener(event.Listener):
        def on_start(self, ev):
            compiled.append(ev.data["dispatcher"].py_func.__qualname__)

        def on_end(self, ev):
            pass

    event.register("numba:compile", Listener())
    print("warmed", warm_up(), flush=True)
    from bridgevib.case import build_case

    res = build_case({{
        "engine": "continuous",
        "bridge": {{"preset": "two-span 60-60"}},
        "vehicle": {{"preset": "HS20-44", "speed_mph": 50.0}},
        "surface": {{"type": "half_sine", "waves_per_span": 2, "amplitude_in": 0.3}},
        "solver": {{"n_steps": 400}},
    }}).run()
    print("lazily compiled", len(compiled) > 0, flush=True)
    print("peak", float(abs(res.histories["acceleration"][1]).max()) > 0, flush=True)
    """
)


def test_without_numbas_private_cache_name_the_kernels_compile_lazily(tmp_path):
    """The one private Numba name the warm-up reads (``Dispatcher._cache._cache_file``) gone,
    with an empty cache: no warm-up starts, and a crossing compiles its kernels at their first
    call and runs."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("BRIDGEVIB_PARALLEL_COMPILE", None)
    out = subprocess.run(
        [sys.executable, "-c", NO_PRIVATE_NAME.format(root=str(ROOT))],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == ["warmed False", "lazily compiled True", "peak True"], out.stdout


KILLED = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {root!r})
    from bridgevib.continuous._kernels.warmup import warm_up

    warm_up()
    """
)


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(p) for p in text.split()]


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="Linux /proc needed to find the child")
def test_the_compiling_child_ends_with_its_parent(tmp_path):
    """A SIGKILL of the process that warms up ends its compiling child too (a worker never
    outlives its parent)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("BRIDGEVIB_PARALLEL_COMPILE", None)
    parent = subprocess.Popen([sys.executable, "-c", KILLED.format(root=str(ROOT))], env=env)
    try:
        children: list[int] = []
        deadline = time.monotonic() + 60
        while not children and time.monotonic() < deadline and parent.poll() is None:
            time.sleep(0.05)
            children = _children(parent.pid)
        assert children, "the warm-up started no child"
        time.sleep(0.5)  # the child is compiling now
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 3  # the child's compiling alone takes longer
        alive = children
        while alive and time.monotonic() < deadline:
            time.sleep(0.05)
            alive = [c for c in alive if Path(f"/proc/{c}").exists() and "zombie" not in _state(c)]
        assert not alive, f"the child {alive} outlived its parent"
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()


def _state(pid: int) -> str:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("State:"):
                return line.lower()
    except OSError:
        return "gone"
    return ""


STOPPED = textwrap.dedent(
    """
    import os, sys
    sys.path.insert(0, {root!r})
    from bridgevib.cli import first_run, notice_and_compile

    try:
        with first_run() as warm:
            print("started", warm is not None and warm.child is not None, flush=True)
            raise ValueError("a bad case")
    except ValueError:
        pass
    try:
        os.waitpid(-1, os.WNOHANG)
        print("a child is left", flush=True)
    except ChildProcessError:
        print("no child left", flush=True)
    with first_run() as warm:  # a plate-only plan: the continuous child is stopped
        notice_and_compile([("plate", "direct")], quiet=True, warm=warm)
        print("stopped", warm.child.poll() is not None, flush=True)
    """
)


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2 if hasattr(os, "sched_getaffinity") else True, reason="one core")
def test_a_first_run_that_ends_early_stops_its_child(tmp_path):
    """The command lines' first run (bridgevib.cli.first_run) stops its compiling child when
    building the cases fails, and when no continuous crossing is to run."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("BRIDGEVIB_PARALLEL_COMPILE", None)
    out = subprocess.run(
        [sys.executable, "-c", STOPPED.format(root=str(ROOT))], env=env, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == ["started True", "no child left", "stopped True"], out.stdout


def test_nothing_compiles_here_for_a_dask_cluster(monkeypatch):
    """`sweep run --backend dask --scheduler ADDRESS`: the cluster's workers compile their own
    kernels, so a first run starts no compiling here (bridgevib.cli.first_run(here=False),
    notice_and_compile(here=False)); here=True does."""
    from bridgevib import cli
    from bridgevib.continuous._kernels import warmup

    def fail():
        raise AssertionError("compiled here")

    monkeypatch.setattr(cli, "compile_notice", lambda e, s="direct": "notice")
    monkeypatch.setattr(warmup, "start", fail)
    monkeypatch.setattr(warmup, "warm_up", fail)
    with cli.first_run(here=False) as warm:
        assert warm is None
        cli.notice_and_compile([("continuous", "direct")], quiet=True, warm=warm, here=False)
    with pytest.raises(AssertionError, match="compiled here"):
        cli.notice_and_compile([("continuous", "direct")], quiet=True)
    with pytest.raises(AssertionError, match="compiled here"), cli.first_run():
        pass
