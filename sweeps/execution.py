"""Running a plan: in a forked copy of this process, on local workers (joblib/loky; each writes
its own part files) or on a Dask cluster; a case that kills the process running it is isolated
to its case (``WorkerCrashed``) in every mode.  :func:`run` and :func:`run_plan` are the sweep's
entry points.

Faults (sweeps/README.md, "Faults"): SIGINT, SIGTERM and SIGHUP stop the sweep alike
(:class:`~sweeps.errors.SweepInterrupted`: the workers are stopped, the lock released); a
worker never outlives its sweep and never writes once the sweep has gone; the machine's faults
(disk full, a folder that cannot be written, a scheduler that cannot be reached) are an
:class:`~sweeps.errors.EnvironmentFault` naming the path and the cause.

The three ways of running (the forked copy, loky, Dask) share one module with the signals and
the crash isolation because each must do all of it alike: the same batches, the same crash
record in the same words, the same stop on a signal."""

from __future__ import annotations

import contextlib
import datetime as _dt
import faulthandler
import itertools
import math
import os
import re
import signal
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from bridgevib._process import die_with_parent, watch_parent
from bridgevib.errors import InputError
from bridgevib.io import DamagedFileError, read_metadata, read_table, write_arrow

from .errors import EnvironmentFault, SweepError, SweepInterrupted
from .planning import CaseSpec, Plan, make_plan
from .progress import Progress
from .rows import failed_frame, run_batch
from .rows import spec_dict as _spec_dict
from .storage import (
    PART_SUFFIX,
    CaseIndex,
    OutLock,
    SweepSummary,
    VerifiedParts,
    clean_tmp,
    consolidate,
    default_out_dir,
    fault,
    part_files,
    part_name,
    provenance,
    quarantine,
    read_manifest,
    scan_parts,
    summarise,
    write_batch,
    write_manifest,
)

__all__ = ["run", "run_plan", "AUTO_IN_PROCESS_S", "check_run_options"]


# ---------------------------------------------------------------------- run
#: with ``jobs`` not given, a sweep whose cases would take less than this in one process
#: (timed on the second case of each engine) runs in this process: starting two workers and
#: loading their kernels costs about 1.5-2 s here, so two workers gain only on longer sweeps.
AUTO_IN_PROCESS_S = 3.0

_BACKENDS = ("loky", "dask", "threading", "sequential")  # the last two: tests and debugging only
_SCHEDULER = re.compile(r"^((tcp|tls|ucx|inproc|ws|wss)://\S+|[A-Za-z0-9_.\-\[\]:]+:\d+)$")


def _auto_batch(n: int, jobs: int) -> int:
    """About n / (8 jobs) cases per task, between 1 and 128: enough tasks to balance the
    workers, few enough part files (each costs a write, two fsyncs and a read).  Within
    [half of that, that], the size whose tasks, dealt to the workers in turn, load them most
    evenly (:func:`_dealt_gap`; the largest such size): 2400 cases on 2 jobs are 20 tasks of
    120, not 18 of 128 and one of 96, one worker running the last task alone.  On several
    jobs the last tasks of this size are cut smaller (:func:`_batch_size`)."""
    jobs = max(1, jobs)
    first = max(1, min(128, math.ceil(n / (jobs * 8))))
    if n <= 0:
        return first
    best, gap = first, _dealt_gap(n, first, jobs)
    for b in range(first - 1, max(1, first // 2) - 1, -1):
        g = _dealt_gap(n, b, jobs)
        if g < gap:
            best, gap = b, g
    return best


def _dealt_gap(n: int, size: int, jobs: int) -> int:
    """How many more cases one worker gets than another when ``n`` cases, in tasks of ``size``
    (the last one smaller), are dealt to ``jobs`` workers in turn."""
    t = math.ceil(n / size)
    loads = [((t - w + jobs - 1) // jobs) * size for w in range(jobs)]
    loads[(t - 1) % jobs] -= t * size - n
    return max(loads) - min(loads)


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def check_run_options(
    jobs=None,
    batch_size=None,
    max_cases=None,
    backend="loky",
    scheduler=None,
    resume=False,
    overwrite=False,
    retry_failed=False,
    cli: bool = False,
) -> None:
    """Validate a sweep's options as case keys are validated, before anything is read or
    computed: :class:`~bridgevib.errors.InputError` names the option (``--batch-size`` with
    ``cli``, else ``batch_size``), its value and what is allowed."""

    def name(n: str) -> str:
        return "--" + n.replace("_", "-") if cli else n

    if jobs is not None and (not _is_int(jobs) or jobs == 0):
        raise InputError(name("jobs"), jobs, "an integer >= 1, or negative to count back from the cores (-1 = all)")
    if batch_size is not None and (not _is_int(batch_size) or batch_size < 1):
        raise InputError(name("batch_size"), batch_size, "an integer >= 1")
    if max_cases is not None and (not _is_int(max_cases) or max_cases < 1):
        raise InputError(name("max_cases"), max_cases, "an integer >= 1")
    if backend not in (("loky", "dask") if cli else _BACKENDS):
        raise InputError(name("backend"), backend, "'loky' or 'dask'")
    if scheduler is not None:
        if not isinstance(scheduler, str) or not _SCHEDULER.match(scheduler):
            raise InputError(
                name("scheduler"), scheduler, "a Dask scheduler address (tcp://host:8786, tls://..., host:port)"
            )
        if backend != "dask":
            raise InputError(name("scheduler"), scheduler, "given with the dask backend only (--backend dask)")
    if resume and overwrite:
        raise InputError(name("overwrite"), overwrite, "false with --resume (one or the other)")
    if retry_failed and overwrite:
        raise InputError(name("retry_failed"), retry_failed, "false with --overwrite (it retries a sweep's failures)")


@dataclass(frozen=True)
class _Written:
    """What a worker that wrote its own part file sends back."""

    first_case_id: str
    n_failed: int


# ---------------------------------------------------------------------- workers' side
class _SweepGone(Exception):
    """The sweep that started this worker has gone: write nothing."""


def _watch_parent(parent_pid: int) -> None:
    """In a worker: end this process as soon as the sweep (its parent) has gone, so that no
    worker outlives its sweep (a SIGKILL of the sweep included).  Started once per process."""
    watch_parent(parent_pid, name="sweep-parent-watch")  # not in a worker (threading backend): nothing
    _no_fault_dumps(parent_pid)


def _no_fault_dumps(sweep_pid: int | None) -> None:
    """In a worker (not the sweep's process ``sweep_pid``): no traceback dump of every thread
    on stderr when a case kills it (loky enables :mod:`faulthandler` in its workers); the case
    is recorded with the signal that killed it (:func:`_crash_reason`).  And loky told what a
    worker holds by design (:func:`worker_holds_bytes`)."""
    if sweep_pid is not None and sweep_pid != os.getpid():
        faulthandler.disable()
        _loky_knows_what_a_worker_holds()


def worker_holds_bytes() -> int:
    """The memory a worker may hold beyond its size after its first batch, by design, bytes:
    one case's arrays (the per-case budget, :data:`bridgevib.stepping.CASE_MEMORY_BUDGET_BYTES`)
    and the continuous engine's memos of per-step arrays (each bounded in bytes)."""
    from bridgevib._memo import Memo
    from bridgevib.continuous import simulate
    from bridgevib.stepping import CASE_MEMORY_BUDGET_BYTES

    memos = sum(m.max_bytes for m in vars(simulate).values() if isinstance(m, Memo) and m.max_bytes)
    return CASE_MEMORY_BUDGET_BYTES + memos


def _loky_knows_what_a_worker_holds() -> None:
    """loky restarts a worker whose resident memory has grown by more than 300 MB since its
    first task, taking it for a leak, and warns "A worker stopped while some jobs were given to
    the executor" when jobs were waiting.  The engine's memos of per-step arrays grow past that
    by design in a sweep of long crossings (several 256 MiB memos), so the threshold, loky's
    module global, is raised to what a worker holds by design; a leak beyond it is still found."""
    from joblib.externals.loky import process_executor

    holds = worker_holds_bytes()
    if getattr(process_executor, "_MAX_MEMORY_LEAK_SIZE", holds) < holds:
        process_executor._MAX_MEMORY_LEAK_SIZE = holds


def _run_batch_in_worker(specs: list[dict], builder, histories: bool, sweep_pid: int | None = None):
    """:func:`~sweeps.rows.run_batch` as a worker's task (no fault dumps)."""
    _no_fault_dumps(sweep_pid)
    return run_batch(specs, builder, histories)


def _parent_check(parent_pid: int | None):
    """Called before a worker moves a file into place: nothing is written once the sweep has
    gone."""
    if parent_pid is None or parent_pid == os.getpid():
        return None

    def check():
        if os.getppid() != parent_pid:
            raise _SweepGone(f"the sweep (pid {parent_pid}) has gone")

    return check


def run_batch_to_files(
    specs: list[dict],
    builder,
    histories: bool,
    name: str,
    parts_dir: str,
    hist_dir: str | None,
    part_meta: dict,
    parent_pid: int | None = None,
) -> _Written:
    """Run a batch in a worker on this machine and write its part file there (the parent
    then only counts): the parent's work per batch stays small, so that it does not limit
    the workers.  The worker ends itself if the sweep (``parent_pid``) goes."""
    _watch_parent(parent_pid)
    peaks, hist = run_batch(specs, builder, histories)
    check = _parent_check(parent_pid)
    try:
        nf = write_batch(
            peaks, hist, name, Path(parts_dir), Path(hist_dir) if hist_dir else None, part_meta, check=check
        )
    except _SweepGone:
        os._exit(1)
    return _Written(specs[0]["case_id"], nf)


# ---------------------------------------------------------------------- signals
@contextlib.contextmanager
def _signals_stop_the_sweep():
    """SIGINT, SIGTERM and SIGHUP raise :class:`SweepInterrupted` in the main thread (the first
    one; later ones are ignored so that the clean-up runs to its end).  A signal whose
    handling the program has changed (nohup's ignored SIGHUP, a handler of its own) is left
    alone; outside the main thread nothing is installed."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired: list[int] = []

    def handler(signum, frame):
        if fired:
            return
        fired.append(signum)
        raise SweepInterrupted(signum)

    prev = {}
    for nm in ("SIGINT", "SIGTERM", "SIGHUP"):
        sig = getattr(signal, nm, None)
        if sig is None:
            continue
        cur = signal.getsignal(sig)
        if cur is (signal.default_int_handler if nm == "SIGINT" else signal.SIG_DFL):
            prev[sig] = cur
            signal.signal(sig, handler)
    try:
        yield
    finally:
        for sig, cur in prev.items():
            signal.signal(sig, cur)


# ---------------------------------------------------------------------- in this process, forked
class _ChildDied(Exception):
    def __init__(self, how: str, signum: int | None):
        self.how, self.signum = how, signum
        super().__init__(how)


def _describe_status(status: int) -> tuple[str, int | None]:
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        try:
            nm = signal.Signals(sig).name
        except ValueError:
            nm = f"signal {sig}"
        extra = "; out of memory?" if sig == signal.SIGKILL else ""
        return f"killed by {nm}{extra}", sig
    if os.WIFEXITED(status):
        return f"exit status {os.WEXITSTATUS(status)}", None
    return f"wait status {status}", None


class _Forked:
    """Runs batches one at a time in a forked copy of this process, so that a case that kills
    its interpreter (a segfault, ``os._exit``) kills that copy, not the sweep.  The copy is
    made when first needed and keeps the kernels it has loaded from batch to batch; it writes
    its batches' part files itself.  A fork costs milliseconds, not the seconds of starting a
    worker and loading its kernels."""

    def __init__(self, builder, histories: bool, files: tuple):
        self.builder, self.histories, self.files = builder, histories, files
        self.pid: int | None = None
        self.to_child = self.from_child = None  # multiprocessing connections (pickled messages)

    def _start(self) -> None:
        from multiprocessing import Pipe

        r1, w1 = Pipe(duplex=False)  # parent -> child
        r2, w2 = Pipe(duplex=False)  # child -> parent
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:  # the copy: never returns
            code = 0
            try:
                w1.close()
                r2.close()
                for nm in ("SIGTERM", "SIGHUP"):
                    if hasattr(signal, nm):
                        signal.signal(getattr(signal, nm), signal.SIG_DFL)
                signal.signal(signal.SIGINT, signal.SIG_IGN)  # the sweep stops it
                die_with_parent()
                if os.getppid() != parent:
                    os._exit(1)
                self._serve(r1, w2, parent)
            except BaseException:  # noqa: BLE001
                code = 1
            finally:
                os._exit(code)
        r1.close()
        w2.close()
        self.pid, self.to_child, self.from_child = pid, w1, r2

    def _serve(self, inbox, outbox, parent: int) -> None:
        parts_dir, hist_dir, part_meta = self.files[:3]
        check = _parent_check(parent)
        while True:
            try:
                msg = inbox.recv()
            except EOFError:  # the sweep has gone
                return
            if msg[0] == "exit":
                return
            _, specs, name = msg
            try:
                t0 = time.perf_counter()
                peaks, hist = run_batch(specs, self.builder, self.histories)
                dt = time.perf_counter() - t0
                nf = write_batch(
                    peaks, hist, name, Path(parts_dir), Path(hist_dir) if hist_dir else None, part_meta, check=check
                )
                outbox.send(("done", specs[0]["case_id"], nf, dt))
            except _SweepGone:
                os._exit(1)
            except OSError as e:
                outbox.send(("oserror", e.errno, e.strerror or str(e), e.filename))
            except Exception as e:  # noqa: BLE001
                outbox.send(("error", f"{type(e).__name__}: {e}"))

    def run(self, batch: list[CaseSpec]) -> tuple[_Written, float]:
        """Run one batch in the copy; raises _ChildDied if the copy died on it."""
        if self.pid is None:
            self._start()
        try:
            self.to_child.send(("run", [_spec_dict(c) for c in batch], part_name(batch)))
            reply = self.from_child.recv()
        except (EOFError, BrokenPipeError):  # the copy died
            reply = None
        if reply is None:
            how, sig = self._reap()
            raise _ChildDied(how, sig)
        if reply[0] == "done":
            return _Written(reply[1], reply[2]), reply[3]
        if reply[0] == "oserror":
            raise OSError(reply[1], reply[2], reply[3])
        raise SweepError(f"the process running the cases failed: {reply[1]}")

    def _reap(self) -> tuple[str, int | None]:
        _, status = os.waitpid(self.pid, 0)
        self._forget()
        return _describe_status(status)

    def _forget(self) -> None:
        for conn in (self.to_child, self.from_child):
            with contextlib.suppress(OSError):
                conn.close()
        self.pid = self.to_child = self.from_child = None

    def close(self, kill: bool = False) -> None:
        """End the copy: asked to exit (after its last batch), or killed (an interruption)."""
        if self.pid is None:
            return
        pid = self.pid
        if kill:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
        else:
            with contextlib.suppress(OSError):
                self.to_child.send(("exit",))
        with contextlib.suppress(ChildProcessError, OSError):
            os.waitpid(pid, 0)
        self._forget()


def _can_fork() -> bool:
    return hasattr(os, "fork") and hasattr(os, "waitpid")


class _InProcess:
    """The cases run here when there is no fork (the process is not isolated from them)."""

    def __init__(self, builder, histories: bool, files: tuple):
        self.builder, self.histories, self.files = builder, histories, files

    def run(self, batch: list[CaseSpec]) -> tuple[_Written, float]:
        parts_dir, hist_dir, part_meta = self.files[:3]
        t0 = time.perf_counter()
        peaks, hist = run_batch([_spec_dict(c) for c in batch], self.builder, self.histories)
        dt = time.perf_counter() - t0
        nf = write_batch(
            peaks, hist, part_name(batch), Path(parts_dir), Path(hist_dir) if hist_dir else None, part_meta
        )
        return _Written(batch[0].case_id, nf), dt

    def close(self, kill: bool = False) -> None:
        pass


def _run_local(batch: list[CaseSpec], local, builder, write) -> float | None:
    """One batch on the local runner; a case that kills the runner's process is found (the
    batch split into single cases) and recorded as failed (``WorkerCrashed``).  Returns the
    time of the cases (None if a crash was recorded)."""
    queue = deque([batch])
    t = 0.0
    crashed = False
    while queue:
        b = queue.popleft()
        try:
            w, dt = local.run(b)
        except _ChildDied as e:
            if e.signum in _STOP_SIGNALS:
                raise SweepInterrupted(e.signum) from None  # the sweep's processes were signalled
            if len(b) > 1:
                queue.extendleft(reversed([[sp] for sp in b]))
                continue
            write(
                failed_frame(_spec_dict(b[0]), "WorkerCrashed", f"the process running this case died ({e.how})"),
                None,
                b,
            )
            crashed = True
            continue
        write(w, None, b)
        t += dt
    return None if crashed else t


_STOP_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))


# ---------------------------------------------------------------------- run_plan
def run_plan(
    plan: Plan,
    out: str | Path | None = None,
    jobs: int | None = None,
    batch_size: int | None = None,
    resume: bool = False,
    overwrite: bool = False,
    histories: bool = False,
    backend: str = "loky",
    scheduler: str | None = None,
    quiet: bool = True,
    builder: Callable | str | None = None,
    progress_stream=None,
    warm: bool = True,
    retry_failed: bool = False,
    other_grid: bool = False,
) -> SweepSummary:
    """Run a validated :class:`~sweeps.planning.Plan`; see :func:`sweeps.run`.

    The output folder is locked (``DIR/.sweep.lock``: the pid, host and start time of the
    process) for the duration of the run: a second sweep writing into the same folder is
    refused, and a lock left by a sweep that has ended is taken over.
    """
    check_run_options(jobs, batch_size, None, backend, scheduler, resume, overwrite, retry_failed)
    resume = resume or retry_failed
    if scheduler:
        _probe_scheduler(scheduler)  # before anything is written
    out = Path(out) if out is not None else default_out_dir(plan)
    _make_out(out)
    with _signals_stop_the_sweep(), OutLock(out) as lock:
        rounds: list[dict] = []
        while True:
            summary = _run_plan(
                plan,
                out,
                jobs=jobs,
                batch_size=batch_size,
                resume=resume,
                overwrite=overwrite,
                histories=histories,
                backend=backend,
                scheduler=scheduler,
                quiet=quiet,
                builder=builder,
                progress_stream=progress_stream,
                warm=warm,
                retry_failed=retry_failed,
                other_grid=other_grid,
            )
            summary.took_over_lock = lock.took_over
            if plan.random is None or not plan.random.adaptive:
                return summary
            # adaptive Monte Carlo: extend the draws (fixed by the seed) until every exceedance
            # probability's 95 % interval is narrow enough; the next round resumes this one
            from .assess import exceedance_counts
            from .sampling import next_total

            counts = exceedance_counts(summary.results_path, by=plan.report.get("group_by"))
            step = next_total(plan.random, plan.n_samples, counts)
            rounds.append(
                {
                    "samples": plan.n_samples,
                    "worst_halfwidth": step.worst_halfwidth,
                    "reason": step.reason,
                    "next_samples": step.next_total,
                }
            )
            rounds[-1].update(n_run=summary.n_run, wall_time_s=summary.wall_time_s)
            summary.rounds = list(rounds)
            if step.next_total is None:  # the counts and times of every round
                summary.n_run = sum(r["n_run"] for r in rounds)
                summary.n_resumed = summary.n_cases - summary.n_run
                summary.wall_time_s = sum(r["wall_time_s"] for r in rounds)
                return summary
            plan = plan.with_samples(step.next_total)
            resume, overwrite, retry_failed, warm = True, False, False, False


def _make_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise EnvironmentFault(
            out, "exists and is not a folder", "--out must name a folder, or a path where one can be made"
        )
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise fault(e, out, "cannot make the output folder") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise EnvironmentFault(out, "the folder is not writable", "make it writable, or use another --out")


def _drop_failed(scan, retry: set[str], parts_dir: Path) -> None:
    """Rewrite the parts holding the failed cases that run again, without them, so that the
    parts hold each case once (a part with no other case is removed)."""
    for f, ids in scan.ids.items():
        if not retry.intersection(ids):
            continue
        t = read_table(f)
        keep = [c not in retry for c in t.column("case_id").to_pylist()]
        if any(keep):
            t = t.filter(pa.array(keep, type=pa.bool_()))
            rest = list(dict.fromkeys(t.column("case_id").to_pylist()))
            first = int(t.column("case_index")[0].as_py())
            import hashlib

            h = hashlib.sha256(",".join(rest).encode()).hexdigest()[:10]
            meta = read_metadata(f)
            meta.pop("checksums", None)
            write_arrow(t, parts_dir / f"part-{first:06d}-{h}{PART_SUFFIX}", meta)
        f.unlink()


def _check_same_grid(plan: Plan, out: Path, parts_dir: Path, other_grid: bool) -> tuple | None:
    """Before a resume: the folder's sweep must be of this plan's grid file (the file may have
    grown), named by the run record, or by a part file's provenance when the record is gone
    or damaged; unless ``other_grid``.  A damaged record is moved aside: returns (record,
    moved to, why) then, else None."""
    damaged = None
    try:
        earlier = read_manifest(out)
    except DamagedFileError as e:
        damaged, earlier = (e.path, quarantine(out / "sweep.json", out), e.reason), None
    if earlier is None:
        for f in part_files(parts_dir):
            with contextlib.suppress(DamagedFileError, OSError):
                earlier = read_metadata(f)
                break
    was = (earlier or {}).get("grid_path")
    if was and not other_grid and was != str(plan.grid_path):
        raise SweepError(
            f"{out} holds a sweep of the grid {was}, not of {plan.grid_path}: --resume would mix the cases "
            "of two grids in one dataset; resume it with its own grid, choose another --out, or pass "
            "--resume-other-grid to add this grid's cases to it"
        )
    return damaged


def _run_plan(
    plan: Plan,
    out: Path,
    jobs,
    batch_size,
    resume,
    overwrite,
    histories,
    backend,
    scheduler,
    quiet,
    builder,
    progress_stream,
    warm,
    retry_failed=False,
    other_grid=False,
) -> SweepSummary:
    t_start = time.perf_counter()
    parts_dir, hist_dir = out / "parts", out / "histories"
    existing = part_files(parts_dir) or (out / "results.parquet").exists()
    if existing and not resume:
        if not overwrite:
            raise SweepError(
                f"{out} already holds results of a sweep; pass --resume to finish it "
                f"(only missing cases run) or --overwrite to start again."
            )
        try:
            for f in part_files(parts_dir) + part_files(hist_dir):
                f.unlink()
            for f in (out / "results.parquet", out / "histories.parquet"):
                if f.exists():
                    f.unlink()
        except OSError as e:
            raise fault(e, out, "cannot remove the earlier results") from None
    try:
        parts_dir.mkdir(parents=True, exist_ok=True)
        if histories:
            hist_dir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise fault(e, out, "cannot make the parts folder") from None
    clean_tmp(out, parts_dir, hist_dir)

    damaged: list[tuple] = []
    damaged_record = None
    n_retried = 0
    index = CaseIndex(plan) if resume else None  # the plan's ids, to look the parts' up
    if resume:
        damaged_record = _check_same_grid(plan, out, parts_dir, other_grid)
        scan = scan_parts(parts_dir, out)
        damaged += scan.moved
        done = scan.done
        if retry_failed:
            failed = list(scan.failed)
            retry = {c for c, i in zip(failed, index.lookup(failed), strict=True) if i >= 0}
            n_retried = len(retry)
            _drop_failed(scan, retry, parts_dir)
            scan = scan_parts(parts_dir, out)
            done = scan.done
        if histories:
            # a case whose histories are missing (earlier run without --histories) runs again
            hscan = scan_parts(hist_dir, out)
            damaged += hscan.moved
            keep = {c for c in done if c in hscan.done or c in scan.failed}
            rerun = done - keep
            if rerun:  # drop the parts whose cases all run again, so that parts hold each case once
                for f, ids in scan.ids.items():
                    if set(ids) <= rerun:
                        f.unlink()
            done = keep
    else:
        done = set()
    # the cases to run, as case indices: the plan makes each CaseSpec when a batch is made
    if done:
        done_mask = np.zeros(len(plan), dtype=bool)
        hit = index.lookup(list(done))
        done_mask[hit[hit >= 0]] = True
        todo = np.flatnonzero(~done_mask)
    else:
        todo = np.arange(len(plan), dtype=np.int64)
    n_resumed = len(plan) - len(todo)

    auto_jobs = jobs is None
    if jobs is None:
        jobs = os.cpu_count() or 1
    elif jobs < 0:
        jobs = max(1, (os.cpu_count() or 1) + 1 + jobs)
    jobs = int(jobs)
    bs = int(batch_size) if batch_size else _auto_batch(len(todo), jobs)
    build_ref = builder if builder is not None else plan.builder

    meta_base = {"jobs": jobs, "backend": backend, "batch_size": bs, "histories": histories, "scheduler": scheduler}
    manifest = provenance(plan, dict(meta_base, state="running", out_dir=str(out)))
    write_manifest(out, manifest)
    part_meta = provenance(plan, meta_base)

    prog = Progress(total=len(plan), done=n_resumed, label=plan.stem, enabled=not quiet, stream=progress_stream)
    n_failed_now = 0
    # each part read and verified as its batch finishes, while the workers run the next, when a
    # core waits for the parent then (_spare_core); the consolidation does not read it again
    verified = VerifiedParts(max_bytes=0)

    def write(peaks, hist: pd.DataFrame | None, specs: list[CaseSpec]) -> None:  # peaks: table, frame or _Written
        nonlocal n_failed_now
        name = part_name(specs)
        if isinstance(peaks, _Written):  # the worker wrote the part itself
            nf = peaks.n_failed
        else:
            nf = write_batch(peaks, hist, name, parts_dir, hist_dir if histories else None, part_meta)
        n_failed_now += nf
        prog.update(len(specs), failed=nf)
        verified.add(parts_dir / name)

    files = (str(parts_dir), str(hist_dir) if histories else None, part_meta, os.getpid())
    local = (_Forked if _can_fork() and backend != "sequential" else _InProcess)(build_ref, histories, files)

    specs = todo  # case indices
    engines = set(plan.engine_counts)
    interrupted = False
    try:
        rounds: list[list[list[CaseSpec]]] = []
        if len(specs) and auto_jobs and jobs > 1 and backend == "loky":
            # --jobs not given: a short sweep costs less in this process than starting
            # workers.  Run the first two cases of each engine here (the first compiles or
            # loads the kernels into the disk cache, the second is timed warm), and go
            # parallel only if the rest would take more than AUTO_IN_PROCESS_S in one process.
            # (a case that crashes is recorded and does not count: up to 4 are tried)
            per: dict[str, float] = {}
            tried: dict[str, int] = {}
            timed: dict[str, int] = {}
            first: dict[str, list[CaseSpec]] = {}
            for i in specs:
                if len(engines) == len(first) and all(timed.get(e, 0) >= 2 or tried[e] >= 4 for e in first):
                    break  # every engine is timed (or tried): the rest need not be looked at
                sp = plan.cases[int(i)]
                e = sp.engine
                if timed.get(e, 0) >= 2 or tried.get(e, 0) >= 4:
                    continue
                first.setdefault(e, []).append(sp)
                tried[e] = tried.get(e, 0) + 1
                t = _run_local([sp], local, build_ref, write)
                if t is not None:
                    timed[e] = timed.get(e, 0) + 1
                    per[e] = t  # the case, not its part file; the last one timed is warm
                per.setdefault(e, 0.0)
            specs = np.setdiff1d(specs, [sp.index for sps in first.values() for sp in sps])
            if len(per) == 1:  # one engine: its cases cost alike
                rest_s = next(iter(per.values())) * len(specs)
            else:
                rest_s = sum(per[plan.cases[int(i)].engine] for i in specs)
            if rest_s < AUTO_IN_PROCESS_S:
                jobs = 1
                bs = int(batch_size) if batch_size else _auto_batch(len(specs), 1)
            else:
                local.close()  # the workers take over
            warm = False  # the kernels are in the disk cache now
        if len(specs) and warm and jobs > 1 and backend in ("loky", "dask"):
            # first round: the first case of each engine alone, so that one worker compiles
            # (or loads) the Numba kernels into their on-disk cache before the others need them
            first_l, seen = [], set()
            for i in specs:
                if len(seen) == len(engines):
                    break
                sp = plan.cases[int(i)]
                if sp.engine not in seen:
                    seen.add(sp.engine)
                    first_l.append(sp)
            rounds.append([[sp] for sp in first_l])
            specs = np.setdiff1d(specs, [sp.index for sp in first_l])
        if len(specs):
            # an automatic size's last tasks shrink; a size given is kept
            rounds.append(_batches(plan, specs, bs, 1 if batch_size else jobs))
        if rounds:
            verified.max_bytes = VerifiedParts.MAX_BYTES if _spare_core(jobs, backend, scheduler) else 0
            _dispatch(rounds, build_ref, histories, jobs, backend, scheduler, write, files, local)
        local.close()
        meta = provenance(plan, dict(meta_base, state="complete"))
        path = consolidate(plan, out, meta, histories, verified=verified)
        failures, n_ex, n_rated, worst = summarise(plan, path)
    except OSError as e:
        raise fault(e) from None
    except BaseException:
        interrupted = True
        raise
    finally:
        local.close(kill=True)
        prog.close()
        if interrupted:  # the workers are stopped: their temporary files can go
            clean_tmp(out, parts_dir, hist_dir)
    wall = time.perf_counter() - t_start
    summary = SweepSummary(
        grid=plan.name,
        out_dir=out,
        results_path=path,
        n_cases=len(plan),
        n_run=len(todo),
        n_resumed=n_resumed,
        n_failed=len(failures),
        wall_time_s=wall,
        jobs=jobs,
        backend="in-process" if jobs == 1 and backend != "dask" else backend,
        batch_size=bs,
        failures=failures,
        n_exceeding=n_ex,
        n_rated=n_rated,
        worst=worst,
        histories_path=(out / "histories.parquet") if histories and (out / "histories.parquet").exists() else None,
        damaged=damaged,
        n_retried=n_retried,
        damaged_record=damaged_record,
    )
    manifest.update(
        state="complete",
        n_failed=len(failures),
        wall_time_s=wall,
        finished_utc=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    )
    write_manifest(out, manifest)
    return summary


def _spare_core(jobs: int, backend: str, scheduler: str | None) -> bool:
    """Whether a core of this machine waits while the workers run, so that the parent can read
    and verify the finished parts then (:class:`~sweeps.storage.VerifiedParts`): fewer local
    workers than cores, or a Dask cluster elsewhere (a scheduler address).  With as many
    workers as cores the reads would only take their time from the workers (measured:
    ``benchmarks/consolidation.py``, docs/performance.md)."""
    if backend == "dask":
        return scheduler is not None
    return jobs < (os.cpu_count() or 1)


def _batch_size(left: int, bs: int, jobs: int) -> int:
    """The size of the next task with ``left`` cases still to hand out: ``bs``, but for the
    last tasks on several workers, which shrink (guided self-scheduling): at most the cases
    left over twice the workers, at least a quarter of ``bs``, so that the worker that takes
    the last task does not run it alone for long while the others wait."""
    if jobs <= 1:
        return bs
    return min(bs, max(math.ceil(bs / 4), math.ceil(left / (2 * jobs))))


def _batches(plan: Plan, indices, bs: int, jobs: int = 1):
    """Batches of at most ``bs`` cases (shrinking towards the end on several ``jobs``:
    :func:`_batch_size`), each a run of consecutive case indices, so that every part file
    holds one contiguous range of the plan; made as they are taken (a generator: the parent
    never holds every case of a large plan)."""
    n = len(indices)
    size = _batch_size(n, bs, jobs)
    cur: list[CaseSpec] = []
    for k, i in enumerate(indices):
        i = int(i)
        if cur and (len(cur) >= size or i != cur[-1].index + 1):
            yield cur
            cur = []
            size = _batch_size(n - k, bs, jobs)
        cur.append(plan.cases[i])
    if cur:
        yield cur


def _dispatch(
    rounds: list[list[list[CaseSpec]]],
    builder,
    histories: bool,
    jobs: int,
    backend: str,
    scheduler: str | None,
    write,
    files=None,
    local=None,
) -> None:
    """Run the batches of each round (one task per batch) and ``write`` each result.  With
    one job the batches run one at a time on ``local`` (a forked copy of this process).  Local
    workers (loky) write their part files themselves (``files``: parts folder, histories
    folder, metadata, the sweep's pid); Dask workers, which may be on other machines, send the
    results back."""
    if backend == "dask":
        _dispatch_dask(rounds, builder, histories, jobs, scheduler, write)
        return
    if jobs == 1 or backend == "sequential":
        local = local if local is not None else _InProcess(builder, histories, files)
        for batches in rounds:
            for b in batches:
                _run_local(b, local, builder, write)
        return
    from joblib import delayed

    def tasks(batches):
        sweep_pid = os.getpid()
        return (
            delayed(_run_batch_in_worker)([_spec_dict(c) for c in b], builder, histories, sweep_pid) for b in batches
        )

    def local_tasks(batches):
        return (
            delayed(run_batch_to_files)([_spec_dict(c) for c in b], builder, histories, part_name(b), *files)
            for b in batches
        )

    for batches in rounds:
        _dispatch_loky(batches, builder, histories, jobs, backend, write, local_tasks if files else tasks, files)


def _worker_died_errors() -> tuple:
    errs: list = []
    try:
        from joblib.externals.loky.process_executor import TerminatedWorkerError

        errs.append(TerminatedWorkerError)
    except ImportError:  # pragma: no cover
        pass
    from concurrent.futures.process import BrokenProcessPool

    errs.append(BrokenProcessPool)
    return tuple(errs)


def _stop_signal_of(e: BaseException) -> int | None:
    """The stop signal (SIGINT, SIGTERM, SIGHUP) that ended a worker, read from loky's message
    ("The exit codes of the workers are {SIGTERM(-15)}"): then the sweep was signalled."""
    text = str(e)
    for sig in _STOP_SIGNALS:
        if f"{signal.Signals(sig).name}(" in text:
            return sig
    return None


def _crash_reason(e: BaseException) -> str:
    """How a loky worker died, from its exit code in loky's message ("The exit codes of the
    workers are {SIGSEGV(-11)}"), in the words of the in-process mode: "killed by SIGSEGV",
    "exit status 70"."""
    found = re.search(r"exit codes of the workers are \{([^{}]*)\}", str(e))
    codes = re.findall(r"\((-?\d+)\)", found.group(1)) if found else []
    if not codes:
        return " ".join(str(e).split()[:12]) or type(e).__name__
    # a wait status: the signal's number, or the exit status shifted by 8
    how = [_describe_status(-c if c < 0 else c << 8)[0] for c in map(int, codes)]
    return ", ".join(dict.fromkeys(how))


def _dispatch_loky(batches, builder, histories, jobs, backend, write, tasks, files=None) -> None:
    """Parallel batches; a worker that dies (a case that crashes the interpreter) does not
    stop the sweep: the unfinished batches are retried one case per task, and after a
    second death the rest run one at a time in a single worker, so that the case that
    kills its worker is found and recorded as failed (``WorkerCrashed``).  On an interruption
    (or any error) the workers are killed before this returns."""
    from joblib import Parallel, parallel_config

    died = _worker_died_errors()
    pending = iter(batches)  # taken lazily: only the batches handed to joblib are held
    for _attempt in range(2):
        inflight: dict[str, list[CaseSpec]] = {}  # first case id -> batch, handed out and not yet written
        gen = None
        try:
            with parallel_config(backend=backend, n_jobs=jobs):
                par = Parallel(n_jobs=jobs, return_as="generator_unordered", batch_size=1, pre_dispatch="2*n_jobs")
                gen = _zip_results(par, tasks(_handed_out(pending, inflight)), inflight)
                for (peaks, hist), b in gen:
                    write(peaks, hist, b)
            return
        except died as e:
            sig = _stop_signal_of(e)
            if sig is not None:
                raise SweepInterrupted(sig) from None
            # the unfinished batches, then the rest, one case per task
            unfinished = list(inflight.values())
            pending = ([sp] for b in itertools.chain(unfinished, pending) for sp in b)
        finally:
            if gen is not None:
                gen.close()  # joblib kills the workers of an unfinished generator
    # one case at a time in a private single-worker pool (not joblib's shared executor)
    from joblib.externals.loky import ProcessPoolExecutor

    parent_pid = files[3] if files and len(files) > 3 else None
    ex = None
    try:
        for b in pending:
            if ex is None:
                ex = ProcessPoolExecutor(max_workers=1)
            try:
                if files:
                    res = ex.submit(
                        run_batch_to_files,
                        [_spec_dict(c) for c in b],
                        builder,
                        histories,
                        part_name(b),
                        *files[:3],
                        parent_pid,
                    ).result()
                    peaks, hist = res, None
                else:
                    peaks, hist = ex.submit(
                        _run_batch_in_worker, [_spec_dict(c) for c in b], builder, histories, os.getpid()
                    ).result()
            except died as e:
                sig = _stop_signal_of(e)
                if sig is not None:
                    raise SweepInterrupted(sig) from None
                peaks, hist = (
                    failed_frame(
                        _spec_dict(b[0]),
                        "WorkerCrashed",
                        f"the worker process died while running this case ({_crash_reason(e)})",
                    ),
                    None,
                )
                ex.shutdown(wait=False, kill_workers=True)
                ex = None
            write(peaks, hist, b)
        if ex is not None:
            ex.shutdown(wait=True)
            ex = None
    finally:
        if ex is not None:
            ex.shutdown(wait=False, kill_workers=True)


def _handed_out(batches, inflight: dict):
    """The batches, each recorded in ``inflight`` (by its first case id) as it is taken."""
    for b in batches:
        inflight[b[0].case_id] = b
        yield b


def _zip_results(par, tasks, inflight: dict):
    """Pair unordered results with their batch (found by the first case id among the batches
    handed out, and forgotten there)."""
    for res in par(tasks):
        if isinstance(res, _Written):
            yield (res, None), inflight.pop(res.first_case_id)
        else:
            peaks, hist = res
            first = peaks.column("case_id")[0].as_py() if isinstance(peaks, pa.Table) else peaks["case_id"].iloc[0]
            yield (peaks, hist), inflight.pop(first)


# ---------------------------------------------------------------------- Dask
def _probe_scheduler(address: str, timeout_s: float = 5.0) -> None:
    """Fail fast, with the address and the cause, when nothing listens there (a TCP
    connection; Client() would retry for 30 s and end in a traceback)."""
    import socket

    m = re.match(r"^(?:(tcp|tls)://)?(\[[^\]]+\]|[^:/]+):(\d+)", address)
    if not m:
        return  # another transport: Client() tells
    host, port = m.group(2).strip("[]"), int(m.group(3))
    try:
        socket.create_connection((host, port), timeout=timeout_s).close()
    except OSError as e:
        cause = e.strerror or str(e) or type(e).__name__
        raise EnvironmentFault(
            address,
            f"cannot reach the Dask scheduler ({cause})",
            "start it (dask scheduler) or check the address",
        ) from None


def _dispatch_dask(rounds, builder, histories: bool, jobs: int, scheduler: str | None, write) -> None:
    """Batches as Dask futures, at most a few per worker in flight; results come back and the
    parent writes them.  A batch that kills its worker (``KilledWorker``) is split into single
    cases, and a single case that does is recorded as failed (``WorkerCrashed``).  On an
    interruption the futures are cancelled and a local cluster is closed (its workers end)."""
    try:
        import dask
        from distributed import Client, LocalCluster, as_completed
        from distributed.scheduler import KilledWorker
    except ImportError:
        raise EnvironmentFault(
            "dask", "the dask backend needs dask[distributed]", "pip install 'bridgevib[dask]'"
        ) from None
    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout="30s")
        except (OSError, TimeoutError) as e:
            raise EnvironmentFault(
                scheduler, f"cannot connect to the Dask scheduler ({' '.join(str(e).split())[:120]})", "check it"
            ) from None
    else:
        with dask.config.set({"distributed.scheduler.allowed-failures": 0}):  # a crash is final at once
            cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=":0")
        client = Client(cluster)
    futures: list = []
    try:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})) or jobs)
        for batches in rounds:
            queue = deque(batches)
            ac = as_completed()
            of = {}

            def submit(b, of=of, ac=ac):
                f = client.submit(run_batch, [_spec_dict(c) for c in b], builder, histories, pure=False)
                of[f.key] = b
                futures.append(f)
                ac.add(f)

            for _ in range(min(len(queue), 2 * n_workers)):
                submit(queue.popleft())
            for f in ac:
                b = of.pop(f.key)
                try:
                    peaks, hist = f.result()
                except KilledWorker:
                    if len(b) > 1:
                        queue.extendleft(reversed([[sp] for sp in b]))
                    else:
                        peaks = failed_frame(
                            _spec_dict(b[0]), "WorkerCrashed", "the Dask worker died while running this case"
                        )
                        write(peaks, None, b)
                else:
                    write(peaks, hist, b)
                f.release()
                if queue:
                    submit(queue.popleft())
    finally:
        with contextlib.suppress(Exception):
            client.cancel([f for f in futures if not f.done()], force=True)
        with contextlib.suppress(Exception):
            client.close()
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()


# ---------------------------------------------------------------------- API
def run(
    grid: str | Path | dict,
    out: str | Path | None = None,
    jobs: int | None = None,
    batch_size: int | None = None,
    resume: bool = False,
    overwrite: bool = False,
    histories: bool = False,
    backend: str = "loky",
    scheduler: str | None = None,
    quiet: bool = True,
    builder: Callable | str | None = None,
    max_cases: int | None = None,
    retry_failed: bool = False,
    other_grid: bool = False,
) -> SweepSummary:
    """Plan, validate and run a grid; write and consolidate its Parquet dataset.

    Parameters
    ----------
    grid : path, name or dict
        A grid file, the name of a shipped grid (``"roughness"``), or a grid as a dict (the
        content of a grid file, :func:`sweeps.grid.load_grid`).
    out : path, optional
        Output folder; default ``sweep-results/<grid file stem>/`` (a dict: its ``name``)
        under the current directory.
    jobs : int, optional
        Worker processes (default: every core, unless the second case of each engine, run
        in this process, shows that the rest would take under ``AUTO_IN_PROCESS_S``: then
        the sweep stays in this process); 1 runs in this process (in a forked copy of it,
        so that a case that kills its interpreter is recorded, not fatal); negative counts
        back from the cores (-1 = all).
    batch_size : int, optional
        Cases per task, >= 1 (default: about n / (8 jobs), between 1 and 128).
    resume : bool
        Keep the part files already in ``out`` (each verified whole; a damaged one is
        moved to ``out/damaged/`` and its cases run again) and run only the missing cases.
    overwrite : bool
        Delete an earlier sweep's results in ``out`` and start again.
    histories : bool
        Also write the full histories (second dataset keyed by ``case_id``).
    backend : {"loky", "dask"}
        ``"dask"`` runs on the Dask cluster at ``scheduler`` (a
        ``distributed.LocalCluster`` of ``jobs`` workers when not given).
    quiet : bool
        No progress bar (it is shown on a terminal only anyway).
    builder : callable or "module:function", optional
        Case builder (default :func:`bridgevib.case.build_case`).
    max_cases : int, optional
        Raise the grid's ``max_cases`` limit (>= 1).
    retry_failed : bool
        With resume: run again the cases that failed in earlier runs (``WorkerCrashed``
        included); without it they are kept as recorded.
    other_grid : bool
        With resume: accept a folder whose sweep was of another grid file (refused without
        it, naming both grids: their cases would mix in one dataset).

    Returns
    -------
    SweepSummary
        ``.ok`` is False when any case failed; failed cases are in the dataset
        with ``status == "failed"`` and NaN values.

    Raises
    ------
    InputError, GridError
        Bad options or grid (nothing computed).
    EnvironmentFault
        The machine stopped the sweep (disk full, folder not writable, lock held, ...).
    SweepInterrupted
        SIGINT, SIGTERM or SIGHUP (a KeyboardInterrupt): finished batches are kept.
    """
    check_run_options(jobs, batch_size, max_cases, backend, scheduler, resume, overwrite, retry_failed)
    plan = make_plan(grid, builder=builder, max_cases=max_cases)
    return run_plan(
        plan,
        out=out,
        jobs=jobs,
        batch_size=batch_size,
        resume=resume,
        overwrite=overwrite,
        histories=histories,
        backend=backend,
        scheduler=scheduler,
        quiet=quiet,
        builder=builder,
        retry_failed=retry_failed,
        other_grid=other_grid,
    )
