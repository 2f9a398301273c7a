"""A sweep's output folder: part files, resume, the run record, the lock, consolidation into
``results.parquet``, the run summary, and :func:`load`.

These concerns share one module because they share one thing, the folder's layout below:
each of them reads or writes the files the others do (the parts that resume scans are the
ones the consolidation streams and :func:`load` reads before it; the record and the lock say
which sweep owns them), and keeping the layout in one place keeps them consistent.


Output folder layout (default ``sweep-results/<grid file stem>/`` under the
current directory)::

    sweep.json                   the run record: grid, hashes, options, state, its checksum (atomic)
    .sweep.lock                  while running: flocked by the sweep writing here (its pid and host)
    parts/part-000000-<h>.arrow  one file per finished batch (atomic)
    results.parquet              every case exactly once, in plan order (atomic)
    histories/part-....arrow     with --histories: one file per batch
    histories.parquet            with --histories: consolidated, keyed by case_id

    damaged/parts/part-....arrow a part found damaged by --resume, kept for inspection

The part files are this package's own: Arrow IPC streams, each followed by the SHA-256 of
all its bytes (:func:`bridgevib.io.write_arrow`), which costs the workers and the
consolidation a fraction of Parquet's encoding and column digests; the user's files,
``results.parquet`` and ``histories.parquet``, are Parquet with page checksums and column
digests (:func:`bridgevib.io.write_parquet`).  Parts written as ``part-*.parquet`` (by an
older version) are read as well, so that ``--resume`` finishes such a folder.

Every file is written to a hidden temporary file in its folder and moved into
place with ``os.replace``, so a sweep killed at any moment (SIGKILL included)
leaves only whole part files; hidden ``.tmp-*`` leftovers are ignored by every
reader and removed by the next run.  Every read here verifies the file's checksums
(:mod:`bridgevib.io`).  ``--resume`` reads every part file whole, every column: a
damaged one is moved to ``damaged/`` and its cases run again; the others' cases are
not run again.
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
from typing import TYPE_CHECKING, NoReturn

import numpy as np
import pandas as pd
import pyarrow as pa

from bridgevib.comfort import COMFORT_LIMIT_IN_S2, exceeds_limit
from bridgevib.io import (
    DamagedFileError,
    ParquetStream,
    iter_tables,
    read_metadata,
    read_schema,
    read_table,
    write_arrow,
    write_parquet,
)

from .errors import EnvironmentFault, SweepError
from .rows import ALWAYS_FLOAT, DERIVED_COLUMNS, ID_COLUMNS, STATUS_COLUMNS

if TYPE_CHECKING:
    from .planning import CaseSpec, Plan

__all__ = ["load", "SweepSummary", "default_out_dir", "write_batch", "SCHEMA_VERSION"]

SCHEMA_VERSION = 1


def default_out_dir(plan: Plan) -> Path:
    """``sweep-results/<grid file stem>/`` under the current directory."""
    return Path.cwd() / "sweep-results" / plan.stem


def write_batch(
    peaks: pd.DataFrame,
    hist: pd.DataFrame | None,
    name: str,
    parts_dir: Path,
    hist_dir: Path | None,
    part_meta: dict,
    check=None,
) -> int:
    """Write a batch's part file(s) atomically; returns its number of failed cases.  The peaks
    part is written last: its presence marks the batch done.  ``check()`` is called before
    each file is moved into place (a worker whose sweep has gone writes nothing)."""
    if hist_dir is not None:
        hist = hist if hist is not None else pd.DataFrame({"case_id": pd.Series([], dtype=object)})
        write_arrow(hist, hist_dir / name, dict(part_meta, dataset="histories"), check=check)
    write_arrow(peaks, parts_dir / name, part_meta, check=check)
    if isinstance(peaks, pa.Table):
        ids, status = peaks.column("case_id").to_pylist(), peaks.column("status").to_pylist()
        return len({c for c, st in zip(ids, status, strict=True) if st != "ok"})
    return int(peaks.loc[peaks["status"] != "ok", "case_id"].nunique())


# ---------------------------------------------------------------------- parts read early
def _file_identity(path: Path) -> tuple:
    st = os.stat(path)
    return (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)


class VerifiedParts:
    """Part files read and verified (:func:`bridgevib.io.read_table`) as their batches finish,
    while the parent waits for its workers, and kept for the consolidation, which then does not
    read them again: the reading moves out of the sweep's serial end into time when a core
    waits.  At most ``max_bytes`` of tables are kept (later parts are read at the end, as
    before).  Each is kept with the file's identity (device, inode, size, modification time)
    when it was read: a file changed since is read again.  A part that cannot be read or
    verified here is not kept (the consolidation reads it and reports it)."""

    #: the default bound (bytes of tables kept)
    MAX_BYTES = 64 * 2**20

    def __init__(self, max_bytes: int = MAX_BYTES):
        self.max_bytes = max_bytes
        self.nbytes = 0
        self._kept: dict[str, tuple] = {}

    def __len__(self) -> int:
        return len(self._kept)

    def add(self, path: Path) -> None:
        if self.nbytes >= self.max_bytes:
            return
        try:
            before = _file_identity(path)
            if self.nbytes + before[2] > self.max_bytes:  # a file larger than the room left: not read for it
                return
            t = read_table(path)
            if _file_identity(path) != before:
                return
        except Exception:  # noqa: BLE001 - damaged or unreadable: the consolidation says so
            return
        size = t.get_total_buffer_size()  # the memory it holds (quicker than t.nbytes)
        if self.nbytes + size <= self.max_bytes:
            self._kept[str(path)] = (before, t, size)
            self.nbytes += size

    def get(self, path: Path, pop: bool = False) -> pa.Table | None:
        """The part's table as :func:`bridgevib.io.read_table` read it, if kept and the file is
        unchanged since; else None (read it).  ``pop``: forget it."""
        kept = self._kept.pop(str(path), None) if pop else self._kept.get(str(path))
        if kept is None:
            return None
        if pop:
            self.nbytes -= kept[2]
        try:
            same = _file_identity(path) == kept[0]
        except OSError:
            same = False
        return kept[1] if same else None


# ---------------------------------------------------------------------- case index
class CaseIndex:
    """The plan's case ids by case index, as 64-bit integers (a case id is 16 hex digits),
    with a sorted copy to look ids up: 24 bytes per case, where a dict of id strings took
    about 200.  The set of cases found is then a bitmap over case indices."""

    def __init__(self, plan: Plan):
        n = len(plan)
        if hasattr(plan.cases, "ids_uint64"):  # the ids the plan already has are not hashed again
            self.ids = plan.cases.ids_uint64()
        else:
            self.ids = np.fromiter((int(c.case_id, 16) for c in plan.cases), dtype=np.uint64, count=n)
        self._order = np.argsort(self.ids, kind="stable")
        self._sorted = self.ids[self._order]

    def __len__(self) -> int:
        return len(self.ids)

    def lookup(self, case_ids) -> np.ndarray:
        """The case index of every id (int64), -1 for an id not in the plan.  Each distinct id
        is read once (a part file repeats a case's id on every one of its rows)."""
        case_ids = list(case_ids)
        distinct: dict = {}
        try:
            code = np.fromiter((distinct.setdefault(c, len(distinct)) for c in case_ids), np.int64, len(case_ids))
        except TypeError:  # an unhashable entry: not an id
            distinct = {}
            code = np.fromiter((distinct.setdefault(repr(c), len(distinct)) for c in case_ids), np.int64, len(case_ids))
        keys = list(distinct)
        q = np.fromiter((_id_int(c) for c in keys), dtype=np.uint64, count=len(keys))
        if len(self._sorted) == 0 or len(q) == 0:
            return np.full(len(case_ids), -1, dtype=np.int64)
        pos = np.minimum(np.searchsorted(self._sorted, q), len(self._sorted) - 1)
        valid = np.fromiter((_id_ok(c) for c in keys), dtype=bool, count=len(keys))
        hit = (self._sorted[pos] == q) & valid
        return np.where(hit, self._order[pos], -1).astype(np.int64)[code]

    def lookup_column(self, col: pa.Array | pa.ChunkedArray) -> np.ndarray:
        """:meth:`lookup` of an Arrow column of ids, each distinct id converted and looked up once
        (the column is dictionary-encoded in Arrow: a part repeats a case's id on all its rows)."""
        arr = col.combine_chunks() if isinstance(col, pa.ChunkedArray) else col
        if not (pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type)):
            return self.lookup(arr.to_pylist())
        enc = arr.dictionary_encode()
        found = np.append(self.lookup(enc.dictionary.to_pylist()), -1)  # a null id: -1
        codes = enc.indices.fill_null(len(found) - 1).to_numpy(zero_copy_only=False)
        return found[codes]

    def id_of(self, i: int) -> str:
        return f"{int(self.ids[i]):016x}"


_HEX = frozenset("0123456789abcdef")


def _id_ok(c) -> bool:
    return isinstance(c, str) and len(c) == 16 and _HEX.issuperset(c)


def _id_int(c) -> int:
    return int(c, 16) if _id_ok(c) else 0


# ---------------------------------------------------------------------- files
def part_name(specs: list[CaseSpec]) -> str:
    h = hashlib.sha256(",".join(s.case_id for s in specs).encode()).hexdigest()[:10]
    return f"part-{specs[0].index:06d}-{h}{PART_SUFFIX}"


def clean_tmp(*dirs: Path) -> None:
    for d in dirs:
        if d.is_dir():
            for f in d.glob(".tmp-*"):
                with contextlib.suppress(OSError):
                    f.unlink()


#: the part files' suffix (:func:`bridgevib.io.write_arrow`); older versions wrote ``.parquet``
PART_SUFFIX = ".arrow"


def part_files(d: Path) -> list[Path]:
    """The folder's part files, those of older versions (``part-*.parquet``) too."""
    if not d.is_dir():
        return []
    return sorted([*d.glob(f"part-*{PART_SUFFIX}"), *d.glob("part-*.parquet")])


def _in_case_order(files: list[Path]) -> list[Path]:
    """Part files by the index of their first case (``part-<index>-<hash>``)."""
    return sorted(files, key=lambda f: (int(f.name.split("-")[1]), f.name))


@dataclass
class PartScan:
    """What the part files of a folder hold, every file read whole and verified."""

    ids: dict[Path, list[str]] = field(default_factory=dict)  # case ids of each sound part
    failed: dict[str, str] = field(default_factory=dict)  # failed case id -> error_type
    moved: list[tuple[Path, Path, str]] = field(default_factory=list)  # damaged: from, to, why

    @property
    def done(self) -> set[str]:
        return {c for ids in self.ids.values() for c in ids}


def scan_parts(folder: Path, out: Path) -> PartScan:
    """Read every part file of ``folder`` whole (every column, checksums verified); a damaged
    one is moved to ``out/damaged/<folder name>/`` (kept for inspection) and its cases count
    as not done."""
    scan = PartScan()
    for f in part_files(folder):
        try:
            t = read_table(f)
            ids = t.column("case_id").to_pylist()
            if "status" in t.column_names:
                et = t.column("error_type").to_pylist() if "error_type" in t.column_names else [None] * len(ids)
                for c, st, e in zip(ids, t.column("status").to_pylist(), et, strict=True):
                    if st != "ok":
                        scan.failed[c] = e or "failed"
        except (DamagedFileError, KeyError) as e:
            why = e.reason if isinstance(e, DamagedFileError) else f"no column {e}"
            scan.moved.append((f, quarantine(f, out), why))
            continue
        except OSError as e:
            raise fault(e, f, "the part file cannot be read") from None
        scan.ids[f] = ids
    return scan


def quarantine(f: Path, out: Path) -> Path:
    """Move a damaged file to ``out/damaged/<its folder>/`` (one of ``out`` itself to
    ``out/damaged/``; never over an earlier one)."""
    dest_dir = out / "damaged" if f.parent == out else out / "damaged" / f.parent.name
    try:
        dest_dir.mkdir(parents=True, exist_ok=True)
        dest = dest_dir / f.name
        k = 1
        while dest.exists():
            dest = dest_dir / f"{f.name}.{k}"
            k += 1
        os.replace(f, dest)
    except OSError as e:
        raise fault(e, f, "the damaged file cannot be moved aside") from None
    return dest


def fault(e: OSError, path: Path | str | None = None, what: str | None = None) -> EnvironmentFault:
    """An :class:`~sweeps.errors.EnvironmentFault` from an OSError: the path, the cause and
    how to recover."""
    import errno

    p = e.filename or path or "?"
    cause = e.strerror or str(e)
    if what:
        cause = f"{what}: {cause}"
    no = e.errno
    if no == errno.ENOSPC or no == getattr(errno, "EDQUOT", -1):
        rec = "free some space (or choose another --out), then run again with --resume: finished batches are kept"
    elif no in (errno.EROFS, errno.EACCES, errno.EPERM):
        rec = "make it writable (or choose another --out), then run again with --resume"
    elif no in (errno.ENOTDIR, errno.EEXIST, errno.EISDIR):
        rec = "--out must name a folder, or a path where one can be made"
    else:
        rec = "fix the cause, then run again with --resume: finished batches are kept"
    return EnvironmentFault(p, cause, rec)


def _write_json_atomic(path: Path, obj: dict) -> None:
    """Write JSON via a temporary file, fsync and ``os.replace``; an OSError is an
    EnvironmentFault naming the path."""
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".json", dir=path.parent)
        with os.fdopen(fd, "w") as fh:
            json.dump(obj, fh, indent=1, default=str)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as e:
        raise fault(e, path, "cannot write the manifest") from None
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)


#: the run record's key holding the SHA-256 of the rest of it
RECORD_CHECKSUM_KEY = "record_sha256"


def _record_digest(record: dict) -> str:
    rest = {k: v for k, v in record.items() if k != RECORD_CHECKSUM_KEY}
    return hashlib.sha256(json.dumps(rest, sort_keys=True, separators=(",", ":"), default=str).encode()).hexdigest()


def write_manifest(out: Path, record: dict) -> None:
    """Write the run record ``out/sweep.json`` atomically, with the SHA-256 of its content
    (``record_sha256``), so that a flipped bit that keeps it valid JSON is found."""
    rec = json.loads(json.dumps({k: v for k, v in record.items() if k != RECORD_CHECKSUM_KEY}, default=str))
    rec[RECORD_CHECKSUM_KEY] = _record_digest(rec)
    _write_json_atomic(out / "sweep.json", rec)


def read_manifest(out: Path) -> dict | None:
    """The run record ``out/sweep.json``, verified against its checksum; None when there is
    none.  Raises :class:`~bridgevib.io.DamagedFileError` for one that is not JSON, has no
    checksum or does not match it."""
    path = out / "sweep.json"
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as e:
        raise fault(e, path, "the run record cannot be read") from None
    try:
        rec = json.loads(raw)
    except ValueError:
        raise DamagedFileError(path, "it is not valid JSON") from None
    if not isinstance(rec, dict) or not isinstance(rec.get(RECORD_CHECKSUM_KEY), str):
        raise DamagedFileError(path, f"it carries no checksum ({RECORD_CHECKSUM_KEY!r})")
    if rec[RECORD_CHECKSUM_KEY] != _record_digest(rec):
        raise DamagedFileError(path, "its content does not match its checksum")
    return rec


def _part_inputs(
    files: list[Path], tally: _DtypeTally, verified: VerifiedParts | None = None
) -> tuple[list[str], dict]:
    """From one pass over the parts: their input columns, in the order they first appear (in
    every part the input columns come before ``location``; the plan builds no case, so the
    cases' own parameters name the columns), and the distinct values of every ``solver_*``
    input column; every schema is also counted into ``tally`` (for :func:`_stream_parts`).
    A part whose schema cannot be read raises (DamagedFileError), as the stream would; one
    whose solver columns cannot be read is skipped (the stream that follows names it).  A part
    in ``verified`` is not read again, and one read here is kept there for the stream (each part
    read once, within its bound)."""
    cols: dict[str, None] = {}
    solver: dict[str, list] = {}
    for f in files:
        whole = None
        if verified is not None:
            whole = verified.get(f)
            if whole is None:  # read whole now, once, for the stream too (within the bound)
                verified.add(f)
                whole = verified.get(f)
        schema = whole.schema if whole is not None else read_schema(f)  # the one read of this part's schema
        tally.add(schema)
        names = schema.names
        solver_names = [n for n in names if n.startswith("solver_")]
        try:
            t = whole.select(solver_names) if whole is not None else read_table(f, columns=solver_names)
        except Exception:  # noqa: BLE001 - an unreadable part is skipped (its cases rerun)
            continue
        stop = "location" if "location" in names else "acceleration_in_s2"  # compact rows: no location
        for n in names[: names.index(stop)] if stop in names else []:
            if n not in ID_COLUMNS:
                cols.setdefault(n, None)
        for n in solver_names:
            for v in t.column(n).unique().to_pylist():
                if v is not None and v not in solver.setdefault(n, []):
                    solver[n].append(v)
    return list(cols), solver


def provenance(plan: Plan, extra: dict | None = None) -> dict:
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
    if getattr(plan, "random", None) is not None:
        meta["random"] = dict(plan.random.describe(), samples=plan.n_samples)
        meta["rows"] = plan.rows
    if extra:
        meta.update(extra)
    return meta


_TEXT_COLUMNS = ("case_id", "study", "engine", "location", "comfort_band", "status", "error_type", "error")


class _DtypeTally:
    """The column types over part files, one schema at a time (nothing kept per part)."""

    def __init__(self):
        self.kinds: dict[str, set] = {}
        self.counts: dict[str, int] = {}
        self.n = 0

    def add(self, schema: pa.Schema) -> None:
        self.n += 1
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
            self.kinds.setdefault(fld.name, set()).add(k)
            self.counts[fld.name] = self.counts.get(fld.name, 0) + 1

    def dtypes(self, always_text: tuple = ()) -> dict[str, str]:
        out = {}
        for name, ks in self.kinds.items():
            ks = ks - {"null"}
            if name in always_text or "text" in ks or "other" in ks:
                out[name] = "string"
            elif ks == {"bool"}:
                out[name] = "boolean"
            elif ks == {"int"} and self.counts.get(name) == self.n:
                out[name] = "int64"
            else:
                out[name] = "float64"
        return out


def _target_dtypes(files: list[Path], always_text: tuple = ()) -> dict[str, str]:
    """One pandas dtype per column over all part files (read from their schemas only):
    text -> "string", bool -> "boolean", int64 if every part has it as an integer, else
    float64."""
    tally = _DtypeTally()
    for f in files:
        tally.add(read_schema(f))  # a damaged part raises DamagedFileError (see consolidate)
    return tally.dtypes(always_text)


def _stream_parts(
    folder: Path,
    files: list[Path],
    dest: Path,
    index: CaseIndex,
    meta: dict,
    columns,
    require_all: bool = False,
    check=None,
    dtypes: dict[str, str] | None = None,
    verified: VerifiedParts | None = None,
) -> np.ndarray:
    """Concatenate the part files ``files`` of ``folder`` (:func:`_in_case_order`) into
    ``dest`` one part at a time (memory flat in the number of cases), each case of ``index``
    taken once (from the first part that holds it), rows in case order.  ``columns(dtypes)``
    gives the column order.  Every part is read whole and verified (a damaged one raises
    DamagedFileError).  ``dtypes``: the parts' column types, when the caller has tallied them
    (else read here).  ``verified``: parts read and verified already (not read again).  Returns
    the cases found (a bitmap over case indices)."""
    dtypes = dict(dtypes) if dtypes is not None else _target_dtypes(files, _TEXT_COLUMNS)
    order = columns(dtypes)
    for c in order:
        dtypes.setdefault(
            c, "string" if c in _TEXT_COLUMNS else "boolean" if c == "exceeds_comfort_limit" else "float64"
        )
    # the target schema, with pandas' metadata for these dtypes ("string", "boolean")
    empty = pd.DataFrame({c: pd.array([], dtype=dtypes[c]) for c in order})
    schema = pa.Table.from_pandas(empty, preserve_index=False).schema
    taken = np.zeros(len(index), dtype=bool)
    in_order, last = True, -1
    staged = dest.parent / f".tmp-{dest.stem}-unsorted.parquet"  # whole, then renamed or sorted
    pending: list = []
    n_pending = 0
    try:
        with ParquetStream(staged, schema, meta) as writer:
            for f in files:
                t = verified.get(f, pop=True) if verified is not None else None
                if t is None:
                    t = read_table(f)
                idx = index.lookup_column(t.column("case_id"))
                keep = idx >= 0
                keep[keep] = ~taken[idx[keep]]  # a case is taken from the first part that holds it
                if not keep.all():
                    t = t.filter(pa.array(keep, type=pa.bool_()))
                    idx = idx[keep]
                if t.num_rows == 0:
                    continue
                taken[idx] = True
                if idx[0] < last or np.any(np.diff(idx) < 0):
                    in_order = False
                last = max(last, int(idx.max()))
                cols = []
                names = set(t.column_names)
                for fld in schema:
                    if fld.name == "case_index":
                        cols.append(pa.array(idx, type=fld.type))
                    elif fld.name in names:
                        col = t.column(fld.name)
                        cols.append(col if col.type == fld.type else col.cast(fld.type))
                    else:
                        cols.append(pa.nulls(t.num_rows, type=fld.type))
                pending.append(pa.Table.from_arrays(cols, schema=schema))
                n_pending += t.num_rows
                if n_pending >= 65536:  # row groups of about 64k rows
                    writer.write_table(pa.concat_tables(pending))
                    pending, n_pending = [], 0
            if pending:
                writer.write_table(pa.concat_tables(pending))
            n_taken = int(np.count_nonzero(taken))
            if require_all and n_taken < len(index):
                first = index.id_of(int(np.argmin(taken)))
                raise SweepError(
                    f"{len(index) - n_taken} case(s) have no result in {folder} "
                    f"(first: {first}); run again with --resume."
                )
        if in_order:
            if check is not None:
                check()
            os.replace(staged, dest)
        else:  # parts from runs with other batch sizes overlap: sort (rare)
            t = read_table(staged)
            keys = index.lookup_column(t.column("case_id"))
            write_parquet(t.take(pa.array(np.argsort(keys, kind="stable"))), dest, meta, check=check)
    except OSError as e:  # named after the dataset, not its temporary file
        raise fault(OSError(e.errno, e.strerror or str(e), str(dest)), dest, "cannot write the dataset") from None
    finally:
        with contextlib.suppress(OSError):
            staged.unlink()
    return taken


def consolidate(
    plan: Plan, out: Path, meta: dict, histories: bool, check=None, verified: VerifiedParts | None = None
) -> Path:
    """results.parquet (and histories.parquet) from the part files, streamed.  A part found
    damaged here is moved aside and the sweep stops (EnvironmentFault): ``--resume`` runs its
    cases again.  ``verified``: peaks parts read and verified while the sweep ran; the others are
    read once here (not once for their inputs and again for the stream) within its bound."""
    index_of = CaseIndex(plan)
    if verified is None or verified.max_bytes == 0:
        verified = VerifiedParts()
    files = _in_case_order(part_files(out / "parts"))  # the stream's order: the same column order
    tally = _DtypeTally()
    try:  # each part's schema read once: the input columns, the solver values and the types
        param_cols, solver_parameters = _part_inputs(files, tally, verified)
    except DamagedFileError as e:
        _stop_on_damage(e, out)
    meta = dict(meta, solver_parameters=solver_parameters)

    def peak_columns(dtypes: dict) -> list[str]:
        present = list(dtypes)
        if plan.rows == "compact":  # one row per case: no location column, nothing added
            head = ID_COLUMNS + (["sample"] if "sample" in dtypes else []) + [c for c in param_cols if c in dtypes]
            tail = [c for c in STATUS_COLUMNS if c in dtypes]
            return head + [c for c in present if c not in set(head) | set(tail)] + tail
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
    try:
        _stream_parts(
            out / "parts",
            files,
            path,
            index_of,
            meta,
            peak_columns,
            require_all=True,
            check=check,
            dtypes=tally.dtypes(_TEXT_COLUMNS),
            verified=verified,
        )
        hist_files = _in_case_order(part_files(out / "histories")) if histories else []
        if hist_files:
            _stream_parts(
                out / "histories",
                hist_files,
                out / "histories.parquet",
                index_of,
                dict(meta, dataset="histories"),
                lambda dtypes: list(dtypes),
                check=check,
            )
    except DamagedFileError as e:
        _stop_on_damage(e, out)
    return path


def _stop_on_damage(e: DamagedFileError, out: Path) -> NoReturn:
    """Move the damaged part aside and stop the sweep (EnvironmentFault)."""
    f = Path(e.path)
    moved = quarantine(f, out) if f.exists() and f.parent.name in ("parts", "histories") else f
    raise EnvironmentFault(
        f,
        f"damaged ({e.reason}); moved to {moved}",
        "run again with --resume: its cases run again",
    ) from None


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
    damaged: list[tuple] = field(default_factory=list)  # (part file, moved to, why): run again
    n_retried: int = 0  # failed cases of earlier runs run again (--retry-failed)
    rounds: list[dict] = field(default_factory=list)  # adaptive Monte Carlo rounds: samples, half-width, why
    took_over_lock: dict | None = None  # the lock of an ended sweep that this one took over
    damaged_record: tuple | None = None  # (sweep.json, moved to, why): written anew by this run

    @property
    def ok(self) -> bool:
        return self.n_failed == 0

    def report(self) -> str:
        lines = [
            f"{self.grid}: {self.n_cases} cases ({self.n_run} run now, {self.n_resumed} from earlier "
            f"parts), {self.n_failed} failed, in {format_seconds(self.wall_time_s)} on {self.jobs} job(s) "
            f"({self.backend}, batches of {self.batch_size})."
        ]
        for f, to, why in self.damaged:
            lines.append(f"Damaged part file {f} ({why}): moved to {to}; its cases were run again.")
        if self.damaged_record is not None:
            f, to, why = self.damaged_record
            lines.append(f"Damaged run record {f} ({why}): moved to {to}; this run wrote it anew.")
        if self.took_over_lock is not None:
            held = self.took_over_lock
            why = "its pid now belongs to another process" if held.get("state") == "reused" else "it had ended"
            since = f", since {held['created_utc']}" if held.get("created_utc") else ""
            lines.append(
                f"Took over the output folder's lock of an earlier sweep (pid {held.get('pid')} on "
                f"{held.get('host')}{since}): {why}."
            )
        if self.n_retried:
            lines.append(f"{self.n_retried} case(s) that had failed were run again (--retry-failed).")
        for r in self.rounds:
            nxt = f"; next {r['next_samples']}" if r["next_samples"] else "; stop"
            lines.append(
                f"Adaptive round: {r['samples']} draws per point, widest 95 % half-width "
                f"{r['worst_halfwidth']:.4g} ({r['reason']}{nxt})."
            )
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


def format_seconds(s: float) -> str:
    if s < 60:
        return f"{s:.1f} s"
    m, s = divmod(int(round(s)), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m} min {s:02d} s"


def summarise(plan: Plan, path: Path) -> tuple[list[dict], int, int, list[dict]]:
    """Failures and the comfort summary, read from results.parquet a batch of rows at a time
    (never the whole dataset): (failures, n_exceeding, n_rated, worst per group)."""
    names = set(read_schema(path).names)
    loc_col = "location" if "location" in names else "acceleration_location"  # compact rows: the worst's
    group_by = plan.report.get("group_by") or (["study"] if plan.studies else ["bridge_name"])
    group_by = [g for g in group_by if g in names] or ["engine"]
    cols = [
        c
        for c in dict.fromkeys(
            ["case_index", "case_id", loc_col, "status", "error_type", "error", "acceleration_in_s2", "comfort_band"]
            + group_by
        )
        if c in names
    ]
    failures: dict[str, dict] = {}
    # the largest |acceleration| of each case, by case index (-1: not rated); per group, its
    # cases' largest values in chunks (case index, value), reduced at the end
    per_case = np.full(len(plan), -1.0)
    groups: dict[tuple, dict] = {}
    for batch in iter_tables(path, columns=cols):  # row groups of 64k rows, verified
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
        m = ok.groupby("case_index", sort=False)["_abs"].max()
        i = m.index.to_numpy(dtype=np.int64)
        per_case[i] = np.maximum(per_case[i], m.to_numpy(dtype=float))
        for key, g in ok.groupby(group_by, sort=False, dropna=False):
            key = key if isinstance(key, tuple) else (key,)
            st = groups.setdefault(key, {"best": None, "cases": []})
            r = g.loc[g["_abs"].idxmax()]
            if st["best"] is None or r["_abs"] > st["best"]["_abs"]:
                st["best"] = r.to_dict()
            gm = g.groupby("case_index", sort=False)["_abs"].max()
            st["cases"].append((gm.index.to_numpy(dtype=np.int64), gm.to_numpy(dtype=float)))
    worst = []
    for key, st in groups.items():
        r = st["best"]
        gi = np.concatenate([c[0] for c in st["cases"]])
        gv = np.concatenate([c[1] for c in st["cases"]])
        o = np.argsort(gi, kind="stable")
        gi, gv = gi[o], gv[o]
        starts = np.flatnonzero(np.r_[True, gi[1:] != gi[:-1]])
        gmax = np.maximum.reduceat(gv, starts)
        worst.append(
            {
                "group": ", ".join(str(k) for k in key),
                "case_id": r["case_id"],
                "n_cases": len(starts),
                "n_exceeding": int(np.count_nonzero(exceeds_limit(gmax, COMFORT_LIMIT_IN_S2))),
                "case_index": int(r["case_index"]),
                "location": r[loc_col],
                "acceleration_in_s2": float(r["acceleration_in_s2"]),
                "comfort_band": r["comfort_band"],
                "exceeds": exceeds_limit(r["_abs"], COMFORT_LIMIT_IN_S2),
                "overrides": plan.cases[int(r["case_index"])].overrides,
            }
        )
    n_ex = int(np.count_nonzero(exceeds_limit(per_case, COMFORT_LIMIT_IN_S2)))
    n_rated = int(np.count_nonzero(per_case >= 0))
    return list(failures.values()), n_ex, n_rated, worst


# ---------------------------------------------------------------------- lock
LOCK_NAME = ".sweep.lock"


def _identity() -> dict:
    """What a lock says of the sweep that holds it (for the messages; the flock decides)."""
    import sys

    return {
        "pid": os.getpid(),
        "host": platform.node(),
        "program": "sweep",
        "argv": sys.argv[:8],
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }


#: the lock files this process holds (open, flocked), closed in a forked child so that only
#: the sweep's own process holds them
_HELD: set[int] = set()


def _close_held_in_child() -> None:
    for fd in list(_HELD):
        with contextlib.suppress(OSError):
            os.close(fd)
    _HELD.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_close_held_in_child)


class OutLock:
    """``DIR/.sweep.lock``: an exclusive ``fcntl.flock`` held on the file for as long as the
    sweep writes into DIR; the kernel releases it when the sweep's process ends, however it
    ends.  The file holds the holder's identity (pid, host, start), written complete under a
    temporary name and linked into place, so that the messages can name it.

    Taking it is serialised by a ``flock`` on DIR: a lock file that is flocked belongs to a
    running sweep and is refused, naming it; one that is not is stale (its sweep was killed)
    and is taken over, and the run's report says whose (``took_over``) -- unless it names
    another host (a flock may not reach across a network file system) or cannot be read
    (not a sweep's): both are refused, saying how to recover (EnvironmentFault)."""

    def __init__(self, out: Path):
        self.out = out
        self.path = out / LOCK_NAME
        self.fd: int | None = None
        self.took_over: dict | None = None

    def _refuse(self, cause: str, recovery: str):
        raise EnvironmentFault(self.path, cause, recovery) from None

    def __enter__(self):
        import fcntl

        data = json.dumps(_identity()).encode()
        with _dir_flock(self.out):
            try:
                fd = os.open(self.path, os.O_RDWR)
            except FileNotFoundError:
                fd = None
            except OSError as e:
                raise fault(e, self.path, "cannot read the lock") from None
            if fd is not None:
                try:
                    try:
                        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    except BlockingIOError:
                        held = self._read(running=True)
                        mine = held.get("pid") == os.getpid()
                        since = f", since {held['created_utc']}" if held.get("created_utc") else ""
                        self._refuse(
                            f"held by {'this process' if mine else 'a running sweep'} "
                            f"(pid {held.get('pid', '?')} on {held.get('host', '?')}{since})",
                            f"wait for it to finish, stop it (kill {held.get('pid', 'PID')}), or use another --out",
                        )
                    held = self._read()
                finally:
                    os.close(fd)
                if held.get("host") != platform.node():
                    since = f", since {held['created_utc']}" if held.get("created_utc") else ""
                    self._refuse(
                        f"held by a sweep on host {held.get('host')} (pid {held.get('pid')}{since})",
                        f"if that sweep is no longer running, delete {self.path} and run again",
                    )
                # stale: no process holds it (its sweep was killed); the report says whose
                self.took_over = dict(held, state="reused" if _alive(held.get("pid")) else "gone")
                try:
                    self.path.unlink(missing_ok=True)
                except OSError as e:
                    raise fault(e, self.path, "cannot remove the stale lock") from None
            try:
                _link_new(self.path, data)
                self.fd = os.open(self.path, os.O_RDWR)
                fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # under the folder's flock: free
            except OSError as e:
                if self.fd is not None:
                    os.close(self.fd)
                    self.fd = None
                raise fault(e, self.path, "cannot write the lock") from None
            _HELD.add(self.fd)
        return self

    def _read(self, running: bool = False) -> dict:
        """The lock's identity; ``running``: a flocked lock, whose holder may not have written
        it yet (then it says nothing)."""
        try:
            raw = self.path.read_bytes()
        except OSError as e:
            raise fault(e, self.path, "cannot read the lock") from None
        try:
            held = json.loads(raw)
            if not isinstance(held, dict) or not isinstance(held.get("pid"), int) or "host" not in held:
                raise ValueError
        except ValueError:
            if running:
                return {}
            what = "empty" if not raw.strip() else "not a sweep lock"
            self._refuse(
                f"unreadable ({what}, {len(raw)} bytes): cannot tell which sweep holds it",
                f"if no sweep is writing into {self.out}, delete {self.path} and run again",
            )
        return held

    def __exit__(self, *exc):
        if self.fd is not None:
            with contextlib.ExitStack() as stack:
                with contextlib.suppress(EnvironmentFault):  # a folder gone: nothing to serialise
                    stack.enter_context(_dir_flock(self.out))
                with contextlib.suppress(OSError):
                    self.path.unlink()  # still holding it: no other sweep has it
                _HELD.discard(self.fd)
                os.close(self.fd)
                self.fd = None
        return False


def _link_new(path: Path, data: bytes) -> None:
    """Create ``path`` holding ``data``, complete or not at all; FileExistsError if it exists."""
    tmp = path.parent / f"{path.name}.{os.getpid()}.{os.urandom(4).hex()}.tmp"
    try:
        fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view) :]
            os.fsync(fd)
        finally:
            os.close(fd)
        try:
            os.link(tmp, path)
        except FileExistsError:
            raise
        except OSError as e:  # no hard links here: rename (the flock on the folder serialises)
            import errno

            if e.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EMLINK, errno.ENOSYS):
                raise
            if path.exists():
                raise FileExistsError(str(path)) from None
            os.rename(tmp, path)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


@contextlib.contextmanager
def _dir_flock(folder: Path, timeout_s: float = 30.0):
    """An exclusive ``flock`` on the folder while a lock is checked and taken (released by
    the kernel if the process dies)."""
    import fcntl
    import time

    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError as e:
        raise fault(e, folder, "cannot open the output folder") from None
    try:
        t0 = time.monotonic()
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() - t0 > timeout_s:
                    raise EnvironmentFault(folder, "another process keeps it locked", "try again") from None
                time.sleep(0.01)
        yield
    finally:
        os.close(fd)


def _alive(pid) -> bool:
    """Whether a process of that pid runs (for the report's words on a stale lock)."""
    if not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:
        return False
    return True


# ---------------------------------------------------------------------- load
def rebuild_hint(out: Path) -> str:
    grid = "GRID"
    with contextlib.suppress(Exception):
        grid = json.loads((out / "sweep.json").read_text()).get("grid_path") or grid
    return f"`sweep run {grid} --out {out} --resume` rebuilds it from the part files"


#: Columns renamed since datasets were first written: old name -> name now (one spelling of the
#: frequencies in both engines).  Reading a dataset that has an old name gives it the name now.
RENAMED_COLUMNS = {
    "bridge_beam_frequency_Hz": "bridge_fundamental_frequency_hz",
    "vehicle_frequency_Hz": "vehicle_frequency_hz",
}


def _current_column_names(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with the old names of :data:`RENAMED_COLUMNS` under their names now (an old
    column's values fill the rows the new one lacks: a dataset of both engines had both), and a
    DeprecationWarning naming them (a dataset written before the renaming)."""
    old = {o: n for o, n in RENAMED_COLUMNS.items() if o in df.columns}
    if not old:
        return df
    import warnings

    warnings.warn(
        "this dataset has the old column names "
        + ", ".join(f"{o!r} (now {n!r})" for o, n in old.items())
        + "; they are read under the names now",
        DeprecationWarning,
        stacklevel=3,
    )
    attrs = dict(df.attrs)
    both = {o: n for o, n in old.items() if n in df.columns}
    df = df.assign(**{n: df[n].where(df[n].notna(), df[o]) for o, n in both.items()}).drop(columns=list(both))
    df = df.rename(columns=old)
    df.attrs.update(attrs)
    return df


def load(out_dir: str | Path, histories: bool = False, include_partial: bool = True) -> pd.DataFrame:
    """The dataset of a sweep as a DataFrame.

    Reads ``results.parquet`` when the sweep finished; otherwise (a sweep that was
    stopped) the part files written so far, in case order, each case once.
    ``histories=True`` reads the histories dataset instead.  Provenance is in
    ``df.attrs["provenance"]``.  Every file is verified (page checksums, column digests):
    a damaged one raises :class:`bridgevib.io.DamagedFileError` naming it and saying that
    ``sweep run ... --resume`` rebuilds it.
    """
    out = Path(out_dir)
    final = out / ("histories.parquet" if histories else "results.parquet")
    if final.exists():
        try:
            df = read_table(final).to_pandas()
            df.attrs["provenance"] = read_metadata(final)
        except DamagedFileError as e:
            raise DamagedFileError(final, e.reason, rebuild_hint(out)) from None
        return _current_column_names(df)
    parts = part_files(out / ("histories" if histories else "parts"))
    if not parts or not include_partial:
        raise SweepError(f"no sweep results in {out}")
    frames, taken = [], set()
    for f in parts:
        try:
            d = read_table(f).to_pandas()
        except DamagedFileError as e:
            raise DamagedFileError(
                f, e.reason, "`sweep run ... --resume` moves it aside and runs its cases again"
            ) from None
        d = d[~d["case_id"].isin(taken)]
        taken.update(d["case_id"].unique().tolist())
        frames.append(d)
    df = pd.concat(frames, ignore_index=True)
    if "case_index" in df:
        df = df.sort_values("case_index", kind="stable").reset_index(drop=True)
    df.attrs["provenance"] = read_metadata(parts[0])
    return _current_column_names(df)
