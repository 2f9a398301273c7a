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
is, its coordinates, are the columns of :attr:`Result.location_info`.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ._kernels import peaks as _peaks
from .units import OUTPUT_UNITS

__all__ = ["OutputRequest", "Result", "QUANTITIES", "signed_peak", "column_name"]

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


@dataclass(frozen=True)
class OutputRequest:
    """What is reported beyond each engine's own locations: sections, as fractions of the
    bridge length (x / L_b; for a simple span, x / L).  The continuous engine adds them to its
    nodes and supports; the plate engine reports its girders at each of them (default the
    midspan, 0.5)."""

    sections_x_over_Lb: tuple = ()

    def __post_init__(self):
        from .errors import check_range

        for s in self.sections_x_over_Lb:
            check_range("sections_x_over_Lb", s, 0.0, 1.0)
        object.__setattr__(self, "sections_x_over_Lb", tuple(float(s) for s in self.sections_x_over_Lb))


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
        v, i = signed_peak(self.history(quantity, location))
        return v, (float(self.x_over_Lb[i]) if i >= 0 else float("nan"))

    # ------------------------------------------------------------------ tables
    def peaks(self, units: str = "si") -> pd.DataFrame:
        """One row per output location: signed peaks of every quantity, each with the time at
        which it occurs and where the front axle was then (x/L_b).

        For quantities that have a crawl companion (deflection, moment, reaction,
        interacting force) the peak crawl value and the dynamic increment
        ``peak_dynamic / peak_static - 1`` (by magnitude) are added.
        """
        locations, cols = self.peak_columns(units)
        return pd.DataFrame({"location": locations, **cols})

    def peak_columns(self, units: str = "si", timings: dict | None = None) -> tuple[list[str], dict[str, list]]:
        """The values of :meth:`peaks` column by column, without a DataFrame: (locations,
        {column: one value per location}), NaN where a location lacks the quantity.  What a
        sweep writes for every case.  With a ``timings`` dict, the time spent in the compiled
        peak kernel is added to its ``"kernel_s"``."""
        locs: dict[str, int] = {}
        for labels, _ in self.histories.values():
            for loc in labels:
                if loc not in locs:
                    locs[loc] = len(locs)
        nl = len(locs)
        cols: dict[str, Any] = {}
        if self.location_info:
            keys = list(dict.fromkeys(k for info in self.location_info.values() for k in info))
            for k in keys:
                cols[k] = np.array([self.location_info.get(loc, {}).get(k) for loc in locs], dtype=object)
        fronts = self.front_axle_x_over_Lb
        n_veh = 1 if fronts is None else fronts.shape[1]
        tk = 0.0
        for q, (labels, values) in self.histories.items():
            t0 = time.perf_counter()
            pk, idx = signed_peaks(values)
            tk += time.perf_counter() - t0
            at = np.maximum(idx, 0)
            found = idx >= 0
            f = _factor(q, units)
            positions = [(f"{q}_time_s_at_peak", self.time_s), (f"{q}_front_axle_x_over_Lb_at_peak", self.x_over_Lb)]
            positions += [(f"{q}_vehicle_{k + 1}_front_axle_x_over_Lb_at_peak", fronts[:, k]) for k in range(1, n_veh)]
            same = len(labels) == nl and all(locs[lab] == j for j, lab in enumerate(labels))
            pos = None if same else [locs[lab] for lab in labels]

            def place(v, pos=pos):
                if pos is None:
                    return v
                out = np.full(nl, np.nan)
                out[pos] = v
                return out

            cols[column_name(q, units)] = place(pk * f)
            for name, series in positions:
                cols[name] = place(np.where(found, series[at], np.nan))
        for q, qs in STATIC_OF.items():
            cq, cs = column_name(q, units), column_name(qs, units)
            if cq in cols and cs in cols:
                s = np.abs(cols[cs])
                with np.errstate(divide="ignore", invalid="ignore"):
                    cols[f"{q}_dynamic_increment"] = np.where(s > 0, np.abs(cols[cq]) / s - 1.0, np.nan)
        if timings is not None:
            timings["kernel_s"] = timings.get("kernel_s", 0.0) + tk
        return list(locs), {k: v.tolist() for k, v in cols.items()}

    def history_frame(self, units: str = "si") -> pd.DataFrame:
        """Tidy histories: one row per step and location, one column per quantity."""
        n = self.time_s.size
        frames = {}
        for q, (labels, values) in self.histories.items():
            f = _factor(q, units)
            col = column_name(q, units)
            for j, loc in enumerate(labels):
                frames.setdefault(loc, {})[col] = values[:, j] * f
        parts = []
        for loc, cols in frames.items():
            d = {
                "step": np.arange(n),
                "time_s": self.time_s,
                "x_over_Lb": self.x_over_Lb,
                "location": np.full(n, loc, dtype=object),
            }
            d.update(cols)
            parts.append(pd.DataFrame(d))
        return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()

    def peak_table(self, quantity: str = "acceleration", units: str = "us") -> str:
        """Short printable table of the signed peaks of one quantity."""
        labels, values = self.histories[quantity]
        f = _factor(quantity, units)
        col = column_name(quantity, units)
        lines = [f"{'location':<16}{col:>22}{'front axle x/L_b at peak':>26}"]
        for j, loc in enumerate(labels):
            v, i = signed_peak(values[:, j])
            lines.append(f"{loc:<16}{v * f:>22.4g}{self.x_over_Lb[i]:>26.2f}")
        return "\n".join(lines)

    def to_parquet(
        self, directory: str | Path, stem: str = "case", units: str = "si", metadata: Mapping[str, Any] | None = None
    ) -> tuple[Path, Path]:
        """Write ``<stem>_peaks.parquet`` and ``<stem>_histories.parquet`` atomically."""
        from .io import write_parquet

        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        meta = {"engine": self.engine, "status": self.status, "message": self.message, "info": dict(self.info)}
        if metadata:
            meta.update(metadata)
        p1 = write_parquet(self.peaks(units), directory / f"{stem}_peaks.parquet", meta)
        p2 = write_parquet(self.history_frame(units), directory / f"{stem}_histories.parquet", meta)
        return p1, p2
