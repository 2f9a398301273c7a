"""The rows of a case in a sweep's dataset: one row per output location, with the case's
identity, its inputs, its signed peaks, its comfort rating and its status (worker side).
A case that fails is recorded with its error and NaN values, never raised."""

from __future__ import annotations

import contextlib
import functools
import gc
import importlib
import json
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from bridgevib.comfort import COMFORT_LIMIT_IN_S2, COMFORT_METRICS, exceeds_limit, wright_walker_bands
from bridgevib.errors import InputError
from bridgevib.results import us_columns
from bridgevib.units import IN

from .grid import copy_tree

#: The name prefixes of the result columns a case's rows hold (the inputs are the others).
RESULT_PREFIXES = (
    "acceleration",
    "deflection",
    "static_",
    "moment",
    "interacting_force",
    "force_increment",
    "reaction",
    "vehicle_displacement",
    "support_deflection",
    "vehicle_acceleration",
    "tire_damper_force",
    "suspension_damper_force",
)

__all__ = [
    "ID_COLUMNS",
    "DERIVED_COLUMNS",
    "STATUS_COLUMNS",
    "ALWAYS_FLOAT",
    "ROWS_MODES",
    "COMPACT_CASE_COLUMNS",
    "run_batch",
    "spec_dict",
    "resolve_builder",
    "builder_name",
]

ID_COLUMNS = ["case_index", "case_id", "study", "engine"]
DERIVED_COLUMNS = ["acceleration_in_s2", "comfort_band", "exceeds_comfort_limit"]
STATUS_COLUMNS = ["status", "error_type", "error", "wall_time_s", "kernel_time_s"]
ALWAYS_FLOAT = ["acceleration_m_s2", "acceleration_front_axle_x_over_Lb_at_peak", "acceleration_in_s2"]
#: The grid's ``rows``: "full" (one row per case and location) or "compact" (one per case).
ROWS_MODES = ("full", "compact")
#: Per-case result columns of a compact row: the worst location's signed peak acceleration,
#: where it is, its comfort band and whether it exceeds the report's limit.
COMPACT_CASE_COLUMNS = ["acceleration_in_s2", "acceleration_location", "comfort_band", "exceeds_comfort_limit"]
#: The per-location metrics of a compact row, ``<metric>@<location>`` (the form of
#: :mod:`sweeps.assess`, whose ``COMPACT_METRICS`` and ``compact_column`` these are).
COMPACT_METRICS = tuple(COMFORT_METRICS) + ("deflection_m",)
#: The quantities a compact row's metrics come from (the Result's histories): a case whose
#: [output] asks for every quantity reports these alone in a compact row (its builder's
#: ``reporting_only``), so the locations that have none of them (supports, axles) are not
#: columns, and the engine skips what only the others need.
COMPACT_QUANTITIES = ("acceleration", "deflection")


# ---------------------------------------------------------------------- builder
#: The default case builder.
DEFAULT_BUILDER = "bridgevib.case:build_case"


def resolve_builder(builder: Callable | str | None) -> Callable:
    """The case builder: a callable, a ``"module:function"`` string, or the default
    :func:`bridgevib.case.build_case`."""
    if builder is None:
        builder = DEFAULT_BUILDER
    if callable(builder):
        return builder
    mod, _, fn = str(builder).partition(":")
    if not fn:
        raise InputError("builder", builder, "of the form 'module:function'")
    try:
        return getattr(importlib.import_module(mod), fn)
    except (ImportError, AttributeError) as e:
        raise InputError("builder", builder, f"an importable function ({e})") from None


def builder_name(builder: Callable | str | None) -> str:
    if builder is None:
        return DEFAULT_BUILDER
    if isinstance(builder, str):
        return builder
    return f"{getattr(builder, '__module__', '?')}:{getattr(builder, '__qualname__', repr(builder))}"


# ---------------------------------------------------------------------- one batch (worker side)
#: The types whose values are their own column values (:func:`_param_value`).
_PLAIN = frozenset((str, float, int, bool, type(None)))


def _param_value(v: Any) -> Any:
    if type(v) in _PLAIN:
        return v
    if isinstance(v, (dict, list, tuple)):
        return json.dumps(v, sort_keys=True)
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        try:
            return v.item()
        except Exception:  # noqa: BLE001
            return v
    return v


_RESERVED = set(ID_COLUMNS) | {"location", "sample"} | set(DERIVED_COLUMNS) | set(STATUS_COLUMNS)


@functools.lru_cache(maxsize=4096)
def _param_key(k: str) -> str | None:
    """Column of an input parameter: its own name, ``input_<name>`` on a clash with a
    column of the schema; ``engine`` is dropped (it is the engine column)."""
    if k == "engine":
        return None
    return f"input_{k}" if k in _RESERVED else k


@functools.lru_cache(maxsize=4096)
def _axis_key(path: str) -> str:
    """Column of an axis value: the dotted path with underscores (``vehicle.speed_mph`` ->
    ``vehicle_speed_mph``), the engines' own naming of their parameters; an entry of
    ``[[vehicles]]`` by its vehicle's number, from 1 (``vehicles.1.entry_time_s`` ->
    ``vehicle_2_entry_time_s``), as the continuous engine names its parameters."""
    head, _, rest = path.partition(".")
    if head == "vehicles":
        i, _, tail = rest.partition(".")
        if i.isdigit() and tail:
            path = f"vehicle_{int(i) + 1}.{tail}"
    return _param_key(path.replace(".", "_")) or "input_engine"


def _param_row(params: dict, overrides: dict | None = None) -> dict:
    """Input columns: every ``case.parameters()`` entry (the engines report every key as it was
    typed, ``vehicle_speed_mph = 60``), then every axis value that the parameters do not
    report under the same name (a builder of other names)."""
    out = {}
    for k, v in params.items():
        c = _param_key(k)
        if c is not None:
            out[c] = _param_value(v)
    for path, v in (overrides or {}).items():
        c = _axis_key(path)
        if path != "engine" and c not in out:
            out[c] = _param_value(v)
    return out


def _comfort(acc_m_s2: np.ndarray) -> tuple[list, list]:
    """The comfort band (Wright and Walker's transient column) and whether the report's limit
    is exceeded, per acceleration (m/s^2); None where it is not finite."""
    a = np.asarray(acc_m_s2, dtype=float)
    ok = np.isfinite(a)
    if not ok.any():
        return [None] * a.size, [None] * a.size
    a_in = np.abs(a[ok]) / IN
    b = wright_walker_bands(a_in, column="transient", units="in_s2").astype(object)  # str
    ex = np.asarray(exceeds_limit(a_in, COMFORT_LIMIT_IN_S2)).astype(object)  # bool
    if ok.all():
        return b.tolist(), ex.tolist()
    bands = np.full(a.size, None, dtype=object)
    exceeds = np.full(a.size, None, dtype=object)
    bands[ok], exceeds[ok] = b, ex
    return bands.tolist(), exceeds.tolist()


def _us_columns(cols: dict, units: str) -> dict[str, np.ndarray]:
    """With the case's ``units = "us"``: the US-unit column of every SI quantity and coordinate
    (``deflection_in``, ``moment_kip_ft``, ``interacting_force_kip``, ``location_x_ft`` ...;
    :func:`bridgevib.results.us_columns`) that the row does not have yet."""
    if units != "us":
        return {}
    return {k: v for k, v in us_columns(cols).items() if k not in DERIVED_COLUMNS}


class _Bands:
    """The comfort bands and ratings of a case's rows (:func:`_comfort` of its peak
    accelerations, m/s^2), made for all the cases of its batch at once when the batch's
    table is made (:func:`_settle`)."""

    __slots__ = ("acc",)

    def __init__(self, acc: np.ndarray):
        self.acc = acc


def _settle(blocks: list) -> None:
    """Make the comfort bands and ratings (:class:`_Bands`) of the blocks that wait for them:
    one :func:`_comfort` of all their accelerations (each value's band and rating depend on
    that value alone), each block's share put in its columns as lists."""
    todo = [b for b in blocks if type(b) is dict and type(b.get("comfort_band")) is _Bands]
    if not todo:
        return
    bands, exceeds = _comfort(np.concatenate([b["comfort_band"].acc for b in todo]))
    first = 0
    for b in todo:
        end = first + b["comfort_band"].acc.size
        b["comfort_band"], b["exceeds_comfort_limit"] = bands[first:end], exceeds[first:end]
        first = end


class _Repeat:
    """A column of a case's rows that holds one value at every location (its identity, inputs
    and status): kept once, repeated when the batch's table is made."""

    __slots__ = ("value", "n")

    def __init__(self, value: Any, n: int):
        self.value, self.n = value, n

    def __len__(self) -> int:
        return self.n

    def tolist(self) -> list:
        return [self.value] * self.n


def _build(spec: dict, builder: Callable, previous: list):
    """The case of ``spec``: made from the batch's case before it where the builder can
    (``builder.rebuild``, a case that differs from it in its road alone), else built; the one
    build of this case.  ``previous`` holds the last case built and its dict (it is updated)."""
    rebuild = getattr(builder, "rebuild", None)
    case = None
    if rebuild is not None and previous:
        case = rebuild(previous[1], previous[0], spec["case"])
    if case is None:
        case = builder(copy_tree(spec["case"]))
    if rebuild is not None:
        previous[:] = [spec["case"], case]
    return case


def _case_rows(
    spec: dict, builder: Callable, histories: bool, previous: list | None = None
) -> tuple[dict, pa.Table | None]:
    """Run one case; a failure of any kind is recorded, never raised.  Returns its rows as
    columns, one entry per output location (each column a list, a float64 array, or a
    :class:`_Repeat` of one value; the comfort bands and ratings a :class:`_Bands` until the
    batch's table is made), or its compact row (a :class:`_CompactRow`), and its histories.
    ``previous``: the batch's last case built and its dict (:func:`_build`)."""
    t0 = time.perf_counter()
    head = None  # made once the case is built (its parameters); the plan's values on a failure before
    hist = None
    try:
        case = _build(spec, builder, [] if previous is None else previous)
        head = _head(spec, case.parameters())
        if spec.get("rows") == "compact" and not histories:
            only = getattr(builder, "reporting_only", None)
            case = case if only is None else only(case, COMPACT_QUANTITIES)
        res = case.run(raise_on_failure=True)
        if not getattr(res, "success", True):
            raise _NotConverged(getattr(res, "message", "the crossing did not converge"))
        timings: dict = {}
        compact = spec.get("rows") == "compact"
        if compact:
            locations, cols = _compact_peaks(res, timings)
        elif hasattr(res, "peak_columns"):
            locations, cols = res.peak_columns("si", timings, arrays=True)
        else:
            locations, cols = _peak_lists(res)
        n = len(locations)
        if n == 0:
            raise RuntimeError("the result has no output location")
        if histories:
            hist = _history_table(res, spec["case_id"])
        wall = time.perf_counter() - t0
        info = getattr(res, "info", None) or {}
        ktime = float(info.get("kernels_wall_time_s", info.get("kernel_wall_time_s", math.nan))) + timings.get(
            "kernel_s", 0.0
        )
        if spec.get("metrics"):
            cols.update(_comfort_columns(res, locations))
        if compact:
            return _compact_row(head, locations, cols, time.perf_counter() - t0, _kernel_s(res, timings)), hist
        acc = np.array(cols.get("acceleration_m_s2", [math.nan] * n), dtype=float)
        block = {k: _Repeat(v, n) for k, v in head.items()}
        block["location"] = locations
        block.update(cols)
        block["acceleration_in_s2"] = acc / IN
        block["comfort_band"] = block["exceeds_comfort_limit"] = _Bands(acc)
        block.update(_us_columns(cols, getattr(case, "units", "us")))
        for k, v in (
            ("status", "ok"),
            ("error_type", None),
            ("error", None),
            ("wall_time_s", wall),
            ("kernel_time_s", ktime),
        ):
            block[k] = _Repeat(v, n)
    except Exception as e:  # noqa: BLE001 - a case that fails must not stop the sweep
        wall = time.perf_counter() - t0
        etype = "ConvergenceError" if isinstance(e, _NotConverged) else type(e).__name__
        if head is None:
            head = _head(spec)
        block = {k: [v] for k, v in _failed_row(head, etype, str(e) or repr(e), wall, spec.get("rows")).items()}
        hist = None
    return block, hist


def _kernel_s(res, timings: dict) -> float:
    info = getattr(res, "info", None) or {}
    return float(info.get("kernels_wall_time_s", info.get("kernel_wall_time_s", math.nan))) + timings.get(
        "kernel_s", 0.0
    )


def _peak_lists(res) -> tuple[list[str], dict[str, list]]:
    """The locations and peak columns of a result that has its peak table alone (``peaks``)."""
    pk = res.peaks("si")
    return pk["location"].tolist(), {c: pk[c].tolist() for c in pk if c != "location"}


def _compact_peaks(res, timings: dict) -> tuple[list[str], dict]:
    """The locations and the peak columns a compact row takes: the signed peaks of
    :data:`COMPACT_QUANTITIES` (``acceleration_m_s2``, ``deflection_m``), the values of the
    peak table's columns, made without its other columns
    (:meth:`bridgevib.results.Result.peak_rows`) where the result can."""
    if hasattr(res, "peak_rows"):
        return res.peak_rows(COMPACT_QUANTITIES, timings)
    if hasattr(res, "peak_columns"):
        return res.peak_columns("si", timings, arrays=True)
    return _peak_lists(res)


#: The metrics of :func:`_comfort_columns` (the signed peak is the peak table's).
_COMFORT_COLUMNS = tuple(m for m in COMFORT_METRICS if m != "acceleration_m_s2")


def _median_step(t: np.ndarray) -> float:
    """``float(np.median(np.diff(t)))`` of a 1-D float array of at least two values, bit for
    bit (the middle value, or the mean of the two middle values as ``np.mean`` takes it: their
    sum halved; NaN where a step is NaN), without ``np.median``'s own work around it."""
    d = t[1:] - t[:-1]
    n = d.size
    h = n // 2
    if n % 2:
        d.partition((h, n - 1))
        m = d[h]
    else:
        d.partition((h - 1, h, n - 1))
        m = (d[h - 1] + d[h]) / 2.0
    return math.nan if d[n - 1] != d[n - 1] else float(m)


@functools.lru_cache(maxsize=256)
def _label_positions(labels: tuple, locations: tuple) -> tuple[np.ndarray, np.ndarray] | None:
    """Where each of ``labels`` (a history's columns) is among ``locations``: (the columns
    that have a location, their locations), None where the labels are the locations in order."""
    if labels == locations:
        return None
    where = {loc: i for i, loc in enumerate(locations)}
    pairs = [(j, where[lab]) for j, lab in enumerate(labels) if lab in where]
    cols = np.array([j for j, _ in pairs], dtype=np.int64)
    locs = np.array([i for _, i in pairs], dtype=np.int64)
    cols.setflags(write=False)
    locs.setflags(write=False)
    return cols, locs


def _comfort_columns(res, locations: list[str]) -> dict[str, np.ndarray]:
    """The comfort metrics of every location's acceleration history (peak, r.m.s., ISO 2631-1
    Wk-weighted r.m.s., MTVV, VDV; :func:`bridgevib.comfort.comfort_metrics`), computed here in
    the worker from the histories, so that an assessment needs no ``--histories``: a float64
    array per metric, one value per location.  NaN where a location has no acceleration, or
    the record is sampled too slowly for the Wk weighting."""
    from bridgevib.comfort import comfort_metrics

    nl = len(locations)
    hist = getattr(res, "histories", {}).get("acceleration")
    t = np.asarray(getattr(res, "time_s", ()), dtype=float)
    if hist is None or t.size < 2:
        return {m: np.full(nl, math.nan) for m in _COMFORT_COLUMNS}
    labels, values = hist
    dt = _median_step(t)
    if not dt > 0 or 1.0 / dt <= 25.0:
        return {m: np.full(nl, math.nan) for m in _COMFORT_COLUMNS}
    m = comfort_metrics(np.asarray(values, dtype=float), dt)
    pos = _label_positions(tuple(labels), tuple(locations))
    out = {}
    for name in _COMFORT_COLUMNS:
        v = np.atleast_1d(m[name])
        if pos is None:
            out[name] = v
        else:
            out[name] = np.full(nl, math.nan)
            out[name][pos[1]] = v[pos[0]]
    return out


def _compact_block(head: dict, locations: list[str], cols: dict[str, list]) -> dict[str, list]:
    """One row for a case: its identity and inputs; the worst location's signed peak
    acceleration (in/s^2), where it is, its comfort band and rating; and for every location
    and per-location metric of :data:`sweeps.assess.COMPACT_METRICS` (peak, r.m.s., Wk r.m.s.,
    MTVV, VDV, peak deflection) a column ``<metric>@<location>``, the form ``sweep assess``
    reads.  A case's row made on its own (:meth:`_CompactRow.block`); a batch's rows are made
    all at once (:func:`_compact_table`), to the same table."""
    block = {k: [v] for k, v in head.items()}
    acc = np.array(cols.get("acceleration_m_s2", [math.nan] * len(locations)), dtype=float)
    ok = np.isfinite(acc)
    if ok.any():
        j = int(np.flatnonzero(ok)[np.argmax(np.abs(acc[ok]))])
        worst, where = float(acc[j]), locations[j]
    else:
        worst, where = math.nan, None
    bands, exceeds = _comfort(np.array([worst]))
    block["acceleration_in_s2"] = [worst / IN]
    block["acceleration_location"] = [where]
    block["comfort_band"] = bands
    block["exceeds_comfort_limit"] = exceeds
    for m in COMPACT_METRICS:
        v = cols.get(m)
        if v is None:
            continue
        values = v.tolist() if isinstance(v, np.ndarray) else v
        names = _compact_names(m, tuple(locations))
        block.update(zip(names, [[math.nan if x is None else float(x)] for x in values], strict=True))
    return block


@functools.lru_cache(maxsize=256)
def _compact_names(metric: str, locations: tuple[str, ...]) -> tuple[str, ...]:
    """The compact row's columns of ``metric`` at ``locations``, ``<metric>@<location>``."""
    return tuple(f"{metric}@{loc}" for loc in locations)


class _CompactRow:
    """A case's compact row (:func:`_compact_block`), kept as its parts until its batch's
    table is made: its identity and inputs (``head``), the metrics it has (``metrics``, in
    the order of :data:`COMPACT_METRICS`) at its ``locations`` (``values``, float64, one row
    per metric) and its times; :func:`_compact_table` makes the worst location's peak, band
    and rating and the ``<metric>@<location>`` columns of all the batch's rows at once."""

    __slots__ = ("head", "locations", "metrics", "values", "wall_time_s", "kernel_time_s")

    def __init__(self, head, locations, metrics, values, wall_time_s, kernel_time_s):
        self.head, self.locations, self.metrics, self.values = head, locations, metrics, values
        self.wall_time_s, self.kernel_time_s = wall_time_s, kernel_time_s

    def block(self) -> dict[str, list]:
        """The row as a block of one-element lists, as :func:`_compact_block` makes it, with
        its status columns."""
        block = _compact_block(self.head, list(self.locations), dict(zip(self.metrics, self.values, strict=True)))
        block.update({"status": ["ok"], "error_type": [None], "error": [None]})
        block.update({"wall_time_s": [self.wall_time_s], "kernel_time_s": [self.kernel_time_s]})
        return block


def _compact_row(
    head: dict, locations: list[str], cols: dict, wall_time_s: float = math.nan, kernel_time_s: float = math.nan
) -> _CompactRow:
    """The compact row of a case (:class:`_CompactRow`) from its columns (peaks and comfort
    metrics, each a float64 array or a list, one value per location; None is NaN)."""
    metrics = tuple(m for m in COMPACT_METRICS if cols.get(m) is not None)
    values = np.empty((len(metrics), len(locations)))
    for i, m in enumerate(metrics):
        v = cols[m]
        values[i] = v if isinstance(v, np.ndarray) else [math.nan if x is None else float(x) for x in v]
    return _CompactRow(head, tuple(locations), metrics, values, wall_time_s, kernel_time_s)


@functools.lru_cache(maxsize=256)
def _compact_columns(metrics: tuple[str, ...], locations: tuple[str, ...]) -> tuple[str, ...]:
    """The ``<metric>@<location>`` columns of a compact row with ``metrics`` at ``locations``,
    in the order of its ``values`` (a metric's locations after another's)."""
    return tuple(name for m in metrics for name in _compact_names(m, locations))


#: The columns of a compact row after its inputs: before its metrics, and after them.
_COMPACT_FIXED = tuple(COMPACT_CASE_COLUMNS) + tuple(STATUS_COLUMNS)


def _worst_locations(rows: list[_CompactRow]) -> tuple[np.ndarray, list]:
    """Each row's signed peak acceleration of largest magnitude over its locations (m/s^2; NaN
    where it has no finite one) and that location (None there); ties keep the first location,
    as :func:`_compact_block` takes it.  ``rows`` share their metrics and locations."""
    r0 = rows[0]
    if "acceleration_m_s2" not in r0.metrics or not r0.locations:
        return np.full(len(rows), math.nan), [None] * len(rows)
    i = r0.metrics.index("acceleration_m_s2")
    acc = np.stack([r.values[i] for r in rows])
    ok = np.isfinite(acc)
    size = np.where(ok, np.abs(acc), -1.0)  # below every finite magnitude
    j = size.argmax(axis=1)
    at = np.arange(len(rows))
    found = ok[at, j]
    worst = np.where(found, acc[at, j], math.nan)
    where = [r0.locations[k] if f else None for k, f in zip(j.tolist(), found.tolist(), strict=True)]
    return worst, where


def _compact_table(blocks: list) -> pa.Table | None:
    """The batch's table of compact rows (:class:`_CompactRow`) and rows of one-element lists
    (a failed case's), the table :func:`_batch_table` makes of their blocks
    (:meth:`_CompactRow.block`), made column by column for all the rows at once: each input
    column a list, the metrics' columns from one array, the worst locations, bands and
    ratings in one call each.  None where a block holds more than one row, or a row's inputs
    share a name with the columns after them (then the blocks' way)."""
    n = len(blocks)
    kinds: dict = {}  # the rows' distinct columns in order (as the blocks' union), the compact rows' by kind
    compact: list[int] = []
    for i, b in enumerate(blocks):
        if type(b) is _CompactRow:
            compact.append(i)
            kinds.setdefault((tuple(b.head), b.metrics, b.locations), []).append(i)
        elif all(type(v) is list and len(v) == 1 for v in b.values()):
            kinds.setdefault((tuple(b), None, None), [])
        else:
            return None
    order: dict[str, None] = {}
    metric_names: dict[str, None] = {}
    listed: set = set()
    for heads, metrics, locations in kinds:
        if metrics is None:
            listed.update(heads)
            order.update(dict.fromkeys(heads))
            continue
        names = _compact_columns(metrics, locations)
        if not set(heads).isdisjoint(_COMPACT_FIXED + names):
            return None
        metric_names.update(dict.fromkeys(names))
        order.update(dict.fromkeys(heads))
        order.update(dict.fromkeys(COMPACT_CASE_COLUMNS))
        order.update(dict.fromkeys(names))
        order.update(dict.fromkeys(STATUS_COLUMNS))
    if not listed.isdisjoint(metric_names):
        return None
    # every row's values of the columns that are not metrics: the compact rows' inputs, the other rows' lists
    scalars = [b.head if type(b) is _CompactRow else {k: v[0] for k, v in b.items()} for b in blocks]
    # the metrics: one row of values per column, zero under the rows that lack it (null there)
    where = {name: j for j, name in enumerate(metric_names)}
    values = np.zeros((len(where), n))
    present = np.zeros((len(where), n), dtype=bool)
    fixed = {k: [s.get(k) for s in scalars] for k in _COMPACT_FIXED}
    worst = np.full(len(compact), math.nan)
    located: list = [None] * len(compact)
    at = {i: c for c, i in enumerate(compact)}
    for (_, metrics, locations), members in kinds.items():
        if metrics is None:
            continue
        rows = [blocks[i] for i in members]
        cols = np.array([where[name] for name in _compact_columns(metrics, locations)], dtype=np.int64)
        idx = np.array(members, dtype=np.int64)
        block = np.stack([r.values.reshape(-1) for r in rows], axis=1)
        values[np.ix_(cols, idx)] = block
        present[np.ix_(cols, idx)] = True
        w, loc = _worst_locations(rows)
        for i, wi, li in zip(members, w.tolist(), loc, strict=True):
            worst[at[i]], located[at[i]] = wi, li
    bands, exceeds = _comfort(worst)
    for c, i in enumerate(compact):
        r = blocks[i]
        fixed["acceleration_location"][i] = located[c]
        fixed["comfort_band"][i] = bands[c]
        fixed["exceeds_comfort_limit"][i] = exceeds[c]
        fixed["status"][i] = "ok"
        fixed["wall_time_s"][i] = r.wall_time_s
        fixed["kernel_time_s"][i] = r.kernel_time_s
    for c, v in zip(compact, (worst / IN).tolist(), strict=True):
        fixed["acceleration_in_s2"][c] = v
    columns: dict = {}
    for k in order:
        if k in where:
            j = where[k]
            columns[k] = pa.array(values[j]) if present[j].all() else pa.array(values[j], mask=~present[j])
        elif k in fixed:
            columns[k] = fixed[k]
        else:
            columns[k] = [s.get(k) for s in scalars]
    return pa.Table.from_pydict(columns)


def _failed_row(head: dict, error_type: str, message: str, wall: float, rows: str | None = None) -> dict:
    row = dict(head)
    if rows == "compact":
        row.update(
            {
                "acceleration_in_s2": math.nan,
                "acceleration_location": None,
                "comfort_band": None,
                "exceeds_comfort_limit": None,
                "status": "failed",
                "error_type": error_type,
                "error": message,
                "wall_time_s": wall,
                "kernel_time_s": math.nan,
            }
        )
        return row
    row.update(
        {
            "location": None,
            "acceleration_m_s2": math.nan,
            "acceleration_front_axle_x_over_Lb_at_peak": math.nan,
            "acceleration_in_s2": math.nan,
            "comfort_band": None,
            "exceeds_comfort_limit": None,
            "status": "failed",
            "error_type": error_type,
            "error": message,
            "wall_time_s": wall,
            "kernel_time_s": math.nan,
        }
    )
    return row


def _head(spec: dict, params: dict | None = None) -> dict:
    """Identity and input columns of a case: its parameters when it was built, else the axis
    values of the plan (a case whose worker died is not built again for its row)."""
    head = {"case_index": spec["index"], "case_id": spec["case_id"], "study": spec["study"], "engine": spec["engine"]}
    if spec.get("sample") is not None:
        head["sample"] = spec["sample"]
    head.update(_param_row(params or {}, spec.get("values")))
    return head


def failed_frame(spec: dict, error_type: str, message: str) -> pa.Table:
    row = _failed_row(_head(spec), error_type, message, math.nan, spec.get("rows"))
    return _batch_table([{k: [v] for k, v in row.items()}])


def _column_order(blocks: list[dict]) -> tuple[list[str], list[int]]:
    """The batch's columns, each where it first appears in its blocks (a batch's blocks mostly
    share their columns: each distinct sequence of them is read once), and the blocks' sizes."""
    order: dict[str, None] = {}
    for keys in dict.fromkeys(tuple(b) for b in blocks):
        order.update(dict.fromkeys(keys))
    return list(order), [len(b["case_id"]) for b in blocks]


def _as_list(v, n: int) -> list:
    """A block's column as a list (None at every row where the case lacks the column)."""
    if v is None:
        return [None] * n
    return v if isinstance(v, list) else v.tolist()


def _joined(parts: list, sizes: list[int]) -> list:
    """One column of the batch as a list: its cases' parts (:func:`_as_list`), one after another."""
    col: list = []
    for p, n in zip(parts, sizes, strict=True):
        col += _as_list(p, n)
    return col


def _batch_columns(blocks: list[dict]) -> dict[str, list]:
    """The batch's columns as lists, a case's rows after another's."""
    _settle(blocks)
    order, sizes = _column_order(blocks)
    return {k: _joined([b.get(k) for b in blocks], sizes) for k in order}


_FLOAT64 = {np.dtype(np.float64)}


def _arrow_column(parts: list, sizes: list[int], repeat: pa.Array):
    """One column of the batch's table from its cases' parts (each a list, a float64 array, a
    :class:`_Repeat`, or None where the case lacks the column): the values Arrow gets from the
    concatenated lists, made without them where every part is a repeat (each case's value
    typed once, then repeated by ``repeat``, the case of every row) or a float64 array
    (concatenated; null where missing)."""
    kinds = {type(p) for p in parts}
    if kinds <= {_Repeat, type(None)}:
        values = pa.array([None if p is None else p.value for p in parts])
        return values if len(repeat) == len(parts) else values.take(repeat)
    if kinds <= {np.ndarray, type(None)} and {p.dtype for p in parts if p is not None} == _FLOAT64:
        if type(None) not in kinds:
            return pa.array(np.concatenate(parts))
        # zeros under the nulls, as Arrow puts there from a list's None
        values = np.concatenate([np.zeros(n) if p is None else p for p, n in zip(parts, sizes, strict=True)])
        missing = np.concatenate([np.full(n, p is None) for p, n in zip(parts, sizes, strict=True)])
        return pa.array(values, mask=missing)
    return _joined(parts, sizes)


def _batch_table(blocks: list[dict]) -> pa.Table:
    """One Arrow table from the cases' column blocks, built straight from their values (the
    DataFrame route costs several times more): the same table as from the concatenated lists;
    a column whose values Arrow cannot type (mixed numbers and text) goes through pandas."""
    _settle(blocks)
    try:
        if any(type(b) is _CompactRow for b in blocks):
            table = _compact_table(blocks)
            if table is not None:
                return table
            blocks = [b.block() if type(b) is _CompactRow else b for b in blocks]
        order, sizes = _column_order(blocks)
        repeat = pa.array(np.repeat(np.arange(len(blocks)), sizes))
        return pa.Table.from_pydict({k: _arrow_column([b.get(k) for b in blocks], sizes, repeat) for k in order})
    except (pa.ArrowInvalid, pa.ArrowTypeError):
        blocks = [b.block() if type(b) is _CompactRow else b for b in blocks]
        return pa.Table.from_pandas(_batch_frame(blocks), preserve_index=False)


def _batch_frame(blocks: list[dict]) -> pd.DataFrame:
    """One DataFrame from the cases' column blocks (a column missing in a case is null there)."""
    peaks = pd.DataFrame(_batch_columns(blocks))
    peaks["exceeds_comfort_limit"] = pd.array(peaks["exceeds_comfort_limit"].tolist(), dtype="boolean")
    for c in ("comfort_band", "error_type", "error", "location", "acceleration_location"):
        if c in peaks:
            peaks[c] = peaks[c].astype(object)
    return peaks


class _NotConverged(Exception):
    pass


@contextlib.contextmanager
def _older_objects_not_collected():
    """Within: the objects that exist on entry (the modules, compiled kernels and kept values of
    the process, some 10^5) left out of the cyclic garbage collector's passes
    (:func:`gc.freeze`), and given back to it on exit (:func:`gc.unfreeze`).  A full pass over
    them takes some 0.1 s, and a batch's rows trigger several; the objects a batch makes are
    collected as before, and nothing is computed otherwise.  Left as it is when the collector
    is off or something is already frozen (the caller's)."""
    if not gc.isenabled() or gc.get_freeze_count():
        yield
        return
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def run_batch(specs: list[dict], builder: Callable | str | None, histories: bool = False):
    """Run a batch of cases (in a worker); returns ``(peaks, histories or None)``, the peaks
    as an Arrow table, the histories as one too (a DataFrame when the cases' columns differ)."""
    build = resolve_builder(builder)
    blocks, hists = [], []
    previous: list = []  # the last case built, from which the next is made where it differs in its road alone
    with _older_objects_not_collected():
        for s in specs:
            b, h = _case_rows(s, build, histories, previous)
            blocks.append(b)
            if h is not None:
                hists.append(h)
    peaks = _batch_table(blocks)
    if not hists:
        return peaks, None
    if all(h.schema.equals(hists[0].schema) for h in hists):
        return peaks, pa.concat_tables(hists)
    return peaks, pd.concat([h.to_pandas() for h in hists], ignore_index=True)  # the columns' union


def _history_table(res, case_id: str) -> pa.Table:
    """A case's histories (``case_id`` first) as one Arrow table, made a location at a time
    (:meth:`bridgevib.results.Result.history_tables`): a worker holds the histories once
    more, not the several copies a DataFrame and its conversion take."""
    if hasattr(res, "history_tables"):
        tables = list(res.history_tables("si", case_id=case_id))
        if tables:
            return pa.concat_tables(tables)
    hist = res.history_frame("si")
    hist.insert(0, "case_id", case_id)
    return pa.Table.from_pandas(hist, preserve_index=False)


def spec_dict(c) -> dict:
    """What a worker needs of a case (a :class:`~sweeps.planning.CaseSpec`; made when its
    batch is dispatched).  A Monte Carlo case also carries its draw index (``sample``) and
    asks for the comfort metrics (``metrics``); a compact plan's cases say so (``rows``)."""
    case = c.case_dict()
    d = {
        "index": c.index,
        "case_id": c.case_id,
        "study": c.study,
        "engine": c.engine,
        "case": case,
        "values": c.values_in(case),
    }
    sample = getattr(c, "sample", None)
    if sample is not None:
        d["sample"] = sample
        d["metrics"] = True
    rows = getattr(getattr(c, "_study", None), "rows", "full")
    if rows != "full":
        d["rows"] = rows
    return d
