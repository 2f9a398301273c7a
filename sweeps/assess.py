"""``sweep assess RESULTS``: how likely is a crossing to exceed the comfort limits?

For each group of cases (default: the bridge, column ``bridge_name``), each location and
"anywhere on the bridge" (the worst location of each case), and each criterion: the number
of cases ``n``, the ``exceedances``, the estimated probability ``p = exceedances / n`` and
its 95 % interval ``ci_low``, ``ci_high``; the quantiles of the peak acceleration (and of
the other per-location metrics present) with distribution-free intervals; which random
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

Criteria (:data:`CRITERIA`, all from :mod:`bridgevib.comfort`)
--------------------------------------------------------------
``aramraks_1975_100_in_s2``  |peak acceleration| > 100 in/s^2 (2.54 m/s^2), the report's limit.
``wright_walker_transient: <band>``  the probability of each band of Table 1.1 (transient
    column; a value on an edge belongs to the higher band), family ``wright_walker_transient``.
``en1990_a2_0.7_m_s2``  |peak acceleration| > 0.7 m/s^2 (EN 1990 A2.4.3.2, written for
    footbridges; here a check for pedestrians on the bridge; EN 1990 requires it where
    f1 < 5 Hz: the page notes f1 where the dataset has it).
``iso2631_mtvv_0.315_m_s2``  MTVV of the Wk-weighted history > 0.315 m/s^2 (ISO 2631-1
    Annex C, the upper edge of "not uncomfortable"; the default of ``comfort.CRITERIA["iso2631"]``).
``iso2631_annex_c: <reaction>``  the probability that the Wk-weighted r.m.s. a_w lies in each
    Annex C range (the ranges overlap, so these do not sum to 1), family ``iso2631_annex_c``.
``aashto_lrfd_L_800``, ``aashto_lrfd_L_1000``  |peak deflection| > L/800 (vehicular), L/1000
    (vehicular and pedestrian), AASHTO LRFD 2.5.2.6.2, with L the span of the location
    (column ``location_span_m`` where the dataset has it; else the bridge's span when it
    has one; else its shortest span, the strictest limit, and the record says so).

A value exactly on a limit (within a relative 1e-12) does not exceed it, as in
:func:`bridgevib.comfort.exceeds_comfort_limit`.  ISO 2631 criteria appear where the dataset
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
    COMFORT_LIMIT_M_S2,
    COMFORT_METRICS,
    EN1990_FREQUENCY_CHECK_HZ,
    EN1990_VERTICAL_LIMIT_M_S2,
    ISO2631_COMFORT_REACTIONS,
    wright_walker_bands,
    wright_walker_edges,
)
from bridgevib.errors import InputError
from bridgevib.units import FT, IN

from .rows import RESULT_PREFIXES
from .sampling import binomial_interval  # defined there: the adaptive rounds need it without this module

__all__ = [
    "SEPARATOR",
    "ANYWHERE",
    "COMPACT_METRICS",
    "METRIC_UNITS",
    "QUANTILES",
    "Criterion",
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
_EDGE_RTOL = 1e-12
_PEAK = "acceleration_m_s2"


# --------------------------------------------------------------------------- intervals
def quantile_interval(values: Any, q: float, confidence: float = 0.95) -> tuple[float, float, float]:
    """Quantile ``q`` of a sample with its distribution-free (order-statistic) interval.

    Returns
    -------
    (estimate, low, high)
        ``np.quantile`` (linear interpolation) and the order statistics X_(r), X_(s) with
        r, s from binomial(n, q) so that P(X_(r) <= x_q <= X_(s)) >= confidence; an end
        beyond the sample is NaN.  NaN values are ignored; an empty sample gives NaNs.
    """

    if not 0 < q < 1:
        raise InputError("q", q, "in (0, 1)")
    x = np.sort(np.asarray(values, dtype=float))
    return _quantile_sorted(x[np.isfinite(x)], q, confidence)


def _quantile_sorted(x: np.ndarray, q: float, confidence: float) -> tuple[float, float, float]:
    from scipy import stats

    n = x.size
    if n == 0:
        return math.nan, math.nan, math.nan
    a = (1.0 - confidence) / 2
    r = int(stats.binom.ppf(a, n, q))  # 1-based order statistic: P(B <= r - 1) < a
    s = int(stats.binom.ppf(1 - a, n, q)) + 1  # P(B <= s - 1) >= 1 - a
    lo = float(x[r - 1]) if r >= 1 else math.nan
    hi = float(x[s - 1]) if s <= n else math.nan
    # linear interpolation between order statistics, as np.quantile's default
    h = (n - 1) * q
    i = int(math.floor(h))
    est = float(x[i] + (h - i) * (x[min(i + 1, n - 1)] - x[i]))
    return est, lo, hi


# --------------------------------------------------------------------------- criteria
@dataclass(frozen=True)
class Criterion:
    """One probability to estimate.

    Attributes
    ----------
    name : str
        Unique; what ``--criterion`` selects (or its ``family``).
    family : str
        Criteria reported together (the bands of one table share one).
    metric : str
        Per-location metric it reads (a :data:`COMPACT_METRICS` name); magnitudes are used.
    kind : {"exceedance", "band"}
        ``exceedance``: P(|value| > threshold); ``band``: P(lower <= |value| < upper).
    threshold : float
        Limit in the metric's unit (``exceedance``); for a span criterion, the divisor n of L/n.
    lower, upper : float
        Band edges (``band``), metric's unit.
    span_divisor : float or None
        The limit is L / span_divisor, L the location's span (m).
    source, title : str
    """

    name: str
    family: str
    metric: str
    kind: str
    threshold: float = math.nan
    lower: float = math.nan
    upper: float = math.nan
    span_divisor: float | None = None
    source: str = ""
    title: str = ""


def _default_criteria() -> tuple[Criterion, ...]:
    out = [
        Criterion(
            "aramraks_1975_100_in_s2",
            "aramraks_1975_100_in_s2",
            _PEAK,
            "exceedance",
            COMFORT_LIMIT_M_S2,
            source="Aramraks (1975) Ch. I: 100 in/s^2 comfort limit (after Wright and Walker 1971)",
            title="|peak acceleration| > 100 in/s^2",
        )
    ]
    for lab, lo, hi in wright_walker_edges("transient", "m_s2"):
        out.append(
            Criterion(
                f"wright_walker_transient: {lab}",
                "wright_walker_transient",
                _PEAK,
                "band",
                lower=lo,
                upper=hi,
                source="Aramraks (1975) Table 1.1 (Wright and Walker 1971), transient column",
                title=f"peak acceleration in band '{lab}'",
            )
        )
    out.append(
        Criterion(
            f"en1990_a2_{EN1990_VERTICAL_LIMIT_M_S2:g}_m_s2",
            f"en1990_a2_{EN1990_VERTICAL_LIMIT_M_S2:g}_m_s2",
            _PEAK,
            "exceedance",
            EN1990_VERTICAL_LIMIT_M_S2,
            source="EN 1990:2002/A1:2005 Annex A2, A2.4.3.2 (footbridges; check required where f1 < 5 Hz)",
            title="|peak acceleration| > 0.7 m/s^2 (pedestrians)",
        )
    )
    out.append(
        Criterion(
            "iso2631_mtvv_0.315_m_s2",
            "iso2631_mtvv_0.315_m_s2",
            "acceleration_mtvv_m_s2",
            "exceedance",
            0.315,
            source="ISO 2631-1:1997 6.3.1 (MTVV, tau = 1 s) against Annex C 'not uncomfortable' (< 0.315 m/s^2)",
            title="MTVV (Wk) > 0.315 m/s^2",
        )
    )
    for lo, hi, text in ISO2631_COMFORT_REACTIONS:
        out.append(
            Criterion(
                f"iso2631_annex_c: {text}",
                "iso2631_annex_c",
                "acceleration_wk_rms_m_s2",
                "band",
                lower=lo,
                upper=hi,
                source="ISO 2631-1:1997 Annex C.2.3 (ranges overlap)",
                title=f"Wk r.m.s. a_w in [{lo:g}, {hi:g}) m/s^2: '{text}'",
            )
        )
    for div, who in ((800.0, "vehicular"), (1000.0, "vehicular and pedestrian")):
        out.append(
            Criterion(
                f"aashto_lrfd_L_{div:g}",
                f"aashto_lrfd_L_{div:g}",
                "deflection_m",
                "exceedance",
                div,
                span_divisor=div,
                source="AASHTO LRFD Bridge Design Specifications, Art. 2.5.2.6.2 (optional limits)",
                title=f"|peak deflection| > L/{div:g} ({who})",
            )
        )
    return tuple(out)


#: Every criterion, in report order.
CRITERIA: tuple[Criterion, ...] = _default_criteria()


def select_criteria(names: Iterable[str] | None = None) -> tuple[Criterion, ...]:
    """Criteria named exactly, or by family, or else by a word of the name (``100`` selects
    the report's limit, ``en1990`` the EN 1990 one), or else by a case-insensitive part of the
    name; all of :data:`CRITERIA` for None."""
    if names is None:
        return CRITERIA
    out: list[Criterion] = []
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
    ``<metric>@<location>`` for each of ``metrics`` the dataset has, locations in the order
    they appear.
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
    for m in metrics:
        if m not in df:
            continue
        mat = np.full((len(out), len(locs)), np.nan)
        mat[rows[have], lcodes[have]] = df[m].to_numpy(dtype=float)[have]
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
    """

    cases: pd.DataFrame
    locations: tuple[str, ...]
    values: dict[str, np.ndarray]
    form: str
    provenance: dict = field(default_factory=dict)
    span_m: np.ndarray | None = None
    span_note: str = ""

    @property
    def ok(self) -> np.ndarray:
        if "status" not in self.cases:
            return np.ones(len(self.cases), dtype=bool)
        return (self.cases["status"] == "ok").to_numpy(dtype=bool)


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
        comp = compact_from_full(df, metrics + ("location_span_m",))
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
    short, count = _spans_of(cases)
    if span is not None and np.isfinite(span).any():
        note = "the span of each location (the dataset's location_span_m)"
        fill = np.isnan(span)
        span = np.where(fill, short[:, None], span)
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
    return CaseTable(cases, tuple(locs), values, form, prov, span, note)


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


def _utilisation(table: CaseTable, c: Criterion) -> np.ndarray | None:
    """|value| / limit per case and location (exceedance criteria), NaN where missing."""
    v = table.values.get(c.metric)
    if v is None:
        return None
    a = np.abs(v)
    lim = table.span_m / c.span_divisor if c.span_divisor is not None else c.threshold
    with np.errstate(invalid="ignore", divide="ignore"):
        return a / lim


def _exceeds(u: np.ndarray) -> np.ndarray:
    return u > 1.0 + _EDGE_RTOL


def _in_band(a: np.ndarray, c: Criterion) -> np.ndarray:
    """Whether |a| (finite) lies in the band; the Table 1.1 bands by bridgevib.comfort's rule."""
    if c.family == "wright_walker_transient":
        lab = c.name.split(": ", 1)[1]
        return wright_walker_bands(a, "transient", "m_s2") == lab
    return (a >= c.lower) & (a < c.upper)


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
    criteria: tuple[Criterion, ...]
    interval: str = "wilson"
    notes: list[str] = field(default_factory=list)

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
        for c in crit:
            note = table.span_note if c.span_divisor is not None else ""
            if c.kind == "exceedance":
                mat = util[c.name][idx]
                x_all = np.column_stack([mat, _worst(mat)])
            else:
                if c.metric not in band_cache:
                    mat = np.abs(table.values[c.metric][idx])
                    x_all = np.column_stack([mat, _worst(mat)])
                    lab = np.full(x_all.shape, None, dtype=object)
                    fin_all = np.isfinite(x_all)
                    if c.family == "wright_walker_transient":
                        lab[fin_all] = wright_walker_bands(x_all[fin_all], "transient", "m_s2")
                    band_cache[c.metric] = (x_all, lab)
                x_all, lab = band_cache[c.metric]
            for j, loc in enumerate([*locs, ANYWHERE]):
                x = x_all[:, j]
                fin = np.isfinite(x)
                n = int(fin.sum())
                if n == 0:
                    continue
                if c.kind == "exceedance":
                    hit = _exceeds(x[fin])
                elif c.family == "wright_walker_transient":
                    hit = lab[fin, j] == c.name.split(": ", 1)[1]
                else:
                    hit = _in_band(x[fin], c)
                k = int(hit.sum())
                lo, hi = binomial_interval(k, n, confidence, interval)
                prob_rows.append(
                    {
                        "group": label,
                        **keys,
                        "location": loc,
                        "criterion": c.name,
                        "family": c.family,
                        "kind": c.kind,
                        "metric": c.metric,
                        "threshold": c.threshold if c.kind == "exceedance" else math.nan,
                        "band_low": c.lower,
                        "band_high": c.upper,
                        "unit": "L/n" if c.span_divisor else METRIC_UNITS.get(c.metric, ""),
                        "n": n,
                        "exceedances": k,
                        "p": k / n,
                        "ci_low": lo,
                        "ci_high": hi,
                        "interval": interval,
                        "n_failed": n_failed,
                        "note": note,
                    }
                )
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
    cor, quart = _sensitivity(table, groups, ins, crit, confidence, interval)
    f1 = _frequency_note(table, groups)
    if f1 and any(c.name.startswith("en1990") for c in crit):
        notes.append(f1)
    return SweepAssessment(
        pd.DataFrame(prob_rows),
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
    )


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


def _sensitivity(table, groups, inputs, crit, confidence, interval):
    from scipy import stats

    cor_rows, q_rows = [], []
    if _PEAK not in table.values or not inputs:
        return pd.DataFrame(cor_rows), pd.DataFrame(q_rows)
    peak = _worst(np.abs(table.values[_PEAK]))
    main = [c for c in crit if c.kind == "exceedance" and c.metric == _PEAK]
    for label, idx, _ in groups:
        y = peak[idx]
        fin = np.isfinite(y)
        for inp in inputs:
            s = table.cases[inp].iloc[idx][fin]
            yy = y[fin]
            numeric = pd.api.types.is_numeric_dtype(s) and not pd.api.types.is_bool_dtype(s)
            nun = s.nunique(dropna=True)
            if nun < 2:
                continue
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
    return pd.DataFrame(cor_rows), pd.DataFrame(q_rows)


def exceedance_counts(results, by: Sequence[str] | None = None, criteria: Iterable[str] | None = None):
    """(exceedances, n) of every exceedance probability of a dataset (each group, location,
    anywhere and exceedance criterion), the input of :func:`sweeps.sampling.next_total`."""
    return assess_sweep(results, by=by, criteria=criteria, inputs=[], quantiles=()).exceedance_counts()


# --------------------------------------------------------------------------- figures and page
def _safe(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(s)).strip("_") or "all"


def _fig_peaks(plt, a: SweepAssessment, label: str, idx: np.ndarray):
    peak = _worst(np.abs(a.table.values[_PEAK][idx])) / IN
    peak = peak[np.isfinite(peak) & (peak > 0)]
    fig, ax = plt.subplots(figsize=(7.5, 4.2), layout="constrained")
    edges = wright_walker_edges("transient", "in_s2")
    lo = max(min(peak.min() if peak.size else 1.0, 100.0) / 1.5, 0.5)
    hi = max(peak.max() if peak.size else 100.0, 100.0) * 1.5
    for i, (lab, e0, e1) in enumerate(edges):
        a0, a1 = max(e0, lo), min(e1, hi)
        if a1 <= a0:
            continue
        ax.axvspan(a0, a1, color=("#f2f2f2" if i % 2 else "#e0e8f0"), zorder=0)
        ax.text(
            math.sqrt(a0 * a1),
            1.0,
            lab,
            rotation=90,
            va="top",
            ha="center",
            fontsize=6.5,
            transform=ax.get_xaxis_transform(),
            color="0.3",
        )
    if peak.size:
        bins = np.geomspace(lo, hi, 50)
        ax.hist(peak, bins=bins, color="C0", alpha=0.85, zorder=2)
    ax.axvline(100.0, color="C3", lw=1.6, zorder=3, label="report limit 100 in/s$^2$")
    ax.axvline(
        EN1990_VERTICAL_LIMIT_M_S2 / IN,
        color="C1",
        lw=1.2,
        ls="--",
        zorder=3,
        label="EN 1990 A2 0.7 m/s$^2$ (pedestrians)",
    )
    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    ax.set_xlabel("worst peak |acceleration| of each crossing, in/s$^2$ (bands: Table 1.1, transient)")
    ax.set_ylabel("cases")
    ax.set_title(f"{label}: distribution of peaks (n = {peak.size})", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, 0.85))
    return fig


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
    axes[0, 0].legend(fontsize=7)
    axes[-1, 0].set_xlabel("cases n (in sample order)")
    fig.suptitle(f"{label}: convergence of the exceedance probabilities, anywhere on the bridge", fontsize=9)
    return fig


def _fig_sensitivity(plt, a: SweepAssessment, label: str):
    cor = a.correlations[a.correlations["group"] == label] if len(a.correlations) else a.correlations
    qt = a.quartiles[a.quartiles["group"] == label] if len(a.quartiles) else a.quartiles
    if not len(cor) and not len(qt):
        return None
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 0.45 * max(len(cor), 3) + 1.8), layout="constrained")
    if len(cor):
        c = cor.sort_values("spearman_rho", key=lambda s: s.abs())
        ax1.barh(c["input"], c["spearman_rho"], color=["C3" if r > 0 else "C0" for r in c["spearman_rho"]])
        ax1.axvline(0, color="0.3", lw=0.8)
        ax1.set_xlim(-1, 1)
        ax1.set_xlabel("Spearman rank correlation with the worst peak |acceleration|")
        ax1.tick_params(labelsize=7)
    if len(qt):
        crit = qt["criterion"].iloc[0]
        q = qt[qt["criterion"] == crit]
        for i, (inp, e) in enumerate(q.groupby("input", sort=False)):
            x = np.arange(1, len(e) + 1) + (i - 0.5 * q["input"].nunique()) * 0.04
            yerr = np.vstack([e["p"] - e["ci_low"], e["ci_high"] - e["p"]])
            ax2.errorbar(x, e["p"], yerr=yerr, marker="o", ms=3, capsize=2, lw=1, label=inp)
        ax2.set_xticks(range(1, int(q.groupby("input").size().max()) + 1))
        ax2.set_xlabel("quartile (or value) of the input")
        ax2.set_ylabel(f"P({crit})", fontsize=8)
        ax2.legend(fontsize=6)
        ax2.tick_params(labelsize=7)
    fig.suptitle(f"{label}: what drives the peak", fontsize=9)
    return fig


def _fmt_p(x: float) -> str:
    return "" if x is None or not np.isfinite(x) else f"{x:.4g}"


def write_assessment(assessment, out, figures: bool = True) -> Path:
    """Write the figures (PNG), CSV tables and the Markdown page ``index.md`` of an assessment
    (a :class:`SweepAssessment`, or results to assess) into ``out``; returns the page."""
    from bridgevib import plotting

    a = assessment if isinstance(assessment, SweepAssessment) else assess_sweep(assessment)
    plt = plotting._pyplot() if figures else None
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    a.probabilities.to_csv(out / "probabilities.csv", index=False)
    a.quantiles.to_csv(out / "quantiles.csv", index=False)
    a.correlations.to_csv(out / "correlations.csv", index=False)
    a.quartiles.to_csv(out / "quartiles.csv", index=False)
    a.convergence.to_csv(out / "convergence.csv", index=False)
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
        if len(any_):
            L += [
                "Anywhere on the bridge (the worst location of each case):",
                "",
                "| criterion | n | exceedances | p | 95 % interval |",
                "|---|---|---|---|---|",
            ]
            for _, r in any_.iterrows():
                L.append(
                    f"| {r['criterion']} | {r['n']} | {r['exceedances']} | {_fmt_p(r['p'])} | "
                    f"[{_fmt_p(r['ci_low'])}, {_fmt_p(r['ci_high'])}] |"
                )
            L.append("")
        main = g[(g["family"] == "aramraks_1975_100_in_s2") & (g["location"] != ANYWHERE)] if len(g) else g
        if len(main):
            L += [
                "Per location, |peak acceleration| > 100 in/s^2:",
                "",
                "| location | n | p | 95 % interval |",
                "|---|---|---|---|",
            ]
            for _, r in main.iterrows():
                ci = f"[{_fmt_p(r['ci_low'])}, {_fmt_p(r['ci_high'])}]"
                L.append(f"| {r['location']} | {r['n']} | {_fmt_p(r['p'])} | {ci} |")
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
                ins = f"{r['value'] / IN:.4g}" if r["unit"] == "m/s^2" else ""
                L.append(
                    f"| {r['metric']} | {r['q']:g} | {r['value']:.4g} {r['unit']} | "
                    f"[{_fmt_p(r['ci_low'])}, {_fmt_p(r['ci_high'])}] | {ins} |"
                )
            L.append("")
        co = a.correlations
        co = co[co["group"] == label] if len(co) else co
        if len(co):
            L += [
                "Sensitivity (rank correlation with the worst peak |acceleration|):",
                "",
                "| input | n | Spearman rho | p-value |",
                "|---|---|---|---|",
            ]
            for _, r in co.sort_values("spearman_rho", key=lambda s: -s.abs()).iterrows():
                L.append(f"| {r['input']} | {r['n']} | {r['spearman_rho']:.3f} | {r['p_value']:.3g} |")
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
