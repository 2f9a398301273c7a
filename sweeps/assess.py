"""``sweep assess RESULTS``: how likely is a crossing to exceed the comfort limits?

For each group of cases (default: the bridge, column ``bridge_name``), each location and
"anywhere on the bridge" (the worst location of each case), and each check of
:data:`bridgevib.comfort.SWEEP_CHECKS`: the number of cases ``n`` and, for a **limit**, the
``exceedances``, the estimated probability ``p = exceedances / n`` and its 95 % interval
``ci_low``, ``ci_high``; for a **band** of a table, the distribution over the bands in two
readings: ``in_band`` with ``p_in_band`` (the value lies in the band) and ``at_or_above`` with
``p_at_or_above`` (in the band or a higher one), each with its interval.  Every record says
where its location is (``location_label``, ``location_x_m``, ``location_x_ft``,
``location_x_over_Lb``, ``location_span``).  Also: the quantiles of the peak acceleration (and
of the other per-location metrics present) with distribution-free intervals; which random
inputs drive the peak; figures and a Markdown page.

Intervals
---------
The probability intervals are **Wilson score intervals** (:func:`binomial_interval`).  The
Clopper-Pearson interval guarantees at least 95 % coverage for every p and n, but it does so
by being conservative (typically 96-99 % for the n of a Monte Carlo study), so it would make
an adaptive run draw more samples than the stated precision needs.  The Wilson interval's
coverage stays close to the nominal 95 % over p and n, it never leaves [0, 1], and it does
not collapse to zero width at 0 or n exceedances as the Wald interval does (Brown, Cai and
DasGupta 2001, Statist. Sci. 16, 101-133).  ``method="clopper-pearson"`` is available.
Both assume independent draws: for ``lhs`` and ``sobol`` draws the variance of the estimate
is usually smaller (for LHS at most n/(n-1) times the independent one, Owen 1997), so the
interval is then conservative or nearly so.

Quantile intervals are the order-statistic intervals [X_(r), X_(s)] with r and s from the
binomial(n, q) distribution (coverage >= 95 %, no assumption on the distribution); an end
that would need an order statistic beyond the sample is NaN (too few cases).

Criteria (:data:`CRITERIA`: the registry's :data:`bridgevib.comfort.SWEEP_CHECKS`)
-----------------------------------------------------------------------------------
``aramraks_1975_100_in_s2``  |peak acceleration| > 100 in/s^2 (2.54 m/s^2), the report's limit.
``wright_walker_transient: <band>``  each band of Table 1.1 (transient column; a value on an
    edge belongs to the higher band), family ``wright_walker_transient``.
``en1990_a2_0.7_m_s2``  |peak acceleration| > 0.7 m/s^2 (EN 1990 A2.4.3.2, written for
    footbridges; here a check for pedestrians on the bridge; EN 1990 requires it where
    f1 < 5 Hz: the page notes f1 where the dataset has it).
``iso2631_mtvv_0.315_m_s2``  MTVV of the Wk-weighted history > 0.315 m/s^2 (ISO 2631-1
    Annex C, the upper edge of "not uncomfortable").
``iso2631_annex_c: <reaction>``  each Annex C range of the Wk-weighted r.m.s. a_w (the
    ranges overlap, so ``in_band`` adds up to more than n; the page and the terminal say so),
    family ``iso2631_annex_c``.
``aashto_lrfd_L_800``, ``aashto_lrfd_L_1000``  |peak deflection| > L/800 (vehicular), L/1000
    (vehicular and pedestrian), AASHTO LRFD 2.5.2.6.2, with L the span of the location
    (column ``location_span_m`` where the dataset has it; else the bridge's span when it
    has one; else its shortest span, the strictest limit, and the record says so).

A value exactly on a limit (within a relative 1e-12) does not exceed it: the rule of
:func:`bridgevib.comfort.exceeds_limit`.  ISO 2631 criteria appear where the dataset
has the metrics (:data:`bridgevib.comfort.COMFORT_METRICS`); the VDV has no limit in
:mod:`bridgevib.comfort` and is reported through its quantiles.  Failed cases are not
counted (``n`` is the number of finished cases with a value); each record gives
``n_failed`` for its group, since failures that depend on the inputs bias the estimate.

Two dataset forms
-----------------
* The sweep dataset (``results.parquet``): one row per case and location, column
  ``location``, the peak columns (``acceleration_m_s2``, ``deflection_m``, ...) and, where
  the worker wrote them, the :data:`~bridgevib.comfort.COMFORT_METRICS` columns.
* The compact form (one row per case, for Monte Carlo sweeps): the case's identity, status
  and inputs (drawn values included, ``sample`` its draw index) as in the sweep dataset, and
  for every location and metric of :data:`COMPACT_METRICS` a column
  ``<metric>@<location>`` (:func:`compact_column`), e.g. ``acceleration_m_s2@beam 3``,
  ``acceleration_mtvv_m_s2@node 5``, ``deflection_m@node 5``, NaN where a location lacks
  the metric.  :func:`compact_from_full` converts a sweep dataset into it.
"""

from __future__ import annotations

import contextlib
import json
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bridgevib.comfort import (
    COMFORT_METRICS,
    EN1990_FREQUENCY_CHECK_HZ,
    ISO2631_COMFORT_REACTIONS,
    SWEEP_CHECKS,
    SweepCheck,
    exceeds_limit,
    wright_walker_bands,
    wright_walker_edges,
)
from bridgevib.errors import InputError
from bridgevib.units import FT, IN

from .rows import RESULT_PREFIXES
from .sampling import binomial_interval  # defined there: the adaptive rounds need it without this module
from .sensitivity import first_order_index, group_inputs

__all__ = [
    "SEPARATOR",
    "ANYWHERE",
    "ANYWHERE_LABEL",
    "WHERE_COLUMNS",
    "COMPACT_METRICS",
    "METRIC_UNITS",
    "QUANTILES",
    "SweepCheck",
    "CRITERIA",
    "select_criteria",
    "binomial_interval",
    "quantile_interval",
    "compact_column",
    "parse_compact_column",
    "compact_from_full",
    "CaseTable",
    "load_cases",
    "SweepAssessment",
    "assess_sweep",
    "exceedance_counts",
    "write_assessment",
    "terminal_summary",
    "format_value",
    "format_p",
]

#: Separates the metric from the location in a compact column name.
SEPARATOR = "@"
#: The location of "anywhere on the bridge": the worst location of each case.
ANYWHERE = "anywhere"
#: Per-location metrics of the compact row (the comfort metrics and the peak deflection).
COMPACT_METRICS = tuple(COMFORT_METRICS) + ("deflection_m",)
METRIC_UNITS = {
    "acceleration_m_s2": "m/s^2",
    "acceleration_rms_m_s2": "m/s^2",
    "acceleration_wk_rms_m_s2": "m/s^2",
    "acceleration_mtvv_m_s2": "m/s^2",
    "acceleration_vdv_m_s1_75": "m/s^1.75",
    "deflection_m": "m",
}
#: Quantile levels reported by default.
QUANTILES = (0.5, 0.9, 0.95, 0.99)
_PEAK = "acceleration_m_s2"


# --------------------------------------------------------------------------- intervals
def quantile_interval(values: Any, q: float, confidence: float = 0.95) -> tuple[float, float, float]:
    """Quantile ``q`` of a sample with its distribution-free (order-statistic) interval.

    Returns
    -------
    (estimate, low, high)
        ``np.quantile`` (linear interpolation) and the interval of
        ``scipy.stats.quantile_test(x, p=q).confidence_interval(confidence)``: the order
        statistics X_(r), X_(s) with r, s from binomial(n, q) so that
        P(X_(r) <= x_q <= X_(s)) >= confidence; an end beyond the sample is NaN.  NaN values
        are ignored; an empty sample gives NaNs.
    """

    if not 0 < q < 1:
        raise InputError("q", q, "in (0, 1)")
    x = np.sort(np.asarray(values, dtype=float))
    return _quantile_sorted(x[np.isfinite(x)], q, confidence)


def _quantile_sorted(x: np.ndarray, q: float, confidence: float) -> tuple[float, float, float]:
    from scipy import stats

    if x.size == 0:
        return math.nan, math.nan, math.nan
    ci = stats.quantile_test(x, p=q).confidence_interval(confidence)
    return float(np.quantile(x, q)), float(ci.low), float(ci.high)


# --------------------------------------------------------------------------- criteria
#: Every check, in report order: :data:`bridgevib.comfort.SWEEP_CHECKS`, the registry's.
CRITERIA: tuple[SweepCheck, ...] = SWEEP_CHECKS


def select_criteria(names: Iterable[str] | None = None) -> tuple[SweepCheck, ...]:
    """Criteria named exactly, or by family, or else by a word of the name (``100`` selects
    the report's limit, ``en1990`` the EN 1990 one), or else by a case-insensitive part of the
    name; all of :data:`CRITERIA` for None."""
    if names is None:
        return CRITERIA
    out: list[SweepCheck] = []
    for nm in names:
        low = str(nm).lower()
        hit = [c for c in CRITERIA if nm in (c.name, c.family)]
        if not hit:  # a word of the name: "100" is the report's limit, not L/1000
            hit = [c for c in CRITERIA if low in re.split(r"[_:\s]+", c.name.lower())]
        if not hit:
            hit = [c for c in CRITERIA if low in c.name.lower()]
        if not hit:
            fams = ", ".join(dict.fromkeys(c.family for c in CRITERIA))
            raise InputError("criterion", nm, f"a criterion name, family or part of a name ({fams})")
        out.extend(c for c in hit if c not in out)
    return tuple(out)


# --------------------------------------------------------------------------- datasets
def compact_column(metric: str, location: str) -> str:
    """Column name of a metric at a location in the compact form: ``metric@location``."""
    if SEPARATOR in location:
        raise InputError("location", location, f"a location name without '{SEPARATOR}'")
    return f"{metric}{SEPARATOR}{location}"


def parse_compact_column(name: str) -> tuple[str, str] | None:
    """``(metric, location)`` of a compact column, None for a per-case column."""
    if SEPARATOR not in name:
        return None
    m, _, loc = name.partition(SEPARATOR)
    return m, loc


#: Where a location is, as the sweep dataset and ``bridgevib run`` say it: its label ("span 2
#: midspan", "beam 1 (left edge girder) at midspan"), x from the bridge's left end (m, ft),
#: x over the bridge's length, and its span (from 1; NaN at a support).
WHERE_COLUMNS = ("location_label", "location_x_m", "location_x_ft", "location_x_over_Lb", "location_span")
#: The label of "anywhere on the bridge".
ANYWHERE_LABEL = "anywhere on the bridge (the worst location of each case)"

_RESULT_PREFIXES = (*RESULT_PREFIXES, "location_")
_PER_LOCATION_EXTRA = {"location", "comfort_band", "exceeds_comfort_limit"}
_NOT_INPUTS = {
    "case_index",
    "case_id",
    "study",
    "engine",
    "status",
    "error_type",
    "error",
    "wall_time_s",
    "kernel_time_s",
    "sample",
    "name",
    "input_form",
}


def _per_location(col: str) -> bool:
    return col in _PER_LOCATION_EXTRA or col.startswith(_RESULT_PREFIXES) or col.endswith("_at_peak")


def compact_from_full(df: pd.DataFrame, metrics: Sequence[str] = COMPACT_METRICS) -> pd.DataFrame:
    """The compact form (one row per case) of a sweep dataset (one row per case and location).

    Keeps the per-case columns (identity, inputs, status) of each case's first row and adds
    ``<metric>@<location>`` for each of ``metrics`` and of :data:`WHERE_COLUMNS` (where the
    location is) the dataset has, locations in the order they appear.
    """
    if "location" not in df:
        raise InputError("df", "no 'location' column", "a sweep dataset (one row per case and location)")
    case_cols = [c for c in df.columns if not _per_location(c)]
    first = df.drop_duplicates("case_id", keep="first")
    out = first[case_cols].reset_index(drop=True)
    codes, uniq = pd.factorize(df["case_id"], sort=False)
    order = {cid: i for i, cid in enumerate(first["case_id"])}
    rows = np.array([order[c] for c in uniq])[codes]
    locs = [x for x in pd.unique(df["location"].dropna())]
    lcodes = pd.Categorical(df["location"], categories=locs).codes
    have = lcodes >= 0
    new = {}
    for m in dict.fromkeys((*metrics, *WHERE_COLUMNS)):
        if m not in df:
            continue
        if m == "location_label":
            mat = np.full((len(out), len(locs)), None, dtype=object)
            mat[rows[have], lcodes[have]] = df[m].astype(object).where(df[m].notna(), None).to_numpy()[have]
        else:
            mat = np.full((len(out), len(locs)), np.nan)
            mat[rows[have], lcodes[have]] = pd.to_numeric(df[m], errors="coerce").to_numpy(dtype=float)[have]
        for j, loc in enumerate(locs):
            new[compact_column(m, loc)] = mat[:, j]
    return pd.concat([out, pd.DataFrame(new)], axis=1)


@dataclass
class CaseTable:
    """A dataset read for assessment, in either form: one row per case.

    Attributes
    ----------
    cases : DataFrame
        One row per case (finished and failed), in case order: identity, status, inputs.
    locations : tuple of str
    values : dict
        Metric -> float array (n_cases, n_locations), NaN where a location lacks the metric
        or the case failed.
    form : {"full", "compact"}
    provenance : dict
        The dataset's metadata.
    span_m : ndarray (n_cases, n_locations)
        Span of each location for the deflection limits, m (NaN: unknown).
    span_note : str
        How the spans were found.
    where : dict
        :data:`WHERE_COLUMNS` name -> array (n_cases, n_locations): where each location is
        (labels as objects, None where unknown; coordinates NaN where unknown), from the
        dataset, else from the bridge its columns describe.
    """

    cases: pd.DataFrame
    locations: tuple[str, ...]
    values: dict[str, np.ndarray]
    form: str
    provenance: dict = field(default_factory=dict)
    span_m: np.ndarray | None = None
    span_note: str = ""
    where: dict = field(default_factory=dict)

    @property
    def ok(self) -> np.ndarray:
        if "status" not in self.cases:
            return np.ones(len(self.cases), dtype=bool)
        return (self.cases["status"] == "ok").to_numpy(dtype=bool)


def _bridge_where(r: pd.Series) -> dict[str, dict]:
    """Where each location of a case's bridge is, from the bridge its columns describe (the
    engine's own ``location_info``); empty where the columns do not say enough."""
    engine = str(r.get("engine", ""))
    try:
        if engine == "continuous":
            from bridgevib.continuous.beam import ContinuousBeam

            beam = ContinuousBeam(
                tuple(_number_list(r["bridge_spans_m"])),
                tuple(int(x) for x in _number_list(r["bridge_panels"])),
                float(r["bridge_EI_N_m2"]),
                float(r["bridge_mass_per_length_kg_m"]),
            )
            return beam.location_info(tuple(_number_list(r.get("output_sections_x_over_Lb"))))
        if engine == "plate":
            from bridgevib.plate.bridge import PlateBridge

            br = PlateBridge(
                float(r["bridge_span_m"]),
                float(r["bridge_width_m"]),
                int(r["bridge_n_girders"]),
                float(r["bridge_slab_D_N_m"]),
                float(r["bridge_slab_mass_kg_m2"]),
                float(r["bridge_EI_interior_N_m2"]),
                float(r["bridge_mass_interior_kg_m"]),
            )
            sec = _number_list(r.get("output_sections_x_over_Lb")) or [0.5]
            return br.location_info(sec[0])
    except (KeyError, TypeError, ValueError, InputError):
        return {}
    return {}


def _where_from_bridges(cases: pd.DataFrame, locs: tuple[str, ...]) -> dict[str, np.ndarray]:
    """:data:`WHERE_COLUMNS` of a dataset that does not hold them (compact rows), from each
    bridge's own description of its locations (one bridge per ``bridge_name`` and engine);
    locations that move with the vehicle ("axle 1", "wheel 2") are said to."""
    n = len(cases)
    out = {
        m: np.full(
            (n, len(locs)), None if m == "location_label" else np.nan, dtype=object if m == "location_label" else float
        )
        for m in WHERE_COLUMNS
    }
    keys = [c for c in ("engine", "bridge_name") if c in cases]
    if not keys or not n:
        return out
    k = cases[keys].astype(str).agg("|".join, axis=1)
    for _, rows in k.groupby(k, sort=False).groups.items():
        rows = np.asarray([cases.index.get_loc(i) for i in rows])
        info = _bridge_where(cases.iloc[rows[0]])
        for j, loc in enumerate(locs):
            w = info.get(loc)
            if w is None and loc.split(" ")[0] in ("axle", "wheel"):
                w = {"location_label": f"{loc} (moves with the vehicle)"}
            if not w:
                continue
            for m in WHERE_COLUMNS:
                v = w.get(m)
                if m == "location_x_ft" and w.get("location_x_m") is not None:
                    v = w["location_x_m"] / FT
                if v is not None:
                    out[m][rows, j] = v
    return out


def _where(table: CaseTable, idx: np.ndarray, j: int) -> dict[str, Any]:
    """Where location ``j`` is over the cases ``idx``: its label and coordinates when they
    share one (labels that differ are joined with " / "; coordinates that differ are NaN)."""
    out: dict[str, Any] = {}
    for m in WHERE_COLUMNS:
        mat = table.where.get(m)
        if m == "location_x_ft" and mat is None and "location_x_m" in table.where:
            mat = table.where["location_x_m"] / FT
        if mat is None:
            out[m] = None if m == "location_label" else math.nan
            continue
        v = mat[idx, j]
        if m == "location_label":
            u = list(dict.fromkeys(x for x in v if isinstance(x, str) and x))
            out[m] = " / ".join(u) if u else None
        else:
            v = np.asarray(v, dtype=float)
            v = v[np.isfinite(v)]
            out[m] = float(v[0]) if v.size and np.all(v == v[0]) else math.nan
    return out


def _where_anywhere() -> dict[str, Any]:
    return {m: ANYWHERE_LABEL if m == "location_label" else math.nan for m in WHERE_COLUMNS}


def _read(results) -> tuple[pd.DataFrame, dict]:
    if isinstance(results, pd.DataFrame):
        return results, dict(results.attrs.get("provenance", {}))
    p = Path(results)
    if p.is_dir():
        from bridgevib.io import DamagedFileError

        from .storage import load

        try:
            df = load(p)
        except DamagedFileError:
            raise  # the machine's fault, not bad input: it names the file and how to rebuild it (exit 3)
        except Exception as e:  # noqa: BLE001
            raise InputError("RESULTS", str(results), f"a sweep output folder with results ({e})") from None
        return df, dict(df.attrs.get("provenance", {}))
    if not p.is_file():
        raise InputError("RESULTS", str(results), "a sweep output folder or a Parquet file of results")
    from bridgevib.io import DIGEST_KEY, DamagedFileError, read_metadata, read_parquet

    try:
        return read_parquet(p), read_metadata(p)  # verified: a damaged byte is an error
    except Exception as e:  # noqa: BLE001
        error = e
    # a file of one's own making (pandas' to_parquet of a filtered sweep, say) carries neither
    # bridgevib's metadata nor its checksums: read as it is; one of ours that fails is damaged
    ours = False
    try:
        import pyarrow.parquet as pq

        keys = pq.read_metadata(p).metadata or {}
        if b"bridgevib" not in keys and DIGEST_KEY not in keys:
            return pd.read_parquet(p), {}
        ours = True
    except Exception:  # noqa: BLE001
        with contextlib.suppress(OSError), open(p, "rb") as fh:
            ours = fh.read(4) == b"PAR1"  # a Parquet file whose footer is damaged
    if ours and isinstance(error, DamagedFileError):
        from .storage import rebuild_hint

        raise DamagedFileError(p, error.reason, rebuild_hint(p.parent)) from None
    raise InputError("RESULTS", str(results), f"a readable Parquet file ({error})") from None


def _spans_of(cases: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """(shortest span m, number of spans) of each case, NaN / 0 where unknown."""
    n = len(cases)
    short = np.full(n, np.nan)
    count = np.zeros(n, dtype=int)
    if "bridge_spans_m" in cases:
        for i, v in enumerate(cases["bridge_spans_m"].tolist()):
            vals = _number_list(v)
            if vals:
                short[i], count[i] = min(vals), len(vals)
    for col, f in (("bridge_span_m", 1.0), ("bridge_span_ft", FT)):
        if col in cases:
            x = pd.to_numeric(cases[col], errors="coerce").to_numpy(dtype=float) * f
            use = np.isnan(short) & np.isfinite(x)
            short[use], count[use] = x[use], 1
    return short, count


def _number_list(v: Any) -> list[float]:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return []
    if isinstance(v, (int, float)):
        return [float(v)]
    if isinstance(v, (list, tuple, np.ndarray)):
        return [float(x) for x in v]
    s = str(v).strip()
    try:
        j = json.loads(s)
        return _number_list(j) if isinstance(j, (list, int, float)) else []
    except ValueError:
        pass
    try:
        return [float(x) for x in s.split(",") if x.strip()]
    except ValueError:
        return []


def _span_of_location(cases: pd.DataFrame, where: dict) -> np.ndarray | None:
    """The length (m) of the span each location is in, from its ``location_span`` and the
    bridge's ``bridge_spans_m``; None where the dataset says neither for a bridge of several
    spans."""
    num = where.get("location_span")
    if num is None or "bridge_spans_m" not in cases or not np.isfinite(num.astype(float)).any():
        return None
    out = np.full(num.shape, np.nan)
    for i, v in enumerate(cases["bridge_spans_m"].tolist()):
        spans = _number_list(v)
        if len(spans) < 2:
            continue
        k = num[i].astype(float)
        ok = np.isfinite(k) & (k >= 1) & (k <= len(spans))
        out[i, ok] = np.asarray(spans)[k[ok].astype(int) - 1]
    return out if np.isfinite(out).any() else None


def load_cases(results, metrics: Sequence[str] | None = None) -> CaseTable:
    """Read a sweep's results in either form (see the module docstring) for assessment.

    Parameters
    ----------
    results : str, Path or DataFrame
        A sweep output folder, a Parquet file, or the DataFrame itself.
    metrics : sequence of str, optional
        Metrics to read (default :data:`COMPACT_METRICS`; the ones absent are skipped).
    """
    metrics = tuple(metrics or COMPACT_METRICS)
    df, prov = _read(results)
    if "location" in df.columns:
        form = "full"
        comp = compact_from_full(df, metrics + ("location_span_m",) + WHERE_COLUMNS)
    elif any(SEPARATOR in c for c in df.columns):
        form, comp = "compact", df
    else:
        raise InputError(
            "RESULTS",
            f"columns {list(df.columns)[:8]}...",
            f"a sweep dataset (a 'location' column) or its compact form ('<metric>{SEPARATOR}<location>' columns)",
        )
    if "case_id" not in comp:
        raise InputError("RESULTS", "no 'case_id' column", "a sweep dataset")
    parsed = {c: parse_compact_column(c) for c in comp.columns}
    locs: list[str] = []
    for pm in parsed.values():
        if pm and pm[1] not in locs and pm[0] in metrics + ("location_span_m",):
            locs.append(pm[1])
    cases = comp[[c for c, pm in parsed.items() if pm is None]].reset_index(drop=True)
    if "case_index" in cases:
        order = np.argsort(cases["case_index"].to_numpy(), kind="stable")
    else:
        order = np.arange(len(cases))
    cases = cases.iloc[order].reset_index(drop=True)
    ok = (cases["status"] == "ok").to_numpy(dtype=bool) if "status" in cases else np.ones(len(cases), bool)
    values: dict[str, np.ndarray] = {}
    span = None
    for m in metrics + ("location_span_m",):
        cols = {pm[1]: c for c, pm in parsed.items() if pm and pm[0] == m}
        if not cols:
            continue
        mat = np.full((len(cases), len(locs)), np.nan)
        for j, loc in enumerate(locs):
            if loc in cols:
                mat[:, j] = pd.to_numeric(comp[cols[loc]], errors="coerce").to_numpy(dtype=float)[order]
        if m == "location_span_m":
            span = mat
            continue
        mat[~ok] = np.nan
        values[m] = mat
    where = {}
    for m in WHERE_COLUMNS:
        cols = {pm[1]: c for c, pm in parsed.items() if pm and pm[0] == m}
        if not cols:
            continue
        text = m == "location_label"
        mat = np.full((len(cases), len(locs)), None if text else np.nan, dtype=object if text else float)
        for j, loc in enumerate(locs):
            if loc in cols:
                col = comp[cols[loc]]
                v = col.astype(object).where(col.notna(), None) if text else pd.to_numeric(col, errors="coerce")
                mat[:, j] = v.to_numpy()[order]
        where[m] = mat
    if "location_label" not in where:  # what the dataset does not say, from the bridges
        where = {**_where_from_bridges(cases, tuple(locs)), **where}
    short, count = _spans_of(cases)
    of_loc = _span_of_location(cases, where)
    if span is not None and np.isfinite(span).any():
        note = "the span of each location (the dataset's location_span_m)"
        fill = np.isnan(span)
        span = np.where(fill, short[:, None], span)
    elif of_loc is not None:
        note = (
            "the span each location is in (location_span of the bridge's spans); at a support, or where that is "
            "not known, the bridge's shortest span (the strictest limit)"
        )
        span = np.where(np.isnan(of_loc), short[:, None], of_loc)
    else:
        span = np.repeat(short[:, None], len(locs), axis=1)
        multi = count > 1
        if multi.any():
            note = (
                "the bridge's shortest span where it has several (the dataset does not say which span a location "
                "is in; the shortest gives the strictest limit)"
            )
        else:
            note = "the bridge's span"
    return CaseTable(cases, tuple(locs), values, form, prov, span, note, where)


# --------------------------------------------------------------------------- assessment
def _groups(cases: pd.DataFrame, by: Sequence[str] | None) -> tuple[list[str], list[tuple[str, np.ndarray, dict]]]:
    if by is None:
        by = ["bridge_name"] if "bridge_name" in cases else []
    by = list(by)
    for c in by:
        if c not in cases:
            avail = ", ".join(c for c in cases.columns)
            raise InputError("by", c, f"a per-case column of the dataset ({avail})")
    if not by:
        return by, [("all", np.arange(len(cases)), {})]
    out = []
    keys = cases[by].astype(object).where(cases[by].notna(), None)
    for vals, idx in keys.groupby(by, sort=False, dropna=False).indices.items():
        vals = vals if isinstance(vals, tuple) else (vals,)
        label = ", ".join(str(v) for v in vals)
        out.append((label, np.sort(idx), dict(zip(by, vals, strict=True))))
    return by, out


def _utilisation(table: CaseTable, c: SweepCheck) -> np.ndarray | None:
    """|value| / limit per case and location (exceedance criteria), NaN where missing."""
    v = table.values.get(c.metric)
    if v is None:
        return None
    a = np.abs(v)
    lim = table.span_m / c.span_divisor if c.span_divisor is not None else c.threshold
    with np.errstate(invalid="ignore", divide="ignore"):
        return a / lim


def _exceeds(u: np.ndarray) -> np.ndarray:
    """Whether a utilisation |value| / limit exceeds 1, by :func:`bridgevib.comfort.exceeds_limit`."""
    return exceeds_limit(u, 1.0)


def _band_index(a: np.ndarray, c: SweepCheck) -> np.ndarray:
    """Index of each finite |a| in the ordered bands of ``c``'s family by
    :mod:`bridgevib.comfort`'s band rule (Table 1.1); -1 where not finite."""
    labels = [lab for lab, _, _ in wright_walker_edges("transient", "m_s2")]
    out = np.full(a.shape, -1, dtype=int)
    fin = np.isfinite(a)
    if fin.any():
        lab = wright_walker_bands(a[fin], "transient", "m_s2")
        out[fin] = [labels.index(x) for x in lab]
    return out


def _band_hits(a: np.ndarray, c: SweepCheck, idx: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """(in the band, at or above the band's lower edge) of each |a| (finite).

    Table 1.1's bands by :mod:`bridgevib.comfort`'s rule (``idx`` their index, from
    :func:`_band_index`); other bands (ISO 2631 Annex C, overlapping) lower edge inclusive,
    upper exclusive."""
    if c.family == "wright_walker_transient":
        j = [lab for lab, _, _ in wright_walker_edges("transient", "m_s2")].index(c.band)
        return idx == j, idx >= j
    return (a >= c.lower) & (a < c.upper), a >= c.lower


def _worst(mat: np.ndarray) -> np.ndarray:
    """Worst (largest) finite value of each row; NaN where none."""
    with np.errstate(invalid="ignore"):
        has = np.isfinite(mat).any(axis=1)
        out = np.full(mat.shape[0], np.nan)
        if has.any():
            out[has] = np.nanmax(mat[has], axis=1)
    return out


def _sample_order(cases: pd.DataFrame, idx: np.ndarray) -> np.ndarray:
    if "sample" in cases:
        s = pd.to_numeric(cases["sample"].iloc[idx], errors="coerce").to_numpy(dtype=float)
        return idx[np.argsort(s, kind="stable")]
    return idx


@dataclass
class SweepAssessment:
    """What :func:`assess_sweep` found.

    Attributes
    ----------
    probabilities : DataFrame
        One record per group, location (and ``"anywhere"``) and criterion: ``group``,
        ``location``, ``criterion``, ``family``, ``kind``, ``metric``, ``threshold``,
        ``unit``, ``n``, ``exceedances``, ``p``, ``ci_low``, ``ci_high``, ``interval``,
        ``n_failed``, ``note``, and the ``by`` columns.
    quantiles : DataFrame
        ``group``, ``location``, ``metric``, ``unit``, ``q``, ``value``, ``ci_low``,
        ``ci_high``, ``n`` (magnitudes).
    correlations : DataFrame
        ``group``, ``input``, ``n``, ``spearman_rho``, ``p_value`` (rank correlation of each
        random input with the worst peak |acceleration| of each case).
    quartiles : DataFrame
        ``group``, ``input``, ``criterion``, ``bin``, ``bin_low``, ``bin_high``, ``n``,
        ``exceedances``, ``p``, ``ci_low``, ``ci_high``: the exceedance probability within
        each quartile of each input (each value, for inputs with at most 4 values).
    convergence : DataFrame
        ``group``, ``criterion``, ``n``, ``exceedances``, ``p``, ``ci_low``, ``ci_high``: the
        estimate anywhere on the bridge after the first n cases (in sample order).
    sensitivity : DataFrame
        ``group``, ``input``, ``output`` (the worst peak |acceleration| of each case, or the
        indicator of exceeding a limit, ``P(<criterion>)``), ``S1``, ``S1_ci_low``,
        ``S1_ci_high`` (first-order Sobol' index, :func:`first_order_index`), ``n``,
        ``n_bins``, ``categorical``, ``rank`` (by S1 of the peak, 1 = the largest): every input
        that varies in the group, categorical ones included, nuisance inputs (seeds) left out
        unless named.
    table : CaseTable
    by : list of str
    inputs : list of str
        The random inputs of the sensitivity study.
    notes : list of str
    """

    probabilities: pd.DataFrame
    quantiles: pd.DataFrame
    correlations: pd.DataFrame
    quartiles: pd.DataFrame
    convergence: pd.DataFrame
    table: CaseTable
    by: list[str]
    inputs: list[str]
    criteria: tuple[SweepCheck, ...]
    interval: str = "wilson"
    notes: list[str] = field(default_factory=list)
    sensitivity: pd.DataFrame = field(default_factory=pd.DataFrame)

    def records(self) -> list[dict]:
        """The probability records as JSON-ready dicts (NaN -> None)."""
        return _json_records(self.probabilities)

    def exceedance_counts(self) -> list[tuple[int, int]]:
        """(exceedances, n) of every exceedance record, for :func:`sweeps.sampling.next_total`."""
        d = self.probabilities[self.probabilities["kind"] == "exceedance"]
        return [(int(k), int(n)) for k, n in zip(d["exceedances"], d["n"], strict=True)]


def _json_records(df: pd.DataFrame) -> list[dict]:
    out = []
    for r in df.to_dict("records"):
        rr = {}
        for k, v in r.items():
            if isinstance(v, (np.integer,)):
                v = int(v)
            elif isinstance(v, (np.floating, float)):
                v = None if not math.isfinite(float(v)) else float(v)
            elif isinstance(v, np.bool_):
                v = bool(v)
            elif v is pd.NA:
                v = None
            rr[k] = v
        out.append(rr)
    return out


def _random_inputs(table: CaseTable, inputs: Sequence[str] | None) -> list[str]:
    cases = table.cases
    if inputs is not None:
        for c in inputs:
            if c not in cases:
                raise InputError("inputs", c, "a per-case column of the dataset")
        return list(inputs)
    rnd = table.provenance.get("random") if isinstance(table.provenance, dict) else None
    if isinstance(rnd, dict) and isinstance(rnd.get("axes"), (dict, list)):
        out = []
        for path in rnd["axes"]:
            c = str(path).replace(".", "_")
            c = c if c in cases else (f"input_{c}" if f"input_{c}" in cases else None)
            if c:
                out.append(c)
        if out:
            return out
    out, ranks = [], []
    ok = table.ok
    for c in cases.columns:
        if c in _NOT_INPUTS or _per_location(c):
            continue
        s = cases[c][ok]
        if s.nunique(dropna=True) < 2:
            continue
        r = s.rank(method="average").to_numpy(dtype=float)
        if any(np.array_equal(r, q) or np.array_equal(r, len(r) + 1 - q) for q in ranks):
            continue  # the same input in another unit (vehicle_speed_mph, vehicle_speed_m_s)
        ranks.append(r)
        out.append(c)
    return out


def assess_sweep(
    results,
    by: Sequence[str] | None = None,
    criteria: Iterable[str] | None = None,
    inputs: Sequence[str] | None = None,
    quantiles: Sequence[float] = QUANTILES,
    interval: str = "wilson",
    confidence: float = 0.95,
) -> SweepAssessment:
    """Probabilities of exceeding the comfort criteria, quantiles and sensitivity of a sweep.

    Parameters
    ----------
    results : str, Path, DataFrame or CaseTable
        A sweep output folder or Parquet file (either form), or what :func:`load_cases` read.
    by : sequence of str, optional
        Per-case columns that group the cases (default ``["bridge_name"]`` where the dataset
        has it, else one group ``"all"``).
    criteria : iterable of str, optional
        Names, families or parts of names (:func:`select_criteria`); default every criterion
        whose metric the dataset has.  A named criterion whose metric is missing is refused.
    inputs : sequence of str, optional
        Random inputs of the sensitivity study (default: the ``[random]`` axes of the
        dataset's metadata, else every input column that varies, one column per input).
    quantiles : sequence of float
        Levels of the quantiles, default 0.5, 0.9, 0.95, 0.99.
    interval : {"wilson", "clopper-pearson"}
    confidence : float, default 0.95

    Returns
    -------
    SweepAssessment
    """
    table = results if isinstance(results, CaseTable) else load_cases(results)
    explicit = criteria is not None
    crit = select_criteria(criteria)
    if explicit:
        for c in crit:
            if c.metric not in table.values:
                raise InputError(
                    "criterion",
                    c.name,
                    f"a criterion whose metric the dataset has ({c.metric} is not in it; it has "
                    f"{', '.join(table.values) or 'none'})",
                )
    crit = tuple(c for c in crit if c.metric in table.values)
    if not crit:
        raise InputError("RESULTS", "no comfort metric", "a dataset with peak accelerations or deflections")
    for q in quantiles:
        if not 0 < q < 1:
            raise InputError("quantiles", q, "levels in (0, 1)")
    by, groups = _groups(table.cases, by)
    ok = table.ok
    if not ok.any():
        raise InputError("RESULTS", "no finished case", "a dataset with at least one case of status 'ok'")
    locs = list(table.locations)
    prob_rows, q_rows, conv_rows = [], [], []
    notes = []
    if "aashto" in " ".join(c.name for c in crit):
        notes.append(f"AASHTO deflection limits: L is {table.span_note}.")
    util = {c.name: _utilisation(table, c) for c in crit if c.kind == "exceedance"}
    for label, idx, keys in groups:
        n_failed = int((~ok[idx]).sum())
        band_cache: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        where = [_where(table, idx, j) for j in range(len(locs))] + [_where_anywhere()]
        for c in crit:
            note = table.span_note if c.span_divisor is not None else ""
            if c.kind == "exceedance":
                mat = util[c.name][idx]
                x_all = np.column_stack([mat, _worst(mat)])
            else:
                if c.metric not in band_cache:
                    mat = np.abs(table.values[c.metric][idx])
                    x_all = np.column_stack([mat, _worst(mat)])
                    band_cache[c.metric] = (x_all, _band_index(x_all, c))
                x_all, bidx = band_cache[c.metric]
            for j, loc in enumerate([*locs, ANYWHERE]):
                x = x_all[:, j]
                fin = np.isfinite(x)
                n = int(fin.sum())
                if n == 0:
                    continue
                rec = {
                    "group": label,
                    **keys,
                    "location": loc,
                    **where[j],
                    "criterion": c.name,
                    "family": c.family,
                    "kind": c.kind,
                    "metric": c.metric,
                    "threshold": c.threshold if c.kind == "exceedance" else math.nan,
                    "band_low": c.lower,
                    "band_high": c.upper,
                    "unit": "L/n" if c.span_divisor else METRIC_UNITS.get(c.metric, ""),
                    "n": n,
                    **_NO_LIMIT,
                    **_NO_BAND,
                    "interval": interval,
                    "n_failed": n_failed,
                    "note": note,
                }
                if c.kind == "exceedance":
                    k = int(_exceeds(x[fin]).sum())
                    lo, hi = binomial_interval(k, n, confidence, interval)
                    rec.update({"exceedances": k, "p": k / n, "ci_low": lo, "ci_high": hi})
                else:
                    inside, above = _band_hits(x[fin], c, bidx[fin, j])
                    k_in, k_up = int(inside.sum()), int(above.sum())
                    lo, hi = binomial_interval(k_in, n, confidence, interval)
                    lo2, hi2 = binomial_interval(k_up, n, confidence, interval)
                    rec.update(
                        {
                            "in_band": k_in,
                            "p_in_band": k_in / n,
                            "p_in_band_ci_low": lo,
                            "p_in_band_ci_high": hi,
                            "at_or_above": k_up,
                            "p_at_or_above": k_up / n,
                            "p_at_or_above_ci_low": lo2,
                            "p_at_or_above_ci_high": hi2,
                        }
                    )
                prob_rows.append(rec)
            if c.kind == "exceedance":
                order = _sample_order(table.cases, idx)
                w = _worst(util[c.name][order])
                w = w[np.isfinite(w)]
                if w.size:
                    cum = np.cumsum(_exceeds(w))
                    ns = np.unique(np.geomspace(1, w.size, num=min(w.size, 60)).astype(int))
                    ks = cum[ns - 1]
                    lo, hi = binomial_interval(ks, ns, confidence, interval)
                    for nn, kk, a, b in zip(ns, ks, np.atleast_1d(lo), np.atleast_1d(hi), strict=True):
                        conv_rows.append(
                            {
                                "group": label,
                                "criterion": c.name,
                                "n": int(nn),
                                "exceedances": int(kk),
                                "p": kk / nn,
                                "ci_low": float(a),
                                "ci_high": float(b),
                            }
                        )
        for m in COMPACT_METRICS:
            if m not in table.values:
                continue
            mat = np.abs(table.values[m][idx])
            worst = _worst(mat)
            for j, loc in enumerate([*locs, ANYWHERE]):
                x = worst if loc == ANYWHERE else mat[:, j]
                x = x[np.isfinite(x)]
                if not x.size:
                    continue
                x = np.sort(x)
                for q in quantiles:
                    est, lo, hi = _quantile_sorted(x, q, confidence)
                    q_rows.append(
                        {
                            "group": label,
                            "location": loc,
                            "metric": m,
                            "unit": METRIC_UNITS[m],
                            "q": q,
                            "value": est,
                            "ci_low": lo,
                            "ci_high": hi,
                            "n": int(x.size),
                        }
                    )
    if ok.any() and (~ok).any():
        notes.append(
            f"{int((~ok).sum())} failed case(s) are not counted in n; if failures depend on the inputs, "
            "the probabilities are biased."
        )
    ins = _random_inputs(table, inputs)
    cor, quart, sens, left_out = _sensitivity(table, groups, ins, crit, confidence, interval, inputs is not None)
    if left_out:
        names = sorted({x for v in left_out.values() for x in v})
        notes.append(
            f"Left out of the sensitivity ranking as nuisance inputs (a seed or a draw index: its value "
            f"means nothing of its own): {', '.join(names)}; name them in inputs to rank them."
        )
    f1 = _frequency_note(table, groups)
    if f1 and any(c.name.startswith("en1990") for c in crit):
        notes.append(f1)
    return SweepAssessment(
        _probability_frame(prob_rows),
        pd.DataFrame(q_rows),
        cor,
        quart,
        pd.DataFrame(conv_rows),
        table,
        by,
        ins,
        crit,
        interval,
        notes,
        sens,
    )


#: Columns of a limit's record, missing (NA) in a band's.
_NO_LIMIT = {"exceedances": pd.NA, "p": math.nan, "ci_low": math.nan, "ci_high": math.nan}
#: Columns of a band's record, missing (NA) in a limit's.
_NO_BAND = {
    "in_band": pd.NA,
    "p_in_band": math.nan,
    "p_in_band_ci_low": math.nan,
    "p_in_band_ci_high": math.nan,
    "at_or_above": pd.NA,
    "p_at_or_above": math.nan,
    "p_at_or_above_ci_low": math.nan,
    "p_at_or_above_ci_high": math.nan,
}


def _probability_frame(rows: list[dict]) -> pd.DataFrame:
    df = pd.DataFrame(rows)
    for c in ("exceedances", "in_band", "at_or_above"):
        if c in df:
            df[c] = df[c].astype("Int64")
    return df


def _frequency_note(table: CaseTable, groups) -> str:
    parts = []
    for label, idx, _ in groups:
        for col in ("bridge_fundamental_frequency_hz", "bridge_beam_frequency_Hz"):
            if col not in table.cases:
                continue
            f = pd.to_numeric(table.cases[col].iloc[idx], errors="coerce").to_numpy(dtype=float)
            f = f[np.isfinite(f)]
            if f.size:
                below = float(np.mean(f < EN1990_FREQUENCY_CHECK_HZ))
                rng = f"{f.min():.3g} Hz" if f.min() == f.max() else f"{f.min():.3g} to {f.max():.3g} Hz"
                parts.append(f"{label}: f1 = {rng} ({col}), below {EN1990_FREQUENCY_CHECK_HZ:g} Hz in {below:.0%}")
                break
    if not parts:
        return ""
    return (
        f"EN 1990 A2 requires its 0.7 m/s^2 check where f1 < {EN1990_FREQUENCY_CHECK_HZ:g} Hz; "
        + "; ".join(parts)
        + "."
    )


def _sensitivity(table, groups, inputs, crit, confidence, interval, named=False):
    from scipy import stats

    cor_rows, q_rows, s_rows, left_out = [], [], [], {}
    if _PEAK not in table.values or not inputs:
        return pd.DataFrame(cor_rows), pd.DataFrame(q_rows), pd.DataFrame(s_rows), left_out
    peak = _worst(np.abs(table.values[_PEAK]))
    main = [c for c in crit if c.kind == "exceedance" and c.metric == _PEAK]
    for label, idx, _ in groups:
        y = peak[idx]
        fin = np.isfinite(y)
        cg = table.cases.iloc[idx][fin]
        ins, nuis = group_inputs(cg, inputs, named)
        if nuis:
            left_out[label] = nuis
        yy = y[fin]
        for inp in ins:
            s = cg[inp]
            numeric = pd.api.types.is_numeric_dtype(s) and not pd.api.types.is_bool_dtype(s)
            nun = s.nunique(dropna=True)
            si = first_order_index(s, yy, categorical=None if numeric else True)
            rec = {"group": label, "input": inp, "output": "worst peak |acceleration|", **si}
            s_rows.append(rec)
            for c in main:
                ind = _exceeds(yy / c.threshold).astype(float)
                s_rows.append({**rec, "output": f"P({c.name})", **first_order_index(s, ind, si["categorical"])})
            if numeric:
                x = s.to_numpy(dtype=float)
                good = np.isfinite(x)
                if good.sum() >= 3:
                    res = stats.spearmanr(x[good], yy[good])
                    rho, pv = float(res.statistic), float(res.pvalue)
                else:  # pragma: no cover - too few cases
                    rho = pv = math.nan
                cor_rows.append(
                    {"group": label, "input": inp, "n": int(good.sum()), "spearman_rho": rho, "p_value": pv}
                )
            if numeric and nun > 4:
                bins = pd.qcut(s.to_numpy(dtype=float), 4, duplicates="drop")
                cats = bins.categories
                codes = bins.codes
                labels = [(f"Q{i + 1} {iv}", float(iv.left), float(iv.right)) for i, iv in enumerate(cats)]
            else:
                vals = list(pd.unique(s.dropna()))
                with contextlib.suppress(TypeError):
                    vals = sorted(vals)
                lookup = {v: i for i, v in enumerate(vals)}
                codes = np.array([lookup.get(v, -1) for v in s.tolist()])
                labels = [(str(v), math.nan, math.nan) for v in vals]
            for c in main:
                lim = c.threshold
                for b, (lab, lo_b, hi_b) in enumerate(labels):
                    sel = codes == b
                    n = int(sel.sum())
                    if not n:
                        continue
                    k = int(_exceeds(yy[sel] / lim).sum())
                    lo, hi = binomial_interval(k, n, confidence, interval)
                    q_rows.append(
                        {
                            "group": label,
                            "input": inp,
                            "criterion": c.name,
                            "bin": lab,
                            "bin_low": lo_b,
                            "bin_high": hi_b,
                            "n": n,
                            "exceedances": k,
                            "p": k / n,
                            "ci_low": lo,
                            "ci_high": hi,
                        }
                    )
    sens = pd.DataFrame(s_rows)
    if len(sens):
        first = sens[sens["output"] == "worst peak |acceleration|"]
        rank = first.groupby("group")["S1"].rank(ascending=False, method="first", na_option="bottom").astype(int)
        rank = dict(zip(zip(first["group"], first["input"], strict=True), rank, strict=True))
        sens["rank"] = [rank[(g, i)] for g, i in zip(sens["group"], sens["input"], strict=True)]
        sens = sens.sort_values(["group", "rank", "input"], kind="stable").reset_index(drop=True)
    return pd.DataFrame(cor_rows), pd.DataFrame(q_rows), sens, left_out


def exceedance_counts(results, by: Sequence[str] | None = None, criteria: Iterable[str] | None = None):
    """(exceedances, n) of every exceedance probability of a dataset (each group, location,
    anywhere and exceedance criterion), the input of :func:`sweeps.sampling.next_total`."""
    return assess_sweep(results, by=by, criteria=criteria, inputs=[], quantiles=()).exceedance_counts()


# --------------------------------------------------------------------------- figures and page
def _safe(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(s)).strip("_") or "all"


def _fig_peaks(plt, a: SweepAssessment, label: str, idx: np.ndarray):
    from bridgevib.plotting import plot_peak_histogram

    return plot_peak_histogram(_worst(np.abs(a.table.values[_PEAK][idx])) / IN, title=label)


def _fig_convergence(plt, a: SweepAssessment, label: str):
    d = a.convergence[a.convergence["group"] == label] if len(a.convergence) else a.convergence
    names = list(dict.fromkeys(d["criterion"])) if len(d) else []
    if not names:
        return None
    fig, axes = plt.subplots(
        len(names), 1, figsize=(7, 1.9 * len(names) + 0.6), sharex=True, squeeze=False, layout="constrained"
    )
    for ax, nm in zip(axes[:, 0], names, strict=True):
        e = d[d["criterion"] == nm]
        ax.fill_between(e["n"], e["ci_low"], e["ci_high"], color="C0", alpha=0.25, lw=0, label="95 % interval")
        ax.plot(e["n"], e["p"], color="C0", lw=1.2, label="estimate")
        ax.set_ylabel("P", fontsize=8)
        ax.set_title(nm, fontsize=8)
        ax.set_xscale("log")
        ax.tick_params(labelsize=7)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=2, fontsize=7, frameon=False)
    axes[-1, 0].set_xlabel("cases n (in sample order)")
    fig.suptitle(f"{label}: convergence of the exceedance probabilities, anywhere on the bridge", fontsize=9)
    return fig


def _fig_sensitivity(plt, a: SweepAssessment, label: str):
    """The inputs ranked by their first-order Sobol' index (of the worst peak and of the
    exceedance indicator, with bootstrap intervals), and, as small multiples in rank order,
    each input's effect on the exceedance probability (quartiles or values, 95 % intervals)."""
    se = a.sensitivity[a.sensitivity["group"] == label] if len(a.sensitivity) else a.sensitivity
    if not len(se):
        return None
    peak = se[se["output"] == "worst peak |acceleration|"].sort_values("rank", kind="stable")
    crit = next((o for o in se["output"] if o != "worst peak |acceleration|"), None)
    ind = se[se["output"] == crit].set_index("input") if crit else None
    qt = a.quartiles[(a.quartiles["group"] == label)] if len(a.quartiles) else a.quartiles
    qcrit = crit[2:-1] if crit else None
    k = len(peak)
    ncol = min(4, k)
    nrow = math.ceil(k / ncol)
    fig = plt.figure(figsize=(10, 0.32 * k + 1.6 + 2.1 * nrow), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[0.32 * k + 1.6, 2.1 * nrow])
    ax = top.subplots()
    names = [f"{r['input']}{' (categorical)' if r['categorical'] else ''}" for _, r in peak.iterrows()]
    yv = np.arange(k)[::-1]
    s1 = peak["S1"].to_numpy(dtype=float)
    err = np.vstack([s1 - peak["S1_ci_low"].to_numpy(dtype=float), peak["S1_ci_high"].to_numpy(dtype=float) - s1])
    ax.barh(yv + 0.18, s1, height=0.36, color="C0", label="S1 of the worst peak |acceleration|")
    ax.errorbar(s1, yv + 0.18, xerr=np.clip(err, 0, None), fmt="none", ecolor="0.2", lw=0.8, capsize=2)
    if ind is not None:
        s2 = ind.reindex(peak["input"])
        v = s2["S1"].to_numpy(dtype=float)
        e2 = np.vstack([v - s2["S1_ci_low"].to_numpy(dtype=float), s2["S1_ci_high"].to_numpy(dtype=float) - v])
        ax.barh(yv - 0.18, v, height=0.36, color="C3", label=f"S1 of the indicator of {qcrit}")
        ax.errorbar(v, yv - 0.18, xerr=np.clip(e2, 0, None), fmt="none", ecolor="0.2", lw=0.8, capsize=2)
    ax.set_yticks(yv, names, fontsize=7)
    ax.set_xlim(min(0.0, np.nanmin(peak["S1_ci_low"].to_numpy(dtype=float), initial=0.0)), 1.0)
    ax.axvline(0, color="0.3", lw=0.8)
    ax.set_xlabel("first-order Sobol' index S1 (share of the variance explained by the input alone; 95 % bootstrap)")
    ax.tick_params(axis="x", labelsize=7)
    top.legend(loc="outside lower center", ncols=2, fontsize=7, frameon=False)
    ax.set_title(f"{label}: what drives the peak, every input ranked", fontsize=9)
    axes = np.atleast_1d(bottom.subplots(nrow, ncol, sharey=True, squeeze=False)).ravel()
    for axi, (_, r) in zip(axes, peak.iterrows(), strict=False):
        q = qt[(qt["input"] == r["input"]) & (qt["criterion"] == qcrit)] if len(qt) else qt
        if len(q):
            x = np.arange(len(q))
            yerr = np.vstack([q["p"] - q["ci_low"], q["ci_high"] - q["p"]])
            axi.errorbar(x, q["p"], yerr=np.clip(yerr, 0, None), marker="o", ms=3, capsize=2, lw=1, color="C3")
            ticks = [b.split(" ", 1)[0] if str(b).startswith("Q") else str(b) for b in q["bin"]]
            axi.set_xticks(x, ticks, fontsize=6, rotation=30 if max(len(t) for t in ticks) > 4 else 0)
            axi.set_xlim(-0.5, len(q) - 0.5)
        axi.set_ylim(0, 1)
        axi.set_title(f"{int(r['rank'])}. {r['input']}", fontsize=7)
        axi.tick_params(axis="y", labelsize=6)
    for axi in axes[k:]:
        axi.set_visible(False)
    for axi in axes[::ncol]:
        axi.set_ylabel(f"P({qcrit})" if qcrit else "P", fontsize=6)
    bottom.suptitle(
        "effect of each input on the exceedance probability (quartiles Q1-Q4, or each value; 95 % intervals)",
        fontsize=8,
    )
    return fig


def format_p(x: Any) -> str:
    """A probability or an interval's end as both the terminal and the page print it: 4 decimals
    (empty where there is none)."""
    if x is None or x is pd.NA or not np.isfinite(float(x)):
        return ""
    return f"{float(x):.4f}"


_fmt_p = format_p


def format_value(x: Any) -> str:
    """A physical value (a quantile and its interval's ends) as the page prints it: 4
    significant figures (empty where there is none)."""
    if x is None or x is pd.NA or not np.isfinite(float(x)):
        return ""
    return f"{float(x):.4g}"


#: What the page and the terminal say where they print overlapping bands.
OVERLAP_NOTE = (
    "ISO 2631-1 Annex C's ranges overlap ("
    + ", ".join(
        f"{lo:g}-{hi:g}"
        for (_, hi, _), (lo, _, _) in zip(ISO2631_COMFORT_REACTIONS, ISO2631_COMFORT_REACTIONS[1:], strict=False)
        if lo < hi
    )
    + " m/s^2 lie in two ranges): a crossing there is counted in both, so in_band adds up to more than n "
    "over the ranges; at_or_above (a_w at or above the range's lower edge) does not depend on the overlap."
)


def _where_text(r) -> str:
    """``"node 5 (span 2 midspan, x = 104 ft)"``: a location with its label and position."""
    loc = str(r["location"])
    if loc == ANYWHERE:
        return ANYWHERE_LABEL
    bits = []
    lab = r.get("location_label")
    if isinstance(lab, str) and lab.startswith(loc):  # "beam 1 (left edge girder) at midspan" names it
        loc = lab
    elif isinstance(lab, str) and lab:
        bits.append(lab)
    x_ft = r.get("location_x_ft")
    if x_ft is not None and np.isfinite(float(x_ft)):
        bits.append(f"x = {float(x_ft):.4g} ft")
    return f"{loc} ({', '.join(bits)})" if bits else loc


def terminal_summary(a: SweepAssessment) -> str:
    """What ``sweep assess`` prints: anywhere on the bridge, for each group, the limits
    (``exceedances``, ``p`` and its interval), then each band table as a distribution
    (``in_band``, ``p_in_band``; ``at_or_above``, ``p_at_or_above``), then where each group's
    report limit is most often exceeded, and the notes."""
    pr = a.probabilities
    d = pr[pr["location"] == ANYWHERE]
    lim = d[d["kind"] == "exceedance"]
    band = d[d["kind"] == "band"]
    w = max([len(str(g)) for g in d["group"]] + [5])
    out = []
    if len(lim):
        wc = max([len(str(c)) for c in lim["criterion"]] + [9])
        out.append(
            f"{'group':<{w}}  {'criterion (limit)':<{wc}}  {'n':>6}  {'exceedances':>11}  {'p':>6}  "
            f"95 % interval ({a.interval})"
        )
        for _, r in lim.iterrows():
            out.append(
                f"{r['group']:<{w}}  {r['criterion']:<{wc}}  {r['n']:>6}  {r['exceedances']:>11}  "
                f"{format_p(r['p']):>6}  [{format_p(r['ci_low'])}, {format_p(r['ci_high'])}]"
            )
    for fam, f in band.groupby("family", sort=False):
        wb = max([len(str(c).split(": ", 1)[-1]) for c in f["criterion"]] + [4])
        out += [
            "",
            f"{fam}: the distribution of the crossings over the bands (in_band: the peak is in the band; "
            "at_or_above: it is in the band or a higher one)",
            f"{'group':<{w}}  {'band':<{wb}}  {'n':>6}  {'in_band':>7}  {'p_in_band':>9}  {'at_or_above':>11}  "
            f"{'p_at_or_above':>13}",
        ]
        for _, r in f.iterrows():
            out.append(
                f"{r['group']:<{w}}  {str(r['criterion']).split(': ', 1)[-1]:<{wb}}  {r['n']:>6}  {r['in_band']:>7}  "
                f"{format_p(r['p_in_band']):>9}  {r['at_or_above']:>11}  {format_p(r['p_at_or_above']):>13}"
            )
        if f["criterion"].map(lambda c: _check(c).overlapping).any():
            out.append(f"note: {OVERLAP_NOTE}")
    main = pr[(pr["criterion"] == CRITERIA[0].name) & (pr["location"] != ANYWHERE)]
    if len(main):
        out.append("")
        for g, e in main.groupby("group", sort=False):
            r = e.loc[e["p"].idxmax()]
            out.append(
                f"{g}: {CRITERIA[0].title} most often at {_where_text(r)}: p = {format_p(r['p'])} "
                f"[{format_p(r['ci_low'])}, {format_p(r['ci_high'])}]"
            )
    out.append(f"(anywhere on the bridge; per location: --json or --out; {len(pr)} records)")
    out += [f"note: {nt}" for nt in a.notes]
    return "\n".join(out).lstrip("\n")


def _check(name: str) -> SweepCheck:
    return next(c for c in CRITERIA if c.name == name)


def write_assessment(assessment, out, figures: bool = True) -> Path:
    """Write the figures (PNG), CSV tables and the Markdown page ``index.md`` of an assessment
    (a :class:`SweepAssessment`, or results to assess) into ``out``; returns the page."""
    from bridgevib import plotting

    a = assessment if isinstance(assessment, SweepAssessment) else assess_sweep(assessment)
    plt = plotting.pyplot() if figures else None
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    a.probabilities.to_csv(out / "probabilities.csv", index=False)
    a.quantiles.to_csv(out / "quantiles.csv", index=False)
    a.correlations.to_csv(out / "correlations.csv", index=False)
    a.quartiles.to_csv(out / "quartiles.csv", index=False)
    a.convergence.to_csv(out / "convergence.csv", index=False)
    a.sensitivity.to_csv(out / "sensitivity.csv", index=False)
    t = a.table
    ok = t.ok
    L = [
        "# Probabilistic serviceability assessment",
        "",
        f"{len(t.cases)} cases ({int(ok.sum())} finished, {int((~ok).sum())} failed), dataset form: {t.form}; "
        f"groups by {', '.join(a.by) or '(none: all cases)'}.",
        "",
        f"p = exceedances / n; 95 % intervals: {a.interval} "
        "(Wilson: coverage close to 95 % at every p and n; see sweeps.assess). Quantile intervals: order "
        "statistics (distribution-free).",
        "",
    ]
    L += [f"* {nt}" for nt in a.notes] + ([""] if a.notes else [])
    _, groups = _groups(t.cases, a.by)
    pr = a.probabilities
    for label, idx, _ in groups:
        L += [f"## {label}", ""]
        g = pr[pr["group"] == label] if len(pr) else pr
        any_ = g[(g["location"] == ANYWHERE)] if len(g) else g
        lim = any_[any_["kind"] == "exceedance"] if len(any_) else any_
        if len(lim):
            L += [
                "Anywhere on the bridge (the worst location of each case), limits:",
                "",
                "| criterion | n | exceedances | p | 95 % interval |",
                "|---|---|---|---|---|",
            ]
            for _, r in lim.iterrows():
                L.append(
                    f"| {r['criterion']} | {r['n']} | {r['exceedances']} | {_fmt_p(r['p'])} | "
                    f"[{_fmt_p(r['ci_low'])}, {_fmt_p(r['ci_high'])}] |"
                )
            L.append("")
        bands = any_[any_["kind"] == "band"] if len(any_) else any_
        for fam, f in bands.groupby("family", sort=False) if len(bands) else ():
            L += [
                f"Anywhere on the bridge, {fam}: the distribution over the bands (in_band: the peak is in the "
                "band; at_or_above: in the band or a higher one):",
                "",
                "| band | n | in_band | p_in_band | 95 % interval | at_or_above | p_at_or_above | 95 % interval |",
                "|---|---|---|---|---|---|---|---|",
            ]
            for _, r in f.iterrows():
                L.append(
                    f"| {str(r['criterion']).split(': ', 1)[-1]} | {r['n']} | {r['in_band']} | "
                    f"{_fmt_p(r['p_in_band'])} | [{_fmt_p(r['p_in_band_ci_low'])}, {_fmt_p(r['p_in_band_ci_high'])}] | "
                    f"{r['at_or_above']} | {_fmt_p(r['p_at_or_above'])} | "
                    f"[{_fmt_p(r['p_at_or_above_ci_low'])}, {_fmt_p(r['p_at_or_above_ci_high'])}] |"
                )
            L.append("")
            if f["criterion"].map(lambda c: _check(c).overlapping).any():
                L += [f"*{OVERLAP_NOTE}*", ""]
        main = g[(g["family"] == CRITERIA[0].family) & (g["location"] != ANYWHERE)] if len(g) else g
        if len(main):
            L += [
                f"Per location, {CRITERIA[0].title}:",
                "",
                "| location | where | x (ft) | x/L_b | n | p | 95 % interval |",
                "|---|---|---|---|---|---|---|",
            ]
            for _, r in main.iterrows():
                ci = f"[{_fmt_p(r['ci_low'])}, {_fmt_p(r['ci_high'])}]"
                lab = r["location_label"] if isinstance(r["location_label"], str) else ""
                xf = f"{r['location_x_ft']:.4g}" if np.isfinite(r["location_x_ft"]) else ""
                xl = f"{r['location_x_over_Lb']:.4g}" if np.isfinite(r["location_x_over_Lb"]) else ""
                L.append(f"| {r['location']} | {lab} | {xf} | {xl} | {r['n']} | {_fmt_p(r['p'])} | {ci} |")
            L.append("")
        qq = a.quantiles
        qq = qq[(qq["group"] == label) & (qq["location"] == ANYWHERE)] if len(qq) else qq
        if len(qq):
            L += [
                "Quantiles anywhere on the bridge (magnitudes):",
                "",
                "| metric | q | value | 95 % interval | in/s^2 |",
                "|---|---|---|---|---|",
            ]
            for _, r in qq.iterrows():
                ins = format_value(r["value"] / IN) if r["unit"] == "m/s^2" else ""
                L.append(
                    f"| {r['metric']} | {r['q']:g} | {format_value(r['value'])} {r['unit']} | "
                    f"[{format_value(r['ci_low'])}, {format_value(r['ci_high'])}] | {ins} |"
                )
            L.append("")
        se = a.sensitivity
        se = se[se["group"] == label] if len(se) else se
        if len(se):
            co = a.correlations
            rho = co[co["group"] == label].set_index("input")["spearman_rho"] if len(co) else pd.Series(dtype=float)
            pk = se[se["output"] == "worst peak |acceleration|"]
            ind = se[se["output"] != "worst peak |acceleration|"]
            out_name = ind["output"].iloc[0] if len(ind) else ""
            ind = ind[ind["output"] == out_name].set_index("input") if len(ind) else ind
            L += [
                "Sensitivity: first-order Sobol' index S1 of each input (binning estimator, 95 % bootstrap "
                "intervals; S1 near 0, or slightly below, is no effect on its own), ranked by its S1 for the worst "
                "peak |acceleration|; Spearman's rho for numeric inputs:",
                "",
                f"| rank | input | S1, peak | 95 % interval | S1, {out_name} | 95 % interval | Spearman rho |",
                "|---|---|---|---|---|---|---|",
            ]
            for _, r in pk.iterrows():
                i = ind.loc[r["input"]] if len(ind) and r["input"] in ind.index else None
                kind = " (categorical)" if r["categorical"] else ""
                L.append(
                    f"| {r['rank']} | {r['input']}{kind} | {_fmt_p(r['S1'])} | "
                    f"[{_fmt_p(r['S1_ci_low'])}, {_fmt_p(r['S1_ci_high'])}] | "
                    + (
                        f"{_fmt_p(i['S1'])} | [{_fmt_p(i['S1_ci_low'])}, {_fmt_p(i['S1_ci_high'])}] | "
                        if i is not None
                        else " | | "
                    )
                    + (f"{rho[r['input']]:.3f} |" if r["input"] in rho.index else " |")
                )
            L.append("")
        qt = a.quartiles
        qt = qt[qt["group"] == label] if len(qt) else qt
        if len(qt):
            L += [
                "Exceedance probability by quartile of each input:",
                "",
                "| input | criterion | bin | n | p | 95 % interval |",
                "|---|---|---|---|---|---|",
            ]
            for _, r in qt.iterrows():
                L.append(
                    f"| {r['input']} | {r['criterion']} | {r['bin']} | {r['n']} | {_fmt_p(r['p'])} | "
                    f"[{_fmt_p(r['ci_low'])}, {_fmt_p(r['ci_high'])}] |"
                )
            L.append("")
        figs = []
        if not figures:
            continue
        if _PEAK in t.values:
            figs.append(("distribution of peaks", _fig_peaks(plt, a, label, idx), "peaks"))
        figs.append(("convergence", _fig_convergence(plt, a, label), "convergence"))
        figs.append(("sensitivity", _fig_sensitivity(plt, a, label), "sensitivity"))
        for what, fig, stem in figs:
            if fig is None:
                continue
            png = out / f"{stem}_{_safe(label)}.png"
            fig.savefig(png, dpi=120)
            plt.close(fig)
            L += [f"![{label}: {what}]({png.name})", ""]
    L += [
        "## Criteria",
        "",
        "| criterion | what | source |",
        "|---|---|---|",
    ]
    for c in a.criteria:
        L.append(f"| {c.name} | {c.title} | {c.source} |")
    page = out / "index.md"
    page.write_text("\n".join(L) + "\n")
    return page
