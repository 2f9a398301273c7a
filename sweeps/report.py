"""``sweep report RESULTS [--out DIR] [--location PLACE]``: figures and a summary for any sweep's results.

For every study of the dataset (or the whole dataset when it has none), one section with all
its cases, whatever other studies share them (a case that several studies share, its
``study`` the names joined by commas, is in each of their sections):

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

``location`` (a location's label, "span 2 midspan", or its name, "node 5", or a position
x/L_b along the bridge, 0.5) names the place the question is about: the summary then gives
that place's answer (the worst |acceleration| there and how many cases exceed the limit
there, on the bridges that have it) beside the answer anywhere on the bridge.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from .rows import RESULT_PREFIXES as _RESULT_PREFIXES

__all__ = [
    "write_sweep_report",
    "comfort_summary",
    "varying_inputs",
    "independent_inputs",
    "study_names",
    "select_location",
]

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


#: Separates the names of the studies that share a case in its ``study`` column.
STUDY_SEPARATOR = ","


def study_names(study) -> list[str]:
    """The studies of a case: its ``study`` value split at the commas that join the names of
    the studies sharing it; ``[]`` for none."""
    if not isinstance(study, str) or not study:
        return []
    return [x for x in (t.strip() for t in study.split(STUDY_SEPARATOR)) if x]


def _study_order(values) -> list[str]:
    """The studies named in ``study`` values, in the grid's order: a shared case lists its
    studies in that order, so the order is the one every list agrees with (the first to
    appear first where none says)."""
    seen: dict[str, int] = {}
    after: dict[str, set[str]] = {}
    for v in values:
        names = study_names(v)
        for nm in names:
            seen.setdefault(nm, len(seen))
            after.setdefault(nm, set())
        for a, b in zip(names, names[1:], strict=False):
            after[a].add(b)
    before = {nm: sum(nm in after[o] for o in after) for nm in after}
    out: list[str] = []
    ready = sorted((nm for nm, k in before.items() if k == 0), key=seen.get)
    while ready:
        nm = ready.pop(0)
        out.append(nm)
        for b in after[nm]:
            before[b] -= 1
            if before[b] == 0:
                ready.append(b)
        ready.sort(key=seen.get)
    return out if len(out) == len(seen) else list(seen)


def _in_study(col: pd.Series, st: str) -> np.ndarray:
    return np.array([st in study_names(v) for v in col.tolist()], dtype=bool)


def select_location(df: pd.DataFrame, location) -> tuple[np.ndarray, str]:
    """The rows of the place ``location`` names, and how to say it.

    ``location``: a label (``"span 2 midspan"``, matched against ``location_label`` without
    regard to case), a location's name (``"node 5"``), or a number x/L_b in [0, 1] (the rows
    whose ``location_x_over_Lb`` is within 1e-9 of it).  Refused (naming what the dataset
    has) where no row matches.
    """
    from bridgevib.errors import InputError

    labels = df["location_label"].astype(object) if "location_label" in df else pd.Series(None, index=df.index)
    names = df["location"].astype(object) if "location" in df else pd.Series(None, index=df.index)
    try:
        x = float(location)
    except (TypeError, ValueError):
        x = None
    if x is not None:
        if not 0.0 <= x <= 1.0 or "location_x_over_Lb" not in df:
            raise InputError("location", location, "x/L_b in [0, 1] in a dataset with location_x_over_Lb")
        xl = pd.to_numeric(df["location_x_over_Lb"], errors="coerce").to_numpy(dtype=float)
        mask = np.abs(xl - x) <= 1e-9
        what = f"x/L_b = {x:g}"
    else:
        want = str(location).strip().lower()
        mask = (labels.map(lambda v: isinstance(v, str) and v.lower() == want)).to_numpy(dtype=bool)
        what = str(location)
        if not mask.any():
            mask = (names.map(lambda v: isinstance(v, str) and v.lower() == want)).to_numpy(dtype=bool)
    if not mask.any():
        have = list(dict.fromkeys(v for v in labels.tolist() if isinstance(v, str)))[:12]
        raise InputError(
            "location",
            location,
            "a location label of the dataset (" + ", ".join(have) + ", ...), a location name or x/L_b in [0, 1]",
        )
    return mask, what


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

    plt = plotting.pyplot()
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


def _place_line(summ_at: pd.DataFrame, what: str, n_all: int) -> str:
    """The answer at the place asked about: the worst there, how many of the cases exceed there."""
    if not len(summ_at):
        return f"at {what}: no case of these has this place"
    w = summ_at.loc[summ_at["acceleration_in_s2"].abs().idxmax()]
    loc = w["worst_location"]
    if (
        isinstance(w.get("worst_location_label"), str)
        and w["worst_location_label"]
        and w["worst_location_label"] != loc
    ):
        loc += f" ({w['worst_location_label']})"
    on = f" on {w['bridge']}" if isinstance(w.get("bridge"), str) and w["bridge"] else ""
    k = int(summ_at["exceeds_comfort_limit"].sum())
    have = "" if len(summ_at) == n_all else f" (the {len(summ_at)} of {n_all} whose bridge has it)"
    return (
        f"at {what}: {k} of {len(summ_at)} cases{have} exceed 100 in/s^2; worst {w['acceleration_in_s2']:.2f} "
        f"in/s^2 at {loc}{on}, case {w['case_id']}"
    )


def write_sweep_report(results, out=None, location=None) -> Path:
    """Write the figures and summary of a sweep's results; returns the page's path.

    Parameters
    ----------
    results : str or Path
        A sweep output folder or its ``results.parquet``.
    out : str or Path, optional
        Default ``RESULTS/report/``.
    location : str or float, optional
        The place asked about (:func:`select_location`): its answer heads the summary.
    """
    from bridgevib import plotting

    plt = plotting.pyplot()
    df = _load(results)
    at_mask, at_what = select_location(df, location) if location is not None else (None, "")
    out = Path(out) if out else (Path(results) if Path(results).is_dir() else Path(results).parent) / "report"
    out.mkdir(parents=True, exist_ok=True)
    summ = comfort_summary(df)
    summ.to_csv(out / "summary.csv", index=False)
    summ_at = comfort_summary(df[at_mask]) if at_mask is not None else None
    if summ_at is not None:
        summ_at.to_csv(out / "summary_at_location.csv", index=False)
    n_ex = int(summ["exceeds_comfort_limit"].sum()) if len(summ) else 0
    lines = ["# Sweep report", ""]
    if summ_at is not None:
        lines += [_place_line(summ_at, at_what, len(summ)) + ".", ""]
    lines += [
        f"{summ.shape[0]} cases computed, {summ.attrs['failed_cases']} failed; "
        f"{n_ex} exceed the 100 in/s^2 comfort limit at some location of the bridge (Wright-Walker, transient "
        "column).",
        "",
    ]
    ok = df[df["status"] == "ok"] if "status" in df else df
    studies = _study_order(pd.unique(ok["study"])) if "study" in ok else []
    for st in studies or [None]:
        d = ok if st is None else ok[_in_study(ok["study"], st)]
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
        s = summ if st is None else summ[_in_study(summ["study"], st)]
        if summ_at is not None and len(s):
            sa = summ_at if st is None else summ_at[_in_study(summ_at["study"], st)]
            lines += [_place_line(sa, at_what, len(s)) + ".", ""]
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
                f"{int(s['exceeds_comfort_limit'].sum())} of {len(s)} cases exceed 100 in/s^2 at some location"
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
            f"| {'; '.join(study_names(r['study']))} | {r['case_id']} | {r['bridge']} | {r['worst_location']} | "
            f"{lab} | "
            f"{r['acceleration_in_s2']:.2f} | {r['front_axle_x_over_Lb_at_peak']:.2f} | {r['comfort_band']} | "
            f"{'yes' if r['exceeds_comfort_limit'] else 'no'} |"
        )
    page = out / "index.md"
    page.write_text("\n".join(lines) + "\n")
    return page
