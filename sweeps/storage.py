"""A sweep's output folder: part files, resume, the lock, consolidation into
``results.parquet``, the run summary, and :func:`load`.


Output folder layout (default ``sweep-results/<grid file stem>/`` under the
current directory)::

    sweep.json                   manifest: grid, hashes, case ids, state (atomic)
    .sweep.lock                  while running: pid and host of the sweep writing here
    parts/part-000000-<h>.parquet   one file per finished batch (atomic)
    results.parquet              every case exactly once, in plan order (atomic)
    histories/part-....parquet   with --histories: one file per batch
    histories.parquet            with --histories: consolidated, keyed by case_id

Every file is written to a hidden temporary file in its folder and moved into
place with ``os.replace``, so a sweep killed at any moment (SIGKILL included)
leaves only whole ``part-*.parquet`` files; hidden ``.tmp-*`` leftovers are
ignored by every reader (pandas / pyarrow skip names starting with ``.``) and
removed by the next run.  ``--resume`` reads the ``case_id`` column of the
part files and runs only the cases not in them.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import os
import platform
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from bridgevib.comfort import COMFORT_LIMIT_IN_S2
from bridgevib.io import META_KEY, read_metadata, write_parquet

from .errors import SweepError
from .rows import ALWAYS_FLOAT, DERIVED_COLUMNS, ID_COLUMNS, STATUS_COLUMNS

if TYPE_CHECKING:
    from .planning import CaseSpec, Plan

__all__ = ["load", "SweepSummary", "default_out_dir", "write_batch", "SCHEMA_VERSION"]

SCHEMA_VERSION = 1


def default_out_dir(plan: Plan) -> Path:
    """``sweep-results/<grid file stem>/`` under the current directory."""
    return Path.cwd() / "sweep-results" / plan.stem


def write_batch(
    peaks: pd.DataFrame, hist: pd.DataFrame | None, name: str, parts_dir: Path, hist_dir: Path | None, part_meta: dict
) -> int:
    """Write a batch's part file(s) atomically; returns its number of failed cases.  The peaks
    part is written last: its presence marks the batch done."""
    if hist_dir is not None:
        hist = hist if hist is not None else pd.DataFrame({"case_id": pd.Series([], dtype=object)})
        write_parquet(hist, hist_dir / name, dict(part_meta, dataset="histories"))
    write_parquet(peaks, parts_dir / name, part_meta)
    if isinstance(peaks, pa.Table):
        ids, status = peaks.column("case_id").to_pylist(), peaks.column("status").to_pylist()
        return len({c for c, st in zip(ids, status, strict=True) if st != "ok"})
    return int(peaks.loc[peaks["status"] != "ok", "case_id"].nunique())


# ---------------------------------------------------------------------- files
def _part_name(specs: list[CaseSpec]) -> str:
    h = hashlib.sha256(",".join(s.case_id for s in specs).encode()).hexdigest()[:10]
    return f"part-{specs[0].index:06d}-{h}.parquet"


def _clean_tmp(*dirs: Path) -> None:
    for d in dirs:
        if d.is_dir():
            for f in d.glob(".tmp-*"):
                with contextlib.suppress(OSError):
                    f.unlink()


def _part_files(d: Path) -> list[Path]:
    return sorted(d.glob("part-*.parquet")) if d.is_dir() else []


def _done_ids(parts_dir: Path) -> set[str]:
    done: set[str] = set()
    for f in _part_files(parts_dir):
        try:
            done.update(pq.read_table(f, columns=["case_id"]).column("case_id").to_pylist())
        except Exception:  # noqa: BLE001 - an unreadable file is not trusted; its cases rerun
            continue
    return done


def _write_json_atomic(path: Path, obj: dict) -> None:
    import tempfile

    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".json", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(obj, fh, indent=1, default=str)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _param_columns(files: list[Path]) -> list[str]:
    """The input columns of the parts, in the order they first appear (in every part the
    input columns come before ``location``): the plan builds no case, so the cases' own
    parameters name the columns."""
    out: dict[str, None] = {}
    for f in files:
        try:
            names = pq.read_schema(f).names
        except Exception:  # noqa: BLE001 - an unreadable part is skipped (its cases rerun)
            continue
        for n in names[: names.index("location")] if "location" in names else []:
            if n not in ID_COLUMNS:
                out.setdefault(n, None)
    return list(out)


def _solver_parameters(files: list[Path]) -> dict:
    """The distinct values of every ``solver_*`` input column of the parts."""
    out: dict[str, list] = {}
    for f in files:
        try:
            names = [n for n in pq.read_schema(f).names if n.startswith("solver_")]
            t = pq.read_table(f, columns=names)
        except Exception:  # noqa: BLE001
            continue
        for n in names:
            for v in t.column(n).unique().to_pylist():
                if v is not None and v not in out.setdefault(n, []):
                    out[n].append(v)
    return out


def _provenance(plan: Plan, extra: dict | None = None) -> dict:
    from bridgevib._version import __version__ as bridgevib_version

    from ._version import __version__ as sweeps_version

    meta = {
        "schema": "bridgevib.sweep",
        "schema_version": SCHEMA_VERSION,
        "bridgevib_version": bridgevib_version,
        "sweeps_version": sweeps_version,
        "grid_name": plan.name,
        "grid_path": str(plan.grid_path),
        "grid_sha256": plan.grid_sha256,
        "plan_sha256": plan.plan_sha256,
        "n_cases": len(plan),
        "builder": plan.builder,
        "solver_settings": list(plan.solver_settings),
        "comfort_limit_in_s2": COMFORT_LIMIT_IN_S2,
        "comfort_column": "transient",
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pandas": pd.__version__,
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "host": platform.node(),
    }
    try:
        import numba

        meta["numba"] = numba.__version__
    except Exception:  # noqa: BLE001
        pass
    if extra:
        meta.update(extra)
    return meta


_TEXT_COLUMNS = ("case_id", "study", "engine", "location", "comfort_band", "status", "error_type", "error")


def _target_dtypes(files: list[Path], always_text: tuple = ()) -> dict[str, str]:
    """One pandas dtype per column over all part files (read from their schemas only):
    text -> "string", bool -> "boolean", int64 if every part has it as an integer, else
    float64."""
    kinds: dict[str, set] = {}
    counts: dict[str, int] = {}
    n = 0
    for f in files:
        try:
            schema = pq.read_schema(f)
        except Exception:  # noqa: BLE001 - an unreadable part is skipped (its cases rerun)
            continue
        n += 1
        for fld in schema:
            t = fld.type
            k = (
                "text"
                if pa.types.is_string(t) or pa.types.is_large_string(t)
                else "bool"
                if pa.types.is_boolean(t)
                else "int"
                if pa.types.is_integer(t)
                else "float"
                if pa.types.is_floating(t)
                else "null"
                if pa.types.is_null(t)
                else "other"
            )
            kinds.setdefault(fld.name, set()).add(k)
            counts[fld.name] = counts.get(fld.name, 0) + 1
    out = {}
    for name, ks in kinds.items():
        ks = ks - {"null"}
        if name in always_text or "text" in ks or "other" in ks:
            out[name] = "string"
        elif ks == {"bool"}:
            out[name] = "boolean"
        elif ks == {"int"} and counts.get(name) == n:
            out[name] = "int64"
        else:
            out[name] = "float64"
    return out


def _stream_parts(folder: Path, dest: Path, index_of: dict, meta: dict, columns, require_all: bool = False) -> set:
    """Concatenate the part files of ``folder`` into ``dest`` one part at a time (memory
    flat in the number of cases), each case of ``index_of`` taken once (from the first
    part that holds it), rows in case order.  ``columns(dtypes)`` gives the column order.
    Returns the cases found."""
    files = sorted(_part_files(folder), key=lambda f: (int(f.name.split("-")[1]), f.name))
    dtypes = _target_dtypes(files, _TEXT_COLUMNS)
    order = columns(dtypes)
    for c in order:
        dtypes.setdefault(
            c, "string" if c in _TEXT_COLUMNS else "boolean" if c == "exceeds_comfort_limit" else "float64"
        )
    # the target schema, with pandas' metadata for these dtypes ("string", "boolean")
    empty = pd.DataFrame({c: pd.Series([], dtype=dtypes[c]) for c in order})
    schema = pa.Table.from_pandas(empty, preserve_index=False).schema
    md = dict(schema.metadata or {})
    md[META_KEY] = json.dumps(dict(meta), default=str).encode()
    schema = schema.with_metadata(md)
    taken: set = set()
    in_order, last = True, -1
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".parquet", dir=dest.parent)
    os.close(fd)
    writer = pq.ParquetWriter(tmp, schema)
    pending: list = []
    n_pending = 0
    try:
        for f in files:
            try:
                t = pq.read_table(f)
            except Exception:  # noqa: BLE001 - an unreadable part is not trusted
                continue
            ids = t.column("case_id").to_pylist()
            keep = [i in index_of and i not in taken for i in ids]
            if not all(keep):
                t = t.filter(pa.array(keep, type=pa.bool_()))
                ids = [i for i, k in zip(ids, keep, strict=True) if k]
            if t.num_rows == 0:
                continue
            taken.update(ids)
            idx = np.fromiter((index_of[i] for i in ids), dtype=np.int64, count=len(ids))
            if idx[0] < last or np.any(np.diff(idx) < 0):
                in_order = False
            last = max(last, int(idx.max()))
            cols = []
            names = set(t.column_names)
            for fld in schema:
                if fld.name == "case_index":
                    cols.append(pa.array(idx, type=fld.type))
                elif fld.name in names:
                    cols.append(t.column(fld.name).cast(fld.type))
                else:
                    cols.append(pa.nulls(t.num_rows, type=fld.type))
            pending.append(pa.Table.from_arrays(cols, schema=schema))
            n_pending += t.num_rows
            if n_pending >= 65536:  # row groups of about 64k rows
                writer.write_table(pa.concat_tables(pending))
                pending, n_pending = [], 0
        if pending:
            writer.write_table(pa.concat_tables(pending))
        writer.close()
        if not in_order:  # parts from runs with other batch sizes overlap: sort (rare)
            t = pq.read_table(tmp)
            keys = np.fromiter((index_of[i] for i in t.column("case_id").to_pylist()), dtype=np.int64)
            pq.write_table(t.take(pa.array(np.argsort(keys, kind="stable"))), tmp)
        if require_all and len(taken) < len(index_of):
            first = next(c for c in index_of if c not in taken)
            raise SweepError(
                f"{len(index_of) - len(taken)} case(s) have no result in {folder} "
                f"(first: {first}); run again with --resume."
            )
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, dest)
    finally:
        writer.close()
        if os.path.exists(tmp):
            os.unlink(tmp)
    return taken


def _consolidate(plan: Plan, out: Path, meta: dict, histories: bool) -> Path:
    """results.parquet (and histories.parquet) from the part files, streamed."""
    index_of = {c.case_id: c.index for c in plan.cases}
    files = _part_files(out / "parts")
    param_cols = _param_columns(files)
    meta = dict(meta, solver_parameters=_solver_parameters(files))

    def peak_columns(dtypes: dict) -> list[str]:
        present = list(dtypes)
        fixed = set(ID_COLUMNS) | set(param_cols) | {"location"} | set(DERIVED_COLUMNS) | set(STATUS_COLUMNS)
        result_cols = [c for c in present if c not in fixed]
        for c in reversed(ALWAYS_FLOAT[:2]):
            if c not in result_cols:
                result_cols.insert(0, c)
        return (
            ID_COLUMNS
            + [c for c in param_cols if c in dtypes]
            + ["location"]
            + result_cols
            + DERIVED_COLUMNS
            + STATUS_COLUMNS
        )

    path = out / "results.parquet"
    _stream_parts(out / "parts", path, index_of, meta, peak_columns, require_all=True)
    if histories and _part_files(out / "histories"):
        _stream_parts(
            out / "histories",
            out / "histories.parquet",
            index_of,
            dict(meta, dataset="histories"),
            lambda dtypes: list(dtypes),
        )
    return path


# ---------------------------------------------------------------------- summary
@dataclass
class SweepSummary:
    """What a sweep did; ``ok`` is False when any case failed."""

    grid: str
    out_dir: Path
    results_path: Path | None
    n_cases: int
    n_run: int
    n_resumed: int
    n_failed: int
    wall_time_s: float
    jobs: int
    backend: str
    batch_size: int
    failures: list[dict] = field(default_factory=list)
    comfort_limit_in_s2: float = COMFORT_LIMIT_IN_S2
    n_exceeding: int = 0
    n_rated: int = 0
    worst: list[dict] = field(default_factory=list)
    histories_path: Path | None = None

    @property
    def ok(self) -> bool:
        return self.n_failed == 0

    def report(self) -> str:
        lines = [
            f"{self.grid}: {self.n_cases} cases ({self.n_run} run now, {self.n_resumed} from earlier "
            f"parts), {self.n_failed} failed, in {_fmt_s(self.wall_time_s)} on {self.jobs} job(s) "
            f"({self.backend}, batches of {self.batch_size})."
        ]
        if self.n_rated:
            lines.append(
                f"Comfort: {self.n_exceeding} of {self.n_rated} cases exceed the "
                f"{self.comfort_limit_in_s2:g} in/s^2 limit (peak |acceleration| at any "
                f"location, Wright-Walker transient column)."
            )
            if self.worst:
                lines.append("Per group: cases exceeding the limit, and the worst case:")
                for w in self.worst:
                    ov = ", ".join(f"{k}={v}" for k, v in w["overrides"].items())
                    lines.append(
                        f"  {w['group']}: {w['n_exceeding']} of {w['n_cases']} exceed; worst "
                        f"{w['acceleration_in_s2']:.1f} in/s^2 at {w['location']}"
                        f" ({w['comfort_band']}; {'EXCEEDS' if w['exceeds'] else 'within'}"
                        f" the limit), case {w['case_id']}" + (f" [{ov}]" if ov else "")
                    )
        if self.failures:
            lines.append(f"{self.n_failed} case(s) FAILED (status 'failed', NaN values):")
            for f in self.failures[:10]:
                lines.append(f"  case {f['case_index']} {f['case_id']}: {f['error_type']}: {f['error']}")
            if len(self.failures) > 10:
                lines.append(f"  ... and {len(self.failures) - 10} more")
        if self.results_path:
            lines.append(f"Results: {self.results_path}")
        if self.histories_path:
            lines.append(f"Histories: {self.histories_path}")
        return "\n".join(lines)


def _fmt_s(s: float) -> str:
    if s < 60:
        return f"{s:.1f} s"
    m, s = divmod(int(round(s)), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m} min {s:02d} s"


def _summarise(plan: Plan, path: Path) -> tuple[list[dict], int, int, list[dict]]:
    """Failures and the comfort summary, read from results.parquet a batch of rows at a time
    (never the whole dataset): (failures, n_exceeding, n_rated, worst per group)."""
    limit = COMFORT_LIMIT_IN_S2 * (1 + 1e-12)
    names = set(pq.read_schema(path).names)
    group_by = plan.report.get("group_by") or (["study"] if plan.studies else ["engine"])
    group_by = [g for g in group_by if g in names] or ["engine"]
    cols = [
        c
        for c in dict.fromkeys(
            ["case_index", "case_id", "location", "status", "error_type", "error", "acceleration_in_s2", "comfort_band"]
            + group_by
        )
        if c in names
    ]
    failures: dict[str, dict] = {}
    per_case: dict[str, float] = {}
    groups: dict[tuple, dict] = {}
    for batch in pq.ParquetFile(path).iter_batches(columns=cols, batch_size=65536):
        df = batch.to_pandas()
        bad = df[df["status"] != "ok"]
        for r in bad.drop_duplicates("case_id").itertuples():
            failures.setdefault(
                r.case_id,
                {"case_index": int(r.case_index), "case_id": r.case_id, "error_type": r.error_type, "error": r.error},
            )
        ok = df[(df["status"] == "ok") & df["acceleration_in_s2"].notna()].copy()
        if ok.empty:
            continue
        ok["_abs"] = ok["acceleration_in_s2"].abs()
        for cid, m in ok.groupby("case_id", sort=False)["_abs"].max().items():
            per_case[cid] = max(m, per_case.get(cid, -1.0))
        for key, g in ok.groupby(group_by, sort=False, dropna=False):
            key = key if isinstance(key, tuple) else (key,)
            st = groups.setdefault(key, {"best": None, "cases": {}})
            r = g.loc[g["_abs"].idxmax()]
            if st["best"] is None or r["_abs"] > st["best"]["_abs"]:
                st["best"] = r.to_dict()
            for cid, m in g.groupby("case_id", sort=False)["_abs"].max().items():
                st["cases"][cid] = max(m, st["cases"].get(cid, -1.0))
    ov_of = {c.case_id: c.overrides for c in plan.cases} if groups else {}
    worst = []
    for key, st in groups.items():
        r = st["best"]
        worst.append(
            {
                "group": ", ".join(str(k) for k in key),
                "case_id": r["case_id"],
                "n_cases": len(st["cases"]),
                "n_exceeding": sum(m > limit for m in st["cases"].values()),
                "case_index": int(r["case_index"]),
                "location": r["location"],
                "acceleration_in_s2": float(r["acceleration_in_s2"]),
                "comfort_band": r["comfort_band"],
                "exceeds": bool(r["_abs"] > COMFORT_LIMIT_IN_S2),
                "overrides": ov_of.get(r["case_id"], {}),
            }
        )
    n_ex = sum(m > limit for m in per_case.values())
    return list(failures.values()), int(n_ex), len(per_case), worst


class _OutLock:
    def __init__(self, out: Path):
        self.path = out / ".sweep.lock"
        self.mine = False

    def __enter__(self):
        me = {"pid": os.getpid(), "host": platform.node()}
        for _ in range(3):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    held = json.loads(self.path.read_text() or "{}")
                except (OSError, ValueError):
                    held = {}
                pid, host = held.get("pid"), held.get("host")
                if host not in (None, me["host"]):
                    raise SweepError(
                        f"{self.path.parent} is being written by a sweep on host {host} "
                        f"(pid {pid}); delete {self.path} if that sweep is gone"
                    ) from None
                if isinstance(pid, int) and pid != me["pid"] and _alive(pid):
                    raise SweepError(
                        f"{self.path.parent} is being written by another sweep (pid {pid}); "
                        f"wait for it, or use another --out"
                    ) from None
                self.path.unlink(missing_ok=True)  # a stale lock: its sweep was killed
                continue
            with os.fdopen(fd, "w") as fh:
                json.dump(me, fh)
            self.mine = True
            return self
        raise SweepError(f"cannot lock {self.path}")

    def __exit__(self, *exc):
        if self.mine:
            self.path.unlink(missing_ok=True)
        return False


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:
        return False
    return True


def load(out_dir: str | Path, histories: bool = False, include_partial: bool = True) -> pd.DataFrame:
    """The dataset of a sweep as a DataFrame.

    Reads ``results.parquet`` when the sweep finished; otherwise (a sweep that was
    stopped) the part files written so far, in case order, each case once.
    ``histories=True`` reads the histories dataset instead.  Provenance is in
    ``df.attrs["provenance"]``.
    """
    out = Path(out_dir)
    final = out / ("histories.parquet" if histories else "results.parquet")
    if final.exists():
        df = pd.read_parquet(final)
        df.attrs["provenance"] = read_metadata(final)
        return df
    parts = _part_files(out / ("histories" if histories else "parts"))
    if not parts or not include_partial:
        raise SweepError(f"no sweep results in {out}")
    frames, taken = [], set()
    for f in parts:
        d = pd.read_parquet(f)
        d = d[~d["case_id"].isin(taken)]
        taken.update(d["case_id"].unique().tolist())
        frames.append(d)
    df = pd.concat(frames, ignore_index=True)
    if "case_index" in df:
        df = df.sort_values("case_index", kind="stable").reset_index(drop=True)
    df.attrs["provenance"] = read_metadata(parts[0])
    return df
