"""Run a plan: joblib batches, Parquet part files, resume, consolidation.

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

import datetime as _dt
import hashlib
import json
import math
import os
import platform
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from bridgevib.errors import BridgevibError
from bridgevib.io import META_KEY, read_metadata, write_parquet
from bridgevib.units import IN

from .grid import CaseSpec, Plan, copy_tree, make_plan, resolve_builder
from .progress import Progress

__all__ = ["run", "load", "SweepSummary", "SweepError", "run_plan", "ID_COLUMNS", "STATUS_COLUMNS",
           "default_out_dir"]

ID_COLUMNS = ["case_index", "case_id", "study", "engine"]
DERIVED_COLUMNS = ["acceleration_in_s2", "comfort_band", "exceeds_comfort_limit"]
STATUS_COLUMNS = ["status", "error_type", "error", "wall_time_s", "kernel_time_s"]
ALWAYS_FLOAT = ["acceleration_m_s2", "acceleration_x_over_Lb", "acceleration_in_s2"]
SCHEMA_VERSION = 1

try:  # the colleague's module; the sweep works (without bands) if it is absent
    from bridgevib.comfort import COMFORT_LIMIT_IN_S2, wright_walker_bands
except Exception:  # pragma: no cover - only before bridgevib.comfort exists
    COMFORT_LIMIT_IN_S2 = 100.0
    wright_walker_bands = None


class SweepError(BridgevibError, RuntimeError):
    """The sweep cannot start or finish (not a case failure: those are recorded)."""


def default_out_dir(plan: Plan) -> Path:
    """``sweep-results/<grid file stem>/`` under the current directory."""
    return Path.cwd() / "sweep-results" / plan.stem


# ---------------------------------------------------------------------- one batch (worker side)
def _param_value(v: Any) -> Any:
    if isinstance(v, (dict, list, tuple)):
        return json.dumps(v, sort_keys=True)
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        try:
            return v.item()
        except Exception:  # noqa: BLE001
            return v
    return v


_RESERVED = set(ID_COLUMNS) | {"location"} | set(DERIVED_COLUMNS) | set(STATUS_COLUMNS)


def _param_key(k: str) -> str | None:
    """Column of an input parameter: its own name, ``input_<name>`` on a clash with a
    column of the schema; ``engine`` is dropped (it is the engine column)."""
    if k == "engine":
        return None
    return f"input_{k}" if k in _RESERVED else k


def _axis_key(path: str) -> str:
    """Column of an axis value: the dotted path with underscores (``vehicle.speed_mph`` ->
    ``vehicle_speed_mph``), the engines' own naming of their parameters."""
    return _param_key(path.replace(".", "_")) or "input_engine"


def _param_row(params: dict, overrides: dict | None = None) -> dict:
    """Input columns: every ``case.parameters()`` entry, then every axis value that the
    parameters do not already report under the same name."""
    out = {}
    for k, v in params.items():
        c = _param_key(k)
        if c is not None:
            out[c] = _param_value(v)
    for path, v in (overrides or {}).items():
        c = _axis_key(path)
        if path == "engine":
            continue
        if c not in out:
            out[c] = _param_value(v)
        elif _close(out[c], v):
            out[c] = _param_value(v)   # the grid's exact value (0.75, not 0.7500000000000001)
    return out


def _close(a: Any, b: Any) -> bool:
    num = (int, float)
    if isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, num) or not isinstance(b, num):
        return False
    return a == b or abs(a - b) <= 1e-9 * max(abs(a), abs(b))


def _comfort(acc_m_s2: np.ndarray) -> tuple[list, list]:
    a = np.asarray(acc_m_s2, dtype=float)
    ok = np.isfinite(a)
    bands: list = [None] * a.size
    exceeds: list = [None] * a.size
    if ok.any():
        a_in = np.abs(a[ok]) / IN
        if wright_walker_bands is not None:
            b = wright_walker_bands(a_in, column="transient", units="in_s2")
        else:  # pragma: no cover
            b = [None] * a_in.size
        ex = a_in > COMFORT_LIMIT_IN_S2 * (1.0 + 1e-12)
        for i, bi, ei in zip(np.flatnonzero(ok), b, ex):
            bands[i] = None if bi is None else str(bi)
            exceeds[i] = bool(ei)
    return bands, exceeds


def _case_rows(spec: dict, builder: Callable, histories: bool) -> tuple[dict[str, list], pd.DataFrame | None]:
    """Run one case; a failure of any kind is recorded, never raised.  Returns its rows as
    columns (one list per column, one entry per output location) and its histories."""
    t0 = time.perf_counter()
    head = {"case_index": spec["index"], "case_id": spec["case_id"], "study": spec["study"],
            "engine": spec["engine"]}
    hist = None
    try:
        case = builder(copy_tree(spec["case"]))
        head.update(_param_row(case.parameters(), spec.get("values")))
        res = case.run(raise_on_failure=True)
        if not getattr(res, "success", True):
            raise _NotConverged(getattr(res, "message", "the crossing did not converge"))
        timings: dict = {}
        if hasattr(res, "peak_columns"):
            locations, cols = res.peak_columns("si", timings)
        else:
            pk = res.peaks("si")
            locations, cols = pk["location"].tolist(), {c: pk[c].tolist() for c in pk if c != "location"}
        n = len(locations)
        if n == 0:
            raise RuntimeError("the result has no output location")
        if histories:
            hist = res.history_frame("si")
            hist.insert(0, "case_id", spec["case_id"])
        wall = time.perf_counter() - t0
        info = getattr(res, "info", None) or {}
        ktime = float(info.get("kernels_wall_time_s", info.get("kernel_wall_time_s", math.nan))) \
            + timings.get("kernel_s", 0.0)
        acc = np.array(cols.get("acceleration_m_s2", [math.nan] * n), dtype=float)
        bands, exceeds = _comfort(acc)
        block = {k: [v] * n for k, v in head.items()}
        block["location"] = locations
        block.update(cols)
        block["acceleration_in_s2"] = (acc / IN).tolist()
        block["comfort_band"] = bands
        block["exceeds_comfort_limit"] = exceeds
        for k, v in (("status", "ok"), ("error_type", None), ("error", None), ("wall_time_s", wall),
                     ("kernel_time_s", ktime)):
            block[k] = [v] * n
    except Exception as e:  # noqa: BLE001 - a case that fails must not stop the sweep
        wall = time.perf_counter() - t0
        etype = "ConvergenceError" if isinstance(e, _NotConverged) else type(e).__name__
        block = {k: [v] for k, v in _failed_row(head, etype, str(e) or repr(e), wall).items()}
        hist = None
    return block, hist


def _failed_row(head: dict, error_type: str, message: str, wall: float) -> dict:
    row = dict(head)
    row.update({"location": None, "acceleration_m_s2": math.nan, "acceleration_x_over_Lb": math.nan,
                "acceleration_in_s2": math.nan, "comfort_band": None, "exceeds_comfort_limit": None,
                "status": "failed", "error_type": error_type, "error": message, "wall_time_s": wall,
                "kernel_time_s": math.nan})
    return row


def _head(spec: dict, builder) -> dict:
    """Identity and input columns of a case, its parameters from the builder."""
    head = {"case_index": spec["index"], "case_id": spec["case_id"], "study": spec["study"],
            "engine": spec["engine"]}
    try:
        params = resolve_builder(builder)(copy_tree(spec["case"])).parameters()
    except Exception:  # noqa: BLE001 - validated at plan time; the axis values still identify it
        params = {}
    head.update(_param_row(params, spec.get("values")))
    return head


def _failed_frame(spec: dict, builder, error_type: str, message: str) -> pa.Table:
    row = _failed_row(_head(spec, builder), error_type, message, math.nan)
    return _batch_table([{k: [v] for k, v in row.items()}])


def _batch_columns(blocks: list[dict[str, list]]) -> dict[str, list]:
    order: dict[str, None] = {}
    for b in blocks:
        for k in b:
            order.setdefault(k, None)
    sizes = [len(b["case_id"]) for b in blocks]
    data = {}
    for k in order:
        col: list = []
        for b, n in zip(blocks, sizes):
            v = b.get(k)
            col += v if v is not None else [None] * n
        data[k] = col
    return data


def _batch_table(blocks: list[dict[str, list]]) -> pa.Table:
    """One Arrow table from the cases' column blocks, built straight from the lists (the
    DataFrame route costs several times more); a column whose values Arrow cannot type
    (mixed numbers and text) goes through pandas."""
    try:
        return pa.Table.from_pydict(_batch_columns(blocks))
    except (pa.ArrowInvalid, pa.ArrowTypeError):
        return pa.Table.from_pandas(_batch_frame(blocks), preserve_index=False)


def _batch_frame(blocks: list[dict[str, list]]) -> pd.DataFrame:
    """One DataFrame from the cases' column blocks (a column missing in a case is null there)."""
    peaks = pd.DataFrame(_batch_columns(blocks))
    peaks["exceeds_comfort_limit"] = pd.array(peaks["exceeds_comfort_limit"].tolist(), dtype="boolean")
    for c in ("comfort_band", "error_type", "error", "location"):
        peaks[c] = peaks[c].astype(object)
    return peaks


class _NotConverged(Exception):
    pass


def run_batch(specs: list[dict], builder: Callable | str | None, histories: bool = False,
              as_table: bool = False):
    """Run a batch of cases (in a worker); returns ``(peaks, histories_df or None)``, the
    peaks as a DataFrame (or an Arrow table with ``as_table``)."""
    build = resolve_builder(builder)
    blocks, hists = [], []
    for s in specs:
        b, h = _case_rows(s, build, histories)
        blocks.append(b)
        if h is not None:
            hists.append(h)
    peaks = _batch_table(blocks) if as_table else _batch_frame(blocks)
    hist = pd.concat(hists, ignore_index=True) if hists else None
    return peaks, hist


def write_batch(peaks: pd.DataFrame, hist: pd.DataFrame | None, name: str, parts_dir: Path,
                hist_dir: Path | None, part_meta: dict) -> int:
    """Write a batch's part file(s) atomically; returns its number of failed cases.  The peaks
    part is written last: its presence marks the batch done."""
    if hist_dir is not None:
        hist = hist if hist is not None else pd.DataFrame({"case_id": pd.Series([], dtype=object)})
        write_parquet(hist, hist_dir / name, dict(part_meta, dataset="histories"))
    write_parquet(peaks, parts_dir / name, part_meta)
    if isinstance(peaks, pa.Table):
        return len({c for c, st in zip(peaks.column("case_id").to_pylist(), peaks.column("status").to_pylist())
                    if st != "ok"})
    return int(peaks.loc[peaks["status"] != "ok", "case_id"].nunique())


@dataclass(frozen=True)
class _Written:
    """What a worker that wrote its own part file sends back."""

    first_case_id: str
    n_failed: int


def run_batch_to_files(specs: list[dict], builder, histories: bool, name: str, parts_dir: str,
                       hist_dir: str | None, part_meta: dict) -> _Written:
    """Run a batch in a worker on this machine and write its part file there (the parent
    then only counts): the parent's work per batch stays small, so that it does not limit
    the workers."""
    peaks, hist = run_batch(specs, builder, histories, as_table=True)
    nf = write_batch(peaks, hist, name, Path(parts_dir), Path(hist_dir) if hist_dir else None, part_meta)
    return _Written(specs[0]["case_id"], nf)


# ---------------------------------------------------------------------- files
def _part_name(specs: list[CaseSpec]) -> str:
    h = hashlib.sha256(",".join(s.case_id for s in specs).encode()).hexdigest()[:10]
    return f"part-{specs[0].index:06d}-{h}.parquet"


def _clean_tmp(*dirs: Path) -> None:
    for d in dirs:
        if d.is_dir():
            for f in d.glob(".tmp-*"):
                try:
                    f.unlink()
                except OSError:
                    pass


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


def _param_columns(plan: Plan) -> list[str]:
    return list(plan.param_columns)


def _provenance(plan: Plan, extra: dict | None = None) -> dict:
    import bridgevib
    from . import __version__ as sweeps_version
    meta = {
        "schema": "bridgevib.sweep", "schema_version": SCHEMA_VERSION,
        "bridgevib_version": bridgevib.__version__, "sweeps_version": sweeps_version,
        "grid_name": plan.name, "grid_path": str(plan.grid_path), "grid_sha256": plan.grid_sha256,
        "plan_sha256": plan.plan_sha256, "n_cases": len(plan), "builder": plan.builder,
        "solver_settings": list(plan.solver_settings),
        "solver_parameters": dict(plan.solver_parameters),
        "comfort_limit_in_s2": COMFORT_LIMIT_IN_S2, "comfort_column": "transient",
        "python": platform.python_version(), "numpy": np.__version__, "pandas": pd.__version__,
        "created_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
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
            k = ("text" if pa.types.is_string(t) or pa.types.is_large_string(t) else
                 "bool" if pa.types.is_boolean(t) else
                 "int" if pa.types.is_integer(t) else
                 "float" if pa.types.is_floating(t) else
                 "null" if pa.types.is_null(t) else "other")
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
        dtypes.setdefault(c, "string" if c in _TEXT_COLUMNS else
                          "boolean" if c == "exceeds_comfort_limit" else "float64")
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
                ids = [i for i, k in zip(ids, keep) if k]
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
            if n_pending >= 65536:          # row groups of about 64k rows
                writer.write_table(pa.concat_tables(pending))
                pending, n_pending = [], 0
        if pending:
            writer.write_table(pa.concat_tables(pending))
        writer.close()
        if not in_order:   # parts from runs with other batch sizes overlap: sort (rare)
            t = pq.read_table(tmp)
            keys = np.fromiter((index_of[i] for i in t.column("case_id").to_pylist()), dtype=np.int64)
            pq.write_table(t.take(pa.array(np.argsort(keys, kind="stable"))), tmp)
        if require_all and len(taken) < len(index_of):
            first = next(c for c in index_of if c not in taken)
            raise SweepError(f"{len(index_of) - len(taken)} case(s) have no result in {folder} "
                             f"(first: {first}); run again with --resume.")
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
    param_cols = _param_columns(plan)

    def peak_columns(dtypes: dict) -> list[str]:
        present = list(dtypes)
        fixed = set(ID_COLUMNS) | set(param_cols) | {"location"} | set(DERIVED_COLUMNS) | set(STATUS_COLUMNS)
        result_cols = [c for c in present if c not in fixed]
        for c in reversed(ALWAYS_FLOAT[:2]):
            if c not in result_cols:
                result_cols.insert(0, c)
        return ID_COLUMNS + [c for c in param_cols if c in dtypes] + ["location"] + result_cols \
            + DERIVED_COLUMNS + STATUS_COLUMNS

    path = out / "results.parquet"
    _stream_parts(out / "parts", path, index_of, meta, peak_columns, require_all=True)
    if histories and _part_files(out / "histories"):
        _stream_parts(out / "histories", out / "histories.parquet", index_of, dict(meta, dataset="histories"),
                      lambda dtypes: list(dtypes))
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
        lines = [f"{self.grid}: {self.n_cases} cases ({self.n_run} run now, {self.n_resumed} from earlier "
                 f"parts), {self.n_failed} failed, in {_fmt_s(self.wall_time_s)} on {self.jobs} job(s) "
                 f"({self.backend}, batches of {self.batch_size})."]
        if self.n_rated:
            lines.append(f"Comfort: {self.n_exceeding} of {self.n_rated} cases exceed the "
                         f"{self.comfort_limit_in_s2:g} in/s^2 limit (peak |acceleration| at any "
                         f"location, Wright-Walker transient column).")
            if self.worst:
                lines.append("Per group: cases exceeding the limit, and the worst case:")
                for w in self.worst:
                    ov = ", ".join(f"{k}={v}" for k, v in w["overrides"].items())
                    lines.append(f"  {w['group']}: {w['n_exceeding']} of {w['n_cases']} exceed; worst "
                                 f"{w['acceleration_in_s2']:.1f} in/s^2 at {w['location']}"
                                 f" ({w['comfort_band']}; {'EXCEEDS' if w['exceeds'] else 'within'}"
                                 f" the limit), case {w['case_id']}" + (f" [{ov}]" if ov else ""))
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
    cols = [c for c in dict.fromkeys(["case_index", "case_id", "location", "status", "error_type", "error",
                                      "acceleration_in_s2", "comfort_band"] + group_by) if c in names]
    failures: dict[str, dict] = {}
    per_case: dict[str, float] = {}
    groups: dict[tuple, dict] = {}
    for batch in pq.ParquetFile(path).iter_batches(columns=cols, batch_size=65536):
        df = batch.to_pandas()
        bad = df[df["status"] != "ok"]
        for r in bad.drop_duplicates("case_id").itertuples():
            failures.setdefault(r.case_id, {"case_index": int(r.case_index), "case_id": r.case_id,
                                            "error_type": r.error_type, "error": r.error})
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
        worst.append({"group": ", ".join(str(k) for k in key), "case_id": r["case_id"],
                      "n_cases": len(st["cases"]), "n_exceeding": sum(m > limit for m in st["cases"].values()),
                      "case_index": int(r["case_index"]), "location": r["location"],
                      "acceleration_in_s2": float(r["acceleration_in_s2"]),
                      "comfort_band": r["comfort_band"], "exceeds": bool(r["_abs"] > COMFORT_LIMIT_IN_S2),
                      "overrides": ov_of.get(r["case_id"], {})})
    n_ex = sum(m > limit for m in per_case.values())
    return list(failures.values()), int(n_ex), len(per_case), worst


# ---------------------------------------------------------------------- run
#: with ``jobs`` not given, a sweep whose cases would take less than this in one process
#: (timed on the second case of each engine) runs in this process: starting two workers and
#: loading their kernels costs about 1.5-2 s here, so two workers gain only on longer sweeps.
AUTO_IN_PROCESS_S = 3.0


def _auto_batch(n: int, jobs: int) -> int:
    """About n / (8 jobs) cases per task, between 1 and 128: enough tasks to balance the
    workers, few enough part files (each costs a write, an fsync and two reads)."""
    return max(1, min(128, math.ceil(n / max(1, jobs * 8))))


def _spec_dict(c: CaseSpec) -> dict:
    """What a worker needs of a case (made when its batch is dispatched)."""
    return {"index": c.index, "case_id": c.case_id, "study": c.study, "engine": c.engine,
            "case": c.case_dict(), "values": c.values}


def run_plan(plan: Plan, out: str | Path | None = None, jobs: int | None = None,
             batch_size: int | None = None, resume: bool = False, overwrite: bool = False,
             histories: bool = False, backend: str = "loky", scheduler: str | None = None,
             quiet: bool = True, builder: Callable | str | None = None,
             progress_stream=None, warm: bool = True) -> SweepSummary:
    """Run a validated :class:`~sweeps.grid.Plan`; see :func:`sweeps.run`.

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
        return _run_plan(plan, out, jobs=jobs, batch_size=batch_size, resume=resume,
                         overwrite=overwrite, histories=histories, backend=backend,
                         scheduler=scheduler, quiet=quiet, builder=builder,
                         progress_stream=progress_stream, warm=warm)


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
                    raise SweepError(f"{self.path.parent} is being written by a sweep on host {host} "
                                     f"(pid {pid}); delete {self.path} if that sweep is gone") from None
                if isinstance(pid, int) and pid != me["pid"] and _alive(pid):
                    raise SweepError(f"{self.path.parent} is being written by another sweep (pid {pid}); "
                                     f"wait for it, or use another --out") from None
                try:
                    self.path.unlink()         # a stale lock: its sweep was killed
                except FileNotFoundError:
                    pass
                continue
            with os.fdopen(fd, "w") as fh:
                json.dump(me, fh)
            self.mine = True
            return self
        raise SweepError(f"cannot lock {self.path}")

    def __exit__(self, *exc):
        if self.mine:
            try:
                self.path.unlink()
            except FileNotFoundError:
                pass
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


def _run_plan(plan: Plan, out: Path, jobs, batch_size, resume, overwrite, histories, backend,
              scheduler, quiet, builder, progress_stream, warm) -> SweepSummary:
    t_start = time.perf_counter()
    parts_dir, hist_dir = out / "parts", out / "histories"
    existing = _part_files(parts_dir) or (out / "results.parquet").exists()
    if existing and not resume:
        if not overwrite:
            raise SweepError(f"{out} already holds results of a sweep; pass --resume to finish it "
                             f"(only missing cases run) or --overwrite to start again.")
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
            try:
                hdone.update(pq.read_table(f, columns=["case_id"]).column("case_id").to_pylist())
            except Exception:  # noqa: BLE001
                pass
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

    meta_base = {"jobs": jobs, "backend": backend, "batch_size": bs, "histories": histories,
                 "scheduler": scheduler}
    manifest = _provenance(plan, dict(meta_base, state="running", case_ids=plan.case_ids,
                                      out_dir=str(out)))
    _write_json_atomic(out / "sweep.json", manifest)
    part_meta = _provenance(plan, meta_base)

    prog = Progress(total=len(plan), done=n_resumed, label=plan.stem, enabled=not quiet,
                    stream=progress_stream)
    n_failed_now = 0

    def write(peaks, hist: pd.DataFrame | None, specs: list[CaseSpec]) -> None:  # peaks: table, frame or _Written
        nonlocal n_failed_now
        if isinstance(peaks, _Written):        # the worker wrote the part itself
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
                    per[eng] = time.perf_counter() - t       # the case, not its part file
                    write(*res, [sp])
            firsts = {sp.case_id for sps in first.values() for sp in sps}
            specs = [sp for sp in specs if sp.case_id not in firsts]
            if sum(per[sp.engine] for sp in specs) < AUTO_IN_PROCESS_S:
                jobs = 1
                bs = int(batch_size) if batch_size else _auto_batch(len(specs), 1)
            warm = False              # the kernels are in the disk cache now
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
        grid=plan.name, out_dir=out, results_path=path, n_cases=len(plan), n_run=len(todo),
        n_resumed=n_resumed, n_failed=len(failures), wall_time_s=wall, jobs=jobs,
        backend="in-process" if jobs == 1 and backend != "dask" else backend,
        batch_size=bs, failures=failures, n_exceeding=n_ex, n_rated=n_rated, worst=worst,
        histories_path=(out / "histories.parquet") if histories and (out / "histories.parquet").exists()
        else None)
    manifest.update(state="complete", n_failed=len(failures), wall_time_s=wall,
                    finished_utc=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"))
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


def _dispatch(rounds: list[list[list[CaseSpec]]], builder, histories: bool, jobs: int, backend: str,
              scheduler: str | None, write, files=None) -> None:
    """Run the batches of each round (one task per batch) and ``write`` each result.  A
    batch's case dicts are made when joblib takes its task (at most 2 x jobs ahead).  Local
    workers (loky) write their part files themselves (``files``: parts folder, histories
    folder, metadata); Dask workers, which may be on other machines, send the results back."""
    from joblib import Parallel, delayed, parallel_config

    def tasks(batches):
        return (delayed(run_batch)([_spec_dict(c) for c in b], builder, histories, True) for b in batches)

    def local_tasks(batches):
        return (delayed(run_batch_to_files)([_spec_dict(c) for c in b], builder, histories, _part_name(b), *files)
                for b in batches)

    if backend == "dask":
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise SweepError("the dask backend needs dask[distributed]: "
                             "pip install 'bridgevib[dask]'") from None
        cluster = None
        if scheduler:
            client = Client(scheduler)
        else:
            cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                                   dashboard_address=":0")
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
    for attempt in range(2):
        written: set[str] = set()
        try:
            with parallel_config(backend=backend, n_jobs=jobs):
                par = Parallel(n_jobs=jobs, return_as="generator_unordered", batch_size=1,
                               pre_dispatch="2*n_jobs")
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
                peaks, hist = _failed_frame(_spec_dict(b[0]), builder, "WorkerCrashed",
                                            f"the worker process died while running this case ({e})"), None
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
def run(grid: str | Path, out: str | Path | None = None, jobs: int | None = None,
        batch_size: int | None = None, resume: bool = False, overwrite: bool = False,
        histories: bool = False, backend: str = "loky", scheduler: str | None = None,
        quiet: bool = True, builder: Callable | str | None = None,
        max_cases: int | None = None) -> SweepSummary:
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
        Case builder (default :func:`bridgevib.casefile.build_case`).
    max_cases : int, optional
        Raise the grid's ``max_cases`` limit.

    Returns
    -------
    SweepSummary
        ``.ok`` is False when any case failed; failed cases are in the dataset
        with ``status == "failed"`` and NaN values.
    """
    plan = make_plan(grid, builder=builder, max_cases=max_cases)
    return run_plan(plan, out=out, jobs=jobs, batch_size=batch_size, resume=resume,
                    overwrite=overwrite, histories=histories, backend=backend, scheduler=scheduler,
                    quiet=quiet, builder=builder)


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
