"""Parquet with JSON provenance metadata, written atomically and checksummed, read verified.

Every file written here carries three checks, and every read here verifies them, so that a
damaged byte is an error (:class:`DamagedFileError`, naming the file), never a number:

* Parquet page checksums (CRC32 of every data page; pyarrow ``write_page_checksum=True``,
  verified with ``page_checksum_verification=True``);
* a SHA-256 digest of every column's values and of the schema with its metadata, in the
  footer key ``bridgevib.sha256``: the page checksums do not cover the footer (the schema,
  the column names and types, the metadata: most of a small file's bytes);
* in the same record, a SHA-256 of the bytes before the footer: the leading magic bytes
  and the page headers, whose statistics (min, max, null count) no reader of these files
  uses, so that a flip there changes no value read and is found by this digest alone.

A file without the record (a bit flipped in the footer's key-value list drops it, with
pyarrow's copy of the schema; or a file written elsewhere) cannot be verified and is refused
the same way.  ``pd.read_parquet`` and ``pyarrow.parquet.read_table`` verify none of this
(pyarrow checks the page checksums only with ``page_checksum_verification=True``); read
these files with :func:`read_table`, :func:`read_parquet` or ``sweeps.load``.

A file named ``*.arrow`` (:func:`write_arrow`: a sweep's part files, which only this package
reads) is instead an Arrow IPC stream followed by a trailer of 40 bytes: the SHA-256 of every
byte before it (32 bytes) and the magic ``BVSHA256``.  Every byte of such a file is covered by
that one digest (the schema, its metadata, the buffers and their lengths), so a flipped bit
anywhere in it is an error; it costs a fraction of the Parquet encoding and its per-column
digests.  :func:`read_table`, :func:`read_schema`, :func:`read_metadata` and
:func:`iter_tables` read either kind, by the file's suffix.  ``pyarrow.ipc.open_stream`` reads
such a file too (it stops at the stream's end), without verifying it.

A file is written to a hidden temporary file in its folder (``.tmp-*``), flushed to disk
(fsync), and moved into place with ``os.replace``, so that a reader never sees a partial
file.  An ``OSError`` (disk full, read-only folder, ...) names the path and removes the
temporary file.
"""

from __future__ import annotations

import contextlib
import errno as _errno
import functools
import hashlib
import json
import os
import re
import tempfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .errors import BridgevibError

__all__ = [
    "META_KEY",
    "DIGEST_KEY",
    "DamagedFileError",
    "write_parquet",
    "write_arrow",
    "ParquetStream",
    "read_table",
    "read_parquet",
    "read_schema",
    "iter_tables",
    "read_metadata",
    "verify_parquet",
]

META_KEY = b"bridgevib"
#: footer key of the per-column digests (JSON: schema digest, rows, one digest per column)
DIGEST_KEY = b"bridgevib.sha256"
#: what the provenance of a checksummed file says
CHECKSUMS = "parquet page CRC32 + per-column SHA-256 (footer key bridgevib.sha256)"
_DIGEST_HEX = 32  # 128 bits of each SHA-256
#: the last bytes of a checksummed Arrow file (:func:`write_arrow`), after the SHA-256 of the rest
ARROW_MAGIC = b"BVSHA256"
_ARROW_TRAILER = 32 + len(ARROW_MAGIC)
#: what the provenance of a checksummed Arrow file says
ARROW_CHECKSUMS = "arrow IPC stream + SHA-256 of every byte before it (trailer BVSHA256)"
#: the buffers LZ4-compressed (about the size of the Parquet file, written in a fraction of its
#: time), in the calling thread: a sweep's workers keep the cores busy, and a pool's threads
#: took longer there
_ARROW_OPTIONS = pa.ipc.IpcWriteOptions(compression="lz4", use_threads=False)
_ARROW_READ = pa.ipc.IpcReadOptions(use_threads=False)


class DamagedFileError(BridgevibError, ValueError):
    """A Parquet file fails its checksums (or cannot be parsed): it is damaged.

    ``.path`` is the file, ``.reason`` what failed.
    """

    def __init__(self, path: str | Path, reason: str, hint: str | None = None):
        self.path = str(path)
        self.reason = reason
        self.hint = hint
        super().__init__(f"{path} is damaged ({reason})" + (f"; {hint}" if hint else ""))


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


# ---------------------------------------------------------------------- digests
def _fields(schema: pa.Schema) -> list:
    return [[f.name, str(f.type), bool(f.nullable)] for f in schema]


def _metadata_digest(metadata: Mapping | None) -> str:
    """The schema's metadata (provenance, pandas' own), but the digests and pyarrow's copy of
    the schema."""
    h = hashlib.sha256()
    md = metadata or {}
    for k in sorted(md):
        if k not in (DIGEST_KEY, b"ARROW:schema"):
            h.update(k + b"\x1f" + md[k] + b"\x1e")
    return h.hexdigest()[:_DIGEST_HEX]


@functools.lru_cache(maxsize=64)
def _all_valid(n: int) -> np.ndarray:
    """The validity stream of an array of ``n`` entries without a null (read-only, shared)."""
    out = np.ones(n, dtype=np.uint8)
    out.setflags(write=False)
    return out


def _array_parts(a: pa.Array) -> Iterable[tuple[int, Any]]:
    """The bytes of an array's values as (stream, bytes) pairs, so that a column's digest does
    not depend on how it is chunked: stream 0 its validity, 1 its values (nulls as zero or
    empty), 2 the bytes of its strings, 3 any other type's values one by one."""
    t = a.type
    if a.null_count == 0 and not pa.types.is_null(t):  # every entry valid: ones, without a compute call
        yield 0, _all_valid(len(a))
    else:
        yield 0, np.ascontiguousarray(a.is_valid().to_numpy(zero_copy_only=False), dtype=np.uint8)
    if pa.types.is_null(t):
        return
    if pa.types.is_integer(t) or pa.types.is_floating(t):
        v = a.fill_null(pa.scalar(0, t)) if a.null_count else a
        yield 1, np.ascontiguousarray(v.to_numpy(zero_copy_only=False))
    elif pa.types.is_boolean(t):
        v = a.fill_null(False) if a.null_count else a
        yield 1, np.ascontiguousarray(v.to_numpy(zero_copy_only=False), dtype=np.uint8)
    elif pa.types.is_string(t) or pa.types.is_large_string(t) or pa.types.is_binary(t) or pa.types.is_large_binary(t):
        text = pa.types.is_string(t) or pa.types.is_large_string(t)
        v = a.fill_null(pa.scalar("" if text else b"", t)) if a.null_count else a
        large = pa.types.is_large_string(t) or pa.types.is_large_binary(t)
        bufs = v.buffers()
        off = np.frombuffer(bufs[1], dtype=np.int64 if large else np.int32)[v.offset : v.offset + len(v) + 1]
        yield 1, np.diff(off).astype(np.int64)
        if len(v) and bufs[2] is not None and off[-1] > off[0]:
            yield 2, memoryview(bufs[2])[int(off[0]) : int(off[-1])]
    else:  # any other type: its values one by one
        for x in a.to_pylist():
            yield 3, repr(x).encode() + b"\x1f"


class _Digests:
    """Per-column SHA-256 of a table written (or read) in pieces."""

    def __init__(self, schema: pa.Schema):
        self.schema = schema
        self.rows = 0
        self.cols = {f.name: [hashlib.sha256() for _ in range(4)] for f in schema}

    def update(self, table: pa.Table) -> None:
        self.rows += table.num_rows
        for name, hs in self.cols.items():
            for chunk in table.column(name).chunks:
                for k, b in _array_parts(chunk):
                    hs[k].update(b)

    def column(self, name: str) -> str:
        return hashlib.sha256("".join(h.hexdigest() for h in self.cols[name]).encode()).hexdigest()[:_DIGEST_HEX]

    def record(self, data: str) -> bytes:
        return json.dumps(
            {
                "fields": _fields(self.schema),
                "metadata": _metadata_digest(self.schema.metadata),
                "rows": self.rows,
                "columns": {k: self.column(k) for k in self.cols},
                "data": data,
            },
            separators=(",", ":"),
        ).encode()


class _HashingFile:
    """A binary file that hashes what is written to it: the Parquet writer's sink, so that the
    bytes before the footer (the leading magic, the page headers and their statistics, the
    pages) get a SHA-256 of their own (the record's ``data``)."""

    def __init__(self, path: str):
        self._f = open(path, "wb")  # noqa: SIM115 - closed by close()
        self._h = hashlib.sha256()

    def write(self, b) -> int:
        self._h.update(b)
        return self._f.write(b)

    def hexdigest(self) -> str:
        return self._h.hexdigest()[:_DIGEST_HEX]

    def tell(self) -> int:
        return self._f.tell()

    def flush(self) -> None:
        self._f.flush()

    def close(self) -> None:
        self._f.close()

    @property
    def closed(self) -> bool:
        return self._f.closed

    def writable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return False

    def readable(self) -> bool:
        return False


def _data_digest(path: Path) -> str:
    """SHA-256 of a Parquet file's bytes before its footer (the file's ending: the footer, its
    4-byte length and the magic ``PAR1``)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        fh.seek(0, os.SEEK_END)
        size = fh.tell()
        if size < 12:
            raise DamagedFileError(path, "it is too short to be a Parquet file")
        fh.seek(size - 8)
        end = fh.read(8)
        n = size - 8 - int.from_bytes(end[:4], "little")
        if end[4:] != b"PAR1" or n < 4:
            raise DamagedFileError(path, "its footer is damaged")
        fh.seek(0)
        while n > 0:
            b = fh.read(min(n, 1 << 20))
            if not b:
                raise DamagedFileError(path, "it is shorter than its footer says")
            h.update(b)
            n -= len(b)
    return h.hexdigest()[:_DIGEST_HEX]


# ---------------------------------------------------------------------- writing
def _io_error(e: OSError, path: Path) -> OSError:
    """An OSError that names ``path`` and its cause (pyarrow's own name neither)."""
    if isinstance(e, DamagedFileError):
        return e
    no = e.errno
    if no is None:  # pyarrow: "... Detail: [errno 28] No space left on device"
        m = re.search(r"errno (\d+)", str(e))
        no = int(m.group(1)) if m else None
    cause = os.strerror(no) if no else (e.strerror or _short(e))
    return OSError(no or _errno.EIO, cause, str(path))


def _make_folder(folder: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        err = _io_error(e, folder)
        what = "exists and is not a folder" if folder.exists() else f"cannot make the folder ({err.strerror})"
        raise OSError(err.errno, what, str(folder)) from e


def _with_checksum_marker(
    schema: pa.Schema, metadata: Mapping[str, Any] | None, checksums: str = CHECKSUMS
) -> pa.Schema:
    meta = dict(schema.metadata or {})
    prov = dict(metadata or {})
    prov["checksums"] = checksums
    meta[META_KEY] = json.dumps(prov, default=_json_default).encode()
    meta.pop(DIGEST_KEY, None)
    return schema.with_metadata(meta)


def _commit(tmp: str, path: Path, check: Callable[[], None] | None) -> None:
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are for everyone to read
    if check is not None:
        check()  # e.g. a worker whose sweep has gone writes nothing
    os.replace(tmp, path)
    with contextlib.suppress(OSError):  # the rename itself to disk
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_parquet(
    df: pd.DataFrame | pa.Table,
    path: str | Path,
    metadata: Mapping[str, Any] | None = None,
    check: Callable[[], None] | None = None,
) -> Path:
    """Write ``df`` (a DataFrame or an Arrow table) to ``path`` via a temporary file and
    ``os.replace`` (never a partial file), with page checksums and column digests.

    ``metadata`` is stored as JSON under the footer key ``bridgevib`` (:func:`read_metadata`).
    ``check()``, if given, is called just before the file is moved into place; if it raises,
    nothing is written.  An ``OSError`` names ``path``.
    """
    path = Path(path)
    _make_folder(path.parent)
    table = df if isinstance(df, pa.Table) else pa.Table.from_pandas(df, preserve_index=False)
    with ParquetStream(path, table.schema, metadata, check) as w:
        w.write_table(table)
    return path


def _is_arrow(path: Path) -> bool:
    return path.suffix == ".arrow"


def write_arrow(
    df: pd.DataFrame | pa.Table,
    path: str | Path,
    metadata: Mapping[str, Any] | None = None,
    check: Callable[[], None] | None = None,
) -> Path:
    """Write ``df`` (a DataFrame or an Arrow table) to ``path`` (``*.arrow``) as an Arrow IPC
    stream (its buffers LZ4-compressed) followed by the SHA-256 of its bytes and the magic
    ``BVSHA256``, via a temporary file and ``os.replace`` (never a partial file).
    ``metadata`` and ``check`` as in :func:`write_parquet`; an ``OSError`` names ``path``."""
    path = Path(path)
    if not _is_arrow(path):
        raise ValueError(f"an Arrow file is named *.arrow, not {path.name!r}")
    _make_folder(path.parent)
    table = df if isinstance(df, pa.Table) else pa.Table.from_pandas(df, preserve_index=False)
    schema = _with_checksum_marker(table.schema, metadata, ARROW_CHECKSUMS)
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, schema, options=_ARROW_OPTIONS) as w:
        w.write_table(table.replace_schema_metadata(schema.metadata))
    body = sink.getvalue()
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".arrow", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            fh.write(body)
            fh.write(hashlib.sha256(body).digest() + ARROW_MAGIC)
        _commit(tmp, path, check)
    except OSError as e:
        raise _io_error(e, path) from e
    finally:
        if tmp is not None and os.path.exists(tmp):
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    return path


class ParquetStream:
    """A Parquet file written in pieces (row groups), atomically, with page checksums and
    column digests: ``with ParquetStream(path, schema, metadata) as w: w.write_table(t)``.
    The file appears at ``path`` when the block ends without an error; otherwise nothing
    is written (the temporary file is removed).  ``check`` as in :func:`write_parquet`."""

    def __init__(
        self,
        path: str | Path,
        schema: pa.Schema,
        metadata: Mapping[str, Any] | None = None,
        check: Callable[[], None] | None = None,
    ):
        self.path = Path(path)
        self.schema = _with_checksum_marker(schema, metadata)
        self.check = check
        self._digests = _Digests(self.schema)
        self._tmp: str | None = None
        self._writer = None
        self._sink: _HashingFile | None = None

    def __enter__(self) -> ParquetStream:
        try:
            fd, self._tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".parquet", dir=self.path.parent)
            os.close(fd)
            self._sink = _HashingFile(self._tmp)
            self._writer = pq.ParquetWriter(self._sink, self.schema, write_page_checksum=True)
        except OSError as e:
            self._cleanup()
            raise _io_error(e, self.path) from e
        return self

    def write_table(self, table: pa.Table) -> None:
        try:
            self._writer.write_table(table)
        except OSError as e:
            raise _io_error(e, self.path) from e
        self._digests.update(table)

    def _cleanup(self) -> None:
        if self._writer is not None:
            with contextlib.suppress(Exception):
                self._writer.close()
            self._writer = None
        if self._sink is not None:
            with contextlib.suppress(Exception):
                self._sink.close()
        if self._tmp is not None and os.path.exists(self._tmp):
            with contextlib.suppress(OSError):
                os.unlink(self._tmp)

    def __exit__(self, etype, exc, tb) -> bool:
        try:
            if etype is None:
                try:
                    # every row group is in the file now; the footer comes with close()
                    self._writer.add_key_value_metadata({DIGEST_KEY: self._digests.record(self._sink.hexdigest())})
                    self._writer.close()
                    self._writer = None
                    self._sink.close()
                    _commit(self._tmp, self.path, self.check)
                except OSError as e:
                    raise _io_error(e, self.path) from e
        finally:
            self._cleanup()
        return False


# ---------------------------------------------------------------------- reading
@contextlib.contextmanager
def _damage_is_an_error(path: Path):
    """pyarrow's errors while parsing or verifying a file -> DamagedFileError naming it."""
    try:
        yield
    except DamagedFileError:
        raise
    except (OSError, pa.ArrowException, ValueError, KeyError, IndexError) as e:
        raise DamagedFileError(path, _short(e)) from None


def _open(path: Path) -> pq.ParquetFile:
    with open(path, "rb") as fh:  # a missing, unreadable or misplaced file is an OSError, not damage
        head = fh.read(4)
    if head != b"PAR1":  # pyarrow reads the magic at the end only
        raise DamagedFileError(path, "its leading magic bytes are not PAR1")
    with _damage_is_an_error(path):
        return pq.ParquetFile(path, page_checksum_verification=True)


def _short(e: BaseException) -> str:
    s = " ".join(str(e).split())
    return s if len(s) <= 160 else s[:157] + "..."


def _digest_record(path: Path, pf: pq.ParquetFile) -> dict:
    """The file's digests, its schema checked against them."""
    with _damage_is_an_error(path):
        kv = pf.metadata.metadata or {}
        schema = pf.schema_arrow
        raw = kv.get(DIGEST_KEY)
        n_rows = pf.metadata.num_rows
    if raw is None:
        # no digests: damaged (a bit flipped in the footer's key-value list drops them all,
        # with pyarrow's copy of the schema), or not written here; either way unverifiable
        raise DamagedFileError(
            path,
            f"it carries no checksum record ({DIGEST_KEY.decode()!r}): damaged, or written without "
            "checksums (before they were added, or by another program), so it cannot be verified",
        )
    try:
        rec = json.loads(raw)
        if not isinstance(rec["columns"], dict) or not isinstance(rec["fields"], list):
            raise ValueError
    except (ValueError, KeyError, TypeError):
        raise DamagedFileError(path, "its checksum record is not readable") from None
    _check_schema(path, schema, rec)
    if rec.get("rows") != n_rows:
        raise DamagedFileError(path, "its row count does not match its checksum record")
    return rec


def _check_schema(path: Path, schema: pa.Schema, rec: dict, subset: bool = False) -> None:
    """Names, types and metadata as written (``subset``: some of the columns)."""
    fields = _fields(schema)
    if subset:
        known = {f[0]: f for f in rec["fields"]}
        ok = all(known.get(f[0]) == f for f in fields)
    else:
        ok = fields == rec["fields"]
    if not ok:
        raise DamagedFileError(path, "its column names or types do not match their checksum")
    if _metadata_digest(schema.metadata) != rec.get("metadata"):
        raise DamagedFileError(path, "its metadata do not match their checksum")


def _read_arrow(path: Path) -> pa.Table:
    """A checksummed Arrow file (:func:`write_arrow`), every byte verified against its SHA-256."""
    with open(path, "rb") as fh:  # a missing or unreadable file is an OSError, not damage
        data = fh.read()
    if len(data) < _ARROW_TRAILER or data[-len(ARROW_MAGIC) :] != ARROW_MAGIC:
        raise DamagedFileError(
            path, f"it does not end in its checksum ({ARROW_MAGIC.decode()!r}): damaged, truncated, or not written here"
        )
    n = len(data) - _ARROW_TRAILER
    body = memoryview(data)[:n]
    if hashlib.sha256(body).digest() != data[n : n + 32]:
        raise DamagedFileError(path, "its bytes do not match their checksum")
    with _damage_is_an_error(path):
        return pa.ipc.open_stream(pa.py_buffer(body), options=_ARROW_READ).read_all()


def read_table(path: str | Path, columns: list[str] | None = None) -> pa.Table:
    """Read a Parquet file (or some of its columns) as an Arrow table, verified: every page
    read against its checksum, every column read and the schema against their digests.

    Raises
    ------
    DamagedFileError
        The file fails a check (the message names it and what failed).
    OSError
        The file is missing or cannot be opened (FileNotFoundError, PermissionError, ...).
    """
    path = Path(path)
    if _is_arrow(path):
        t = _read_arrow(path)
        if columns is None:
            return t
        with _damage_is_an_error(path):
            return t.select(columns)
    pf = _open(path)
    rec = _digest_record(path, pf)
    with _damage_is_an_error(path):
        t = pf.read(columns=columns)
    if t.num_rows != rec["rows"]:
        raise DamagedFileError(path, "it holds fewer rows than written")
    _check_schema(path, t.schema, rec, subset=columns is not None)
    d = _Digests(t.schema)
    with _damage_is_an_error(path):
        d.update(t)
    for name in d.cols:
        if rec["columns"].get(name) != d.column(name):
            raise DamagedFileError(path, f"column {name!r} does not match its checksum")
    _check_data(path, rec)
    return t


#: the checksum record's keys in files written before it held the digest of the bytes before
#: the footer (``"data"``): such files are read, verified by their column digests
_RECORD_KEYS_WITHOUT_DATA = frozenset({"columns", "fields", "metadata", "rows"})


def _check_data(path: Path, rec: dict) -> None:
    """The bytes before the footer against their digest: the one check that sees a flip in
    the leading magic bytes or in a page header's statistics (min, max, null count), which no
    reader of these files uses and which change no value read, but are damage all the same."""
    if "data" not in rec:
        if set(rec) == _RECORD_KEYS_WITHOUT_DATA:
            # written before the record kept the bytes' digest: its values, schema and row count
            # are verified as they always were; its page headers and magic cannot be
            return
        # another key in the record: a bit flipped in the key "data" (JSON that still parses)
        raise DamagedFileError(path, "its checksum record has no digest of its pages, so it cannot be verified")
    if _data_digest(path) != rec["data"]:
        raise DamagedFileError(
            path,
            "its bytes before the footer do not match their checksum (a page header or its statistics, "
            "which change no value read)",
        )


def iter_tables(path: str | Path, columns: list[str] | None = None):
    """The file's row groups one at a time (Arrow tables), verified as :func:`read_table`
    does; the column digests are compared after the last row group, so that a caller that
    reads the file to its end learns of any damage (the pages are verified as they are
    read)."""
    path = Path(path)
    if _is_arrow(path):  # one record batch or a few: read whole
        yield read_table(path, columns)
        return
    pf = _open(path)
    rec = _digest_record(path, pf)
    d = None
    n = 0
    for i in range(pf.metadata.num_row_groups):
        with _damage_is_an_error(path):
            t = pf.read_row_group(i, columns=columns)
        if d is None:
            _check_schema(path, t.schema, rec, subset=columns is not None)
            d = _Digests(t.schema)
        with _damage_is_an_error(path):
            d.update(t)
        n += t.num_rows
        yield t
    if n != rec["rows"]:
        raise DamagedFileError(path, "it holds fewer rows than written")
    for name in d.cols if d is not None else ():
        if rec["columns"].get(name) != d.column(name):
            raise DamagedFileError(path, f"column {name!r} does not match its checksum")
    _check_data(path, rec)


def read_schema(path: str | Path) -> pa.Schema:
    """The file's Arrow schema, verified against its digest (an Arrow file: read whole)."""
    path = Path(path)
    if _is_arrow(path):
        return _read_arrow(path).schema
    pf = _open(path)
    _digest_record(path, pf)
    with _damage_is_an_error(path):
        return pf.schema_arrow


def read_parquet(path: str | Path, columns: list[str] | None = None) -> pd.DataFrame:
    """:func:`read_table` as a DataFrame."""
    return read_table(path, columns).to_pandas()


def verify_parquet(path: str | Path) -> pa.Table:
    """Read the whole file, every column, verified (see :func:`read_table`); returns it."""
    return read_table(path)


def read_metadata(path: str | Path) -> dict:
    """The JSON provenance stored by :func:`write_parquet` (the schema and the metadata
    verified against their digest)."""
    path = Path(path)
    if _is_arrow(path):
        raw = (_read_arrow(path).schema.metadata or {}).get(META_KEY)
    else:
        pf = _open(path)
        _digest_record(path, pf)
        with _damage_is_an_error(path):
            raw = (pf.schema_arrow.metadata or {}).get(META_KEY)
    try:
        return json.loads(raw) if raw else {}
    except ValueError:
        raise DamagedFileError(path, "its provenance metadata is not valid JSON") from None
