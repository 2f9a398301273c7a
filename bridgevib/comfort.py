"""Human comfort: is the bridge's vibration acceptable to the people on it?

The report (Aramraks 1975, Chapter I) judges a crossing by the peak vertical
acceleration of the deck against the Wright-Walker criteria of its Table 1.1,
and takes **100 in/s^2** (2.54 m/s^2) for the amplitude of the dynamic
acceleration as the comfort limit.  That limit is the package default
(:data:`COMFORT_LIMIT_IN_S2`).

Table 1.1 (read from the shipped ``data/tables/table_1_01.csv``)
-----------------------------------------------------------------
The printed table lists eleven response levels and, against nine of them, an
acceleration amplitude in each of two columns (transient and sustained).  The
numbers are read as the **lower edges of the row they are printed on** (the
natural reading of the OCR'd layout; TABLES_CH3.md notes that the printed table
might put the numbers on the row boundaries, which cannot be checked).  So, in
the transient column::

    Imperceptible          |a| <    5 in/s^2
    Perceptible to few     5  <= |a| < 10
    ...
    Intolerable to some  2000 <= |a|

**Band-edge rule:** a value equal to an edge belongs to the HIGHER band (lower
edges inclusive, upper edges exclusive).  Values within a relative 1e-12 of an
edge count as on it, so that unit conversions (in/s^2 <-> m/s^2) do not move a
value across an edge.  The last row, "Intolerable", has no number in the table
and can therefore never be returned; the numbered row above it is open-ended.
The row labels are the CSV's, but row 9's OCR word "rew" is printed "few"; the second of the
two rows "Intolerable to few" then carries its range, so that each band keeps a name of its own.

Other criteria
--------------
:data:`CRITERIA` registers the report's criterion and, beyond the report,
OHBDC / CSA S6 (deflection against frequency), AASHTO LRFD 2.5.2.6.2 (L/800,
L/1000), EN 1990 Annex A2 (0.7 m/s^2 on footbridges), BS 5400 (0.5 sqrt(f0)),
the HIVOSS / Setra comfort classes and ISO 2631-1 (Wk-weighted running r.m.s.,
MTVV, VDV).  See ``docs/comfort.md`` for sources and for which criterion applies
to which users.  Every input is SI unless its name says otherwise
(``..._in_s2``, ``..._mm``).
"""

from __future__ import annotations

import csv
import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numba
import numpy as np

from .errors import InputError, check_choice, check_finite, check_positive
from .units import IN, UNITS

__all__ = [
    "COMFORT_LIMIT_IN_S2",
    "COMFORT_LIMIT_M_S2",
    "DEFAULT_CRITERION",
    "USERS",
    "WRIGHT_WALKER_COLUMNS",
    "wright_walker_table",
    "wright_walker_edges",
    "wright_walker_band",
    "wright_walker_bands",
    "exceeds_comfort_limit",
    "PEDESTRIAN_USE",
    "ohbdc_deflection_limit_mm",
    "aashto_deflection_limit",
    "en1990_footbridge_limit",
    "bs5400_limit",
    "HIVOSS_CLASSES",
    "hivoss_class",
    "hivoss_classes",
    "WK_PARAMETERS",
    "WK_TABLE",
    "wk_magnitude",
    "wk_sos",
    "sos_filter",
    "wk_filter",
    "running_rms",
    "mtvv",
    "vdv",
    "iso2631_evaluate",
    "COMFORT_METRICS",
    "comfort_metrics",
    "ISO2631_COMFORT_REACTIONS",
    "iso2631_comfort_reactions",
    "Assessment",
    "Criterion",
    "CRITERIA",
    "SweepCheck",
    "SWEEP_CHECKS",
    "exceeds_limit",
    "AASHTO_SPAN_DIVISORS",
    "ISO2631_NOT_UNCOMFORTABLE_M_S2",
    "get_criterion",
    "assess",
    "peak_comfort_table",
    "iso2631_from_result",
]

#: The report's comfort limit on the amplitude of the dynamic acceleration, in/s^2.
COMFORT_LIMIT_IN_S2 = 100.0
#: The same limit in m/s^2 (2.54 m/s^2).
COMFORT_LIMIT_M_S2 = COMFORT_LIMIT_IN_S2 * IN

#: Name of the default criterion in :data:`CRITERIA`.
DEFAULT_CRITERION = "aramraks_1975"

#: The users a criterion may be meant for.
USERS = ("pedestrians on a highway bridge", "people in halted vehicles", "footbridge users")

WRIGHT_WALKER_COLUMNS = ("transient", "sustained")

_EDGE_RTOL = 1e-12


def _acc_factor(units: str) -> float:
    """Factor from ``units`` to m/s^2 (acceleration units of :data:`units.UNITS`)."""
    check_choice("units", units, UNITS["acceleration"])
    return UNITS["acceleration"][units]


def _magnitudes(name: str, values: Any) -> np.ndarray:
    try:
        a = np.abs(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise InputError(name, values, "a number or an array of numbers") from None
    if a.size and not np.all(np.isfinite(a)):
        raise InputError(name, values, "finite (no NaN or inf)")
    return a


# --------------------------------------------------------------------------- Table 1.1
def _read_table_1_1() -> tuple[tuple[str, ...], dict[str, tuple[float | None, ...]]]:
    path = resources.files("bridgevib").joinpath("data/tables/table_1_01.csv")
    with path.open("r", encoding="utf-8", newline="") as fh:
        rows = sorted(csv.DictReader(fh), key=lambda r: int(r["row"]))
    labels = tuple(r["human_response"].strip() for r in rows)
    cols: dict[str, tuple[float | None, ...]] = {}
    for c in WRIGHT_WALKER_COLUMNS:
        cols[c] = tuple(float(r[f"{c}_in_s2"]) if r[f"{c}_in_s2"].strip() else None for r in rows)
    return labels, cols


_WW_LABELS, _WW_VALUES = _read_table_1_1()


def _bands_of(column: str) -> tuple[tuple[str, ...], np.ndarray]:
    """Labels of the reachable bands and their lower edges (in/s^2) for one column.

    Row 1 (no number) is the band below the first edge; numbered rows start at
    their number; trailing rows without a number are unreachable.
    """
    vals = _WW_VALUES[column]
    labels = [_WW_LABELS[0]]
    edges = []
    for lab, v in zip(_WW_LABELS[1:], vals[1:], strict=True):
        if v is None:
            continue
        labels.append(_printed_label(lab))
        edges.append(v)
    e = np.asarray(edges, dtype=float)
    if np.any(np.diff(e) <= 0):  # pragma: no cover - guards the shipped data
        raise RuntimeError("Table 1.1 edges are not increasing")
    return _unique_labels(labels, e), e


def _printed_label(label: str) -> str:
    """A row label as printed: the OCR's "Intolerable to rew" (row 9) reads "few" (docs/comfort.md)."""
    return "Intolerable to few" if label == "Intolerable to rew" else label


def _unique_labels(labels: list[str], edges: np.ndarray) -> tuple[str, ...]:
    """Labels that name one band each: where the table gives a label to two bands (rows 8 and
    9, "Intolerable to few"), the higher band carries its range, "Intolerable to few
    (1000-2000 in/s^2)"; the lower keeps the name it had in the datasets written before."""
    lows = np.concatenate([[0.0], edges])
    highs = np.concatenate([edges, [np.inf]])
    out = []
    for k, lab in enumerate(labels):
        if lab in labels[:k]:
            hi = f"{highs[k]:g}" if np.isfinite(highs[k]) else ""
            lab = f"{lab} ({lows[k]:g}-{hi} in/s^2)" if hi else f"{lab} (from {lows[k]:g} in/s^2)"
        out.append(lab)
    return tuple(out)


_WW_BANDS = {c: _bands_of(c) for c in WRIGHT_WALKER_COLUMNS}


def wright_walker_table() -> list[dict[str, Any]]:
    """Table 1.1 as read from the package data, one dict per printed row.

    Returns
    -------
    list of dict
        Keys ``row``, ``human_response``, ``transient_in_s2``, ``sustained_in_s2``
        (None where the table prints no number).
    """
    return [
        {
            "row": i + 1,
            "human_response": _printed_label(lab),
            "transient_in_s2": _WW_VALUES["transient"][i],
            "sustained_in_s2": _WW_VALUES["sustained"][i],
        }
        for i, lab in enumerate(_WW_LABELS)
    ]


def wright_walker_edges(column: str = "transient", units: str = "in_s2") -> list[tuple[str, float, float]]:
    """Bands of one column as ``(label, lower, upper)`` in ``units``; lower edge inclusive.

    Parameters
    ----------
    column : {"transient", "sustained"}
    units : str
        Acceleration unit: ``"in_s2"`` (default), ``"m_s2"``, ``"g"``, ``"ft_s2"``.
    """
    check_choice("column", column, WRIGHT_WALKER_COLUMNS)
    f = IN / _acc_factor(units)
    labels, e = _WW_BANDS[column]
    lo = np.concatenate([[0.0], e]) * f
    hi = np.concatenate([e * f, [np.inf]])
    return [(lab, float(a), float(b)) for lab, a, b in zip(labels, lo, hi, strict=True)]


def wright_walker_bands(acceleration: Any, column: str = "transient", units: str = "in_s2") -> np.ndarray:
    """Wright-Walker response level (Table 1.1) of each acceleration, vectorised.

    Parameters
    ----------
    acceleration : array_like
        Accelerations (signed peaks are fine: the magnitude is used), in ``units``.
    column : {"transient", "sustained"}
        Which column of Table 1.1.
    units : str
        ``"in_s2"`` (default, the table's unit), ``"m_s2"``, ``"g"`` or ``"ft_s2"``.

    Returns
    -------
    ndarray of str, same shape as ``acceleration``
        The band labels.  A value equal to an edge gets the higher band.
    """
    check_choice("column", column, WRIGHT_WALKER_COLUMNS)
    f = _acc_factor(units) / IN
    a = _magnitudes("acceleration", acceleration) * f
    labels, edges = _WW_BANDS[column]
    idx = np.searchsorted(edges, a * (1.0 + _EDGE_RTOL), side="right")
    return np.asarray(np.asarray(labels, dtype=str)[idx])


def wright_walker_band(acceleration: float, column: str = "transient", units: str = "in_s2") -> str:
    """Wright-Walker response level (Table 1.1) of one acceleration.

    Parameters
    ----------
    acceleration : float
        Acceleration in ``units`` (a signed peak: its magnitude is used).
    column : {"transient", "sustained"}
    units : str
        ``"in_s2"`` (default), ``"m_s2"``, ``"g"`` or ``"ft_s2"``.

    Returns
    -------
    str
        E.g. ``"Unpleasant to some"`` for 100 in/s^2 (transient).  Edge values
        belong to the higher band.

    Examples
    --------
    >>> wright_walker_band(-5.0)
    'Perceptible to few'
    >>> wright_walker_band(4.99)
    'Imperceptible'
    """
    a = _magnitudes("acceleration", acceleration)
    if a.ndim != 0:
        raise InputError("acceleration", acceleration, "a single number (use wright_walker_bands)")
    return str(wright_walker_bands(a, column, units)[()])


def _check_limit(name: str, value: Any) -> float:
    return check_positive(name, value)


def exceeds_limit(value: Any, limit: Any) -> Any:
    """Whether ``|value|`` exceeds ``limit``: the one rule of every limit in this package.

    A value equal to the limit within a relative 1e-12 does not exceed it, so that a unit
    conversion (in/s^2 <-> m/s^2) cannot move a value across.  NaN never exceeds.

    Parameters
    ----------
    value : float or array_like
        Values in the limit's unit (signed: the magnitude is used).
    limit : float or array_like
        Limit(s), same unit, > 0 (broadcast against ``value``).

    Returns
    -------
    bool or ndarray of bool
    """
    with np.errstate(invalid="ignore"):
        out = np.abs(np.asarray(value, dtype=float)) > np.asarray(limit, dtype=float) * (1.0 + _EDGE_RTOL)
    return bool(out) if out.ndim == 0 else out


def exceeds_comfort_limit(acceleration_m_s2: Any, limit_in_s2: float = COMFORT_LIMIT_IN_S2):
    """Whether |acceleration| exceeds the comfort limit (the report's 100 in/s^2).

    Parameters
    ----------
    acceleration_m_s2 : float or array_like
        Acceleration(s), m/s^2 (signed peaks: the magnitude is used).
    limit_in_s2 : float, default 100.0
        Limit in in/s^2; must be > 0.

    Returns
    -------
    bool or ndarray of bool
        True where ``|a| > limit``.  A value equal to the limit (within a relative
        1e-12) does not exceed it.
    """
    lim = _check_limit("limit_in_s2", limit_in_s2) * IN
    return exceeds_limit(_magnitudes("acceleration_m_s2", acceleration_m_s2), lim)


# --------------------------------------------------------------------------- OHBDC / CSA S6
#: The three curves of the OHBDC / CSA S6 superstructure-vibration figure (CSA S6-14
#: Figure 3.1, "Deflection limits for highway bridge superstructure vibration"; OHBDC
#: 1983/1991 clause 2-7 / 3-6) are NOT shipped: the figure was not available here and a
#: made-up curve would be a placeholder posing as a code check.  Pass the points you
#: digitise from your copy of the standard as ``curves = {"none": [(f_Hz, d_mm), ...],
#: "occasional": [...], "frequent": [...]}``; they are interpolated log-log.
PEDESTRIAN_USE = ("none", "occasional", "frequent")


def _check_curves(curves):
    if curves is None:
        raise InputError(
            "curves",
            None,
            "given: the OHBDC / CSA S6 curves are not shipped; digitise "
            "CSA S6 Figure 3.1 as {'none': [(f_Hz, deflection_mm), ...], 'occasional': ..., "
            "'frequent': ...}",
        )
    if not isinstance(curves, dict):
        raise InputError("curves", curves, "a dict of pedestrian use -> [(f_Hz, deflection_mm), ...]")
    out = {}
    for use, pts in curves.items():
        check_choice("curves", use, PEDESTRIAN_USE)
        try:
            a = np.asarray(pts, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"curves[{use!r}]", pts, "a list of (frequency Hz, deflection mm) pairs") from None
        if a.ndim != 2 or a.shape[1] != 2 or a.shape[0] < 2 or np.any(a <= 0) or np.any(np.diff(a[:, 0]) <= 0):
            raise InputError(
                f"curves[{use!r}]",
                pts,
                "at least two (frequency Hz, deflection mm) pairs, positive, with increasing frequencies",
            )
        out[use] = a
    return out


def ohbdc_deflection_limit_mm(frequency_hz: Any, pedestrian_use: str = "none", curves=None):
    """Allowed static deflection (mm) for the first flexural frequency, OHBDC / CSA S6.

    Parameters
    ----------
    frequency_hz : float or array_like
        First flexural frequency, Hz, within the range of the given curve.
    pedestrian_use : {"none", "occasional", "frequent"}
        Which curve: no sidewalk / occasional / frequent pedestrian use.
    curves : dict
        The standard's curves as digitised by the user (see above); required.

    Returns
    -------
    float or ndarray
        Allowed static deflection, mm, interpolated log-log in the curve.
    """
    check_choice("pedestrian_use", pedestrian_use, PEDESTRIAN_USE)
    cv = _check_curves(curves)
    if pedestrian_use not in cv:
        raise InputError("pedestrian_use", pedestrian_use, "one of the given curves: " + ", ".join(cv))
    pts = cv[pedestrian_use]
    try:
        f = np.asarray(frequency_hz, dtype=float)
    except (TypeError, ValueError):
        raise InputError("frequency_hz", frequency_hz, "a number or an array of numbers") from None
    lo, hi = pts[0, 0], pts[-1, 0]
    if f.size and (not np.all(np.isfinite(f)) or np.any(f < lo) or np.any(f > hi)):
        raise InputError("frequency_hz", frequency_hz, f"in [{lo}, {hi}] Hz (the range of the given curve)")
    out = np.exp(np.interp(np.log(f), np.log(pts[:, 0]), np.log(pts[:, 1])))
    return float(out) if out.ndim == 0 else out


# --------------------------------------------------------------------------- simple limits
#: AASHTO LRFD 2.5.2.6.2 deflection limits L/n: n without (False) and with (True) pedestrians.
AASHTO_SPAN_DIVISORS = {False: 800.0, True: 1000.0}


def aashto_deflection_limit(span_m: float, pedestrian_use: bool = False) -> float:
    """AASHTO LRFD 2.5.2.6.2 optional live-load deflection limit, m.

    Parameters
    ----------
    span_m : float
        Span length, m (> 0).
    pedestrian_use : bool
        False: vehicular load, L/800.  True: vehicular and pedestrian, L/1000.
    """
    L = check_positive("span_m", span_m)
    if not isinstance(pedestrian_use, (bool, np.bool_)):
        raise InputError("pedestrian_use", pedestrian_use, "True or False")
    return L / AASHTO_SPAN_DIVISORS[bool(pedestrian_use)]


#: EN 1990 Annex A2 (A2.4.3.2) maximum vertical deck acceleration of footbridges, m/s^2.
EN1990_VERTICAL_LIMIT_M_S2 = 0.7
#: The check is required when the fundamental vertical frequency is below this, Hz.
EN1990_FREQUENCY_CHECK_HZ = 5.0


def en1990_footbridge_limit(frequency_hz: float) -> tuple[float, bool]:
    """EN 1990 Annex A2 vertical footbridge limit.

    Parameters
    ----------
    frequency_hz : float
        Fundamental vertical frequency f1, Hz (> 0).

    Returns
    -------
    (limit_m_s2, applicable)
        0.7 m/s^2, and whether the comfort check is required (f1 < 5 Hz).
    """
    f = check_positive("frequency_hz", frequency_hz)
    return EN1990_VERTICAL_LIMIT_M_S2, f < EN1990_FREQUENCY_CHECK_HZ


def bs5400_limit(frequency_hz: float) -> tuple[float, bool]:
    """BS 5400-2 (Appendix B / BD 37) footbridge limit 0.5 sqrt(f0) m/s^2.

    Parameters
    ----------
    frequency_hz : float
        Fundamental vertical frequency f0, Hz (> 0).

    Returns
    -------
    (limit_m_s2, applicable)
        ``0.5 * sqrt(f0)`` m/s^2, and whether the check applies (f0 <= 5 Hz;
        above 5 Hz the requirement is deemed satisfied).
    """
    f = check_positive("frequency_hz", frequency_hz)
    return 0.5 * math.sqrt(f), f <= 5.0


#: HIVOSS / Setra comfort classes: (class, description, lower edge m/s^2), lower edges inclusive.
HIVOSS_CLASSES = (
    ("CL1", "maximum comfort", 0.0),
    ("CL2", "medium comfort", 0.5),
    ("CL3", "minimum comfort", 1.0),
    ("CL4", "unacceptable discomfort", 2.5),
)


def hivoss_classes(acceleration_m_s2: Any) -> np.ndarray:
    """HIVOSS comfort class of each vertical deck acceleration (m/s^2), vectorised.

    CL1 < 0.5 <= CL2 < 1.0 <= CL3 < 2.5 <= CL4; an edge value belongs to the higher
    (worse) class, as for Table 1.1.
    """
    a = _magnitudes("acceleration_m_s2", acceleration_m_s2)
    edges = np.array([c[2] for c in HIVOSS_CLASSES[1:]])
    idx = np.searchsorted(edges, a * (1.0 + _EDGE_RTOL), side="right")
    return np.asarray(np.asarray([c[0] for c in HIVOSS_CLASSES], dtype=str)[idx])


def hivoss_class(acceleration_m_s2: float) -> str:
    """HIVOSS comfort class (``"CL1"`` .. ``"CL4"``) of one acceleration, m/s^2."""
    a = _magnitudes("acceleration_m_s2", acceleration_m_s2)
    if a.ndim != 0:
        raise InputError("acceleration_m_s2", acceleration_m_s2, "a single number")
    return str(hivoss_classes(a)[()])


# --------------------------------------------------------------------------- ISO 2631-1 Wk
#: Wk parameters (ISO 2631-1:1997 Table A.2 / ISO 8041): frequencies Hz, quality factors.
WK_PARAMETERS = {
    "f1": 0.4,
    "f2": 100.0,
    "Q1": 1.0 / math.sqrt(2.0),
    "Q2": 1.0 / math.sqrt(2.0),
    "f3": 12.5,
    "f4": 12.5,
    "Q4": 0.63,
    "f5": 2.37,
    "Q5": 0.91,
    "f6": 3.35,
    "Q6": 0.91,
}

#: ISO 2631-1:1997 Table 3, Wk (x1000) at the one-third-octave centre frequencies, Hz.
WK_TABLE = (
    (0.1, 31.2),
    (0.125, 48.6),
    (0.16, 79.0),
    (0.2, 121.0),
    (0.25, 182.0),
    (0.315, 263.0),
    (0.4, 352.0),
    (0.5, 418.0),
    (0.63, 459.0),
    (0.8, 477.0),
    (1.0, 482.0),
    (1.25, 484.0),
    (1.6, 494.0),
    (2.0, 531.0),
    (2.5, 631.0),
    (3.15, 804.0),
    (4.0, 967.0),
    (5.0, 1039.0),
    (6.3, 1054.0),
    (8.0, 1036.0),
    (10.0, 988.0),
    (12.5, 902.0),
    (16.0, 768.0),
    (20.0, 636.0),
    (25.0, 513.0),
    (31.5, 405.0),
    (40.0, 314.0),
    (50.0, 246.0),
    (63.0, 186.0),
    (80.0, 132.0),
    (100.0, 88.7),
    (125.0, 54.0),
    (160.0, 28.5),
    (200.0, 15.2),
    (250.0, 7.90),
    (315.0, 3.98),
    (400.0, 1.95),
)


@functools.cache
def _wk_sections() -> tuple[tuple[tuple[float, float, float], tuple[float, float, float], float, str], ...]:
    """Analogue second-order factors of Wk: (num b0,b1,b2), (den a0,a1,a2) in powers of s,
    the pre-warping frequency (Hz) and a name (computed once)."""
    p = WK_PARAMETERS
    w1, w2, w3, w4, w5, w6 = (2 * math.pi * p[k] for k in ("f1", "f2", "f3", "f4", "f5", "f6"))
    return (
        # high-pass  s^2 / (s^2 + w1/Q1 s + w1^2)
        ((0.0, 0.0, 1.0), (w1 * w1, w1 / p["Q1"], 1.0), p["f1"], "high-pass"),
        # low-pass   w2^2 / (s^2 + w2/Q2 s + w2^2)
        ((w2 * w2, 0.0, 0.0), (w2 * w2, w2 / p["Q2"], 1.0), p["f2"], "low-pass"),
        # a-v transition (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)
        ((1.0, 1.0 / w3, 0.0), (1.0, 1.0 / (p["Q4"] * w4), 1.0 / w4**2), p["f4"], "transition"),
        # upward step (1 + s/(Q5 w5) + s^2/w5^2) / (1 + s/(Q6 w6) + s^2/w6^2) * (w5/w6)^2
        (
            tuple((w5 / w6) ** 2 * c for c in (1.0, 1.0 / (p["Q5"] * w5), 1.0 / w5**2)),
            (1.0, 1.0 / (p["Q6"] * w6), 1.0 / w6**2),
            p["f6"],
            "upward step",
        ),
    )


def _poly_s(c: tuple[float, float, float], s: np.ndarray) -> np.ndarray:
    return c[0] + c[1] * s + c[2] * s * s


def wk_magnitude(f_hz: Any):
    """|Wk(j 2 pi f)| of the analogue ISO 2631-1 weighting (H = Hh Hl Ht Hs).

    Parameters
    ----------
    f_hz : float or array_like
        Frequency, Hz (>= 0).

    Returns
    -------
    float or ndarray
        Weighting factor (dimensionless; 0.418 at 0.5 Hz, 1.054 at 6.3 Hz).
    """
    f = np.asarray(f_hz, dtype=float)
    if f.size and (not np.all(np.isfinite(f)) or np.any(f < 0)):
        raise InputError("f_hz", f_hz, ">= 0 and finite")
    s = 2j * np.pi * f
    h = np.ones_like(s)
    for num, den, _, _ in _wk_sections():
        h = h * _poly_s(num, s) / _poly_s(den, s)
    out = np.abs(h)
    return float(out) if out.ndim == 0 else out


def _bilinear_biquad(num, den, fs: float, f_warp: float) -> tuple[float, ...]:
    """Bilinear transform of one analogue biquad, pre-warped at ``f_warp`` Hz: the row
    ``(b0, b1, b2, 1, a1, a2)`` (floats: the row of six is built by :func:`wk_sos`; a Monte
    Carlo draw's new sampling frequency designs it anew).

    s -> K (1 - z^-1)/(1 + z^-1), K = w / tan(w / (2 fs)), so that the digital
    response equals the analogue one exactly at ``f_warp``.
    """
    w = 2 * math.pi * f_warp
    K = w / math.tan(w / (2.0 * fs))
    b0, b1, b2 = num
    a0, a1, a2 = den
    A0 = a0 + a1 * K + a2 * K * K
    return (
        (b0 + b1 * K + b2 * K * K) / A0,
        (2 * b0 - 2 * b2 * K * K) / A0,
        (b0 - b1 * K + b2 * K * K) / A0,
        A0 / A0,
        (2 * a0 - 2 * a2 * K * K) / A0,
        (a0 - a1 * K + a2 * K * K) / A0,
    )


def wk_sos(fs_hz: float, band_limit: bool | None = None) -> np.ndarray:
    """Digital Wk filter as second-order sections, bilinear transform with pre-warping.

    Each analogue factor is pre-warped at its own characteristic frequency
    (f1 = 0.4, f2 = 100, f4 = 12.5 and f6 = 3.35 Hz).

    Parameters
    ----------
    fs_hz : float
        Sampling frequency, Hz; > 2 f4 = 25 Hz.
    band_limit : bool, optional
        Include the 100 Hz band-limiting low-pass.  Default: included when
        ``fs_hz > 2 f2 = 200 Hz`` (it cannot be represented below that; a record
        sampled at fs has no content above fs/2 anyway).  ``True`` with
        ``fs_hz <= 200`` raises InputError.

    Returns
    -------
    ndarray, shape (n_sections, 6)
        Rows ``[b0, b1, b2, 1, a1, a2]``.
    """
    fs = check_positive("fs_hz", fs_hz)
    p = WK_PARAMETERS
    if not fs > 2 * p["f4"]:
        raise InputError("fs_hz", fs_hz, f"> {2 * p['f4']} Hz (twice the Wk transition frequency)")
    can = fs > 2 * p["f2"]
    if band_limit is None:
        band_limit = can
    elif band_limit and not can:
        raise InputError("fs_hz", fs_hz, f"> {2 * p['f2']} Hz when band_limit=True")
    rows = []
    for num, den, fw, name in _wk_sections():
        if name == "low-pass" and not band_limit:
            continue
        rows.append(_bilinear_biquad(num, den, fs, fw))
    return np.array(rows)


# Compiled here rather than taken from scipy.signal (sosfilt, lfilter), which give the same
# numbers bit for bit on the Wk sections and the exponential average: importing scipy.signal
# takes about 3 s in a fresh worker process (against a Monte Carlo sweep's few ms per case),
# and scipy's calls are no faster (one location of 2001 samples, 4 sections: sosfilt 50 us
# against this kernel's 42 us, lfilter 18 us against 6 us; nine locations side by side in
# :func:`_comfort_metrics_kernel`); ``python benchmarks/comfort_filters.py`` measures it.
@numba.njit(cache=True)
def _sosfilt_kernel(sos, x, y):  # pragma: no cover - compiled
    n = x.shape[0]
    for i in range(n):
        y[i] = x[i]
    for k in range(sos.shape[0]):
        b0 = sos[k, 0]
        b1 = sos[k, 1]
        b2 = sos[k, 2]
        a1 = sos[k, 4]
        a2 = sos[k, 5]
        z1 = 0.0
        z2 = 0.0
        for i in range(n):
            xi = y[i]
            yi = b0 * xi + z1
            z1 = b1 * xi - a1 * yi + z2
            z2 = b2 * xi - a2 * yi
            y[i] = yi
    return y


def _as_history(name: str, values: Any) -> np.ndarray:
    try:
        x = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, values, "a 1-D array of numbers") from None
    if x.ndim != 1 or x.size == 0:
        raise InputError(name, f"array of shape {x.shape}", "a non-empty 1-D array")
    if not np.all(np.isfinite(x)):
        raise InputError(name, "array with NaN/inf", "finite")
    return np.ascontiguousarray(x)


def sos_filter(sos: Any, x: Any) -> np.ndarray:
    """Apply second-order sections (rows ``[b0, b1, b2, 1, a1, a2]``) to ``x``, zero initial state.

    Direct form II transposed, one section after another.
    """
    s = np.ascontiguousarray(np.asarray(sos, dtype=float))
    if s.ndim != 2 or s.shape[1] != 6 or s.shape[0] == 0:
        raise InputError("sos", f"array of shape {s.shape}", "an array of shape (n, 6)")
    if not np.allclose(s[:, 3], 1.0):
        raise InputError("sos", s[:, 3].tolist(), "normalised (a0 = 1 in every row)")
    xx = _as_history("x", x)
    return _sosfilt_kernel(s, xx, np.empty_like(xx))


def wk_filter(acceleration_m_s2: Any, fs_hz: float, band_limit: bool | None = None) -> np.ndarray:
    """Wk-weighted acceleration history, m/s^2 (ISO 2631-1, vertical, seated/standing).

    Parameters
    ----------
    acceleration_m_s2 : array_like, shape (n,)
        Vertical acceleration sampled at ``fs_hz``, m/s^2.
    fs_hz : float
        Sampling frequency, Hz.
    band_limit : bool, optional
        See :func:`wk_sos`.
    """
    x = _as_history("acceleration_m_s2", acceleration_m_s2)
    return sos_filter(wk_sos(fs_hz, band_limit), x)


def running_rms(weighted_m_s2: Any, fs_hz: float, tau_s: float = 1.0, method: str = "linear") -> np.ndarray:
    """Running r.m.s. a_w(t0) of a weighted acceleration (ISO 2631-1 6.3.1), m/s^2.

    Parameters
    ----------
    weighted_m_s2 : array_like, shape (n,)
        Frequency-weighted acceleration, m/s^2.
    fs_hz : float
        Sampling frequency, Hz.
    tau_s : float, default 1.0
        Integration time, s (the standard recommends 1 s for MTVV).
    method : {"linear", "exponential"}
        ``"linear"``: eq. (2), the mean square over the last tau (the record is
        taken as zero before its start); ``"exponential"``: eq. (3), running
        exponential averaging with time constant tau.
    """
    fs = check_positive("fs_hz", fs_hz)
    tau = check_positive("tau_s", tau_s)
    check_choice("method", method, ("linear", "exponential"))
    a = _as_history("weighted_m_s2", weighted_m_s2)
    sq = a * a
    if method == "linear":
        n = max(1, int(round(tau * fs)))
        c = np.concatenate([[0.0], np.cumsum(sq)])
        i = np.arange(1, a.size + 1)
        ms = (c[i] - c[np.maximum(i - n, 0)]) / (n)
        return np.sqrt(np.maximum(ms, 0.0))
    # exponential: d(ms)/dt = (a^2 - ms)/tau, exact for piecewise-constant a^2
    g = math.exp(-1.0 / (tau * fs))
    ms = _exp_average(sq, g)
    return np.sqrt(ms)


@numba.njit(cache=True)
def _exp_average(sq, g):  # pragma: no cover - compiled
    out = np.empty_like(sq)
    m = 0.0
    for i in range(sq.shape[0]):
        m = g * m + (1.0 - g) * sq[i]
        out[i] = m
    return out


def mtvv(weighted_m_s2: Any, fs_hz: float, tau_s: float = 1.0, method: str = "linear") -> float:
    """Maximum transient vibration value: max of :func:`running_rms`, m/s^2."""
    return float(np.max(running_rms(weighted_m_s2, fs_hz, tau_s, method)))


def vdv(weighted_m_s2: Any, fs_hz: float) -> float:
    """Vibration dose value (ISO 2631-1 eq. 5), (integral of a_w^4 dt)^(1/4), m/s^1.75."""
    fs = check_positive("fs_hz", fs_hz)
    a = _as_history("weighted_m_s2", weighted_m_s2)
    return float((np.sum(a**4) / fs) ** 0.25)


#: ISO 2631-1:1997 Annex C.2.3 likely reactions in public transport: (lower, upper m/s^2, text).
#: ISO 2631-1 Annex C upper edge of "not uncomfortable", m/s^2: the default MTVV limit.
ISO2631_NOT_UNCOMFORTABLE_M_S2 = 0.315

ISO2631_COMFORT_REACTIONS = (
    (0.0, ISO2631_NOT_UNCOMFORTABLE_M_S2, "not uncomfortable"),
    (ISO2631_NOT_UNCOMFORTABLE_M_S2, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, math.inf, "extremely uncomfortable"),
)


def iso2631_comfort_reactions(a_w_m_s2: float) -> tuple[str, ...]:
    """Annex C reactions whose (overlapping) ranges contain the weighted r.m.s. a_w.

    Lower edges inclusive, upper exclusive.
    """
    a = check_finite("a_w_m_s2", a_w_m_s2)
    if a < 0:
        raise InputError("a_w_m_s2", a_w_m_s2, ">= 0")
    return tuple(t for lo, hi, t in ISO2631_COMFORT_REACTIONS if lo <= a < hi)


def iso2631_evaluate(
    acceleration_m_s2: Any, fs_hz: float, tau_s: float = 1.0, band_limit: bool | None = None
) -> dict[str, Any]:
    """ISO 2631-1 evaluation of a vertical acceleration history (Wk weighting).

    Parameters
    ----------
    acceleration_m_s2 : array_like, shape (n,)
        Unweighted vertical acceleration, m/s^2, sampled at ``fs_hz``.
    fs_hz : float
        Sampling frequency, Hz (> 25).
    tau_s : float, default 1.0
        Running r.m.s. integration time, s.
    band_limit : bool, optional
        See :func:`wk_sos`.

    Returns
    -------
    dict
        ``a_w_m_s2`` (overall weighted r.m.s.), ``mtvv_m_s2``, ``vdv_m_s1_75``,
        ``crest_factor``, ``mtvv_ratio`` (MTVV / a_w), ``vdv_ratio``
        (VDV / (a_w T^0.25)), ``basic_method_sufficient`` (crest factor <= 9 and
        ratios <= 1.5 / 1.75, ISO 2631-1 6.2-6.3.3), ``duration_s``,
        ``reactions`` (Annex C, for a_w), ``band_limited``.
    """
    x = _as_history("acceleration_m_s2", acceleration_m_s2)
    fs = check_positive("fs_hz", fs_hz)
    tau = check_positive("tau_s", tau_s)
    sos = wk_sos(fs, band_limit)
    aw = sos_filter(sos, x)
    T = x.size / fs
    a_rms = float(np.sqrt(np.mean(aw * aw)))
    m = mtvv(aw, fs, tau)
    d = vdv(aw, fs)
    peak = float(np.max(np.abs(aw)))
    crest = peak / a_rms if a_rms > 0 else float("nan")
    r1 = m / a_rms if a_rms > 0 else float("nan")
    r2 = d / (a_rms * T**0.25) if a_rms > 0 else float("nan")
    return {
        "a_w_m_s2": a_rms,
        "mtvv_m_s2": m,
        "vdv_m_s1_75": d,
        "peak_weighted_m_s2": peak,
        "crest_factor": crest,
        "mtvv_ratio": r1,
        "vdv_ratio": r2,
        "basic_method_sufficient": bool(crest <= 9.0 and r1 <= 1.5 and r2 <= 1.75),
        "duration_s": T,
        "reactions": iso2631_comfort_reactions(a_rms),
        "band_limited": bool(sos.shape[0] == 4),
    }


#: Keys of :func:`comfort_metrics`, each with its unit: the per-location comfort metrics a
#: sweep writes for every case.
COMFORT_METRICS = (
    "acceleration_m_s2",
    "acceleration_rms_m_s2",
    "acceleration_wk_rms_m_s2",
    "acceleration_mtvv_m_s2",
    "acceleration_vdv_m_s1_75",
)


#: Locations side by side in one block of :func:`_comfort_metrics_kernel`.  A compile-time
#: constant: every state of a block sits at a fixed distance from the others in one array, so
#: the compiler can prove the locations independent and run them in vector registers.
_LANES = 16


@numba.njit(cache=True)
def _wk_block(cf, four, a, j0, nl, w, h, h_read, z, n_avg):  # pragma: no cover - compiled
    """One block's pass, its ``nl`` lanes (locations) side by side, sample by sample.

    Lane j is the column j0 + j of ``a`` (n, m); its a_w goes to w[:, j].  ``cf`` (4, 5): the
    Wk sections' b0, b1, b2, a1, a2, the fourth used when ``four``.  ``z`` (13 L): the states
    at fixed offsets, z1 and z2 of each section (0-7 L), the running sum of a_w^2 (8 L), the
    largest windowed difference (9 L), the sum of a^2 (10 L), the largest |a| (11 L) and the
    signed peak (12 L).  Row i + 1 of ``h`` (n + 1, >= nl) gets the running sum c of a_w^2
    through sample i (np.cumsum's order; row 0 holds zeros).  ``h_read`` is the same array,
    read for c[lo], lo = max(i + 1 - n_avg, 0), and the samples go in runs of at most
    ``n_avg``, so that the rows a run reads all come before the rows it writes: the compiler,
    which cannot tell that from the indices, checks it at run time, once a run, and runs the
    lanes in vector registers.  The column index is unsigned so that it is not wrapped as a
    negative index could be (which would keep the lanes' loads from being contiguous)."""
    L = _LANES
    b00, b01, b02, a01, a02 = cf[0, 0], cf[0, 1], cf[0, 2], cf[0, 3], cf[0, 4]
    b10, b11, b12, a11, a12 = cf[1, 0], cf[1, 1], cf[1, 2], cf[1, 3], cf[1, 4]
    b20, b21, b22, a21, a22 = cf[2, 0], cf[2, 1], cf[2, 2], cf[2, 3], cf[2, 4]
    b30, b31, b32, a31, a32 = cf[3, 0], cf[3, 1], cf[3, 2], cf[3, 3], cf[3, 4]
    n = a.shape[0]
    i0 = 0
    while i0 < n:
        i1 = min(n, i0 + n_avg)
        for i in range(i0, i1):
            lo = i + 1 - n_avg
            if lo < 0:
                lo = 0
            for j in range(nl):
                x = a[i, np.uint64(j0 + j)]
                z[10 * L + j] = z[10 * L + j] + x * x
                u = abs(x)
                big = u > z[11 * L + j]
                z[11 * L + j] = u if big else z[11 * L + j]
                z[12 * L + j] = x if big else z[12 * L + j]
                y = b00 * x + z[j]
                z[j] = b01 * x - a01 * y + z[L + j]
                z[L + j] = b02 * x - a02 * y
                x = y
                y = b10 * x + z[2 * L + j]
                z[2 * L + j] = b11 * x - a11 * y + z[3 * L + j]
                z[3 * L + j] = b12 * x - a12 * y
                x = y
                y = b20 * x + z[4 * L + j]
                z[4 * L + j] = b21 * x - a21 * y + z[5 * L + j]
                z[5 * L + j] = b22 * x - a22 * y
                if four:
                    x = y
                    y = b30 * x + z[6 * L + j]
                    z[6 * L + j] = b31 * x - a31 * y + z[7 * L + j]
                    z[7 * L + j] = b32 * x - a32 * y
                sq = y * y
                v = z[8 * L + j] + sq
                z[8 * L + j] = v
                w[i, j] = y
                h[i + 1, j] = v
                d = v - h_read[lo, j]
                z[9 * L + j] = d if d > z[9 * L + j] else z[9 * L + j]
        i0 = i1


@numba.njit(cache=True)
def _pairwise_block_lanes(w, lo, k, nl, acc, vals, vp):  # pragma: no cover - compiled
    """NumPy's sums of at most 128 values, for the lanes side by side: into vals[vp, 0, j] and
    vals[vp, 1, j] the sums of v = w[i, j]^2 (a_w^2) and of v^2, i = lo .. lo + k - 1
    (k <= 128), each in eight running sums, then the rest; ``acc`` (16 L) the eight running
    sums of each, which start at 0 (0 + v is v: v >= 0) so that one loop fills them; below 8
    values one running sum from 0."""
    L = _LANES
    for j in range(16 * L):
        acc[j] = 0.0
    top = k - (k % 8) if k >= 8 else 0  # below 8 values: one running sum of them all
    for i in range(top):
        t = (i % 8) * L
        for j in range(nl):
            x = w[lo + i, j]
            v = x * x
            acc[t + j] = acc[t + j] + v
            acc[8 * L + t + j] = acc[8 * L + t + j] + v * v
    for j in range(nl):
        if top == 0:
            vals[vp, 0, j] = 0.0
            vals[vp, 1, j] = 0.0
        else:
            vals[vp, 0, j] = ((acc[j] + acc[L + j]) + (acc[2 * L + j] + acc[3 * L + j])) + (
                (acc[4 * L + j] + acc[5 * L + j]) + (acc[6 * L + j] + acc[7 * L + j])
            )
            vals[vp, 1, j] = ((acc[8 * L + j] + acc[9 * L + j]) + (acc[10 * L + j] + acc[11 * L + j])) + (
                (acc[12 * L + j] + acc[13 * L + j]) + (acc[14 * L + j] + acc[15 * L + j])
            )
    for i in range(top, k):
        for j in range(nl):
            x = w[lo + i, j]
            v = x * x
            vals[vp, 0, j] = vals[vp, 0, j] + v
            vals[vp, 1, j] = vals[vp, 1, j] + v * v


@numba.njit(cache=True)
def _pairwise_lanes(w, n, nl, acc, s_lo, s_n, s_join, vals):  # pragma: no cover - compiled
    """The sums of v = w[i, j]^2 and of v^2 over the first n rows of each lane j < nl, in
    NumPy's pairwise order (its sum of a contiguous array of the values), into vals[0, 0, j]
    and vals[0, 1, j]: blocks of at most 128 (:func:`_pairwise_block_lanes`), halves (the
    first a multiple of 8) summed above that, the lanes side by side (their halving is the
    same); the halving walked with the stack ``s_lo``, ``s_n``, ``s_join``, ``vals`` of at
    least 4 (log2 n + 2) rows (a recursive kernel is not safe to cache)."""
    if n <= 128:
        _pairwise_block_lanes(w, 0, n, nl, acc, vals, 0)
        return
    vp = 0
    s_lo[0] = 0
    s_n[0] = n
    s_join[0] = False
    sp = 1
    while sp > 0:
        sp -= 1
        lo = s_lo[sp]
        k = s_n[sp]
        if k <= 128:
            _pairwise_block_lanes(w, lo, k, nl, acc, vals, vp)
            vp += 1
        elif s_join[sp]:
            for j in range(nl):
                vals[vp - 2, 0, j] = vals[vp - 2, 0, j] + vals[vp - 1, 0, j]
                vals[vp - 2, 1, j] = vals[vp - 2, 1, j] + vals[vp - 1, 1, j]
            vp -= 1
        else:
            n2 = k // 2
            n2 -= n2 % 8
            s_join[sp] = True  # this node again, after its halves: their sum
            sp += 1
            s_lo[sp], s_n[sp], s_join[sp] = lo + n2, k - n2, False
            sp += 1
            s_lo[sp], s_n[sp], s_join[sp] = lo, n2, False
            sp += 1


@numba.njit(cache=True)
def _comfort_metrics_kernel(sos, a, n_avg, fs, out):  # pragma: no cover - compiled
    """The rows of ``out`` (5, m), in the order of :data:`COMFORT_METRICS`, for each location
    j (column of ``a``, n samples sampled at ``fs``): the sample of largest magnitude, the
    first on ties (as :func:`bridgevib.results.signed_peaks`); sqrt(s / n) of the sum s of
    a[:, j]^2, row after row (as NumPy's sum over the first axis of a C-ordered array) for
    several locations, pairwise for one; sqrt(s / n) of the sum s of a_w^2 in NumPy's
    pairwise order, a_w being a[:, j] through the sections ``sos`` (3 or 4 rows, as
    :func:`_sosfilt_kernel`); the square root of the largest running mean square over
    ``n_avg`` samples (as :func:`running_rms`, ``"linear"``; np.maximum(ms, 0) first, NaN and
    -0 kept); (s / fs) ** 0.25 of the sum s of (a_w^2)^2 in NumPy's pairwise order (the C
    library's pow, as a NumPy scalar's).  The divisions and square roots are correctly
    rounded wherever done.

    The locations go in blocks of up to :data:`_LANES` (:func:`_wk_block`,
    :func:`_pairwise_lanes`): each location's operations are those of the functions, in
    their order, whatever its neighbours, so each location's numbers are those of a call of
    its own.  The work arrays have a column per location of a block, no more: a larger
    allocation is mapped afresh by the C library on every call, and its page faults cost
    more than the pass."""
    n, m = a.shape
    ns = sos.shape[0]
    L = _LANES
    cf = np.zeros((4, 5))
    for k in range(ns):
        cf[k, 0] = sos[k, 0]
        cf[k, 1] = sos[k, 1]
        cf[k, 2] = sos[k, 2]
        cf[k, 3] = sos[k, 4]
        cf[k, 4] = sos[k, 5]
    w = np.empty((n, min(m, L)))
    h = np.empty((n + 1, min(m, L)))
    z = np.empty(13 * L)
    acc = np.empty(16 * L)
    depth = 4 * (int(np.log2(n)) + 2)
    s_lo = np.empty(depth, dtype=np.int64)
    s_n = np.empty(depth, dtype=np.int64)
    s_join = np.empty(depth, dtype=np.bool_)
    vals = np.empty((depth, 2, L))
    for j0 in range(0, m, L):
        nb = min(L, m - j0)
        for j in range(9 * L):
            z[j] = 0.0
        for j in range(L):
            z[9 * L + j] = -np.inf
            z[10 * L + j] = 0.0
            z[11 * L + j] = -1.0
            z[12 * L + j] = 0.0
        for j in range(nb):
            h[0, j] = 0.0
        _wk_block(cf, ns == 4, a, j0, nb, w, h, h, z, n_avg)
        _pairwise_lanes(w, n, nb, acc, s_lo, s_n, s_join, vals)
        for j in range(nb):
            out[0, j0 + j] = z[12 * L + j]
            out[1, j0 + j] = np.sqrt(z[10 * L + j] / n)
            out[2, j0 + j] = np.sqrt(vals[0, 0, j] / n)
            # the largest difference over the mean square's divisor: a division by a positive
            # number keeps the order of its rounded quotients, so this is the largest of the
            # running means (c[i] - c[lo]) / n_avg, as running_rms takes them
            ms = z[9 * L + j] / n_avg
            out[3, j0 + j] = np.sqrt(ms if (ms >= 0.0 or ms != ms) else 0.0)
            out[4, j0 + j] = (vals[0, 1, j] / fs) ** 0.25
    if m == 1:  # one location: its sum of squares pairwise, as NumPy's of a 1-D array
        _pairwise_lanes(a, n, 1, acc, s_lo, s_n, s_join, vals)
        out[1, 0] = np.sqrt(vals[0, 0, 0] / n)


@functools.lru_cache(maxsize=16)
def _wk_sos_kept(fs_hz: float, band_limit: bool | None) -> np.ndarray:
    """:func:`wk_sos`, kept per sampling frequency (read-only)."""
    sos = wk_sos(fs_hz, band_limit)
    sos.flags.writeable = False
    return sos


def comfort_metrics(
    acceleration_m_s2: Any, dt_s: float, tau_s: float = 1.0, band_limit: bool | None = None
) -> dict[str, Any]:
    """Per-location comfort metrics of acceleration histories (what a sweep worker records).

    Parameters
    ----------
    acceleration_m_s2 : array_like, shape (n,) or (n, n_locations)
        Vertical acceleration histories, m/s^2, sampled every ``dt_s`` (one column per
        location), finite.
    dt_s : float
        Time step, s (> 0); the sampling frequency ``1/dt_s`` must exceed 25 Hz for the
        Wk weighting (:func:`wk_sos`).
    tau_s : float, default 1.0
        Integration time of the running r.m.s. for the MTVV, s (ISO 2631-1 6.3.1
        recommends 1 s).
    band_limit : bool, optional
        Whether the Wk weighting includes the 100 Hz band-limiting low-pass; see
        :func:`wk_sos` (default: where 1/dt_s > 200 Hz).

    Returns
    -------
    dict
        Keys :data:`COMFORT_METRICS`, each a float (1-D input) or an array of one value
        per location:

        ``acceleration_m_s2``
            Signed peak: the value of largest magnitude with its sign, first occurrence on
            ties (as :meth:`bridgevib.results.Result.peaks`).
        ``acceleration_rms_m_s2``
            r.m.s. of the unweighted history over the record, (1/T int a^2 dt)^(1/2).
        ``acceleration_wk_rms_m_s2``
            ISO 2631-1 eq. (1): the r.m.s. a_w of the Wk-weighted history over the record.
        ``acceleration_mtvv_m_s2``
            ISO 2631-1 eq. (4): the maximum of the running r.m.s. (eq. 2, linear
            integration over ``tau_s``, the record taken as zero before its start) of the
            weighted history.
        ``acceleration_vdv_m_s1_75``
            ISO 2631-1 eq. (5): the vibration dose value (int a_w^4 dt)^(1/4), m/s^1.75.

    Notes
    -----
    The metrics are of the record as given, a crossing: T = n dt.  The Wk filter starts
    at rest at the first sample.  Each sample stands for one step dt in the integrals
    (rectangle rule), as in :func:`running_rms` and :func:`vdv`.
    """
    try:
        a = np.asarray(acceleration_m_s2, dtype=float)
    except (TypeError, ValueError):
        raise InputError("acceleration_m_s2", acceleration_m_s2, "an array of numbers") from None
    if a.ndim not in (1, 2) or a.shape[0] == 0 or (a.ndim == 2 and a.shape[1] == 0):
        raise InputError("acceleration_m_s2", f"array of shape {a.shape}", "shape (n,) or (n, n_locations), n >= 1")
    if not np.all(np.isfinite(a)):
        raise InputError("acceleration_m_s2", "array with NaN/inf", "finite")
    dt = check_positive("dt_s", dt_s)
    tau = check_positive("tau_s", tau_s)
    fs = 1.0 / dt
    sos = _wk_sos_kept(fs, band_limit)
    cols = np.ascontiguousarray(a.reshape(a.shape[0], -1))
    # every location's Wk filter, running mean square and sums of squares in one compiled pass
    # (the same operations, location by location, as sos_filter, running_rms, np.mean and
    # np.sum of one history)
    # VDV: a_w^4 as (a_w^2)^2, where :func:`vdv` takes NumPy's a**4 (a call of pow per sample,
    # most of the time of the metrics): equal to it to a few units in the last place (the one
    # place where these metrics' order of operations differs from the functions'); each
    # location's (sum / fs) ** 0.25 as a scalar, as :func:`vdv` takes it
    res = np.empty((len(COMFORT_METRICS), cols.shape[1]))
    _comfort_metrics_kernel(sos, cols, max(1, int(round(tau * fs))), fs, res)
    if a.ndim == 1:
        return {k: float(v) for k, v in zip(COMFORT_METRICS, res[:, 0], strict=True)}
    return dict(zip(COMFORT_METRICS, res, strict=True))


# --------------------------------------------------------------------------- registry
@dataclass(frozen=True)
class Assessment:
    """Outcome of one criterion.

    Attributes
    ----------
    criterion : str
        Registry name.
    value : float
        The checked quantity, in ``unit``.
    limit : float
        Its allowed value, in ``unit`` (nan when the criterion sets none).
    unit : str
        ``"m_s2"``, ``"m"`` or ``"mm"``.
    passed : bool or None
        True when ``value <= limit`` (or the check does not apply); None when
        there is no limit.
    applicable : bool
        Whether the criterion's own conditions of application hold (e.g. f1 < 5 Hz).
    label : str
        Band / class / verdict text.
    details : dict
        Extra numbers (e.g. the ISO 2631 measures).
    """

    criterion: str
    value: float
    limit: float
    unit: str
    passed: bool | None
    applicable: bool = True
    label: str = ""
    details: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Criterion:
    """A selectable comfort / serviceability criterion.

    Attributes
    ----------
    name : str
        Registry key.
    title : str
        Short description.
    source : str
        Citation.
    applies_to : tuple of str
        Users (from :data:`USERS`) the criterion is meant for.
    quantity : str
        What it checks.
    assess : callable
        ``assess(**inputs) -> Assessment``; see each criterion's docstring.
    sweep_checks : tuple of SweepCheck
        What it checks in a sweep's per-location peaks (the probabilities ``sweep assess``
        estimates): its limits and bands, in report order; empty where a sweep's results do
        not hold its quantity (a static deflection, a class).
    """

    name: str
    title: str
    source: str
    applies_to: tuple[str, ...]
    quantity: str
    assess: Callable[..., Assessment]
    sweep_checks: tuple[SweepCheck, ...] = ()


@dataclass(frozen=True)
class SweepCheck:
    """One probability a sweep's results answer: a limit (P(|value| > limit)) or a band
    (P(lower <= |value| < upper)) of a per-location metric, belonging to a :class:`Criterion`.

    Attributes
    ----------
    name : str
        Unique over :data:`SWEEP_CHECKS`; what ``sweep assess --criterion`` selects.
    family : str
        Checks reported together (the bands of one table share one; a limit is its own).
    metric : str
        Per-location metric it reads (a sweep column, e.g. ``acceleration_m_s2``).
    kind : {"exceedance", "band"}
        ``exceedance``: a limit, :func:`exceeds_limit`; ``band``: one band of a table.
    threshold : float
        The limit in the metric's unit (``exceedance``); for a span limit, the divisor n of L/n.
    lower, upper : float
        Band edges (``band``), the metric's unit; NaN for a limit.
    span_divisor : float or None
        The limit is L / span_divisor, L the location's span, m.
    overlapping : bool
        The family's bands overlap (ISO 2631 Annex C): a value may be in several.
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
    overlapping: bool = False
    source: str = ""
    title: str = ""

    @property
    def band(self) -> str:
        """The band's name (the part after ``": "``), empty for a limit."""
        return self.name.split(": ", 1)[1] if self.kind == "band" else ""


def _aramraks_checks() -> tuple[SweepCheck, ...]:
    src = "Aramraks (1975) Table 1.1 (Wright and Walker 1971), transient column"
    out = [
        SweepCheck(
            "aramraks_1975_100_in_s2",
            "aramraks_1975_100_in_s2",
            "acceleration_m_s2",
            "exceedance",
            COMFORT_LIMIT_M_S2,
            source="Aramraks (1975) Ch. I: 100 in/s^2 comfort limit (after Wright and Walker 1971)",
            title="|peak acceleration| > 100 in/s^2",
        )
    ]
    for lab, lo, hi in wright_walker_edges("transient", "m_s2"):
        out.append(
            SweepCheck(
                f"wright_walker_transient: {lab}",
                "wright_walker_transient",
                "acceleration_m_s2",
                "band",
                lower=lo,
                upper=hi,
                source=src,
                title=f"peak acceleration in band '{lab}'",
            )
        )
    return tuple(out)


def _aashto_checks() -> tuple[SweepCheck, ...]:
    return tuple(
        SweepCheck(
            f"aashto_lrfd_L_{div:g}",
            f"aashto_lrfd_L_{div:g}",
            "deflection_m",
            "exceedance",
            div,
            span_divisor=div,
            source="AASHTO LRFD Bridge Design Specifications, Art. 2.5.2.6.2 (optional limits)",
            title=f"|peak deflection| > L/{div:g} ({'vehicular and pedestrian' if ped else 'vehicular'})",
        )
        for ped, div in AASHTO_SPAN_DIVISORS.items()
    )


def _en1990_checks() -> tuple[SweepCheck, ...]:
    lim = EN1990_VERTICAL_LIMIT_M_S2
    return (
        SweepCheck(
            f"en1990_a2_{lim:g}_m_s2",
            f"en1990_a2_{lim:g}_m_s2",
            "acceleration_m_s2",
            "exceedance",
            lim,
            source="EN 1990:2002/A1:2005 Annex A2, A2.4.3.2 (footbridges; check required where f1 < "
            f"{EN1990_FREQUENCY_CHECK_HZ:g} Hz)",
            title=f"|peak acceleration| > {lim:g} m/s^2 (pedestrians)",
        ),
    )


def _iso2631_checks() -> tuple[SweepCheck, ...]:
    lim = ISO2631_NOT_UNCOMFORTABLE_M_S2
    out = [
        SweepCheck(
            f"iso2631_mtvv_{lim:g}_m_s2",
            f"iso2631_mtvv_{lim:g}_m_s2",
            "acceleration_mtvv_m_s2",
            "exceedance",
            lim,
            source=f"ISO 2631-1:1997 6.3.1 (MTVV, tau = 1 s) against Annex C 'not uncomfortable' (< {lim:g} m/s^2)",
            title=f"MTVV (Wk) > {lim:g} m/s^2",
        )
    ]
    for lo, hi, text in ISO2631_COMFORT_REACTIONS:
        out.append(
            SweepCheck(
                f"iso2631_annex_c: {text}",
                "iso2631_annex_c",
                "acceleration_wk_rms_m_s2",
                "band",
                lower=lo,
                upper=hi,
                overlapping=True,
                source="ISO 2631-1:1997 Annex C.2.3 (ranges overlap)",
                title=f"Wk r.m.s. a_w in [{lo:g}, {hi:g}) m/s^2: '{text}'",
            )
        )
    return tuple(out)


def _peak_acc(peak_acceleration_m_s2: Any) -> float:
    return float(_magnitudes("peak_acceleration_m_s2", check_finite("peak_acceleration_m_s2", peak_acceleration_m_s2)))


def _assess_aramraks(
    peak_acceleration_m_s2: float, limit_in_s2: float = COMFORT_LIMIT_IN_S2, column: str = "transient"
) -> Assessment:
    """Peak acceleration (m/s^2) against the report's 100 in/s^2 and Table 1.1 band."""
    lim = _check_limit("limit_in_s2", limit_in_s2)
    check_choice("column", column, WRIGHT_WALKER_COLUMNS)
    a = _peak_acc(peak_acceleration_m_s2)
    band = wright_walker_band(a, column, "m_s2")
    return Assessment(
        DEFAULT_CRITERION,
        a,
        lim * IN,
        "m_s2",
        not exceeds_comfort_limit(a, lim),
        True,
        band,
        {"peak_in_s2": a / IN, "limit_in_s2": lim, "column": column},
    )


def _assess_ohbdc(
    static_deflection_m: float, frequency_hz: float, pedestrian_use: str = "none", curves=None
) -> Assessment:
    """Static deflection (m) under the design load against the OHBDC curve at f (Hz);
    ``curves`` digitised by the user from the standard (not shipped)."""
    check_choice("pedestrian_use", pedestrian_use, PEDESTRIAN_USE)
    d = abs(check_finite("static_deflection_m", static_deflection_m)) * 1e3
    f = check_positive("frequency_hz", frequency_hz)
    lim = ohbdc_deflection_limit_mm(f, pedestrian_use, curves)
    return Assessment(
        "ohbdc",
        d,
        lim,
        "mm",
        d <= lim,
        True,
        "acceptable" if d <= lim else "too flexible",
        {"pedestrian_use": pedestrian_use, "frequency_hz": f, "curves": "user-supplied"},
    )


def _assess_aashto(deflection_m: float, span_m: float, pedestrian_use: bool = False) -> Assessment:
    """Live-load deflection (m) against L/800 (or L/1000 with pedestrian use)."""
    lim = aashto_deflection_limit(span_m, pedestrian_use)
    d = abs(check_finite("deflection_m", deflection_m))
    return Assessment(
        "aashto_lrfd", d, lim, "m", d <= lim, True, f"L/{1000 if pedestrian_use else 800}", {"span_m": float(span_m)}
    )


def _assess_en1990(peak_acceleration_m_s2: float, frequency_hz: float) -> Assessment:
    """Peak vertical deck acceleration (m/s^2) against 0.7 m/s^2, required where f1 < 5 Hz."""
    lim, app = en1990_footbridge_limit(frequency_hz)
    a = _peak_acc(peak_acceleration_m_s2)
    ok = (a <= lim) if app else True
    return Assessment(
        "en1990_a2",
        a,
        lim,
        "m_s2",
        ok,
        app,
        ("acceptable" if ok else "exceeds") if app else "not required (f1 >= 5 Hz)",
    )


def _assess_bs5400(peak_acceleration_m_s2: float, frequency_hz: float) -> Assessment:
    """Peak vertical acceleration (m/s^2) against 0.5 sqrt(f0), applies for f0 <= 5 Hz."""
    lim, app = bs5400_limit(frequency_hz)
    a = _peak_acc(peak_acceleration_m_s2)
    ok = (a <= lim) if app else True
    return Assessment(
        "bs5400",
        a,
        lim,
        "m_s2",
        ok,
        app,
        ("acceptable" if ok else "exceeds") if app else "deemed satisfied (f0 > 5 Hz)",
    )


def _assess_hivoss(peak_acceleration_m_s2: float, required_class: str = "CL2") -> Assessment:
    """Peak vertical acceleration (m/s^2): comfort class, passes if no worse than required."""
    names = [c[0] for c in HIVOSS_CLASSES]
    check_choice("required_class", required_class, names[:3])
    a = _peak_acc(peak_acceleration_m_s2)
    cl = hivoss_class(a)
    upper = HIVOSS_CLASSES[names.index(required_class) + 1][2]
    return Assessment(
        "hivoss",
        a,
        upper,
        "m_s2",
        names.index(cl) <= names.index(required_class),
        True,
        cl,
        {"required_class": required_class},
    )


def _assess_iso2631(
    acceleration_m_s2: Any,
    fs_hz: float,
    limit_m_s2: float = ISO2631_NOT_UNCOMFORTABLE_M_S2,
    tau_s: float = 1.0,
    band_limit: bool | None = None,
) -> Assessment:
    """Acceleration history (m/s^2, fs Hz): MTVV of the Wk-weighted signal against ``limit_m_s2``."""
    lim = _check_limit("limit_m_s2", limit_m_s2)
    ev = iso2631_evaluate(acceleration_m_s2, fs_hz, tau_s, band_limit)
    v = ev["mtvv_m_s2"]
    return Assessment("iso2631", v, lim, "m_s2", v <= lim, True, ", ".join(iso2631_comfort_reactions(v)), ev)


CRITERIA: dict[str, Criterion] = {
    c.name: c
    for c in [
        Criterion(
            DEFAULT_CRITERION,
            "Peak acceleration <= 100 in/s^2; Wright-Walker band (Table 1.1)",
            "Aramraks (1975), Highway Bridge Vibration Studies, Purdue JHRP, Ch. I and Table 1.1, "
            "after Wright & Walker (1971), AISI Bulletin 19",
            (USERS[0], USERS[1]),
            "peak vertical acceleration",
            _assess_aramraks,
            _aramraks_checks(),
        ),
        Criterion(
            "ohbdc",
            "Static deflection against first flexural frequency (3 curves)",
            "Ontario Highway Bridge Design Code (1983, 1991); CSA S6-14 cl. 3.4.4 and Fig. 3.1 "
            "(curves PROVISIONAL, not digitised from the figure)",
            (USERS[0], USERS[1]),
            "static deflection under the design load",
            _assess_ohbdc,
        ),
        Criterion(
            "aashto_lrfd",
            "Optional live-load deflection limit L/800 (L/1000 with pedestrians)",
            "AASHTO LRFD Bridge Design Specifications, Article 2.5.2.6.2",
            (USERS[0], USERS[1]),
            "live-load deflection",
            _assess_aashto,
            _aashto_checks(),
        ),
        Criterion(
            "en1990_a2",
            "Footbridge vertical deck acceleration <= 0.7 m/s^2 (f1 < 5 Hz)",
            "EN 1990:2002/A1:2005, Annex A2, A2.4.3.2",
            (USERS[2],),
            "peak vertical deck acceleration",
            _assess_en1990,
            _en1990_checks(),
        ),
        Criterion(
            "bs5400",
            "Footbridge vertical acceleration <= 0.5 sqrt(f0) m/s^2 (f0 <= 5 Hz)",
            "BS 5400-2:1978 Appendix C / BD 37/01 Appendix B",
            (USERS[2],),
            "peak vertical acceleration",
            _assess_bs5400,
        ),
        Criterion(
            "hivoss",
            "Comfort classes CL1 < 0.5 <= CL2 < 1.0 <= CL3 < 2.5 <= CL4 m/s^2",
            "HIVOSS (2008) Design of Footbridges Guideline, Table 4-3; Setra (2006) "
            "Footbridges: assessment of vibrational behaviour",
            (USERS[2],),
            "peak vertical deck acceleration",
            _assess_hivoss,
        ),
        Criterion(
            "iso2631",
            "ISO 2631-1 Wk weighting: running r.m.s. (1 s), MTVV, VDV",
            "ISO 2631-1:1997 (6.3, Table 3, Annex A, Annex C); filters per ISO 8041",
            (USERS[1], USERS[0]),
            "Wk-weighted acceleration history",
            _assess_iso2631,
            _iso2631_checks(),
        ),
    ]
}


#: Every check of a sweep's results, in report order: the report's limit and Table 1.1, EN 1990,
#: ISO 2631 (MTVV limit and Annex C), AASHTO; each belongs to a criterion of :data:`CRITERIA`.
SWEEP_CHECKS: tuple[SweepCheck, ...] = tuple(
    c for k in (DEFAULT_CRITERION, "en1990_a2", "iso2631", "aashto_lrfd") for c in CRITERIA[k].sweep_checks
)
assert len(SWEEP_CHECKS) == sum(len(c.sweep_checks) for c in CRITERIA.values())


def get_criterion(name: str) -> Criterion:
    """The criterion registered as ``name`` in :data:`CRITERIA`."""
    check_choice("name", name, CRITERIA)
    return CRITERIA[name]


def assess(name: str = DEFAULT_CRITERION, **inputs: Any) -> Assessment:
    """Assess with the named criterion; ``inputs`` are that criterion's arguments."""
    return get_criterion(name).assess(**inputs)


# --------------------------------------------------------------------------- Result helpers
def peak_comfort_table(result, column: str = "transient", limit_in_s2: float = COMFORT_LIMIT_IN_S2):
    """Peak acceleration of every location of a Result with its band and the limit check.

    Parameters
    ----------
    result : bridgevib.results.Result
        Must hold an ``"acceleration"`` history (m/s^2).
    column : {"transient", "sustained"}
        Table 1.1 column for the band.
    limit_in_s2 : float, default 100.0
        Comfort limit, in/s^2.

    Returns
    -------
    pandas.DataFrame
        Columns ``location``, ``acceleration_m_s2``, ``acceleration_in_s2`` (signed
        peaks), ``front_axle_x_over_Lb_at_peak`` (the front axle's position over the bridge
        length when the peak occurs, not the location's position), ``band``, ``exceeds_limit``.
        A crossing that failed has NaN peaks, no band (None) and ``exceeds_limit`` missing
        (``pd.NA`` in a nullable boolean column): "not known", never "does not exceed".
    """
    import pandas as pd

    check_choice("column", column, WRIGHT_WALKER_COLUMNS)
    lim = _check_limit("limit_in_s2", limit_in_s2)
    hist = getattr(result, "histories", None)
    if hist is None or "acceleration" not in hist:
        raise InputError("result", type(result).__name__, "a Result with an 'acceleration' history")
    rows = []
    for loc in result.locations("acceleration"):
        v, x = result.peak("acceleration", loc)
        rows.append(
            {
                "location": loc,
                "acceleration_m_s2": v,
                "acceleration_in_s2": v / IN,
                "front_axle_x_over_Lb_at_peak": x,
            }
        )
    df = pd.DataFrame(rows)
    a = df["acceleration_m_s2"].to_numpy(dtype=float)
    ok = np.isfinite(a) & bool(getattr(result, "success", True))
    band = np.full(a.shape, None, dtype=object)
    band[ok] = wright_walker_bands(a[ok], column, "m_s2")
    exc = pd.array([pd.NA] * a.size, dtype="boolean")
    exc[ok] = exceeds_comfort_limit(a[ok], lim)
    df["band"] = band
    df["exceeds_limit"] = exc
    return df


def iso2631_from_result(result, location: str, tau_s: float = 1.0, band_limit: bool | None = None) -> dict[str, Any]:
    """:func:`iso2631_evaluate` of the acceleration history of one location of a Result.

    The sampling frequency is taken from ``result.time_s``, which must be uniformly
    spaced (relative spread of the steps <= 1e-6).
    """
    hist = getattr(result, "histories", None)
    if hist is None or "acceleration" not in hist:
        raise InputError("result", type(result).__name__, "a Result with an 'acceleration' history")
    check_choice("location", location, result.locations("acceleration"))
    t = np.asarray(result.time_s, dtype=float)
    if t.size < 2:
        raise InputError("result", f"{t.size} time step(s)", "a history of at least 2 samples")
    dt = np.diff(t)
    h = float(np.median(dt))
    if not h > 0 or np.max(np.abs(dt - h)) > 1e-6 * h:
        raise InputError("result.time_s", "non-uniform steps", "uniformly spaced")
    return iso2631_evaluate(result.history("acceleration", location), 1.0 / h, tau_s, band_limit)
