"""The result model shared by both engines.

A :class:`Result` holds, for one bridge crossing, the time axis, the position of
the front axle as a fraction of the bridge length (``x_over_Lb``), and histories
of named output quantities at named locations.  Every quantity has one SI unit
(see :data:`QUANTITIES`); column names carry the unit (``acceleration_m_s2``, or
``acceleration_in_s2`` with ``units="us"``).

Sign convention (the report's): deflection and acceleration positive downward;
interacting forces positive when they press on the bridge; moments positive
sagging.

A *signed peak* is the value of largest magnitude with its sign (first occurrence on ties);
the peak tables give, beside each quantity's peak, the time at which it occurs
(``<quantity>_time_s_at_peak``) and where the front axle was then
(``<quantity>_front_axle_x_over_Lb_at_peak``: the front axle's position over L_b, not the
location's; with several vehicles, vehicle 1's, and
``<quantity>_vehicle_<k>_front_axle_x_over_Lb_at_peak`` for the others).  Where a location
is, its coordinates, are the columns of :attr:`Result.location_info` (``location_x_m``,
``location_x_over_Lb``, ``location_span``, ``location_label``, ...), in every table.

Units: every table gives every quantity in SI with its unit in the column name; with
``units="us"`` each dimensional quantity and coordinate also gets its US-unit column beside it
(``acceleration_m_s2`` and ``acceleration_in_s2``, ``deflection_m`` and ``deflection_in``,
``moment_N_m`` and ``moment_kip_ft``, ``location_x_m`` and ``location_x_ft``).

A failed crossing (``status != 0``) is never shown as numbers: its peak tables hold NaN for
every peak with ``status = "failed"`` and the reason in ``error``; its history frame holds NaN
(the steps integrated before the failure only with ``partial=True``, for diagnosis);
:meth:`Result.peak_table` gives the status and the reason instead of a table.
"""

from __future__ import annotations

import copy
import functools
import itertools
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, NamedTuple

import numpy as np
import pandas as pd

from ._kernels import peaks as _peaks
from .errors import Interval
from .units import OUTPUT_UNITS, US_COORDINATE, US_UNIT_SIZE

__all__ = [
    "OutputRequest",
    "Result",
    "QUANTITIES",
    "signed_peak",
    "column_name",
    "us_columns",
    "STATUS_OK",
    "STATUS_FAILED",
]

STATUS_OK = "ok"
STATUS_FAILED = "failed"

# quantity -> physical dimension used for its unit (see units.OUTPUT_UNITS)
QUANTITIES: dict[str, str] = {
    "acceleration": "acceleration",
    "deflection": "deflection",
    "static_deflection": "deflection",
    "moment": "moment",
    "static_moment": "moment",
    "deflection_increment": "deflection",
    "moment_increment": "moment",
    "reaction": "force",
    "static_reaction": "force",
    "interacting_force": "force",
    "static_interacting_force": "force",
    "force_increment": "force",
    "vehicle_displacement": "deflection",
    "support_deflection": "deflection",
    "static_support_deflection": "deflection",
    "vehicle_acceleration": "acceleration",
    "tire_damper_force": "force",
    "suspension_damper_force": "force",
    # dimensionless outputs of the plate engine run from dimensionless inputs
    "acceleration_dimensionless": "dimensionless",
    "force_increment_ratio": "dimensionless",
}

# For each dynamic quantity, its crawl (static) companion used for dynamic increments.
STATIC_OF = {
    "deflection": "static_deflection",
    "moment": "static_moment",
    "reaction": "static_reaction",
    "interacting_force": "static_interacting_force",
}


def column_name(quantity: str, units: str = "si") -> str:
    """Column name of ``quantity`` with its unit suffix."""
    dim = QUANTITIES[quantity]
    si, us, _ = OUTPUT_UNITS[dim]
    unit = si if units == "si" else us
    return f"{quantity}_{unit}" if unit else quantity


def _factor(quantity: str, units: str) -> float:
    return 1.0 if units == "si" else OUTPUT_UNITS[QUANTITIES[quantity]][2]


def _check_units(units: str) -> str:
    if units not in ("si", "us"):
        from .errors import InputError

        raise InputError("units", units, "'si' or 'us'")
    return units


@functools.lru_cache(maxsize=4096)
def _us_of(column: str) -> tuple[str, float] | None:
    """The US-unit column of an SI column and the size of its unit in SI, or None (no US unit);
    once per column name in a process (a sweep asks it for every column of every case)."""
    for q, dim in QUANTITIES.items():
        si, us, _ = OUTPUT_UNITS[dim]
        if si and column == f"{q}_{si}":
            return f"{q}_{us}", US_UNIT_SIZE[dim]
    if column.startswith("location_"):
        for suffix, (us_suffix, size) in US_COORDINATE.items():
            if column.endswith(suffix):
                return column[: -len(suffix)] + us_suffix, size
    return None


def us_columns(columns: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """The US-unit companions of SI columns: ``{"acceleration_m_s2": a}`` ->
    ``{"acceleration_in_s2": a / 0.0254}``; every quantity of :data:`QUANTITIES` with a
    dimension (deflection in in, moment in kip ft, force in kip) and every ``location_*_m``
    coordinate (in ft).  Columns without a US unit (times, x/L_b, increments) give nothing."""
    return {us: np.asarray(columns[c], dtype=float) / size for c, us, size in _us_plan(tuple(columns))}


@functools.lru_cache(maxsize=256)
def _us_plan(names: tuple) -> tuple[tuple[str, str, float], ...]:
    """The (SI column, US-unit column, size of its unit in SI) of :func:`us_columns` over
    columns named ``names``, in their order: once per set of names in a process (a sweep's
    cases share it)."""
    have = set(names)
    return tuple((c, us[0], us[1]) for c in names if (us := _us_of(c)) is not None and us[0] not in have)


def _with_us(cols: dict, units: str) -> dict:
    """``cols`` with each US-unit column inserted right after its SI column (``units="us"``)."""
    if units == "si":
        return cols
    us = us_columns(cols)
    out = {}
    for c, v in cols.items():
        out[c] = v
        u = _us_of(c)
        if u is not None and u[0] in us:
            out[u[0]] = us[u[0]]
    return out


def signed_peaks(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Column-wise :func:`signed_peak` of a 2-D array: values and indices (-1 where all NaN)."""
    v = np.ascontiguousarray(values, dtype=float)
    peak = np.empty(v.shape[1])
    index = np.empty(v.shape[1], dtype=np.int64)
    _peaks.signed_peaks(v, peak, index)
    return peak, index


def signed_peak(values: np.ndarray) -> tuple[float, int]:
    """Value of largest magnitude (with its sign) and its index; NaN-safe."""
    v = np.asarray(values, dtype=float)
    if v.size == 0 or np.all(np.isnan(v)):
        return float("nan"), -1
    i = int(np.nanargmax(np.abs(v)))
    return float(v[i]), i


class _PeakLayout(NamedTuple):
    """Where each history column's peak goes in a peak table (:func:`_peak_layout`)."""

    locations: tuple  # the table's locations, in order of first appearance
    names: tuple  # its columns per quantity: the peak, its time, the front axles' positions
    spans: tuple  # per quantity, (first, end) of its columns among all history columns
    peak_cells: np.ndarray  # per history column, the flat index of its peak cell in the grid
    n_history_columns: int
    increments: tuple  # (quantity, row of its peak, row of its static companion's peak)
    increment_names: tuple  # the increments' columns, "<quantity>_dynamic_increment"
    increment_rows: np.ndarray  # the rows of their peaks (int64)
    increment_static_rows: np.ndarray  # the rows of their static companions' peaks
    peak_names: tuple  # per quantity, the column of its peak (its name with its SI unit)
    positions: tuple  # per quantity, its labels' locations (int64), None where they are all in order


@functools.lru_cache(maxsize=64)
def _peak_layout(labels_of: tuple, n_vehicles: int) -> _PeakLayout:
    """The layout of :meth:`Result.peak_columns` for histories with these ``(quantity,
    labels)`` in order: once per shape of result in a process (a sweep's cases share it)."""
    locs: dict[str, int] = {}
    for _, labels in labels_of:
        for loc in labels:
            locs.setdefault(loc, len(locs))
    nl = len(locs)
    n_rows = 2 + n_vehicles
    names: list[str] = []
    cells, spans, positions = [], [], []
    first = 0
    for iq, (q, labels) in enumerate(labels_of):
        names += [column_name(q), f"{q}_time_s_at_peak", f"{q}_front_axle_x_over_Lb_at_peak"]
        names += [f"{q}_vehicle_{k + 1}_front_axle_x_over_Lb_at_peak" for k in range(1, n_vehicles)]
        where = np.array([locs[lab] for lab in labels], dtype=np.int64)
        where.setflags(write=False)
        cells.append(iq * n_rows * nl + where)
        positions.append(None if tuple(labels) == tuple(locs) else where)
        spans.append((first, first + len(labels)))
        first += len(labels)
    row = {q: iq * n_rows for iq, (q, _) in enumerate(labels_of)}
    increments = tuple((q, row[q], row[qs]) for q, qs in STATIC_OF.items() if q in row and qs in row)
    peak_cells = np.concatenate(cells) if cells else np.zeros(0, dtype=np.int64)
    rows_q = np.array([r for _, r, _ in increments], dtype=np.int64)
    rows_s = np.array([r for _, _, r in increments], dtype=np.int64)
    for a in (peak_cells, rows_q, rows_s):
        a.setflags(write=False)
    inc_names = tuple(f"{q}_dynamic_increment" for q, _, _ in increments)
    peak_names = tuple(column_name(q) for q, _ in labels_of)
    return _PeakLayout(
        tuple(locs),
        tuple(names),
        tuple(spans),
        peak_cells,
        first,
        increments,
        inc_names,
        rows_q,
        rows_s,
        peak_names,
        tuple(positions),
    )


@dataclass(frozen=True)
class OutputRequest:
    """What is reported: sections beyond each engine's own locations, as fractions of the
    bridge length (x / L_b; for a simple span, x / L), and which quantities.

    Parameters
    ----------
    sections_x_over_Lb : tuple of float
        The continuous engine adds them to its nodes and supports; the plate engine reports its
        girders at each of them (default the midspan, 0.5).
    quantities : tuple of str
        The quantities reported (the names of :attr:`Result.histories`, e.g.
        ``("acceleration",)``); empty (the default) reports every one.  The engine computes
        only what they need: the continuous engine skips the statics of every instant (moments,
        reactions, static response) when no quantity asked for needs them.  Each engine says
        which names it knows (:data:`bridgevib.continuous.QUANTITIES`,
        :data:`bridgevib.plate.QUANTITIES`).
    """

    sections_x_over_Lb: tuple = ()
    quantities: tuple = ()

    #: the bounds of a section, once (both engines' case tables read them)
    BOUNDS: ClassVar[dict[str, Interval]] = {"sections_x_over_Lb": Interval(0.0, 1.0)}

    def __post_init__(self):
        from .errors import InputError

        for s in self.sections_x_over_Lb:
            self.BOUNDS["sections_x_over_Lb"].check("sections_x_over_Lb", s)
        object.__setattr__(self, "sections_x_over_Lb", tuple(float(s) for s in self.sections_x_over_Lb))
        q = (self.quantities,) if isinstance(self.quantities, str) else tuple(self.quantities)
        for name in q:
            if not isinstance(name, str):
                raise InputError("quantities", name, "a quantity's name (a string)")
        if len(set(q)) != len(q):
            raise InputError("quantities", list(q), "a list without repeats")
        object.__setattr__(self, "quantities", q)

    def check_quantities(self, known: tuple) -> frozenset | None:
        """The quantities asked for, checked against an engine's ``known`` names; None when
        every quantity is asked for."""
        from .errors import check_choice

        for name in self.quantities:
            check_choice("quantities", name, known)
        return frozenset(self.quantities) if self.quantities else None


#: The location columns of :meth:`Result.peak_columns` by locations: (the location_info they
#: were made of, the columns); the newest few kept.
_LOCATION_COLUMNS: dict = {}
_LOCATION_COLUMNS_KEPT = 16


def _value_types(location_info: Mapping) -> tuple:
    return tuple(map(type, itertools.chain.from_iterable(info.values() for info in location_info.values())))


def _same_info(kept: tuple, location_info: Mapping) -> bool:
    """Whether ``location_info`` is the one the kept columns were made of: equal, typed alike
    (a value that does not compare to one bool, an array, is taken for another)."""
    try:
        return bool(kept[0] == location_info) and kept[1] == _value_types(location_info)
    except (ValueError, TypeError):
        return False


def _location_columns(location_info: Mapping, locations: list[str]) -> dict[str, np.ndarray]:
    """:meth:`Result._location_columns`, made afresh."""
    cols: dict[str, np.ndarray] = {}
    keys = list(dict.fromkeys(k for info in location_info.values() for k in info))
    for k in keys:
        vals = [location_info.get(loc, {}).get(k) for loc in locations]
        numeric = all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)) for v in vals)
        if numeric and any(isinstance(v, float) for v in vals):
            cols[k] = np.array([np.nan if v is None else v for v in vals], dtype=float)
        else:
            cols[k] = np.array(vals, dtype=object)
    return cols


@dataclass(frozen=True)
class Result:
    """Outcome of one simulated crossing.

    Attributes
    ----------
    engine : str
        ``"continuous"`` or ``"plate"``.
    time_s : ndarray, shape (n,)
        Time from the front axle entering the bridge, s.
    x_over_Lb : ndarray, shape (n,)
        Front-axle position over the total bridge length L_b (the report's x/L_b).
    histories : dict
        ``quantity -> (labels, values)`` with ``values`` of shape (n, len(labels)), SI.
    info : dict
        Model facts (frequencies, step count, time step, ...), JSON-serialisable.
    status : int
        0 = converged over the whole crossing; 1 = a step did not converge.
    message : str
        Human-readable outcome.
    front_axle_x_over_Lb : ndarray, shape (n, n_vehicles), optional
        With several vehicles: each vehicle's front-axle position over L_b (column 0 is
        ``x_over_Lb``).  None for one vehicle.
    location_info : dict
        ``location -> {column: value}``: where each location is (its coordinates, with the
        unit in every column name), given by the engine; the peak tables carry these columns.
    """

    engine: str
    time_s: np.ndarray
    x_over_Lb: np.ndarray
    histories: Mapping[str, tuple[tuple[str, ...], np.ndarray]]
    info: Mapping[str, Any] = field(default_factory=dict)
    status: int = 0
    message: str = "The crossing was integrated to the end."
    front_axle_x_over_Lb: np.ndarray | None = None
    location_info: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == 0

    # ------------------------------------------------------------------ access
    def history(self, quantity: str, location: str) -> np.ndarray:
        """History of ``quantity`` at ``location`` (SI)."""
        labels, values = self.histories[quantity]
        try:
            j = labels.index(location)
        except ValueError:
            raise KeyError(f"{quantity!r} has no location {location!r}; available: {', '.join(labels)}") from None
        return values[:, j]

    def locations(self, quantity: str) -> tuple[str, ...]:
        return self.histories[quantity][0]

    def peak(self, quantity: str, location: str) -> tuple[float, float]:
        """Signed peak of ``quantity`` at ``location`` (SI) and the x/L_b where it occurs."""
        h = self.history(quantity, location)
        if not self.success:  # a failed crossing has no peak
            return float("nan"), float("nan")
        v, i = signed_peak(h)
        return v, (float(self.x_over_Lb[i]) if i >= 0 else float("nan"))

    # ------------------------------------------------------------------ tables
    @property
    def status_text(self) -> str:
        """``"ok"`` or ``"failed"``: the ``status`` column of the tables (as in a sweep's dataset)."""
        return STATUS_OK if self.success else STATUS_FAILED

    def peaks(self, units: str = "si") -> pd.DataFrame:
        """One row per output location: where it is (the ``location_*`` columns), the signed
        peaks of every quantity, each with the time at which it occurs and where the front
        axle was then (x/L_b), the status and, for a failed crossing, the reason.

        Every quantity in SI; with ``units="us"`` also in US units (the column beside it).
        For quantities that have a crawl companion (deflection, moment, reaction,
        interacting force) the peak crawl value and the dynamic increment
        ``peak_dynamic / peak_static - 1`` (by magnitude) are added.  A failed crossing
        gives NaN for every peak, ``status = "failed"`` and its message in ``error``.
        """
        locations, cols = self.peak_columns(units)
        n = len(locations)
        df = pd.DataFrame({"location": locations, **cols})
        for c, v in cols.items():  # counts (the span number) as integers, missing where absent
            ints = all(x is None or (isinstance(x, int) and not isinstance(x, bool)) for x in v)
            if c.startswith("location_") and ints and any(isinstance(x, int) for x in v):
                df[c] = pd.array(v, dtype="Int64")
        df["status"] = [self.status_text] * n
        df["error"] = pd.Series([None if self.success else self.message] * n, dtype=object)
        return df

    def _location_columns(self, locations: list[str]) -> dict[str, np.ndarray]:
        """The ``location_info`` columns over ``locations``: float (NaN where a location lacks
        the coordinate) for real numbers; object for text and counts (None where lacking).
        Made once per distinct ``locations`` and ``location_info`` in a process (a sweep's
        cases share them); each call gets arrays of its own."""
        info = self.location_info
        key = tuple(locations)
        kept = _LOCATION_COLUMNS.get(key)
        # equal content, typed alike (1 and 1.0 are equal, but make other columns): the same columns
        if kept is None or not _same_info(kept, info):
            kept = (copy.deepcopy(dict(info)), _value_types(info), _location_columns(info, locations))
            _LOCATION_COLUMNS[key] = kept
            while len(_LOCATION_COLUMNS) > _LOCATION_COLUMNS_KEPT:
                del _LOCATION_COLUMNS[next(iter(_LOCATION_COLUMNS))]
        return {k: v.copy() for k, v in kept[2].items()}

    def peak_columns(
        self, units: str = "si", timings: dict | None = None, arrays: bool = False
    ) -> tuple[list[str], dict[str, list]]:
        """The values of :meth:`peaks` column by column, without a DataFrame (and without its
        status columns): (locations, {column: one value per location}), NaN where a location
        lacks the quantity, and for every peak of a failed crossing.  What a sweep writes for
        every case.  With a ``timings`` dict, the time spent in the compiled peak kernel is
        added to its ``"kernel_s"``.  ``arrays`` (SI only): each column of numbers as a float64
        array, not a list (the same values; what a sweep's batch table takes straight)."""
        _check_units(units)
        fronts = self.front_axle_x_over_Lb
        n_veh = 1 if fronts is None else fronts.shape[1]
        lay = _peak_layout(tuple((q, tuple(labels)) for q, (labels, _) in self.histories.items()), n_veh)
        nl = len(lay.locations)
        # every history column's signed peak, written by the kernel into one array
        pk = np.empty(lay.n_history_columns)
        idx = np.empty(lay.n_history_columns, dtype=np.int64)
        t0 = time.perf_counter()
        for (_, values), (a, b) in zip(self.histories.values(), lay.spans, strict=True):
            _peaks.signed_peaks(np.ascontiguousarray(values, dtype=float), pk[a:b], idx[a:b])
        tk = time.perf_counter() - t0
        if not self.success:  # a failed crossing has no peak
            pk[:] = np.nan
            idx[:] = -1
        at = np.maximum(idx, 0)
        found = idx >= 0
        # one row per column of the table, one entry per location (NaN where it lacks the quantity)
        grid = np.full(len(lay.names) * nl, np.nan)
        cell = lay.peak_cells
        grid[cell] = pk
        grid[cell + nl] = np.where(found, self.time_s[at], np.nan)
        grid[cell + 2 * nl] = np.where(found, self.x_over_Lb[at], np.nan)
        for k in range(1, n_veh):
            grid[cell + (2 + k) * nl] = np.where(found, fronts[at, k], np.nan)
        grid = grid.reshape(len(lay.names), nl)
        # every increment at once: |peak| / |static peak| - 1, NaN where the static peak is 0
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.abs(grid[lay.increment_static_rows])
            incr = np.where(s > 0, np.abs(grid[lay.increment_rows]) / s - 1.0, np.nan)
        if timings is not None:
            timings["kernel_s"] = timings.get("kernel_s", 0.0) + tk
        cols: dict[str, Any] = self._location_columns(list(lay.locations))
        if units == "si":  # straight from the arrays: lists, or the float64 arrays themselves
            if arrays:  # the rows of the grid and of the increments are float64 arrays
                out = {k: v if v.dtype == np.float64 else v.tolist() for k, v in cols.items()}
                out.update(zip(lay.names, grid, strict=True))
                out.update(zip(lay.increment_names, incr, strict=True))
            else:
                out = {k: v.tolist() for k, v in cols.items()}
                out.update(zip(lay.names, grid.tolist(), strict=True))
                out.update(zip(lay.increment_names, incr.tolist(), strict=True))
            return list(lay.locations), out
        cols.update(zip(lay.names, grid, strict=True))
        cols.update(zip(lay.increment_names, incr, strict=True))
        cols = _with_us(cols, units)
        return list(lay.locations), {k: v.tolist() for k, v in cols.items()}

    def peak_rows(self, quantities: tuple[str, ...], timings: dict | None = None) -> tuple[list[str], dict]:
        """The signed peaks of ``quantities`` alone, at the locations of :meth:`peak_columns`
        (the locations of every quantity, in its order): (locations, {column: float64 array,
        one value per location}), the values of :meth:`peak_columns`'s peak columns
        (``acceleration_m_s2``, ``deflection_m``, SI) without its times, front axle
        positions, increments and location columns; a quantity the result lacks has no
        column.  NaN where a location lacks the quantity, and for a failed crossing.  Only
        the histories of ``quantities`` are read (what a sweep's compact row takes).  With a
        ``timings`` dict, the time spent in the compiled peak kernel is added to its
        ``"kernel_s"``."""
        fronts = self.front_axle_x_over_Lb
        n_veh = 1 if fronts is None else fronts.shape[1]
        lay = _peak_layout(tuple((q, tuple(labels)) for q, (labels, _) in self.histories.items()), n_veh)
        nl = len(lay.locations)
        out: dict[str, np.ndarray] = {}
        tk = 0.0
        for iq, (q, (_, values)) in enumerate(self.histories.items()):
            if q not in quantities:
                continue
            a, b = lay.spans[iq]
            peak = np.empty(b - a)
            index = np.empty(b - a, dtype=np.int64)
            t0 = time.perf_counter()
            _peaks.signed_peaks(np.ascontiguousarray(values, dtype=float), peak, index)
            tk += time.perf_counter() - t0
            if not self.success:  # a failed crossing has no peak
                peak[:] = np.nan
            pos = lay.positions[iq]
            if pos is not None:  # NaN where a location lacks the quantity
                row, peak = peak, np.full(nl, np.nan)
                peak[pos] = row
            out[lay.peak_names[iq]] = peak
        if timings is not None:
            timings["kernel_s"] = timings.get("kernel_s", 0.0) + tk
        return list(lay.locations), out

    def _history_parts(self, units: str, partial: bool, first_row: bool = False):
        """The tidy histories' columns, one location at a time (:meth:`history_frame`); with
        ``first_row`` only each location's first row."""
        _check_units(units)
        n = min(self.time_s.size, 1) if first_row else self.time_s.size
        hide = not self.success and not partial
        frames = {}
        for q, (labels, values) in self.histories.items():
            col = column_name(q)
            for j, loc in enumerate(labels):
                frames.setdefault(loc, {})[col] = np.full(n, np.nan) if hide else values[:n, j]
        where = self._location_columns(list(frames))
        for i, (loc, cols) in enumerate(frames.items()):
            d = {
                "step": np.arange(n),
                "time_s": self.time_s[:n],
                "front_axle_x_over_Lb": self.x_over_Lb[:n],
                "location": np.full(n, loc, dtype=object),
            }
            for k, v in where.items():
                d[k] = np.full(n, v[i], dtype=v.dtype)
            d.update(cols)
            d["status"] = np.full(n, self.status_text, dtype=object)
            yield _with_us(d, units)

    def history_frame(self, units: str = "si", partial: bool = False) -> pd.DataFrame:
        """Tidy histories: one row per step and location, one column per quantity (SI, and
        with ``units="us"`` also in US units), with the location's coordinates (the
        ``location_*`` columns), the front axle's position ``front_axle_x_over_Lb`` and the
        ``status``.

        A failed crossing gives NaN for every quantity; with ``partial=True`` the steps
        integrated before the failure keep their values (NaN after it), for diagnosis.
        """
        parts = [pd.DataFrame(d) for d in self._history_parts(units, partial)]
        return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()

    def history_tables(self, units: str = "si", partial: bool = False, case_id: str | None = None):
        """The rows of :meth:`history_frame` as Arrow tables, one per location, all of one
        schema (the frame's), so that a writer holds one location's rows at a time beside
        the histories; with ``case_id`` a first column ``case_id`` holds it."""
        import pyarrow as pa

        def table(d):  # a location's rows, a column it lacks null (as the frame's concat gives)
            if case_id is not None:
                d = {"case_id": np.full(d["step"].size, case_id, dtype=object), **d}
            t = pa.Table.from_pandas(pd.DataFrame(d), preserve_index=False)
            n = t.num_rows
            cols = [t.column(f.name) if f.name in d else pa.nulls(n, f.type) for f in schema]
            return pa.Table.from_arrays(cols, schema=schema.remove_metadata()).cast(schema)

        heads = [pd.DataFrame(d) for d in self._history_parts(units, partial, first_row=True)]
        if not heads:
            return
        first_rows = pd.concat(heads, ignore_index=True)
        if case_id is not None:
            first_rows.insert(0, "case_id", case_id)
        schema = pa.Table.from_pandas(first_rows, preserve_index=False).schema
        for d in self._history_parts(units, partial):
            yield table(d)

    def peak_table(self, quantity: str = "acceleration", units: str = "us") -> str:
        """Printable table of the signed peaks of one quantity, location by location with
        where each location is (its label and its position), the front axle's position and the
        time at the peak.  A failed crossing gives its status and reason, and no numbers."""
        _check_units(units)
        if not self.success:
            return f"status: failed ({self.status}); no peaks are shown.\nreason: {self.message}"
        pk = self.peaks(units)
        col = column_name(quantity, units)
        labels = self.histories[quantity][0]
        pk = pk[pk["location"].isin(labels)]
        show = ["location"]
        for c in ("location_label", "location_x_ft" if units == "us" else "location_x_m", "location_x_over_Lb"):
            if c in pk and pk[c].notna().any():
                show.append(c)
        for c in ("location_eta", "location_y_ft" if units == "us" else "location_y_m"):
            if c in pk and pk[c].notna().any():
                show.append(c)
        front = f"{quantity}_front_axle_x_over_Lb_at_peak"
        others = [
            c
            for c in pk.columns
            if c.startswith(f"{quantity}_vehicle_") and c.endswith("_front_axle_x_over_Lb_at_peak")
        ]
        show += [col, front, *others, f"{quantity}_time_s_at_peak"]
        fronts = {front: "front axle x/L_b at peak"}
        if others:  # several vehicles: each one's front axle at the peak
            fronts = {front: "vehicle 1 front axle x/L_b at peak"}
            for c in others:  # <quantity>_vehicle_<k>_front_axle_x_over_Lb_at_peak
                k = c[len(quantity) + len("_vehicle_") :].split("_", 1)[0]
                fronts[c] = f"vehicle {k} front axle x/L_b at peak"
        t = pk[show].rename(
            columns={
                **fronts,
                "location_label": "where",
                "location_x_ft": "x (ft)",
                "location_x_m": "x (m)",
                "location_x_over_Lb": "x/L_b",
                "location_eta": "eta = y/b",
                "location_y_ft": "y (ft)",
                "location_y_m": "y (m)",
                f"{quantity}_time_s_at_peak": "time at peak (s)",
            }
        )
        # by hand: DataFrame.to_string right-aligns text values whatever its justify= (headers only), one space apart
        cells, left = {}, set()
        for c in t.columns:
            if t[c].dtype.kind == "f":
                spec = ".3f" if c == "x/L_b" or c.endswith("front axle x/L_b at peak") else ".4g"
                cells[c] = ["" if pd.isna(v) else format(v, spec) for v in t[c]]
            else:
                cells[c] = ["" if v is None or (isinstance(v, float) and np.isnan(v)) else str(v) for v in t[c]]
                left.add(c)
        widths = {c: max([len(c)] + [len(v) for v in cells[c]]) for c in t.columns}

        def line(values):
            return "  ".join(
                v.ljust(widths[c]) if c in left else v.rjust(widths[c]) for c, v in zip(t.columns, values, strict=True)
            ).rstrip()

        rows = [line(list(t.columns))] + [line([cells[c][k] for c in t.columns]) for k in range(len(t))]
        return "\n".join(rows)

    def to_parquet(
        self, directory: str | Path, stem: str = "case", units: str = "si", metadata: Mapping[str, Any] | None = None
    ) -> tuple[Path, Path]:
        """Write ``<stem>_peaks.parquet`` and ``<stem>_histories.parquet`` atomically."""
        from .io import ParquetStream, write_parquet

        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        meta = {"engine": self.engine, "status": self.status, "message": self.message, "info": dict(self.info)}
        if metadata:
            meta.update(metadata)
        meta["status_text"] = self.status_text
        p1 = write_parquet(self.peaks(units), directory / f"{stem}_peaks.parquet", meta)
        p2 = directory / f"{stem}_histories.parquet"
        tables = self.history_tables(units)
        first = next(tables, None)
        if first is None:
            write_parquet(pd.DataFrame(), p2, meta)
            return p1, p2
        with ParquetStream(p2, first.schema, meta) as w:  # one location at a time: see history_tables
            w.write_table(first)
            for t in tables:
                w.write_table(t)
        return p1, p2
