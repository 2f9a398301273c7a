"""Running a plan: in this process, on local workers (joblib/loky; each writes its own part
files) or on a Dask cluster (joblib's Dask backend); a worker that dies is isolated to its case
(``WorkerCrashed``).  :func:`run` and :func:`run_plan` are the sweep's entry points."""

from __future__ import annotations

import contextlib
import datetime as _dt
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .errors import SweepError
from .planning import CaseSpec, Plan, make_plan
from .progress import Progress
from .rows import _failed_frame, run_batch
from .rows import spec_dict as _spec_dict
from .storage import (
    SweepSummary,
    _clean_tmp,
    _consolidate,
    _done_ids,
    _OutLock,
    _part_files,
    _part_name,
    _provenance,
    _summarise,
    _write_json_atomic,
    default_out_dir,
    write_batch,
)

__all__ = ["run", "run_plan", "AUTO_IN_PROCESS_S"]


# ---------------------------------------------------------------------- run
#: with ``jobs`` not given, a sweep whose cases would take less than this in one process
#: (timed on the second case of each engine) runs in this process: starting two workers and
#: loading their kernels costs about 1.5-2 s here, so two workers gain only on longer sweeps.
AUTO_IN_PROCESS_S = 3.0


def _auto_batch(n: int, jobs: int) -> int:
    """About n / (8 jobs) cases per task, between 1 and 128: enough tasks to balance the
    workers, few enough part files (each costs a write, an fsync and two reads)."""
    return max(1, min(128, math.ceil(n / max(1, jobs * 8))))


@dataclass(frozen=True)
class _Written:
    """What a worker that wrote its own part file sends back."""

    first_case_id: str
    n_failed: int


def run_batch_to_files(
    specs: list[dict], builder, histories: bool, name: str, parts_dir: str, hist_dir: str | None, part_meta: dict
) -> _Written:
    """Run a batch in a worker on this machine and write its part file there (the parent
    then only counts): the parent's work per batch stays small, so that it does not limit
    the workers."""
    peaks, hist = run_batch(specs, builder, histories, as_table=True)
    nf = write_batch(peaks, hist, name, Path(parts_dir), Path(hist_dir) if hist_dir else None, part_meta)
    return _Written(specs[0]["case_id"], nf)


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
) -> SweepSummary:
    """Run a validated :class:`~sweeps.planning.Plan`; see :func:`sweeps.run`.

    The output folder is locked (``DIR/.sweep.lock``, holding the pid and host) for the
    duration of the run: a second sweep writing into the same folder is refused, and a
    lock left by a sweep that was killed is taken over.
    """
    if backend not in ("loky", "dask", "threading", "sequential"):
        raise SweepError(f"unknown backend {backend!r}; use 'loky' or 'dask'")
    if scheduler and backend != "dask":
        raise SweepError("--scheduler needs --backend dask")
    out = Path(out) if out is not None else default_out_dir(plan)
    out.mkdir(parents=True, exist_ok=True)
    with _OutLock(out):
        return _run_plan(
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
        )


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
) -> SweepSummary:
    t_start = time.perf_counter()
    parts_dir, hist_dir = out / "parts", out / "histories"
    existing = _part_files(parts_dir) or (out / "results.parquet").exists()
    if existing and not resume:
        if not overwrite:
            raise SweepError(
                f"{out} already holds results of a sweep; pass --resume to finish it "
                f"(only missing cases run) or --overwrite to start again."
            )
        for f in _part_files(parts_dir) + _part_files(hist_dir):
            f.unlink()
        for f in (out / "results.parquet", out / "histories.parquet"):
            if f.exists():
                f.unlink()
    parts_dir.mkdir(parents=True, exist_ok=True)
    if histories:
        hist_dir.mkdir(parents=True, exist_ok=True)
    _clean_tmp(out, parts_dir, hist_dir)

    done = _done_ids(parts_dir) if resume else set()
    if histories and resume:
        # a case whose histories are missing (earlier run without --histories) runs again
        hdone = set()
        for f in _part_files(hist_dir):
            with contextlib.suppress(Exception):  # an unreadable part is not trusted
                hdone.update(pq.read_table(f, columns=["case_id"]).column("case_id").to_pylist())
        failed_ok = set()
        for f in _part_files(parts_dir):
            try:
                t = pq.read_table(f, columns=["case_id", "status"]).to_pandas()
                failed_ok.update(t.loc[t["status"] != "ok", "case_id"])
            except Exception:  # noqa: BLE001
                pass
        keep = {c for c in done if c in hdone or c in failed_ok}
        rerun = done - keep
        if rerun:  # drop the parts whose cases all run again, so that parts hold each case once
            for f in _part_files(parts_dir):
                try:
                    ids = set(pq.read_table(f, columns=["case_id"]).column("case_id").to_pylist())
                except Exception:  # noqa: BLE001
                    continue
                if ids <= rerun:
                    f.unlink()
        done = keep
    todo = [c for c in plan.cases if c.case_id not in done]
    n_resumed = len(plan) - len(todo)

    auto_jobs = jobs is None
    if jobs is None or jobs == 0:
        jobs = os.cpu_count() or 1
    elif jobs < 0:
        jobs = max(1, (os.cpu_count() or 1) + 1 + jobs)
    jobs = int(jobs)
    bs = int(batch_size) if batch_size else _auto_batch(len(todo), jobs)
    if bs < 1:
        raise SweepError(f"batch size must be >= 1; got {bs}")
    build_ref = builder if builder is not None else plan.builder

    meta_base = {"jobs": jobs, "backend": backend, "batch_size": bs, "histories": histories, "scheduler": scheduler}
    manifest = _provenance(plan, dict(meta_base, state="running", out_dir=str(out)))
    _write_json_atomic(out / "sweep.json", manifest)
    part_meta = _provenance(plan, meta_base)

    prog = Progress(total=len(plan), done=n_resumed, label=plan.stem, enabled=not quiet, stream=progress_stream)
    n_failed_now = 0

    def write(peaks, hist: pd.DataFrame | None, specs: list[CaseSpec]) -> None:  # peaks: table, frame or _Written
        nonlocal n_failed_now
        if isinstance(peaks, _Written):  # the worker wrote the part itself
            nf = peaks.n_failed
        else:
            nf = write_batch(peaks, hist, _part_name(specs), parts_dir, hist_dir if histories else None, part_meta)
        n_failed_now += nf
        prog.update(len(specs), failed=nf)

    files = (str(parts_dir), str(hist_dir) if histories else None, part_meta)

    specs = todo
    try:
        rounds: list[list[list[CaseSpec]]] = []
        if specs and auto_jobs and jobs > 1 and backend == "loky":
            # --jobs not given: a short sweep costs less in this process than starting
            # workers.  Run the first two cases of each engine here (the first compiles or
            # loads the kernels into the disk cache, the second is timed warm), and go
            # parallel only if the rest would take more than AUTO_IN_PROCESS_S in one process.
            first: dict[str, list[CaseSpec]] = {}
            for sp in specs:
                got = first.setdefault(sp.engine, [])
                if len(got) < 2:
                    got.append(sp)
            per: dict[str, float] = {}
            for eng, sps in first.items():
                for sp in sps:
                    t = time.perf_counter()
                    res = run_batch([_spec_dict(sp)], build_ref, histories, as_table=True)
                    per[eng] = time.perf_counter() - t  # the case, not its part file
                    write(*res, [sp])
            firsts = {sp.case_id for sps in first.values() for sp in sps}
            specs = [sp for sp in specs if sp.case_id not in firsts]
            if sum(per[sp.engine] for sp in specs) < AUTO_IN_PROCESS_S:
                jobs = 1
                bs = int(batch_size) if batch_size else _auto_batch(len(specs), 1)
            warm = False  # the kernels are in the disk cache now
        if specs and warm and jobs > 1 and backend in ("loky", "dask"):
            # first round: the first case of each engine alone, so that one worker compiles
            # (or loads) the Numba kernels into their on-disk cache before the others need them
            first, seen = [], set()
            for sp in specs:
                if sp.engine not in seen:
                    seen.add(sp.engine)
                    first.append(sp)
            rounds.append([[sp] for sp in first])
            firsts = {sp.case_id for sp in first}
            specs = [sp for sp in specs if sp.case_id not in firsts]
        if specs:
            rounds.append(_batches(specs, bs))
        if rounds:
            _dispatch(rounds, build_ref, histories, jobs, backend, scheduler, write, files)
    finally:
        prog.close()

    meta = _provenance(plan, dict(meta_base, state="complete"))
    path = _consolidate(plan, out, meta, histories)
    failures, n_ex, n_rated, worst = _summarise(plan, path)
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
    )
    manifest.update(
        state="complete",
        n_failed=len(failures),
        wall_time_s=wall,
        finished_utc=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    )
    _write_json_atomic(out / "sweep.json", manifest)
    return summary


def _batches(specs: list[CaseSpec], bs: int) -> list[list[CaseSpec]]:
    """Batches of at most ``bs`` cases, each a run of consecutive case indices, so that
    every part file holds one contiguous range of the plan."""
    out: list[list[CaseSpec]] = []
    cur: list[CaseSpec] = []
    for sp in specs:
        if cur and (len(cur) >= bs or sp.index != cur[-1].index + 1):
            out.append(cur)
            cur = []
        cur.append(sp)
    if cur:
        out.append(cur)
    return out


def _dispatch(
    rounds: list[list[list[CaseSpec]]],
    builder,
    histories: bool,
    jobs: int,
    backend: str,
    scheduler: str | None,
    write,
    files=None,
) -> None:
    """Run the batches of each round (one task per batch) and ``write`` each result.  A
    batch's case dicts are made when joblib takes its task (at most 2 x jobs ahead).  Local
    workers (loky) write their part files themselves (``files``: parts folder, histories
    folder, metadata); Dask workers, which may be on other machines, send the results back."""
    from joblib import Parallel, delayed, parallel_config

    def tasks(batches):
        return (delayed(run_batch)([_spec_dict(c) for c in b], builder, histories, True) for b in batches)

    def local_tasks(batches):
        return (
            delayed(run_batch_to_files)([_spec_dict(c) for c in b], builder, histories, _part_name(b), *files)
            for b in batches
        )

    if backend == "dask":
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise SweepError("the dask backend needs dask[distributed]: pip install 'bridgevib[dask]'") from None
        cluster = None
        if scheduler:
            client = Client(scheduler)
        else:
            cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=":0")
            client = Client(cluster)
        try:
            with parallel_config(backend="dask"):
                for batches in rounds:
                    par = Parallel(n_jobs=-1, return_as="generator_unordered", batch_size=1)
                    for (peaks, hist), b in _zip_results(par, tasks(batches), batches):
                        write(peaks, hist, b)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        return
    if jobs == 1 or backend == "sequential":
        for batches in rounds:
            for b in batches:
                write(*run_batch([_spec_dict(c) for c in b], builder, histories, as_table=True), b)
        return
    for batches in rounds:
        _dispatch_loky(batches, builder, histories, jobs, backend, write, local_tasks if files else tasks)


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


def _dispatch_loky(batches, builder, histories, jobs, backend, write, tasks) -> None:
    """Parallel batches; a worker that dies (a case that crashes the interpreter) does not
    stop the sweep: the unfinished batches are retried one case per task, and after a
    second death the rest run one at a time in a single worker, so that the case that
    kills its worker is found and recorded as failed (``WorkerCrashed``)."""
    from joblib import Parallel, parallel_config

    died = _worker_died_errors()
    pending = list(batches)
    for _attempt in range(2):
        written: set[str] = set()
        try:
            with parallel_config(backend=backend, n_jobs=jobs):
                par = Parallel(n_jobs=jobs, return_as="generator_unordered", batch_size=1, pre_dispatch="2*n_jobs")
                for (peaks, hist), b in _zip_results(par, tasks(pending), pending):
                    write(peaks, hist, b)
                    written.add(b[0].case_id)
            return
        except died:
            pending = [[sp] for b in pending if b[0].case_id not in written for sp in b]
    # one case at a time in a private single-worker pool (not joblib's shared executor)
    from joblib.externals.loky import ProcessPoolExecutor

    ex = None
    try:
        for b in pending:
            if ex is None:
                ex = ProcessPoolExecutor(max_workers=1)
            try:
                peaks, hist = ex.submit(run_batch, [_spec_dict(c) for c in b], builder, histories, True).result()
            except died as e:
                peaks, hist = (
                    _failed_frame(
                        _spec_dict(b[0]),
                        builder,
                        "WorkerCrashed",
                        f"the worker process died while running this case ({e})",
                    ),
                    None,
                )
                ex.shutdown(wait=False)
                ex = None
            write(peaks, hist, b)
    finally:
        if ex is not None:
            ex.shutdown(wait=True)


def _zip_results(par, tasks, batches):
    """Pair unordered results with their batch (found by the first case id)."""
    by_first = {b[0].case_id: b for b in batches}
    for res in par(tasks):
        if isinstance(res, _Written):
            yield (res, None), by_first[res.first_case_id]
        else:
            peaks, hist = res
            first = peaks.column("case_id")[0].as_py() if isinstance(peaks, pa.Table) else peaks["case_id"].iloc[0]
            yield (peaks, hist), by_first[first]


# ---------------------------------------------------------------------- API
def run(
    grid: str | Path,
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
) -> SweepSummary:
    """Plan, validate and run a grid; write and consolidate its Parquet dataset.

    Parameters
    ----------
    grid : path or name
        A grid file, or the name of a shipped grid (``"roughness"``).
    out : path, optional
        Output folder; default ``sweep-results/<grid file stem>/`` under the
        current directory.
    jobs : int, optional
        Worker processes (default: every core, unless the second case of each engine, run
        in this process, shows that the rest would take under ``AUTO_IN_PROCESS_S``: then
        the sweep stays in this process); 1 runs in this process.
    batch_size : int, optional
        Cases per task (default: about n / (8 jobs), between 1 and 128).
    resume : bool
        Keep the part files already in ``out`` and run only the missing cases.
    overwrite : bool
        Delete an earlier sweep's results in ``out`` and start again.
    histories : bool
        Also write the full histories (second dataset keyed by ``case_id``).
    backend : {"loky", "dask"}
        joblib backend; ``"dask"`` runs on the Dask cluster at ``scheduler``
        (a ``distributed.LocalCluster`` of ``jobs`` workers when not given).
    quiet : bool
        No progress bar (it is shown on a terminal only anyway).
    builder : callable or "module:function", optional
        Case builder (default :func:`bridgevib.case.build_case`).
    max_cases : int, optional
        Raise the grid's ``max_cases`` limit.

    Returns
    -------
    SweepSummary
        ``.ok`` is False when any case failed; failed cases are in the dataset
        with ``status == "failed"`` and NaN values.
    """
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
    )
