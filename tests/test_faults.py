"""What machines and schedulers do to a sweep, with real processes and real files.

One test (or a few) per fault: (1) SIGTERM / SIGHUP, (2) a damaged part file,
(3) a damaged results.parquet, (4) the machine's faults (a full disk on a small tmpfs, an
``--out`` that is a file, a read-only folder, a scheduler that cannot be reached), (5) a case
that crashes its interpreter, (6) an ``n_steps`` that would exhaust memory, (7) the lock's
gaps, (8) options and plans.  Each fault is followed by ``--resume``, and the dataset must
hold every case exactly once, with numbers bit-identical to an uninterrupted run (every
column but the wall and kernel times).  The toy engine (sweeps/testing.py) keeps it fast.
"""

from __future__ import annotations

import contextlib
import json
import os
import platform
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest

import sweeps
from bridgevib.io import DamagedFileError, read_table
from sweeps import storage
from sweeps.errors import EnvironmentFault

TOY = "sweeps.testing:build_case"
TIMING = ["wall_time_s", "kernel_time_s"]
LINUX = sys.platform.startswith("linux")

GRID = """
[base]
engine = "toy"
bridge = {span_ft = 60, beams = 2}
control = {delay_s = DELAY}
[product]
"vehicle.speed_mph" = {start = 10, stop = 120, step = 10}
"surface.amplitude_in" = [0.0, 1.0]
[[cases]]
"control.fail" = "none"
[[cases]]
"control.fail" = "raise"
"""
N_CASES, N_FAILED = 48, 24


def grid(tmp_path: Path, delay: float = 0.0, name: str = "g") -> Path:
    g = tmp_path / f"{name}.toml"
    g.write_text(GRID.replace("DELAY", repr(float(delay))))
    return g


@pytest.fixture(scope="module", autouse=True)
def _kernels_loaded_here():
    """Load the kernels (Numba's cache) in this process once, so that the forked copies that
    run the in-process sweeps inherit them instead of each loading them again (about 1.3 s)."""
    from sweeps.planning import make_plan
    from sweeps.rows import run_batch, spec_dict

    with contextlib.suppress(Exception):
        d = Path(os.environ.get("TMPDIR", "/tmp"))
        run_batch([spec_dict(make_plan(grid_text_file(d), builder=TOY).cases[0])], TOY, False, as_table=True)


def grid_text_file(d: Path) -> Path:
    import tempfile

    fd, name = tempfile.mkstemp(suffix=".toml", dir=d)
    os.close(fd)
    Path(name).write_text(GRID.replace("DELAY", "0.0"))
    return Path(name)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run of each grid (by delay; the delay is an input column), in this process."""
    cache: dict[float, pd.DataFrame] = {}

    def get(delay: float = 0.0) -> pd.DataFrame:
        if delay not in cache:
            d = tmp_path_factory.mktemp("ref")
            s = sweeps.run(grid(d, delay), out=d / "out", jobs=1, batch_size=5, builder=TOY)
            assert s.n_cases == N_CASES and s.n_failed == N_FAILED
            cache[delay] = sweeps.load(d / "out")
        return cache[delay]

    return get


def numbers(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=TIMING).reset_index(drop=True)


def assert_complete_and_identical(out: Path, ref: pd.DataFrame) -> None:
    """Every case exactly once (one row per location: 2 for an ok case, 1 for a failed one), in
    plan order, bit-identical to the uninterrupted run; no temporary file and no lock left."""
    got = sweeps.load(out)
    per_case = got.groupby("case_id").size()
    ok = set(got.loc[got["status"] == "ok", "case_id"])
    assert got["case_id"].nunique() == N_CASES
    assert all(per_case[c] == (2 if c in ok else 1) for c in per_case.index)
    pd.testing.assert_frame_equal(numbers(got), numbers(ref))
    # the parts, too, hold each case once
    ids = [c for f in sorted((out / "parts").glob("part-*.arrow")) for c in read_table(f)["case_id"].to_pylist()]
    assert sorted(set(ids)) == sorted(per_case.index) and len(ids) == len(got)
    assert not list(out.rglob(".tmp-*"))
    assert not (out / ".sweep.lock").exists()


def sweep_cmd(g: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "sweeps", "run", str(g), "--out", str(out), "--builder", TOY, "--quiet", *extra]


def run_cli(args: list[str], timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(args, capture_output=True, text=True, timeout=timeout)


def cli(args: list[str], prog: str = "sweep") -> subprocess.CompletedProcess:
    """``sweep ARGS`` (or ``bridgevib ARGS``) run by its ``main()`` in this process (its cases still
    run in other processes: a forked copy, loky workers), as a CompletedProcess."""
    import io
    from contextlib import redirect_stderr, redirect_stdout

    if prog == "sweep":
        from sweeps.cli import main
    else:
        from bridgevib.cli import main
    if args[:3] == [sys.executable, "-m", "sweeps"]:
        args = args[3:]
    o, e = io.StringIO(), io.StringIO()
    with redirect_stdout(o), redirect_stderr(e):
        try:
            rc = main(args)
        except SystemExit as x:
            rc = x.code
    return subprocess.CompletedProcess(args, rc, o.getvalue(), e.getvalue())


def one_line_error(r: subprocess.CompletedProcess, prog: str = "sweep") -> str:
    """The stderr of a refused command: one line ``prog: error: ...``, no traceback."""
    err = r.stderr.strip()
    assert "Traceback" not in err, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"{prog}: error: "), err
    return lines[0]


# ---------------------------------------------------------------------- processes
def _ppid_and_state(pid: int) -> tuple[int, str] | None:
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            rest = fh.read().rsplit(b")", 1)[1].split()
        return int(rest[1]), rest[0].decode()
    except (OSError, IndexError, ValueError):
        return None


def descendants(root: int) -> set[int]:
    """The processes below ``root`` now (from /proc)."""
    children: dict[int, list[int]] = {}
    for p in os.listdir("/proc"):
        if p.isdigit():
            st = _ppid_and_state(int(p))
            if st is not None:
                children.setdefault(st[0], []).append(int(p))
    out, todo = set(), [root]
    while todo:
        for c in children.get(todo.pop(), []):
            if c not in out:
                out.add(c)
                todo.append(c)
    return out


def running(pids: set[int]) -> set[int]:
    """Those of ``pids`` that still run (a zombie has ended)."""
    out = set()
    for p in pids:
        st = _ppid_and_state(p)
        if st is not None and st[1] not in ("Z", "X"):
            out.add(p)
    return out


def parts_of(out: Path) -> set[str]:
    return {f.name for f in (out / "parts").glob("part-*.arrow")} if (out / "parts").is_dir() else set()


def _sigint_as_at_a_terminal() -> None:
    """In the sweep's process before it starts: SIGINT at its default disposition, as for a
    command run at a terminal (a shell script's background job, which may run this suite,
    starts its commands with SIGINT ignored, and a sweep started so inherits that)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def signal_mid_run(cmd: list[str], out: Path, sig: int, min_parts: int, min_children: int) -> tuple[int, set, set]:
    """Start ``cmd``, wait for ``min_parts`` part files and ``min_children`` processes below it,
    send ``sig`` to the sweep's process alone (as timeout, systemd and Slurm's first signal
    do), and wait for it.  Returns (exit status, the processes seen below it, parts at its end)."""
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True, preexec_fn=_sigint_as_at_a_terminal
    )
    seen: set[int] = set()
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and proc.poll() is None:
            seen |= descendants(proc.pid)
            if len(parts_of(out)) >= min_parts and len(running(seen)) >= min_children:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the sweep ended before it was signalled: " + proc.stderr.read().decode()
        seen |= descendants(proc.pid)
        os.kill(proc.pid, sig)
        _, err = proc.communicate(timeout=30)
        at_end = parts_of(out)
    finally:
        if proc.poll() is None:  # pragma: no cover - a sweep that did not stop: clean up
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    proc.stderr_text = err.decode()
    return proc, seen, at_end


def assert_no_survivor(seen: set[int], out: Path, at_end: set[str], wait_s: float = 10.0) -> None:
    """Every process of the sweep has gone soon after it, and none wrote a part file after it."""
    deadline = time.monotonic() + wait_s
    while running(seen) and time.monotonic() < deadline:
        time.sleep(0.05)
    left = running(seen)
    assert not left, {p: Path(f"/proc/{p}/cmdline").read_bytes()[:120] for p in left}
    time.sleep(0.3)
    assert parts_of(out) == at_end  # nothing written after the sweep had gone


# ---------------------------------------------------------------------- 1. signals
#: variants that other test files also cover, run with BRIDGEVIB_SLOW_TESTS=1 (the suite's time)
SLOW = pytest.mark.skipif(
    not os.environ.get("BRIDGEVIB_SLOW_TESTS"), reason="covered elsewhere too; BRIDGEVIB_SLOW_TESTS=1 runs it"
)


@pytest.mark.skipif(not LINUX, reason="reads /proc")
@pytest.mark.parametrize(
    ("sig", "mode"),
    [
        (signal.SIGTERM, ["--jobs", "2", "--batch-size", "2"]),
        (signal.SIGHUP, ["--jobs", "1", "--batch-size", "2"]),
        (signal.SIGINT, ["--batch-size", "2"]),
        pytest.param(signal.SIGKILL, ["--jobs", "2", "--batch-size", "2"], marks=SLOW),  # tests/test_sweep_kill.py
    ],
    ids=["SIGTERM-jobs2", "SIGHUP-jobs1", "SIGINT-auto", "SIGKILL-jobs2"],
)
def test_a_signalled_sweep_stops_its_workers_releases_its_lock_and_resumes(tmp_path, reference, sig, mode):
    g = grid(tmp_path, delay=0.05)
    out = tmp_path / "out"
    cmd = sweep_cmd(g, out, *mode)
    n_children = 2 if mode[:2] == ["--jobs", "2"] else 1
    proc, seen, at_end = signal_mid_run(cmd, out, sig, min_parts=2, min_children=n_children)
    if sig == signal.SIGKILL:  # no handler runs: the lock stays (the next sweep takes it over)
        assert proc.returncode == -sig and (out / ".sweep.lock").exists()
    else:
        assert proc.returncode == 128 + sig, proc.stderr_text  # 130 SIGINT, 143 SIGTERM, 129 SIGHUP
        assert f"interrupted by {signal.Signals(sig).name}" in proc.stderr_text
        assert "--resume" in proc.stderr_text and "Traceback" not in proc.stderr_text
        assert not (out / ".sweep.lock").exists()
    assert not (out / "results.parquet").exists()
    assert len(seen) >= n_children
    assert_no_survivor(seen, out, at_end)
    n_done = len({c for f in at_end for c in read_table(out / "parts" / f)["case_id"].to_pylist()})
    assert 0 < n_done < N_CASES

    r = cli(sweep_cmd(g, out, "--jobs", "1", "--resume"))  # (the numbers do not depend on the jobs)
    assert r.returncode == 1, r.stderr  # the grid fails half its cases on purpose
    assert f"{N_CASES} cases ({N_CASES - n_done} run now, {n_done} from earlier parts)" in r.stdout
    assert_complete_and_identical(out, reference(0.05))


@pytest.mark.skipif(not LINUX, reason="reads /proc")
@pytest.mark.skipif(
    not os.environ.get("BRIDGEVIB_SLOW_TESTS"),
    reason="starts a Dask process cluster (tens of seconds); BRIDGEVIB_SLOW_TESTS=1 runs it",
)
def test_sigterm_to_a_sweep_on_its_own_dask_cluster_ends_the_cluster(tmp_path, reference):
    pytest.importorskip("distributed")
    g = grid(tmp_path, delay=0.05)
    out = tmp_path / "out"
    cmd = sweep_cmd(g, out, "--backend", "dask", "--jobs", "2", "--batch-size", "2")
    proc, seen, at_end = signal_mid_run(cmd, out, signal.SIGTERM, min_parts=2, min_children=2)
    assert proc.returncode == 143, proc.stderr_text
    assert not (out / ".sweep.lock").exists()
    assert_no_survivor(seen, out, at_end)
    r = cli(sweep_cmd(g, out, "--jobs", "1", "--resume"))
    assert r.returncode == 1, r.stderr
    assert_complete_and_identical(out, reference(0.05))


# ---------------------------------------------------------------------- 2./3. damaged files
def flip(f: Path, offset: int, n: int = 64) -> None:
    b = bytearray(f.read_bytes())
    for i in range(offset, min(offset + n, len(b))):
        b[i] ^= 0xFF
    f.write_bytes(bytes(b))


def finished_sweep(tmp_path: Path) -> tuple[Path, Path]:
    g = grid(tmp_path)
    out = tmp_path / "out"
    s = sweeps.run(g, out=out, jobs=1, batch_size=5, builder=TOY)
    assert s.n_cases == N_CASES
    return g, out


@pytest.mark.parametrize("where", [0.02, 0.4, 0.95])
def test_a_damaged_part_is_moved_aside_and_its_cases_run_again(tmp_path, reference, where):
    g, out = finished_sweep(tmp_path)
    parts = sorted((out / "parts").glob("part-*.arrow"))
    victim = parts[3]
    its_cases = read_table(victim)["case_id"].to_pylist() if where > 0.05 else None
    flip(victim, int(where * victim.stat().st_size))
    with pytest.raises(DamagedFileError, match=victim.name):
        read_table(victim)
    (out / "results.parquet").unlink()  # as after a stop before consolidation
    r = cli(sweep_cmd(g, out, "--resume", "--jobs", "1"))
    assert r.returncode == 1, r.stderr
    moved = out / "damaged" / "parts" / victim.name
    assert moved.exists() and not victim.exists()
    assert moved.read_bytes() != b""  # kept for inspection, as it was
    assert victim.name in r.stdout + r.stderr  # the output names it
    n_again = len(set(its_cases)) if its_cases else None
    if n_again:
        assert f"({n_again} run now, {N_CASES - n_again} from earlier parts)" in r.stdout
    assert_complete_and_identical(out, reference())


def test_resume_of_a_finished_sweep_with_a_damaged_part_rebuilds_it(tmp_path, reference):
    g, out = finished_sweep(tmp_path)
    victim = sorted((out / "parts").glob("part-*.arrow"))[1]
    flip(victim, victim.stat().st_size // 2)
    s = sweeps.run(g, out=out, jobs=1, resume=True, builder=TOY)
    assert [d[0].name for d in s.damaged] == [victim.name]
    assert_complete_and_identical(out, reference())


@pytest.mark.parametrize("where", [0.05, 0.3, 0.6, 0.97])
def test_a_damaged_results_file_is_an_error_never_numbers_and_resume_rebuilds_it(tmp_path, reference, where):
    g, out = finished_sweep(tmp_path)
    res = out / "results.parquet"
    flip(res, int(where * res.stat().st_size))
    with pytest.raises(DamagedFileError) as e:
        sweeps.load(out)
    msg = str(e.value)
    assert str(res) in msg and "--resume" in msg and "rebuilds" in msg
    s = sweeps.run(g, out=out, jobs=1, resume=True, builder=TOY)
    assert s.n_run == 0 and s.n_resumed == N_CASES
    assert_complete_and_identical(out, reference())


def test_sweep_report_and_assess_on_a_damaged_results_file_exit_3_naming_it(tmp_path):
    _, out = finished_sweep(tmp_path)
    res = out / "results.parquet"
    flip(res, res.stat().st_size // 2)
    for args in (["report", str(out)], ["assess", str(out)], ["assess", str(res)]):
        r = cli(args)
        assert r.returncode == 3, (args, r.stderr)
        line = one_line_error(r)
        assert str(res) in line and "is damaged" in line and "--resume" in line and "rebuilds it" in line, line
    assert not (out / "report").exists() or not list((out / "report").glob("*.png"))


# ---------------------------------------------------------------------- 4. the machine
def _can_mount() -> bool:
    return LINUX and os.geteuid() == 0 and shutil.which("mount") is not None


@contextlib.contextmanager
def tmpfs(path: Path, size: str, options: str = ""):
    path.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}{options}", "tmpfs", str(path)], capture_output=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.decode().strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


@pytest.mark.skipif(not _can_mount(), reason="mounts a small tmpfs (root on Linux)")
def test_a_full_disk_stops_the_sweep_with_one_line_and_resume_finishes_it(tmp_path, reference):
    g = grid(tmp_path)
    with tmpfs(tmp_path / "disk", "1m") as disk:
        out = disk / "out"
        filler = disk / "filler"
        # leave room for the folder, the manifest, the lock and a few part files (about 8 kB each)
        st = os.statvfs(disk)
        filler.write_bytes(b"\0" * (st.f_bavail * st.f_frsize - 60 * 1024))
        r = cli(sweep_cmd(g, out, "--jobs", "1", "--batch-size", "4"))
        assert r.returncode == 3, r.stdout + r.stderr
        line = one_line_error(r)
        assert "No space left on device" in line and str(out) in line and "--resume" in line
        # consistent: every part left is whole and verified, no temporary file, no lock
        left = sorted((out / "parts").glob("part-*.arrow"))
        assert 0 < len(left) < 12, left
        for f in left:
            read_table(f)
        assert not list(out.rglob(".tmp-*")) and not (out / ".sweep.lock").exists()
        assert not (out / "results.parquet").exists()
        # a full disk from the start: even the lock cannot be written, and none is left
        out2 = disk / "out2"
        out2.mkdir()
        r2 = cli(sweep_cmd(g, out2, "--jobs", "1"))
        assert r2.returncode == 3 and "No space left on device" in one_line_error(r2)
        assert not [p for p in out2.iterdir() if p.name.startswith(".sweep.lock")]
        filler.unlink()  # the user frees some space
        r = cli(sweep_cmd(g, out, "--jobs", "1", "--resume"))
        assert r.returncode == 1, r.stderr
        assert_complete_and_identical(out, reference())


@pytest.mark.skipif(not _can_mount(), reason="mounts a read-only tmpfs (root on Linux)")
def test_a_read_only_folder_is_one_line_exit_3(tmp_path):
    with tmpfs(tmp_path / "ro", "1m", ",ro") as ro:
        r = cli(sweep_cmd(grid(tmp_path), ro / "out", "--jobs", "1"))
        assert r.returncode == 3
        line = one_line_error(r)
        assert str(ro / "out") in line and "Read-only file system" in line


def test_an_out_that_is_a_file_or_under_one_and_an_unreachable_scheduler_are_exit_3(tmp_path):
    g = grid(tmp_path)
    f = tmp_path / "a_file"
    f.write_text("x")
    for out, cause in ((f, "not a folder"), (f / "sub", "Not a directory")):
        with pytest.raises(EnvironmentFault, match=cause):
            sweeps.run(g, out=out, jobs=1, builder=TOY)
    t = time.perf_counter()
    r = cli(sweep_cmd(g, tmp_path / "out", "--backend", "dask", "--scheduler", "tcp://127.0.0.1:1"))
    assert r.returncode == 3
    assert "tcp://127.0.0.1:1" in one_line_error(r) and "cannot reach the Dask scheduler" in r.stderr
    assert time.perf_counter() - t < 25  # not Client()'s 30 s of retries
    assert not (tmp_path / "out").exists()  # probed before anything is written
    assert f.read_text() == "x"


def test_bridgevib_run_of_a_folder_is_bad_input_and_an_out_that_is_a_file_exit_3(tmp_path):
    r = cli(["run", str(tmp_path)], prog="bridgevib")
    assert r.returncode == 2
    assert str(tmp_path) in one_line_error(r, "bridgevib")
    f = tmp_path / "a_file"
    f.write_text("x")
    r = cli(["run", "three_span_rough", "--out", str(f / "sub")], prog="bridgevib")
    assert r.returncode == 3, r.stderr
    assert str(f / "sub") in one_line_error(r, "bridgevib")
    assert f.read_text() == "x"


# ---------------------------------------------------------------------- 5. crashes
CRASH_GRID = """
[base]
engine = "toy"
bridge = {span_ft = 60, beams = 2}
""" + "".join(
    f'[[cases]]\n"vehicle.speed_mph" = {v}\n"surface.amplitude_in" = {a}\n'
    + ('"control.fail" = "crash"\n' if v == 40 and a == 0.5 else "")
    for v in (30, 40, 50)
    for a in (0.0, 0.5, 1.0)
)


@pytest.mark.parametrize(
    "mode",
    # with two workers: also tests/test_sweep_run.py (a crash recorded as WorkerCrashed)
    [[], pytest.param(["--jobs", "2", "--batch-size", "3"], marks=SLOW)],
    ids=["default-in-process", "jobs2"],
)
def test_a_crashing_case_is_recorded_and_resume_does_not_crash_on_it_again(tmp_path, mode):
    g = tmp_path / "crash.toml"
    g.write_text(CRASH_GRID)
    out = tmp_path / "out"
    r = cli(sweep_cmd(g, out, *mode))
    assert r.returncode == 1, r.stderr
    assert "1 failed" in r.stdout and "WorkerCrashed" in r.stdout
    df = sweeps.load(out)
    bad = (df["vehicle_speed_mph"] == 40) & (df["surface_amplitude_in"] == 0.5)
    crashed = df[bad]
    assert (crashed["error_type"] == "WorkerCrashed").all() and len(crashed) == 1
    assert (df.loc[~bad, "status"] == "ok").all()
    assert df["case_id"].nunique() == 9
    # the same numbers as the cases run alone, without the crashing ones
    ok_grid = tmp_path / "ok.toml"
    ok_grid.write_text(CRASH_GRID.replace('"control.fail" = "crash"', ""))
    ref = sweeps.load(sweeps.run(ok_grid, out=tmp_path / "ref", jobs=1, builder=TOY).out_dir)
    keep = ~bad
    cols = [c for c in df.columns if c not in TIMING and c not in ("case_id", "control_fail")]
    # (the crashed case is not built again for its row: its input columns that are not axes are
    # empty, and an integer column with an empty value is read as float; the values are the same)
    pd.testing.assert_frame_equal(
        df.loc[keep, cols].reset_index(drop=True),
        ref.loc[~((ref["vehicle_speed_mph"] == 40) & (ref["surface_amplitude_in"] == 0.5)), cols].reset_index(
            drop=True
        ),
        check_dtype=False,
    )
    before = {f.name: f.read_bytes() for f in (out / "parts").glob("part-*.arrow")}
    # --resume keeps the recorded crashes: nothing runs again
    r = cli(sweep_cmd(g, out, "--resume", *mode))
    assert r.returncode == 1 and "(0 run now, 9 from earlier parts)" in r.stdout, r.stdout + r.stderr
    assert {f.name: f.read_bytes() for f in (out / "parts").glob("part-*.arrow")} == before
    # --retry-failed runs it again (in this process: one case) and it crashes again, recorded once
    r = cli(sweep_cmd(g, out, "--resume", "--retry-failed"))
    assert r.returncode == 1 and "(1 run now, 8 from earlier parts)" in r.stdout, r.stdout + r.stderr
    again = sweeps.load(out)
    assert len(again) == len(df) and again["case_id"].nunique() == 9
    pd.testing.assert_frame_equal(
        again.drop(columns=TIMING + ["error"]).reset_index(drop=True), df.drop(columns=TIMING + ["error"])
    )


@pytest.mark.parametrize("mode", [[], ["--jobs", "2", "--batch-size", "3"]], ids=["in-process", "jobs2"])
def test_a_case_killed_by_a_signal_is_recorded_with_the_signal_and_no_dumps(tmp_path, mode):
    """A case that kills its process with SIGSEGV: the reason names the signal in every mode,
    and the workers print no fault dump of their threads."""
    g = tmp_path / "segv.toml"
    g.write_text(CRASH_GRID.replace('"control.fail" = "crash"', '"control.fail" = "segfault"'))
    out = tmp_path / "out"
    r = run_cli(sweep_cmd(g, out, *mode))
    assert r.returncode == 1, r.stdout + r.stderr
    df = sweeps.load(out)
    crashed = df[df["status"] != "ok"]
    assert len(crashed) == 1 and crashed["error_type"].item() == "WorkerCrashed"
    assert crashed["error"].item().endswith("died while running this case (killed by SIGSEGV)") or (
        crashed["error"].item() == "the process running this case died (killed by SIGSEGV)"
    ), crashed["error"].item()
    assert "Fatal Python error" not in r.stderr and "Current thread" not in r.stderr, r.stderr
    assert len(r.stderr.splitlines()) <= 2, r.stderr


# ---------------------------------------------------------------------- 6. memory
def test_an_n_steps_that_would_exhaust_memory_is_refused_before_computing(tmp_path):
    from bridgevib.examples import resolve_case_file

    case = resolve_case_file("three_span_rough")
    base = tmp_path / "big.toml"
    base.write_text(Path(case).read_text().replace("n_steps = 2000 ", "n_steps = 5000000 "))
    g = tmp_path / "bigg.toml"
    g.write_text('base = "big.toml"\n[product]\n"vehicle.speed_mph" = [50, 60]\n')
    out = tmp_path / "out"
    r = cli([sys.executable, "-m", "sweeps", "run", str(g), "--out", str(out), "--quiet"])
    assert r.returncode == 2
    line = one_line_error(r)
    assert "n_steps must be <= " in line and "got 5000000" in line and "memory budget of 2 GiB" in line
    largest = int(line.split("n_steps must be <= ")[1].split()[0])
    assert 100_000 < largest < 5_000_000
    assert not out.exists()  # refused before anything was computed or written


MEMORY_PROBE = r"""
import gc, json, resource, sys, tempfile
from pathlib import Path
from bridgevib.case import build_case, load_case
from bridgevib.examples import resolve_case_file
from bridgevib.io import write_parquet
from sweeps.rows import run_batch

def spec(d):
    return {"case": d, "case_id": "c", "index": 0, "study": "", "engine": "continuous", "axes": {}}

def status_kb(key):
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024
    raise KeyError(key)

def rss():  # the largest resident memory since the last reset (VmHWM), else since the start
    if Path("/proc/self/clear_refs").exists():
        return status_kb("VmHWM")
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024

def reset_peak():
    # the peak's count restarts from the memory held now (Linux >= 4.0: 5 > clear_refs), so
    # that a kernel compiled during the warm-up (LLVM's memory) is not taken for the run's
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return status_kb("VmRSS")
    except OSError:
        return rss()

small = load_case(resolve_case_file("three_span_rough"))
run_batch([spec(small)], None, True)  # the kernels loaded, the imports made
small["solver"]["n_steps"] = 4000
write_parquet(run_batch([spec(small)], None, True)[1], Path(tempfile.mkdtemp()) / "h.parquet")
d = load_case(resolve_case_file("three_span_rough"))
d["solver"]["n_steps"] = int(sys.argv[1])
estimate = build_case(d, "x").steps.memory_bytes
gc.collect()
rss0, peaks = reset_peak(), {}
for path in ("sweep run", "bridgevib run", "sweep run --histories"):  # the peak grows from one to the next
    if path == "bridgevib run":  # what the command does: run, then write the peaks and histories
        build_case(d, "x").run(raise_on_failure=False).to_parquet(tempfile.mkdtemp(), units="us")
    else:  # a worker's batch, then its part files
        rows, hist = run_batch([spec(d)], None, path.endswith("histories"))
        if hist is not None:
            write_parquet(hist, Path(tempfile.mkdtemp()) / "h.parquet")
        del rows, hist
    gc.collect()
    peaks[path] = rss() - rss0  # the largest resident memory of this path and those before it
print(json.dumps({"estimate": estimate, "peaks": peaks}))
"""


def test_the_memory_estimate_holds_what_a_run_really_holds():
    """The budget's estimate (stepping.decide_steps, from the engine's count of values per
    step) against the resident memory a case of 20000 steps adds to its process, in the three
    ways a case is run: a sweep's batch and its part file, the command's run and its Parquet
    files (US units), and a sweep's batch with --histories.  The estimate must hold each of
    them (so that the largest n_steps accepted fits the budget) and be within a factor 2 of
    the largest."""
    r = subprocess.run([sys.executable, "-c", MEMORY_PROBE, "20000"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout.strip().splitlines()[-1])
    est, peaks = got["estimate"], got["peaks"]
    for path, peak in peaks.items():
        assert peak <= est, (path, peak / est)
    assert max(peaks.values()) > est / 2, {k: v / est for k, v in peaks.items()}


def test_workers_holding_the_engines_memos_are_not_restarted_as_leaking(tmp_path):
    """A sweep of long crossings on two workers: the continuous engine's memos of per-step
    arrays (bounded in bytes, by design) grow a worker past loky's 300 MB leak threshold, which
    restarted it mid-run with "A worker stopped while some jobs were given to the executor";
    the workers tell loky what they hold by design (sweeps.execution.worker_holds_bytes)."""
    from bridgevib.continuous.simulate import MEMO_MAX_BYTES
    from bridgevib.examples import resolve_case_file
    from bridgevib.stepping import CASE_MEMORY_BUDGET_BYTES

    base = tmp_path / "long.toml"
    case = Path(resolve_case_file("three_span_rough")).read_text()
    base.write_text(case.replace("n_steps = 2000 ", "n_steps = 60000 "))
    g = tmp_path / "long_grid.toml"
    g.write_text('base = "long.toml"\n[product]\n"vehicle.speed_mph" = [46, 48, 50, 52, 54, 56, 58, 60, 62, 64]\n')
    cmd = [sys.executable, "-m", "sweeps", "run", str(g), "--out", str(tmp_path / "out"), "--quiet"]
    r = run_cli([*cmd, "--jobs", "2", "--batch-size", "1"], timeout=300)
    assert r.returncode == 0, r.stderr
    assert "A worker stopped" not in r.stderr and "Warning" not in r.stderr, r.stderr
    from sweeps.execution import worker_holds_bytes

    assert worker_holds_bytes() >= CASE_MEMORY_BUDGET_BYTES + 4 * MEMO_MAX_BYTES


# ---------------------------------------------------------------------- 7. the lock
def _lock(out: Path) -> Path:
    out.mkdir(exist_ok=True)
    return out / ".sweep.lock"


def test_an_empty_or_garbled_lock_is_refused_with_how_to_recover(tmp_path, reference):
    g = grid(tmp_path)
    out = tmp_path / "out"
    lock = _lock(out)
    for content in (b"", b"\x00\x00\x00", b'{"pid": 12', b"[1, 2]", b'{"host": "x"}'):
        lock.write_bytes(content)
        with pytest.raises(EnvironmentFault) as e:
            sweeps.run(g, out=out, jobs=1, builder=TOY)
        msg = str(e.value)
        assert str(lock) in msg and "unreadable" in msg and f"delete {lock}" in msg, content
        assert lock.read_bytes() == content and not (out / "parts").exists()
    r = cli(sweep_cmd(g, out, "--jobs", "1"))
    assert r.returncode == 3 and "unreadable" in one_line_error(r)
    lock.unlink()  # as the message says
    sweeps.run(g, out=out, jobs=1, builder=TOY)
    assert_complete_and_identical(out, reference())


@pytest.mark.skipif(not LINUX, reason="reads /proc")
def test_a_lock_whose_pid_is_now_another_process_is_taken_over(tmp_path, reference):
    g = grid(tmp_path)
    out = tmp_path / "out"
    lock = _lock(out)
    other = subprocess.Popen(["sleep", "60"])  # a live process that is not a sweep (pid reuse)
    try:
        held = {"pid": other.pid, "host": platform.node(), "created_utc": "2000-01-01T00:00:00+00:00"}
        lock.write_text(json.dumps(held))  # no process holds its flock
        s = sweeps.run(g, out=out, jobs=1, builder=TOY)
        assert s.n_cases == N_CASES
        # the report says whose lock it took over, and why
        assert s.took_over_lock["pid"] == other.pid and s.took_over_lock["state"] == "reused"
        assert f"lock of an earlier sweep (pid {other.pid} on {platform.node()}" in s.report()
        assert "its pid now belongs to another process" in s.report()
        lock.write_text(json.dumps({"pid": other.pid, "host": platform.node()}))  # an old lock: no start time
        s = sweeps.run(g, out=out, jobs=1, builder=TOY, overwrite=True)
        assert other.poll() is None  # left alone
        assert s.took_over_lock is not None
        ended = subprocess.Popen(["true"])
        ended.wait()
        lock.write_text(json.dumps({"pid": ended.pid, "host": platform.node()}))
        s = sweeps.run(g, out=out, jobs=1, builder=TOY, overwrite=True)
        assert s.took_over_lock["state"] == "gone" and "it had ended" in s.report()
        s = sweeps.run(g, out=out, jobs=1, builder=TOY, overwrite=True)  # no lock left: nothing taken over
        assert s.took_over_lock is None and "Took over" not in s.report()
    finally:
        other.kill()
        other.wait()
    assert_complete_and_identical(out, reference())


def test_a_lock_of_a_running_sweep_is_refused_naming_it_and_how_to_recover(tmp_path):
    from sweeps.storage import OutLock, _identity

    g = grid(tmp_path)
    out = tmp_path / "out"
    lock = _lock(out)
    with OutLock(out):  # this process: a live sweep holding the lock
        with pytest.raises(EnvironmentFault) as e:
            sweeps.run(g, out=out, jobs=1, builder=TOY)
        msg = str(e.value)
        assert f"pid {os.getpid()}" in msg and "wait for it to finish" in msg and f"kill {os.getpid()}" in msg
        assert lock.exists()
    lock.write_text(json.dumps(dict(_identity(), host="elsewhere.example")))
    with pytest.raises(EnvironmentFault, match=f"delete {lock}"):
        sweeps.run(g, out=out, jobs=1, builder=TOY)


def _race_for_the_lock(out: Path, start: float, report: int, release: int) -> None:
    """In a forked child: take out's lock at ``start``, say what happened, and hold the lock
    until the test lets go."""
    from sweeps.storage import OutLock

    code = 0
    try:
        while time.time() < start:
            pass
        try:
            with OutLock(out):
                os.write(report, b"took\n")
                os.read(release, 1)  # held until the test has heard from every process
        except EnvironmentFault as e:
            os.write(report, f"refused {e}\n".encode())
    except BaseException:  # noqa: BLE001
        code = 1
    finally:
        os._exit(code)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="forks")
def test_sweeps_racing_for_one_folder_one_takes_the_lock(tmp_path):
    """Four processes try to take one folder's lock at the same instant, five times: each time
    exactly one takes it (and holds it until all have tried), the others are refused naming
    it, and it is released complete."""
    out = tmp_path / "out"
    out.mkdir()
    for _ in range(5):
        start = time.time() + 0.3
        pids, reads, releases = [], [], []
        for _ in range(4):
            r, w = os.pipe()
            rr, rw = os.pipe()
            pid = os.fork()
            if pid == 0:
                for fd in reads + releases + [r, rw]:  # the other ends: EOF reaches whoever waits
                    os.close(fd)
                _race_for_the_lock(out, start, w, rr)
            os.close(w)
            os.close(rr)
            pids.append(pid)
            reads.append(r)
            releases.append(rw)
        said = []
        for r in reads:
            with os.fdopen(r, "rb") as fh:
                said.append(fh.readline().decode().strip())
        for rw in releases:
            os.close(rw)
        assert all(os.waitpid(pid, 0)[1] == 0 for pid in pids)
        assert sum(x == "took" for x in said) == 1, said
        assert all(x == "took" or ("refused" in x and "held by a running sweep" in x) for x in said), said
        assert not list(out.iterdir())  # the lock released, no temporary lock left


# ---------------------------------------------------------------------- 8. options and plans
@pytest.mark.parametrize(
    ("option", "value"),
    [("--batch-size", "0"), ("--batch-size", "-3"), ("--max-cases", "0"), ("--max-cases", "-1"), ("--jobs", "0")],
)
def test_bad_options_are_refused_with_exit_2_before_anything_is_written(tmp_path, option, value):
    from sweeps.cli import main

    out = tmp_path / "out"
    args = ["run", str(grid(tmp_path)), "--out", str(out), "--builder", TOY, "--quiet", option, value]
    import io
    from contextlib import redirect_stderr

    err = io.StringIO()
    with redirect_stderr(err):
        rc = main(args)
    assert rc == 2
    line = err.getvalue().strip()
    assert line.startswith("sweep: error: ") and "\n" not in line
    assert f"'{option}'" in line and f"got {value}" in line
    assert not out.exists()


def test_sweep_plan_of_ten_million_cases_answers_at_once(tmp_path):
    g = tmp_path / "huge.toml"
    g.write_text("""
[base]
engine = "toy"
[product]
"vehicle.speed_mph" = {start = 1, stop = 1000, step = 1}
"bridge.span_ft" = {start = 1, stop = 100, step = 1}
"surface.amplitude_in" = {start = 0.01, stop = 1.0, num = 100}
""")
    r = cli(["plan", str(g), "--max-cases", "10000000", "--no-time", "--builder", TOY])
    assert r.returncode == 0, r.stderr
    assert "10000000 cases" in r.stdout and "every case validated" in r.stdout


def test_one_flipped_bit_anywhere_is_an_error_or_changes_nothing(tmp_path):
    """bridgevib.io's claim, on a sample of positions of a real sweep file (Parquet): a flipped
    bit gives DamagedFileError, or (in bytes that carry no value: padding, statistics) the very
    same table and metadata; never other numbers."""
    from bridgevib.io import read_metadata

    _, out = finished_sweep(tmp_path)
    src = out / "results.parquet"
    good, meta = read_table(src), read_metadata(src)
    good_df = good.to_pandas()
    raw = src.read_bytes()
    f = tmp_path / "flipped.parquet"
    n_err = 0
    positions = range(0, len(raw), max(1, len(raw) // 400))
    for pos in positions:
        b = bytearray(raw)
        b[pos] ^= 1 << (pos % 8)
        f.write_bytes(bytes(b))
        try:
            t = read_table(f)
        except DamagedFileError:
            n_err += 1
            continue
        assert t.schema.equals(good.schema, check_metadata=True) and read_metadata(f) == meta, pos
        assert t.to_pandas().equals(good_df), pos  # NaN where NaN was, every other value the same
    assert n_err > 0.5 * len(positions)  # most bytes carry a value, a length or a checksum (measured: 256 of 404)


def test_every_flipped_bit_of_a_part_file_is_an_error(tmp_path):
    """A part file (an Arrow stream and the SHA-256 of all its bytes) is covered byte for byte:
    a flipped bit anywhere in it, its trailer included, is DamagedFileError, as is the file cut
    short; the file as written reads back as the batch's table, with its provenance."""
    from bridgevib.io import read_metadata, read_schema

    _, out = finished_sweep(tmp_path)
    src = sorted((out / "parts").glob("part-*.arrow"))[0]
    good = read_table(src)
    assert read_metadata(src)["plan_sha256"] == read_metadata(out / "results.parquet")["plan_sha256"]
    assert read_schema(src).equals(good.schema, check_metadata=True) and good.num_rows > 0
    raw = src.read_bytes()
    f = tmp_path / "flipped.arrow"
    positions = sorted({*range(0, len(raw), max(1, len(raw) // 300)), *range(len(raw) - 40, len(raw))})
    for pos in positions:
        b = bytearray(raw)
        b[pos] ^= 1 << (pos % 8)
        f.write_bytes(bytes(b))
        with pytest.raises(DamagedFileError, match="flipped.arrow"):
            read_table(f)
    for n in (0, 10, len(raw) // 2, len(raw) - 1):
        f.write_bytes(raw[:n])
        with pytest.raises(DamagedFileError):
            read_table(f)
    f.write_bytes(raw)
    assert read_table(f).to_pandas().equals(good.to_pandas())


@pytest.mark.parametrize(
    ("key", "old", "new"),
    [
        ("n_cases", "48", "40"),
        ("grid_sha256", None, None),
        ("plan_sha256", None, None),
        ("state", '"complete"', '"running"'),
        ("batch_size", "5", "4"),
    ],
)
def test_a_flipped_bit_in_the_run_record_is_reported(tmp_path, key, old, new):
    """sweep.json carries the SHA-256 of its content: a change that keeps it valid JSON is
    found by --resume, which moves it aside, says so and writes it anew."""
    g, out = finished_sweep(tmp_path)
    rec = out / "sweep.json"
    text = rec.read_text()
    value = json.loads(text)[key]
    if old is None:  # a hex digest: one digit changed
        old, new = f'"{value}"', f'"{value[:-1]}{"0" if value[-1] != "0" else "1"}"'
    assert f'"{key}": {old}' in text
    rec.write_text(text.replace(f'"{key}": {old}', f'"{key}": {new}'))
    json.loads(rec.read_text())  # still valid JSON
    with pytest.raises(DamagedFileError, match="does not match its checksum"):
        storage.read_manifest(out)
    s = sweeps.run(g, out=out, jobs=1, resume=True, builder=TOY)
    assert s.n_run == 0 and "Damaged run record" in s.report() and "sweep.json" in s.report(), s.report()
    assert (out / "damaged" / "sweep.json").read_text() == text.replace(f'"{key}": {old}', f'"{key}": {new}')
    assert storage.read_manifest(out)["n_cases"] == N_CASES


def test_resume_with_another_grid_is_refused_naming_both_unless_asked(tmp_path):
    g, out = finished_sweep(tmp_path)
    other = tmp_path / "other.toml"
    other.write_text(GRID.replace("DELAY", "0.0").replace("stop = 120", "stop = 60"))
    before = sorted(f.name for f in (out / "parts").iterdir())
    with pytest.raises(sweeps.SweepError) as e:
        sweeps.run(other, out=out, jobs=1, resume=True, builder=TOY)
    assert str(g) in str(e.value) and str(other) in str(e.value) and "--resume-other-grid" in str(e.value)
    assert sorted(f.name for f in (out / "parts").iterdir()) == before  # nothing written
    r = cli(sweep_cmd(other, out, "--resume", "--jobs", "1"))
    assert r.returncode == 2 and str(other) in one_line_error(r)
    # without the record, the parts' provenance names the grid
    (out / "sweep.json").unlink()
    with pytest.raises(sweeps.SweepError, match="holds a sweep of the grid"):
        sweeps.run(other, out=out, jobs=1, resume=True, builder=TOY)
    s = sweeps.run(other, out=out, jobs=1, resume=True, builder=TOY, other_grid=True)
    assert s.n_run == 0 and s.n_cases == 24  # its cases are among the first grid's


def test_every_flipped_bit_before_the_footer_is_an_error(tmp_path):
    """The bytes before a Parquet file's footer (the leading magic, the page headers with their
    statistics, the pages) carry a digest of their own: a flip there is always DamagedFileError,
    also where it changes no value read (the leading magic, a page header's min or max); and
    --resume moves a damaged part aside naming it."""
    import pyarrow.parquet as pq_

    g, out = finished_sweep(tmp_path)
    raw = (out / "results.parquet").read_bytes()
    footer_start = len(raw) - 8 - int.from_bytes(raw[-8:-4], "little")
    f = tmp_path / "flipped.parquet"
    unseen_by_pyarrow = 0
    for pos in [0, 1, 2, 3, *range(4, footer_start, max(1, footer_start // 150))]:
        b = bytearray(raw)
        b[pos] ^= 1 << (pos % 8)
        f.write_bytes(bytes(b))
        with pytest.raises(DamagedFileError, match="leading magic bytes" if pos < 4 else None):
            read_table(f)
        with contextlib.suppress(Exception):
            pq_.read_table(f, page_checksum_verification=True)
            unseen_by_pyarrow += 1
    assert unseen_by_pyarrow >= 4  # the leading magic at least: pyarrow's own checks miss it
    # a part's first byte flipped: --resume names it and moves it aside
    src = sorted((out / "parts").glob("part-*.arrow"))[0]
    raw = src.read_bytes()
    b = bytearray(raw)
    b[0] ^= 1
    src.write_bytes(bytes(b))
    r = cli(sweep_cmd(g, out, "--resume", "--jobs", "1"))
    assert src.name in r.stdout + r.stderr and "do not match their checksum" in r.stdout + r.stderr, r.stdout + r.stderr
    assert not src.exists() and (out / "damaged" / "parts" / src.name).exists()


@pytest.mark.parametrize("spare_core", [True, False])
def test_parts_verified_as_their_batches_finish_are_not_read_again_and_give_the_same_dataset(
    tmp_path, reference, monkeypatch, spare_core
):
    # with a core to spare, the parent reads and verifies each part when its batch is done
    # (sweeps.storage.VerifiedParts), and the consolidation reads none of them again; without,
    # the consolidation reads each part once (not for its inputs and again for the stream).
    # The dataset is the one of reading them at the end either way.
    from sweeps import execution, storage

    kept, reads, during = [], [], []
    consolidate = storage.consolidate

    def watched(*args, **kw):
        kept.append(len(kw["verified"]))
        start = len(reads)
        try:
            return consolidate(*args, **kw)
        finally:
            during.extend(reads[start:])  # the parts read by the consolidation

    def counted(f, *a, **kw):
        if "parts" in Path(f).parts:
            reads.append(Path(f).name)
        return read_table(f, *a, **kw)

    monkeypatch.setattr(execution, "consolidate", watched)
    monkeypatch.setattr(execution, "_spare_core", lambda *a: spare_core)  # whatever this machine's cores
    g = grid(tmp_path)
    out = tmp_path / "out"
    monkeypatch.setattr(storage, "read_table", counted)
    monkeypatch.setattr(storage, "read_schema", lambda f: counted(f).schema)
    s = sweeps.run(g, out=out, jobs=1, batch_size=5, builder=TOY)
    assert s.n_cases == N_CASES
    names = sorted(p.name for p in (out / "parts").glob("part-*.arrow"))
    assert kept == [len(names) if spare_core else 0] and len(names) == 10
    # every part read once: while the sweep ran (and not again), or by the consolidation
    assert sorted(during) == ([] if spare_core else names)
    assert sorted(reads) == names
    assert_complete_and_identical(out, reference())


def test_a_kept_part_changed_since_is_read_again_and_a_damaged_one_is_never_kept(tmp_path):
    from sweeps.storage import VerifiedParts

    _, out = finished_sweep(tmp_path)
    first, second, third = sorted((out / "parts").glob("part-*.arrow"))[:3]
    v = VerifiedParts()
    v.add(first)
    v.add(second)
    assert len(v) == 2 and v.nbytes > 0
    got, again = v.get(first), read_table(first)
    assert got.schema.equals(again.schema, check_metadata=True) and got.to_pandas().equals(again.to_pandas())
    assert v.get(first) is not None  # still kept after a get
    assert v.get(first, pop=True) is not None and v.get(first) is None  # popped
    shutil.copy(third, second)  # another file under the kept one's name
    assert v.get(second) is None
    flip(third, third.stat().st_size // 2)
    v.add(third)
    assert v.get(third) is None and len(v) == 1  # a damaged part is not kept (the stream reports it)
    small = VerifiedParts(max_bytes=1)
    small.add(first)
    assert len(small) == 0  # the bound: nothing above it is kept


def test_parts_are_read_early_only_when_a_core_waits_for_the_parent(monkeypatch):
    from sweeps.execution import _spare_core

    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    assert _spare_core(1, "loky", None) and not _spare_core(2, "loky", None)
    assert _spare_core(1, "sequential", None) and not _spare_core(3, "loky", None)
    assert _spare_core(2, "dask", "tcp://10.0.0.5:8786") and not _spare_core(2, "dask", None)


def _rewrite_record(src: Path, dst: Path, edit) -> None:
    """``src`` written again to ``dst`` page for page by pyarrow, its checksum record edited
    by ``edit`` (as a writer of another version of this package would have left it)."""
    from bridgevib.io import DIGEST_KEY

    pf = pq.ParquetFile(src)
    rec = json.loads(pf.metadata.metadata[DIGEST_KEY])
    t = pf.read()
    with pq.ParquetWriter(dst, t.schema, write_page_checksum=True) as w:
        w.write_table(t)
        w.add_key_value_metadata({DIGEST_KEY: json.dumps(edit(rec))})


def test_a_file_written_before_the_pages_digest_reads_and_a_flipped_record_key_does_not(tmp_path):
    """A results file whose checksum record predates the digest of the bytes before the footer
    (its keys: columns, fields, metadata, rows) is read, verified by its column digests; the
    same record with the key "data" flipped to another name is damage."""
    import pyarrow as pa

    from bridgevib.io import write_parquet

    src = tmp_path / "new.parquet"
    write_parquet(pa.table({"x": [1.0, 2.0, 3.0], "s": ["a", "b", "c"]}), src, metadata={"k": "v"})
    old = tmp_path / "old.parquet"
    _rewrite_record(src, old, lambda r: {k: v for k, v in r.items() if k != "data"})
    assert read_table(old).column("x").to_pylist() == [1.0, 2.0, 3.0]
    flipped = tmp_path / "flipped.parquet"
    _rewrite_record(src, flipped, lambda r: {("dbta" if k == "data" else k): v for k, v in r.items()})
    with pytest.raises(DamagedFileError, match="no digest of its pages"):
        read_table(flipped)
