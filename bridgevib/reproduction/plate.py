"""Chapter III tables (3.1 to 3.13) recomputed with the plate engine.

:func:`compute_table` returns, for one table, one row per row of the table's
shipped CSV (``bridgevib/data/tables``, withheld ones in ``tables/withheld``),
with the key columns copied from it and the value computed:

* Tables 3.1 to 3.3: the dimensionless midspan acceleration (acceleration over
  w0 (v/L)^2, eq. 2-57) at the vehicle position x/L given in the row;
* Tables 3.5 to 3.13: the signed peak of the midspan acceleration of the beam
  over the crossing, in in/s^2, and the x/L at which it occurs;
* Table 3.4: the bridge weight (kips), the frequency f_b of eq. 2-44 (cps) and
  the period (s).

Every table's conditions are mapped to engine inputs in :data:`TABLE_CONDITIONS`
and the ``_inputs_*`` functions below (the one place where this is done).  The
published numbers are read only by :func:`compare_table`, never by the engine.
"""

from __future__ import annotations

from functools import cache
from importlib import resources

import numpy as np
import pandas as pd

from ..errors import InputError
from ..plate import PlateParameters, PlateSolver, bpr_bridge, simulate_plate
from ..units import KIP

__all__ = [
    "compute_table",
    "compare_table",
    "TABLES",
    "TABLE_CONDITIONS",
    "PUBLISHED_NOTES",
    "COLUMNS",
    "read_reference",
]

COLUMNS = ["table", "case", "varied", "varied_value", "location", "value", "x_over_Lb"]
TABLES = ["3.1", "3.2", "3.3", "3.4", "3.5", "3.6", "3.7", "3.8", "3.9", "3.10", "3.11", "3.12", "3.13"]
_WITHHELD = {"3.10", "3.12", "3.13"}

#: Dimensionless parameters of Tables 3.1-3.3 (text of sec. 3.2; "mu = 0.2" read as nu).
TABLE_3_1_PARAMETERS = dict(
    n_girders=5, c=0.4, lam=12.5, k=0.0, gamma=0.05, rho=0.5, omega=0.0, alpha=0.15, nu=0.2, kappa=0.25
)

# The runs of Tables 3.5-3.13 (wheel positions of Figs. 3.9 and 3.11, girders, speeds,
# roughness) are written once, in the tables' grids sweeps/grids/table_3_05.toml ... 3_13.

TABLE_CONDITIONS = {
    "3.1": "dimensionless: c=0.4, lambda=12.5, k=0, gamma=0.05, rho=0.5, omega=0, alpha=0.15, "
    "nu=0.2 (printed mu), kappa=0.25, eta=(0.35, 0.65), 5 girders; m0=15, n0=8, n1=4; N varied; "
    "value at the row's x/L",
    "3.2": "as 3.1 with N=400; n1 varied",
    "3.3": "as 3.2 with eta=(0.10, 0.40); right edge beam = beam 5",
    "3.4": "B.P.R. bridges: 28 ft roadway -> 4 girders, 7 in slab, b = 23 ft; 44 ft roadway -> "
    "6 girders, 7.5 in slab, b = 39 ft; 150 pcf concrete; f_b of eq. 2-44",
    "3.5": "Table 3.4 bridges; H15-44 30 kip (28 ft) / HS20-44 72 kip (44 ft); two wheels 6 ft apart, "
    "right wheel over beam 2; 6 kip/in per tire; 60 mph; level; N=400, m0=15, n0=8, n1=6",
    "3.6": "8 ft spacing, 60 ft, 7.5 in, 36WF230; 24/32/40 ft -> 4/5/6 girders; HS20-44 two wheels; "
    "A: centred on the centre line; B: left wheel over beam 1; table beam numbers mapped "
    "(32 ft: 1,2,5,3,4 from the left; 40 ft: 1,2,5,6,3,4; 24 ft: 1,2,3,4)",
    "3.7": "32 ft 5-girder bridge, girder of the row (Table 3.7 I and weight), case 3.8 A",
    "3.8": "32 ft 5-girder 36WF230, HS20-44 two wheels at Fig. 3.9 positions A-F",
    "3.9": "one wheel (72 kip, 12 kip/in) over beam 1 / beam 2 / beam 3, or two wheels of 3.8 A / C / F",
    "3.10": "one wheel 72 kip (12 kip/in) at Fig. 3.11 A-E (0, 4, 8, 12, 16 ft), girder of Table 3.7",
    "3.11": "case 3.8 A at 20-70 mph",
    "3.12": "case 3.8 A on HalfSineProfile(m1, +0.5 in) (first wave upward), same under both wheels",
    "3.13": "as 3.12, m1 = 3 (case A) or 12 (case B), amplitude varied",
}

PUBLISHED_NOTES: dict[str, str] = {
    "3.2": "Cells flagged in the design oracles as misprints: x/L=0.20 center beam n1=4 "
    "(-0.217295; Table 3.1 prints -0.317395 for the same case, which the model gives) and n1=6 "
    "(-0.210257; model -0.3104); n1=6 at x/L=0.80 and 1.00, edge and center beams (model -0.2123, "
    "-0.3840, 0.0531, 0.2167).  Every other cell agrees to 1e-4.",
    "3.3": "Cell n1=2, x/L=0.80, left edge beam prints 0.011045; the model gives 0.1105 (a lost digit, "
    "as the neighbouring right-edge cell 0.011037 suggests a copying slip).",
    "3.4": "Frequencies use the AISC moments of inertia for sections that Table 3.7 does not list; "
    "agreement 0.05 % median, 0.16 % worst.",
    "3.5": "28 ft roadway: edge beams 5-16 % low with the wheels placed as the text says (right wheel "
    "over beam 2 = 7.67 ft from beam 1 on the 23 ft slab the printed weights imply, 6 ft track). "
    "The fit is sharply best (median 0.8 %, worst 4 %) with the wheels at 1 ft and 7 ft, i.e. as "
    "if the girders were spaced 28/4 = 7 ft; Fig. 3.1 is not in the OCR text, so the wheel "
    "position is an open input.  The mapping keeps the text's reading.  44 ft roadway: median "
    "0.6 %.  Sign differences: near-equal extremes of opposite sign (see 3.7).",
    "3.7": "Beam 1 of the three lightest girders (I = 10500, 9760, 7820 in^4): the printed value equals "
    "the model's early positive maximum (x/L ~ 0.05) to 0.3 %, but the model's crossing also has a "
    "later negative extreme (x/L ~ 0.77) 2-17 % larger, which the report's peak does not reflect; "
    "the table prints no x/L, so whether the report's response lacks that extreme or its peak "
    "search differed cannot be told.  Every other cell: within 1.8 %.",
    "3.8": "Case D beam 4 and a few cells of 3.6, 3.9 and 3.11: the two extremes of opposite sign differ "
    "by 1-5 %, and the model's larger one is the other sign (|value| agrees within 2.5 %).",
    "3.9": "Beam 3, two wheels over the centre beam: printed -72.42 (Table 3.8 case F prints +72.42); "
    "the model gives +73.27.  Most one-wheel cells are unreadable in the OCR.",
    "3.11": "20 mph beam 1 unreadable; 30 and 40 mph beam 1: near-equal extremes of opposite sign.",
}


# --------------------------------------------------------------------------- data
def _table_path(table_id: str):
    name = f"table_3_{int(table_id.split('.')[1]):02d}.csv"
    base = resources.files("bridgevib") / "data" / "tables"
    return (base / "withheld" / name) if table_id in _WITHHELD else (base / name)


def read_reference(table_id: str) -> pd.DataFrame:
    """The shipped CSV of a table (package data; published values where given)."""
    if table_id not in TABLES:
        raise InputError("table_id", table_id, "one of " + ", ".join(TABLES))
    with resources.as_file(_table_path(table_id)) as p:
        return pd.read_csv(p, dtype={"table": str, "varied_value": str, "case": str, "location": str})


# --------------------------------------------------------------------------- runs


def _peaks_in_s2(peaks: pd.DataFrame) -> dict:
    """``location -> (signed peak acceleration in in/s^2, where the axle was then, x/L)`` from a
    case's rows of its sweep; NaN for a failed case."""
    import collections

    if (peaks["status"] != "ok").any():
        return collections.defaultdict(lambda: (float("nan"), float("nan")))
    a, x = peaks["acceleration_in_s2"], peaks["acceleration_front_axle_x_over_Lb_at_peak"]
    return {loc: (float(v), float(xo)) for loc, v, xo in zip(peaks["location"], a, x, strict=True)}


@cache
def _run_dimensionless(eta, N, n1):
    p = PlateParameters(eta=eta, **TABLE_3_1_PARAMETERS)
    r = simulate_plate(p, solver=PlateSolver(n_steps=N, m0=15, n0=8, n1=n1))
    return r


_MAP_3_6 = {
    24.0: {"beam 1": 1, "beam 2": 2, "beam 3": 3, "beam 4": 4},
    32.0: {"beam 1": 1, "beam 2": 2, "beam 5": 3, "beam 3": 4, "beam 4": 5},
    40.0: {"beam 1": 1, "beam 2": 2, "beam 5": 3, "beam 6": 4, "beam 3": 5, "beam 4": 6},
}
_LOC_3_1 = {"edge beam": 1, "left edge beam": 1, "beam 2": 2, "center beam": 3, "right edge beam": 5}


def _dimensionless_value(table_id: str, row) -> tuple[float, float]:
    """Tables 3.1-3.3: the dimensionless acceleration at the row's (input) position."""
    vv = row.varied_value
    eta = (0.10, 0.40) if table_id == "3.3" else (0.35, 0.65)
    N = int(vv) if table_id == "3.1" else 400
    n1 = 4 if table_id == "3.1" else int(vv)
    r = _run_dimensionless(eta, N, n1)
    x = float(row.x_over_Lb)
    i = int(round(x * N))
    labels, a = r.histories["acceleration_dimensionless"]
    return float(a[i, labels.index(f"beam {_LOC_3_1[row.location]}")]), x


def _beam_label(table_id: str, row) -> str:
    """The engine's beam label (beam 1 = left edge) of a table's location."""
    if table_id == "3.6":  # the table's own numbering: exterior beams 1 and 4 (TABLES_CH3.md)
        return f"beam {_MAP_3_6[float(row.varied_value)][row.location]}"
    return row.location


def compute_table(table_id: str, jobs: int = 1) -> pd.DataFrame:
    """Recompute one Chapter III table.

    Parameters
    ----------
    table_id : str
        '3.1' ... '3.13'.
    jobs : int
        Worker processes of the sweep of Tables 3.5-3.13.

    Returns
    -------
    pandas.DataFrame
        Columns ``table, case, varied, varied_value, location, value, x_over_Lb`` (one row
        per row of the shipped CSV); for '3.4' the CSV's ``table, case, span_ft,
        beam_section`` and the computed ``weight_kips, freq_cps, period_sec``.
        ``value`` is dimensionless for 3.1-3.3 (x_over_Lb is then the input position) and
        the signed peak in in/s^2 for the others (x_over_Lb where it occurs).
    """
    ref = read_reference(table_id)
    if table_id == "3.4":
        rows = []
        for _, r in ref.iterrows():
            roadway = 28 if "28 ft" in r.case else 44
            br = bpr_bridge(roadway, float(r.span_ft), r.beam_section)
            f = br.beam_frequency_Hz
            rows.append(
                {
                    "table": r.table,
                    "case": r.case,
                    "span_ft": r.span_ft,
                    "beam_section": r.beam_section,
                    "weight_kips": br.weight_N / KIP,
                    "freq_cps": f,
                    "period_sec": 1.0 / f,
                }
            )
        return pd.DataFrame(rows)
    if table_id in ("3.1", "3.2", "3.3"):
        values = [_dimensionless_value(table_id, r) for r in ref.itertuples()]
    else:
        # the runs of Tables 3.5-3.13 are their shipped grids (sweeps/grids/table_3_05.toml ...),
        # run through the public sweep API
        from .common import run_table

        results = run_table(table_id, jobs=jobs)
        peaks_of = {key: _peaks_in_s2(peaks) for key, (peaks, _) in results.items()}
        values = [peaks_of[(r.case, r.varied, r.varied_value)][_beam_label(table_id, r)] for r in ref.itertuples()]
    out = []
    for (_, r), (v, x) in zip(ref.iterrows(), values, strict=True):
        out.append(
            {
                "table": str(r.table),
                "case": r.case,
                "varied": r.varied,
                "varied_value": r.varied_value,
                "location": r.location,
                "value": v,
                "x_over_Lb": x,
            }
        )
    return pd.DataFrame(out, columns=COLUMNS)


def compare_table(table_id: str) -> dict:
    """Deviation of the computed table from the published one (given tables only).

    Returns a dict with ``n`` (cells with a published value), ``median`` and ``worst``
    of |computed/published - 1| (signed values), the same by magnitude
    (``median_abs``, ``worst_abs``), and for peak tables ``position_agree`` (fraction
    of cells with a published x/L whose peak position agrees within 0.05).
    """
    if table_id in _WITHHELD:
        raise InputError("table_id", table_id, "a table with published numbers")
    ref = read_reference(table_id)
    comp = compute_table(table_id)
    if table_id == "3.4":
        d = {}
        for col in ("weight_kips", "freq_cps"):
            e = np.abs(comp[col].to_numpy() / ref[col].to_numpy() - 1.0)
            d[col] = {"median": float(np.median(e)), "worst": float(e.max())}
        return {"n": len(ref), **d}
    pub = pd.to_numeric(ref["value"], errors="coerce").to_numpy()
    val = comp["value"].to_numpy()
    ok = np.isfinite(pub)
    e = np.abs(val[ok] / pub[ok] - 1.0)
    ea = np.abs(np.abs(val[ok]) / np.abs(pub[ok]) - 1.0)
    res = {
        "n": int(ok.sum()),
        "median": float(np.median(e)),
        "worst": float(e.max()),
        "median_abs": float(np.median(ea)),
        "worst_abs": float(ea.max()),
    }
    if table_id not in ("3.1", "3.2", "3.3"):
        xp = pd.to_numeric(ref["x_over_Lb"], errors="coerce").to_numpy()
        okx = ok & np.isfinite(xp)
        if okx.any():
            res["position_agree"] = float(np.mean(np.abs(comp["x_over_Lb"].to_numpy()[okx] - xp[okx]) <= 0.05))
            res["n_positions"] = int(okx.sum())
    return res


def measurement_table(tables=None) -> str:
    """Markdown table of the agreement of every table with published numbers."""
    lines = [
        "| table | cells | median abs(c/p - 1) | worst | median by magnitude | worst by magnitude "
        "| peak x/L within 0.05 |",
        "|---|---|---|---|---|---|---|",
    ]
    for t in tables or TABLES:
        if t in _WITHHELD:
            continue
        c = compare_table(t)
        if t == "3.4":
            lines.append(
                f"| 3.4 weight | {c['n']} | {c['weight_kips']['median']:.2e} | {c['weight_kips']['worst']:.2e} | | | |"
            )
            lines.append(
                f"| 3.4 freq | {c['n']} | {c['freq_cps']['median']:.2e} | {c['freq_cps']['worst']:.2e} | | | |"
            )
            continue
        pos = f"{c['position_agree']:.2f} of {c['n_positions']}" if "position_agree" in c else "(input or not printed)"
        lines.append(
            f"| {t} | {c['n']} | {c['median']:.2e} | {c['worst']:.3g} | {c['median_abs']:.2e} | "
            f"{c['worst_abs']:.3g} | {pos} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    import sys

    if sys.argv[1:] == ["--markdown"]:
        print(measurement_table())
    else:
        for t in sys.argv[1:] or TABLES:
            if t in _WITHHELD:
                print(t, "withheld", len(compute_table(t)), "rows")
            else:
                print(t, compare_table(t))
