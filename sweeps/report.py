"""``sweep report RESULTS [--out DIR]``: figures and a summary table for any sweep's results.

For every study of the dataset (or the whole dataset when it has none):

* the comfort summary: per case the worst peak acceleration, where, its Wright-Walker band
  and whether it exceeds the 100 in/s^2 limit (``summary.csv``, and in ``index.md``);
* parameter-effect figures (the report's Figures 3.2, 3.8, 3.14, 3.15, 4.4, 4.17, 5.13 ...),
  one per bridge and per input that varies: where that input is the only one that varies,
  peak |acceleration| per location against it; where other inputs vary too, the envelope
  over them: at each value, the worst and the median over the cases that share it of each
  case's worst |acceleration| (nothing is sliced away: every case is in every figure of its
  bridge, so the worst case named in the text is the top of a curve); the caption says which;
* distributions across girders (Figure 3.3) for plate-engine bridges with one varying input;
* the design chart of Chapter VI (Figures 6.1, 6.2): peak acceleration against the speed
  parameter alpha = v T_b / 2L, one curve per weight ratio, each curve naming its bridges
  (the worst case at each point when other inputs vary).

Inputs that determine one another one to one across a bridge's cases (``vehicle_speed_mph``
and ``vehicle_speed_m_s``; the speed and alpha on one bridge) are one input: one figure.
Figures are written as PNG and SVG with the plotted numbers beside them (CSV); the page
``index.md`` links them.  Failed cases are listed with their errors, never as numbers.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from .rows import RESULT_PREFIXES as _RESULT_PREFIXES

__all__ = ["write_sweep_report", "comfort_summary", "varying_inputs", "independent_inputs"]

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
_BRIDGE = "bridge_name"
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
        if (
            c in _ID
            or c.startswith(_RESULT_PREFIXES)
            or c.startswith("location_")
            or c.endswith(("_x_over_Lb_at_peak", "_time_s_at_peak"))
        ):
            continue
        if df[c].nunique(dropna=True) > 1:
            cols.append(c)
    return cols


def comfort_summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per case: worst |peak acceleration| (in/s^2) over the locations, where (the location, its
    label where the engine gives one), the bridge, the band and the flag."""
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
                "bridge": r.get(_BRIDGE, ""),
                "worst_location": r["location"],
                "worst_location_label": r.get("location_label", None),
                "acceleration_in_s2": r["acceleration_in_s2"],
                "front_axle_x_over_Lb_at_peak": r.get("acceleration_front_axle_x_over_Lb_at_peak", np.nan),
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


_US_SUFFIXES = ("_mph", "_ft", "_in", "_kip", "_kips", "_k_per_ft", "_in4", "_ksi")


def _one_to_one(cases: pd.DataFrame, a: str, b: str) -> bool:
    return bool(
        cases.groupby(a, dropna=False)[b].nunique(dropna=False).max() <= 1
        and cases.groupby(b, dropna=False)[a].nunique(dropna=False).max() <= 1
    )


def independent_inputs(cases: pd.DataFrame, columns: list[str]) -> list[str]:
    """``columns`` with those that determine one another one to one over ``cases`` (one row
    per case) merged: one per group, the report's unit preferred (``vehicle_speed_mph`` over
    ``vehicle_speed_m_s`` and over the speed parameter alpha on one bridge)."""
    groups: list[list[str]] = []
    for c in columns:
        for g in groups:
            if _one_to_one(cases, g[0], c):
                g.append(c)
                break
        else:
            groups.append([c])
    out = []
    for g in groups:
        us = [c for c in g if c.endswith(_US_SUFFIXES)]
        out.append(us[0] if us else g[0])
    return out


def _determined_by(cases: pd.DataFrame, by: list[str], c: str) -> bool:
    """Whether ``c`` takes one value for each combination of ``by`` over ``cases``."""
    return bool(cases.groupby(by, dropna=False)[c].nunique(dropna=False).max() <= 1)


def _per_case(acc: pd.DataFrame) -> pd.DataFrame:
    """One row per case: the row of its worst |acceleration| location."""
    idx = acc.groupby("case_id", sort=False)["acceleration_in_s2"].apply(lambda v: v.abs().idxmax())
    return acc.loc[idx.to_numpy()]


def _envelope(cases: pd.DataFrame, c: str) -> pd.DataFrame:
    """Per value of ``c``: the worst, the median and the least of the cases' worst |acceleration|
    over the cases that share it, and their number."""
    a = cases.assign(_a=cases["acceleration_in_s2"].abs())
    g = a.groupby(c, sort=True)["_a"]
    return pd.DataFrame(
        {
            "worst_acceleration_in_s2": g.max(),
            "median_acceleration_in_s2": g.median(),
            "least_acceleration_in_s2": g.min(),
            "n_cases": g.size(),
        }
    ).reset_index()


def _plot_envelope(env: pd.DataFrame, c: str, title: str):
    from bridgevib import plotting

    plt = plotting._pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    x = env[c].to_numpy(dtype=float)
    ax.fill_between(
        x,
        env["least_acceleration_in_s2"],
        env["worst_acceleration_in_s2"],
        color="0.85",
        label="range over the other inputs",
        gid="envelope_range",
    )
    ax.plot(x, env["worst_acceleration_in_s2"], "o-", ms=4, color="crimson", label="worst", gid="curve")
    ax.plot(x, env["median_acceleration_in_s2"], "s--", ms=4, color="0.2", label="median", gid="curve")
    ax.axhline(100.0, color="crimson", linestyle=":", linewidth=1.2, label="comfort limit 100 in/s$^2$")
    ax.set_xlabel(plotting._axis_label(c))
    ax.set_ylabel("peak |acceleration| (in/s$^2$)")
    ax.set_ylim(bottom=0.0)
    ax.set_title(title, fontsize=9)
    plotting.legend_outside(ax)
    return fig


def _input_text(r: pd.Series, cols: list[str]) -> str:
    parts = []
    for c in cols:
        v = r.get(c)
        parts.append(f"{c} = {v:g}" if isinstance(v, (int, float, np.number)) else f"{c} = {v}")
    return ", ".join(parts)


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
    for st in studies:
        d = ok if st is None else ok[ok["study"] == st]
        title = st or "all cases"
        lines += [f"## {title}", ""]
        acc = d[d["acceleration_in_s2"].notna()]
        if acc.empty:
            lines += ["no acceleration computed in this study", ""]
            continue
        cases = _per_case(acc)
        figs: list[tuple[str, str, str, set]] = []  # (what, png name, caption, case ids in it)

        def save(fig, stem, what, caption, data, ids, figs=figs):
            paths = plotting.save_figure(fig, out / stem)
            plt.close(fig)
            data.to_csv(out / f"{stem}.csv", index=False)
            figs.append((what, paths[0].name, caption, set(ids)))

        # design chart: every bridge of the study in one chart, each curve naming its bridges
        vary_raw = [c for c in varying_inputs(cases) if _numeric(cases[c])]
        alpha = next((c for c in _ALPHA if c in vary_raw), None)
        nu = next((c for c in _NU if c in vary_raw), None)
        vary_all = vary_raw
        if _BRIDGE in cases:  # a bridge's own numbers (its length, frequency) are the bridge
            vary_all = [c for c in vary_raw if not _determined_by(cases, [_BRIDGE], c)]
        if alpha and nu:
            bcol = _BRIDGE if _BRIDGE in cases else None
            fig = plotting.plot_design_chart(cases, alpha, nu, "acceleration_in_s2", bridge_col=bcol)
            fig.axes[0].set_title(f"{title}: design chart", fontsize=9)
            others = [c for c in independent_inputs(cases, vary_all) if not _determined_by(cases, [alpha, nu], c)]
            caption = "peak |acceleration| of each case's worst location against alpha, one curve per weight ratio"
            if bcol:
                caption += " (its bridges in the legend)"
            if others:
                caption += "; at each point the worst over " + ", ".join(others)
            cols = [c for c in (bcol, alpha, nu, "case_id", "location", "acceleration_in_s2") if c]
            save(fig, f"{_safe(title)}_design_chart", "design chart", caption, cases[cols], cases["case_id"])
        # parameter effects, split by bridge
        bridges = list(dict.fromkeys(cases[_BRIDGE])) if _BRIDGE in cases else [None]
        for b in bridges:
            cb = cases if b is None else cases[cases[_BRIDGE] == b]
            rb = acc if b is None else acc[acc[_BRIDGE] == b]
            where = f" on {b}" if b is not None and len(bridges) > 1 else ""
            label = f"{title}{where}"
            stem_b = _safe(title) + (f"_{_safe(b)}" if b is not None and len(bridges) > 1 else "")
            vary = independent_inputs(cb, [c for c in varying_inputs(cb) if _numeric(cb[c]) and c != _BRIDGE])
            for c in vary:
                others = [o for o in vary if o != c]
                if not others:
                    fig = plotting.plot_parameter_effect(rb, c, "acceleration_in_s2")
                    fig.axes[0].set_title(f"{label}: effect of {c}", fontsize=9)
                    caption = f"peak |acceleration| per location against {c}; no other input varies{where}"
                    data = rb[["case_id", "location", c, "acceleration_in_s2"]]
                    save(fig, f"{stem_b}_{_safe(c)}", f"effect of {c}{where}", caption, data, cb["case_id"])
                    if (rb["engine"] == "plate").all() and rb[c].nunique() <= 8:
                        beams = rb[rb["location"].str.startswith("beam")]
                        if len(beams):
                            fig = plotting.plot_distribution(beams, "acceleration_in_s2", group_col=c)
                            fig.axes[0].set_title(f"{label}: distribution across girders", fontsize=9)
                            save(
                                fig,
                                f"{stem_b}_{_safe(c)}_girders",
                                f"distribution across girders{where}",
                                f"peak |acceleration| per girder, one curve per {c}",
                                beams[["case_id", "location", c, "acceleration_in_s2"]],
                                cb["case_id"],
                            )
                    continue
                env = _envelope(cb, c)
                n = env["n_cases"]
                per = f"{n.min()}" if n.min() == n.max() else f"{n.min()} to {n.max()}"
                caption = (
                    f"envelope over the other inputs ({', '.join(others)}): at each {c}, the worst and the "
                    f"median over its {per} cases of each case's worst |acceleration|, and their range"
                )
                fig = _plot_envelope(
                    env,
                    c,
                    f"{label}: effect of {c}\neach case's worst location; envelope over {', '.join(others)}",
                )
                save(fig, f"{stem_b}_{_safe(c)}", f"effect of {c}{where}", caption, env, cb["case_id"])
        s = summ if st is None else summ[summ["study"] == st]
        if len(s):
            w = s.loc[s["acceleration_in_s2"].abs().idxmax()]
            wrow = cases[cases["case_id"] == w["case_id"]].iloc[0]
            shown = [f"*{what}*" for what, _, _, ids in figs if w["case_id"] in ids]
            loc = w["worst_location"]
            if isinstance(w.get("worst_location_label"), str) and w["worst_location_label"]:
                loc += f" ({w['worst_location_label']})"
            on = f" on {w['bridge']}" if isinstance(w.get("bridge"), str) and w["bridge"] else ""
            inputs = independent_inputs(cases, [c for c in vary_all if c != _BRIDGE])
            lines += [
                f"worst: {w['acceleration_in_s2']:.2f} in/s^2 at {loc}{on} ({w['comfort_band']}), case "
                f"{w['case_id']}" + (f" ({_input_text(wrow, inputs)})" if inputs else "") + "; "
                f"{int(s['exceeds_comfort_limit'].sum())} of {len(s)} cases exceed 100 in/s^2"
                + (f"; it is in: {', '.join(shown)}" if shown else ""),
                "",
            ]
        for what, png, caption, _ in figs:
            lines += [f"![{what}]({png})", "", f"*{what}*: {caption}.", ""]
    failed = df[df["status"] != "ok"] if "status" in df else df.iloc[:0]
    if len(failed):
        lines += ["## Failed cases (no numbers: they did not finish)", "", "| study | case | error |", "|---|---|---|"]
        for cid, f in failed.groupby("case_id", sort=False):
            r = f.iloc[0]
            lines.append(f"| {r.get('study', '')} | {cid} | {r.get('error_type', '')}: {r.get('error', '')} |")
        lines.append("")
    lines += [
        "## Cases",
        "",
        "| study | case | bridge | worst location | where | in/s^2 | front axle x/L_b at peak | band | exceeds |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in summ.iterrows():
        lab = r["worst_location_label"] if isinstance(r["worst_location_label"], str) else ""
        lines.append(
            f"| {r['study']} | {r['case_id']} | {r['bridge']} | {r['worst_location']} | {lab} | "
            f"{r['acceleration_in_s2']:.2f} | {r['front_axle_x_over_Lb_at_peak']:.2f} | {r['comfort_band']} | "
            f"{'yes' if r['exceeds_comfort_limit'] else 'no'} |"
        )
    page = out / "index.md"
    page.write_text("\n".join(lines) + "\n")
    return page
