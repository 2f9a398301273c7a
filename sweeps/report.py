"""``sweep report RESULTS [--out DIR]``: figures and a summary table for any sweep's results.

For every study of the dataset (or the whole dataset when it has none):

* the comfort summary: per case the worst peak acceleration, where, its Wright-Walker band
  and whether it exceeds the 100 in/s^2 limit (``summary.csv``, and in ``index.md``);
* parameter-effect curves (the report's Figures 3.2, 3.8, 3.14, 3.15, 4.4, 4.17, 5.13 ...):
  peak |acceleration| per location against each input that varies in the study, the other
  varying inputs held at their first value;
* distributions across girders (Figure 3.3) for plate-engine studies;
* the design chart of Chapter VI (Figures 6.1, 6.2): peak acceleration against the speed
  parameter alpha = v T_b / 2L, one curve per weight ratio, where both vary.

Figures are written as PNG and SVG; the page ``index.md`` links them.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["write_sweep_report", "comfort_summary", "varying_inputs"]

_RESULT_PREFIXES = (
    "acceleration",
    "deflection",
    "static_",
    "moment",
    "interacting_force",
    "force_increment",
    "reaction",
    "vehicle_displacement",
)
_ID = {
    "case_index",
    "case_id",
    "study",
    "engine",
    "location",
    "status",
    "error_type",
    "error",
    "wall_time_s",
    "kernel_time_s",
    "comfort_band",
    "exceeds_comfort_limit",
    "name",
    "input_form",
}
_ALPHA = ("speed_parameter_alpha", "dimensionless_alpha")
_NU = ("weight_ratio", "dimensionless_nu")


def _load(results) -> pd.DataFrame:
    p = Path(results)
    if p.is_dir():
        p = p / "results.parquet"
    if not p.exists():
        from bridgevib.errors import InputError

        raise InputError("RESULTS", str(results), "a sweep output directory or its results.parquet")
    from bridgevib.io import read_parquet

    return read_parquet(p)  # verified: a damaged file is an error, never a number


def varying_inputs(df: pd.DataFrame) -> list[str]:
    """Input columns (not results, not ids) that take more than one value."""
    cols = []
    for c in df.columns:
        if c in _ID or c.startswith(_RESULT_PREFIXES) or c.endswith(("_x_over_Lb_at_peak", "_time_s_at_peak")):
            continue
        if df[c].nunique(dropna=True) > 1:
            cols.append(c)
    return cols


def comfort_summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per case: worst |peak acceleration| (in/s^2) over the locations, with band and flag."""
    ok = df[(df["status"] == "ok") & df["acceleration_in_s2"].notna()] if "status" in df else df
    rows = []
    for cid, d in ok.groupby("case_id", sort=False):
        i = d["acceleration_in_s2"].abs().idxmax()
        r = d.loc[i]
        rows.append(
            {
                "study": r.get("study", ""),
                "case_id": cid,
                "engine": r.get("engine", ""),
                "worst_location": r["location"],
                "acceleration_in_s2": r["acceleration_in_s2"],
                "x_over_Lb": r.get("acceleration_front_axle_x_over_Lb_at_peak", np.nan),
                "comfort_band": r.get("comfort_band", ""),
                "exceeds_comfort_limit": bool(r.get("exceeds_comfort_limit", False)),
            }
        )
    failed = df[df["status"] != "ok"]["case_id"].nunique() if "status" in df else 0
    out = pd.DataFrame(rows)
    out.attrs["failed_cases"] = int(failed)
    return out


def _safe(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(s)).strip("_") or "all"


def _numeric(s: pd.Series) -> bool:
    return pd.api.types.is_numeric_dtype(s) and not pd.api.types.is_bool_dtype(s)


def write_sweep_report(results, out=None) -> Path:
    """Write the figures and summary of a sweep's results; returns the page's path."""
    from bridgevib import plotting

    plt = plotting._pyplot()
    df = _load(results)
    out = Path(out) if out else (Path(results) if Path(results).is_dir() else Path(results).parent) / "report"
    out.mkdir(parents=True, exist_ok=True)
    summ = comfort_summary(df)
    summ.to_csv(out / "summary.csv", index=False)
    n_ex = int(summ["exceeds_comfort_limit"].sum()) if len(summ) else 0
    lines = [
        "# Sweep report",
        "",
        f"{summ.shape[0]} cases computed, {summ.attrs['failed_cases']} failed; "
        f"{n_ex} exceed the 100 in/s^2 comfort limit (Wright-Walker, transient column).",
        "",
    ]
    ok = df[df["status"] == "ok"] if "status" in df else df
    studies = list(dict.fromkeys(ok["study"])) if "study" in ok else [None]
    figs = []
    for st in studies:
        d = ok if st is None else ok[ok["study"] == st]
        title = st or "all cases"
        lines += [f"## {title}", ""]
        s = summ if st is None else summ[summ["study"] == st]
        worst = s.loc[s["acceleration_in_s2"].abs().idxmax()] if len(s) else None
        if worst is not None:
            lines += [
                f"worst: {worst['acceleration_in_s2']:.2f} in/s^2 at {worst['worst_location']} "
                f"({worst['comfort_band']}), case {worst['case_id']}; "
                f"{int(s['exceeds_comfort_limit'].sum())} of {len(s)} cases exceed 100 in/s^2",
                "",
            ]
        acc = d[d["acceleration_in_s2"].notna()]
        vary = [c for c in varying_inputs(acc) if _numeric(acc[c])]
        alpha = next((c for c in _ALPHA if c in vary), None)
        nu = next((c for c in _NU if c in vary), None)
        if alpha and nu:
            per_case = acc.loc[acc.groupby("case_id")["acceleration_in_s2"].apply(lambda v: v.abs().idxmax())]
            fig = plotting.plot_design_chart(per_case, alpha, nu, "acceleration_in_s2")
            fig.axes[0].set_title(f"{title}: design chart", fontsize=9)
            figs.append((title, "design chart", plotting.save_figure(fig, out / f"{_safe(title)}_design_chart")))
            plt.close(fig)
        for c in vary:
            if alpha and nu and c in _ALPHA + _NU:
                continue
            sub = acc
            for o in vary:
                if o != c:
                    sub = sub[sub[o] == sub[o].iloc[0]]
            if sub[c].nunique() < 2:
                continue
            fig = plotting.plot_parameter_effect(sub, c, "acceleration_in_s2")
            fig.axes[0].set_title(f"{title}: effect of {c}", fontsize=9)
            figs.append((title, f"effect of {c}", plotting.save_figure(fig, out / f"{_safe(title)}_{_safe(c)}")))
            plt.close(fig)
            if (sub["engine"] == "plate").all() and sub[c].nunique() <= 8:
                beams = sub[sub["location"].str.startswith("beam")]
                if len(beams):
                    fig = plotting.plot_distribution(beams, "acceleration_in_s2", group_col=c)
                    fig.axes[0].set_title(f"{title}: distribution across girders", fontsize=9)
                    figs.append(
                        (
                            title,
                            "distribution across girders",
                            plotting.save_figure(fig, out / f"{_safe(title)}_{_safe(c)}_girders"),
                        )
                    )
                    plt.close(fig)
        for t, what, paths in figs:
            if t == title:
                lines += [f"![{what}]({paths[0].name})", ""]
    lines += [
        "## Cases",
        "",
        "| study | case | worst location | in/s^2 | x/L_b | band | exceeds |",
        "|---|---|---|---|---|---|---|",
    ]
    for _, r in summ.iterrows():
        lines.append(
            f"| {r['study']} | {r['case_id']} | {r['worst_location']} | {r['acceleration_in_s2']:.2f} | "
            f"{r['x_over_Lb']:.2f} | {r['comfort_band']} | {'yes' if r['exceeds_comfort_limit'] else 'no'} |"
        )
    page = out / "index.md"
    page.write_text("\n".join(lines) + "\n")
    return page
