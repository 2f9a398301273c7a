"""Reproduction of the report's tables (Chapters III to V).

``compute_table("4.9")`` returns one row per row of that table's shipped reference CSV
(``bridgevib/data/tables``; the withheld tables' row lists in ``tables/withheld``) with the
columns ``table, case, varied, varied_value, location, value, x_over_Lb``: the key columns
copied from the reference, ``value`` in the report's unit (in/s^2, or dimensionless for
Tables 3.1-3.3) with the report's sign convention (deflection and acceleration positive
downward), ``x_over_Lb`` the front axle's position over the bridge length L_b when the signed peak
occurs (the vehicle's position, not the location's; it runs past 1 while the last axles are
on the bridge), or, in the convergence tables 3.1-3.3, 4.2 and 5.1, the given front-axle
position at which the value is read.  :func:`value_unit` names the unit of ``value`` and of
the published value (the command's CSV adds it as the column ``value_unit``).
:func:`with_published` adds the published value and the deviations beside them
(``bridgevib reproduce T --format csv --with-published``).

The conditions of every table of Chapters IV and V (the report's headings and prose,
TABLES_*.md, the withheld README) are written once, in the table's shipped grid
(``sweeps/grids/table_4_09.toml`` ...), which holds exactly its runs in the order of the
reference rows; Chapter III's tables live in :mod:`bridgevib.reproduction.plate`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import InputError
from ..units import IN
from .common import CONTINUOUS_TABLES, PLATE_TABLES, TABLES, reference_table, run_table, table_cases

__all__ = [
    "reference_table",
    "compute_table",
    "agreement",
    "format_table",
    "with_published",
    "value_unit",
    "TABLES",
    "CONTINUOUS_TABLES",
    "table_cases",
]

OUT_COLUMNS = ["table", "case", "varied", "varied_value", "location", "value", "x_over_Lb"]
#: The tables whose value is dimensionless: acceleration over w0 (v/L)^2 (eq. 2-57).
DIMENSIONLESS_TABLES = ("3.1", "3.2", "3.3")


def value_unit(table: str) -> str:
    """The unit of a table's ``value`` and published value: ``"in/s^2"``, or ``"dimensionless"``
    for Tables 3.1-3.3 (acceleration over w0 (v/L)^2, eq. 2-57); ``""`` for Tables 3.4 and 4.3,
    whose columns name their units (``freq_cps``, ``period_sec``, ...)."""
    if table not in TABLES:
        raise InputError("table", table, "one of " + ", ".join(TABLES))
    if table in ("3.4", "4.3"):
        return ""
    return "dimensionless" if table in DIMENSIONLESS_TABLES else "in/s^2"


def _node_label(location: str) -> str:
    # "mid-center span (node 5)" -> "node 5"
    if "(" in location:
        return location[location.index("(") + 1 : location.index(")")]
    return location


def _rows_from_results(table: str, ref: pd.DataFrame, results: dict) -> pd.DataFrame:
    """The table's rows from its sweep (:func:`~bridgevib.reproduction.common.run_table`): the
    signed peak of the acceleration at the row's location and where the front axle was then, or
    (Tables 4.2 and 5.1) the acceleration history at the row's x/L_b; NaN for a failed case."""
    out = []
    cols = ("acceleration_in_s2", "acceleration_front_axle_x_over_Lb_at_peak")
    lookup = {  # (case key, location) -> (signed peak in/s^2, front axle x/L_b then); None: failed
        (key, loc): (None if st != "ok" else (a, x))
        for key, (peaks, _) in results.items()
        for loc, st, a, x in zip(peaks["location"], peaks["status"], peaks[cols[0]], peaks[cols[1]], strict=True)
    }
    failed = {key for key, (peaks, _) in results.items() if (peaks["status"] != "ok").any()}
    for _, r in ref.iterrows():
        key = (r["case"], r["varied"], r["varied_value"])
        loc = _node_label(r["location"])
        if key in failed:
            value, xo = float("nan"), float("nan")
        elif r.get("x_over_Lb", "") != "" and table in ("4.2", "5.1"):
            hist = results[key][1]
            h = hist[hist["location"] == loc].sort_values("step")
            a = h["acceleration_m_s2"].to_numpy() / IN
            xo = float(r["x_over_Lb"])
            value = float(np.interp(xo, h["front_axle_x_over_Lb"].to_numpy(), a))
        else:
            value, xo = (float(v) for v in lookup[(key, loc)])
        out.append(
            {
                "table": r["table"],
                "case": r["case"],
                "varied": r["varied"],
                "varied_value": r["varied_value"],
                "location": r["location"],
                "value": round(value, 4),
                "x_over_Lb": round(xo, 4),
            }
        )
    return pd.DataFrame(out, columns=OUT_COLUMNS)


def _table_4_3() -> pd.DataFrame:
    from ..continuous import beam_preset

    ref = reference_table("4.3")
    rows = []
    for _, r in ref.iterrows():
        b = beam_preset(f"three-span {r['span_ft']}")
        f = b.fundamental_frequency_hz
        rows.append(
            {
                "table": "4.3",
                "span_ft": r["span_ft"],
                "girder": r["girder"],
                "I_in4": round(b.EI_N_m2 / (29000.0 * 4448.2216152605 / IN**2) / IN**4, 1),
                "Wb_k_per_ft": round(b.mass_per_length_kg_m * 9.80665 / 4448.2216152605 * 0.3048, 4),
                "freq_cps": round(f, 4),
                "period_sec": round(1.0 / f, 4),
            }
        )
    return pd.DataFrame(rows)


def compute_table(table: str, jobs: int = 1, progress=None) -> pd.DataFrame:
    """Compute one table of Chapters III to V in the reference CSV's long format; the runs
    of Tables 3.5 to 5.11 are their shipped grids, run through the public sweep API.

    ``progress``: a progress bar (:func:`bridgevib.progress.progress_bar`) that the table's
    runs are counted on (its total raised by their number), or None."""
    if table not in TABLES:
        raise InputError("table", table, "one of " + ", ".join(TABLES))
    if table == "4.3":
        return _table_4_3()
    if table in PLATE_TABLES:
        from . import plate

        return plate.compute_table(table, jobs=jobs)
    ref = reference_table(table)
    n_runs = len(dict.fromkeys(zip(ref["case"], ref["varied"], ref["varied_value"], strict=True)))
    if progress is not None:
        progress.total = (progress.total or 0) + n_runs
        progress.refresh()
    results = run_table(table, jobs=jobs, histories=table in ("4.2", "5.1"))
    if progress is not None:
        progress.update(n_runs)
    return _rows_from_results(table, ref, results)


def agreement(computed: pd.DataFrame, table: str) -> dict:
    """Median and worst |computed/published - 1| (by magnitude), sign agreement, and the
    fraction of peaks whose position agrees within 0.05 of x/L_b."""
    ref = reference_table(table)
    if ref.attrs.get("withheld"):
        return {"table": table, "cells": 0, "withheld": True}
    pub = pd.to_numeric(ref["value"], errors="coerce").to_numpy()
    val = computed["value"].to_numpy(dtype=float)
    ok = np.isfinite(pub) & np.isfinite(val) & (pub != 0)
    dev = np.abs(np.abs(val[ok]) / np.abs(pub[ok]) - 1.0)
    sign = np.mean(np.sign(val[ok]) == np.sign(pub[ok])) if ok.any() else float("nan")
    conv_tables = {"3.1", "3.2", "3.3", "4.2", "5.1"}
    pos = float("nan")
    if table not in conv_tables and "x_over_Lb" in ref:
        px = pd.to_numeric(ref["x_over_Lb"], errors="coerce").to_numpy()
        cx = computed["x_over_Lb"].to_numpy(dtype=float)
        okp = np.isfinite(px) & np.isfinite(cx)
        pos = float(np.mean(np.abs(px[okp] - cx[okp]) <= 0.05)) if okp.any() else float("nan")
    return {
        "table": table,
        "cells": int(ok.sum()),
        "median_dev": float(np.median(dev)) if dev.size else float("nan"),
        "worst_dev": float(np.max(dev)) if dev.size else float("nan"),
        "sign_agreement": float(sign),
        "position_within_0.05": pos,
        "withheld": False,
    }


def with_published(table: str, computed: pd.DataFrame) -> pd.DataFrame:
    """``computed`` with the published value and its comparison added after its columns.

    ``published`` is the report's number for the row (empty for a withheld table), in the
    unit of ``value`` (:func:`value_unit`); ``deviation`` is |computed| / |published| - 1 (by
    magnitude, as in :func:`agreement`); ``signed_deviation`` is computed / published - 1 (a
    sign disagreement makes it < -1: 13.82 against -13.26 gives -2.04 where ``deviation`` is
    0.042); ``sign_agrees`` is whether both have the same sign.  NaN (``sign_agrees``: empty)
    where either is missing.  Table 4.3 compares its frequency (``freq_cps``)."""
    ref = reference_table(table)
    out = computed.copy()
    vcol = "value" if "value" in computed else "freq_cps" if "freq_cps" in computed else None
    if vcol is None or vcol not in ref or len(ref) != len(out):
        out["published"] = ""
        out["deviation"] = np.nan
        out["signed_deviation"] = np.nan
        out["sign_agrees"] = pd.array([pd.NA] * len(out), dtype="boolean")
        return out
    pub = ref[vcol].reset_index(drop=True)
    out["published"] = pub.to_numpy()
    p = pd.to_numeric(pub, errors="coerce").to_numpy(dtype=float)
    c = pd.to_numeric(out[vcol], errors="coerce").to_numpy(dtype=float)
    both = np.isfinite(p) & np.isfinite(c) & (p != 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        out["deviation"] = np.where(both, np.abs(c) / np.abs(p) - 1.0, np.nan)
        out["signed_deviation"] = np.where(both, c / p - 1.0, np.nan)
    agrees = pd.array(np.sign(c) == np.sign(p), dtype="boolean")
    agrees[~(np.isfinite(p) & np.isfinite(c))] = pd.NA
    out["sign_agrees"] = agrees
    return out


def _number(v, fmt: str) -> str:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return str(v)
    return "" if not np.isfinite(x) else format(x, fmt)


def _text(t: pd.DataFrame, left=()) -> str:
    """``t`` as text (:meth:`pandas.DataFrame.to_string`), every value whole, two spaces between
    columns: the ``left`` columns flush left, the others flush right."""
    # to_string right-aligns text values and its justify= moves every header: hence formatters and the header patch
    width = {c: max([len(str(c))] + [len(str(v)) for v in t[c]]) for c in t.columns}
    fmt = {c: f"{{:<{width[c] + 1}}}".format for c in left}
    space = {c: width[c] + 1 for c in t.columns if c not in left}
    lines = t.to_string(index=False, formatters=fmt, col_space=space).splitlines()
    head = lines[0]
    for c in left:  # their headers flush left too
        w = width[c] + 1
        i = head.find(f"{c:>{w}}")
        if i >= 0:
            head = head[:i] + f"{c:<{w}}" + head[i + w :]
    return "\n".join(ln.rstrip() for ln in [head, *lines[1:]])


def format_table(table: str, computed: pd.DataFrame) -> str:
    """Readable table: computed / published per cell and the agreement summary, every value
    whole (no column is cut to a width)."""
    ref = reference_table(table)
    lines = [f"Table {table}"]
    if table == "4.3" or "value" not in computed:
        lines.append(computed.to_string(index=False))
        if table == "4.3":
            lines.append("published freq_cps: " + ", ".join(ref["freq_cps"]))
        return "\n".join(lines)
    conv = table in ("3.1", "3.2", "3.3", "4.2", "5.1")
    unit = value_unit(table)
    pubx = ref["x_over_Lb"].to_numpy() if "x_over_Lb" in ref else np.full(len(ref), "")
    cmp = with_published(table, computed)
    t = pd.DataFrame(
        {
            "case": computed["case"].to_numpy(),
            "varied": (computed["varied"] + " = " + computed["varied_value"]).to_numpy(),
            "location": computed["location"].to_numpy(),
            f"computed ({unit})": [_number(v, ".4g") for v in computed["value"]],
            "front axle x/L_b" + (" (given)" if conv else " at peak"): [
                _number(v, ".2f") for v in computed["x_over_Lb"]
            ],
            f"published ({unit})": cmp["published"].to_numpy(),
        }
    )
    if not conv:
        t["published x/L_b"] = pubx
    t["computed/published - 1"] = [_number(v, "+.3f") for v in cmp["signed_deviation"]]
    t["signs"] = ["" if pd.isna(v) else "agree" if v else "DIFFER" for v in cmp["sign_agrees"]]
    if (t["case"].astype(str) == "").all():
        t = t.drop(columns="case")
    if (t["signs"] == "").all():  # withheld: nothing to compare
        t = t.drop(columns=["computed/published - 1", "signs"])
    lines.append(_text(t, left=[c for c in ("case", "varied", "location") if c in t]))
    a = agreement(computed, table)
    if a.get("withheld"):
        lines.append("published values withheld: computed only")
    else:
        lines.append(
            f"median |computed/published - 1| = {a['median_dev']:.3f}, worst {a['worst_dev']:.3f}, "
            f"signs agree {a['sign_agreement']:.0%}, peak position within 0.05: "
            f"{a['position_within_0.05']:.0%} ({a['cells']} cells)"
        )
    return "\n".join(lines)
