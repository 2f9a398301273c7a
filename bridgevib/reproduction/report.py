"""The reproduction report: every table of Chapters III to V computed and set beside the
published numbers, with the agreement summary, the reasons recorded for the tables that
disagree, and the figures (parameter effects and the history curves of the report's
Figures 3.4, 3.16-3.17, 4.5, 4.18, 5.3, 5.14).

``bridgevib reproduce all --report DIR`` writes ``DIR/index.md`` and ``DIR/*.png``.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pandas as pd

from . import tables as rp

__all__ = ["write_report", "summary_table", "summary_markdown"]

# the crossings of the report's history figures (4.5, 4.18, 5.3, 5.14)
THREE = {
    "engine": "continuous",
    "bridge": {"preset": "three-span 64-80-64", "damping_ratio": 0.02},
    "vehicle": {"preset": "HS20-44", "speed_mph": 60.0},
    "solver": {"n_steps": 2000},
}
# Chapter V as the report's two-span program computed it: without the nodal deflections under
# the axles (docs/continuous_model.md, "Two-span bridges").
TWO = {
    "engine": "continuous",
    "bridge": {"preset": "two-span 60-60", "damping_ratio": 0.02},
    "vehicle": {"preset": "HS20-44", "speed_mph": 60.0},
    "solver": {"n_steps": 2000},
    "model": {"axles_feel_nodal_deflections": False},
}


def _with(base: dict, **tables) -> dict:
    d = copy.deepcopy(base)
    for t, kv in tables.items():
        d.setdefault(t, {}).update(kv)
    return d


def _notes(table: str) -> str:
    """Why a table disagrees with the report, where it was chased (Chapter III: the
    misprints and open inputs of :data:`bridgevib.reproduction.plate.PUBLISHED_NOTES`)."""
    from .plate import PUBLISHED_NOTES

    return PUBLISHED_NOTES.get(table, "")


def summary_table(computed: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """One row per table: cells compared, median and worst |computed/published - 1| (by
    magnitude), signs agreeing, peak positions within 0.05 of x/L_b, and the note."""
    rows = []
    for t, df in computed.items():
        if "value" not in df:
            continue
        a = rp.agreement(df, t)
        rows.append(
            {
                "table": t,
                "cells": a["cells"],
                "withheld": a["withheld"],
                "median_dev": a.get("median_dev", np.nan),
                "worst_dev": a.get("worst_dev", np.nan),
                "sign_agreement": a.get("sign_agreement", np.nan),
                "position_within_0.05": a.get("position_within_0.05", np.nan),
                "note": _notes(t),
            }
        )
    return pd.DataFrame(rows)


def _fmt(v, pct=False):
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "-"
    if pct:
        return f"{v:.0%}"
    return f"{v:.1e}" if abs(v) < 0.01 and v != 0 else f"{v:.3f}"


def summary_markdown(summary: pd.DataFrame) -> str:
    lines = [
        "| table | cells | median \\|c/p-1\\| | worst | signs agree | peak x/L_b within 0.05 |",
        "|---|---|---|---|---|---|",
    ]
    for _, r in summary.iterrows():
        if r["withheld"]:
            lines.append(f"| {r['table']} | withheld | computed | | | |")
            continue
        lines.append(
            f"| {r['table']} | {r['cells']} | {_fmt(r['median_dev'])} | {_fmt(r['worst_dev'])} | "
            f"{_fmt(r['sign_agreement'], True)} | {_fmt(r['position_within_0.05'], True)} |"
        )
    return "\n".join(lines)


def _effect_figure(table: str, df: pd.DataFrame, ref: pd.DataFrame, out: Path):
    from ..plotting import legend_outside, pyplot, save_figure

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    pub = pd.to_numeric(ref["value"], errors="coerce") if "value" in ref else pd.Series(np.nan, index=ref.index)
    cases = list(dict.fromkeys(df["case"]))
    if len(cases) > 1 and all(df.loc[df["case"] == c, "varied_value"].nunique() == 1 for c in cases):
        # one run per case (Table 3.8's wheel positions A-F): peaks across the locations, one curve per case
        locs = list(dict.fromkeys(df["location"]))
        for case in cases:
            sub = df[df["case"] == case]
            xs = np.array([locs.index(v) for v in sub["location"]], dtype=float)
            (line,) = ax.plot(xs, np.abs(sub["value"].to_numpy()), "-", lw=1.2, label=str(case))
            py = np.abs(pub[sub.index].to_numpy())
            if np.any(np.isfinite(py)):
                ax.plot(xs, py, "o", ms=3.5, color=line.get_color(), mfc="none")
        ax.set_xticks(np.arange(len(locs)), locs, rotation=20 if len(locs) > 6 else 0)
        ax.set_xlabel(f"location (one curve per case: {df['varied'].iloc[0]})")
        cases = []
    for case in cases:
        sub = df[df["case"] == case]
        vv = list(dict.fromkeys(sub["varied_value"]))
        try:
            xs = np.array([float(v.split("-")[0]) if "-" in v[1:] else float(v) for v in vv])
            if not np.all(np.isfinite(xs)):  # e.g. mu = inf (Table 4.15): the values as categories
                raise ValueError(vv)
            ticks = None
        except ValueError:
            xs = np.arange(len(vv), dtype=float)
            ticks = vv
        for loc in dict.fromkeys(sub["location"]):
            m = (sub["location"] == loc).to_numpy()
            order = [vv.index(v) for v in sub["varied_value"][m]]
            y = np.abs(sub["value"].to_numpy()[m])
            (line,) = ax.plot(xs[order], y, "-", lw=1.2, label=f"{case + ': ' if len(cases) > 1 else ''}{loc}")
            py = np.abs(pub[sub.index[m]].to_numpy())
            if np.any(np.isfinite(py)):
                ax.plot(xs[order], py, "o", ms=3.5, color=line.get_color(), mfc="none")
        if ticks:
            ax.set_xticks(xs, ticks, rotation=20)
    if not ax.get_xlabel():
        ax.set_xlabel(df["varied"].iloc[0])
    unit = "dimensionless" if table in ("3.1", "3.2", "3.3") else "in/s$^2$"
    ax.set_ylabel(f"|acceleration| ({unit})")
    ax.set_title(f"Table {table}: computed (lines), published (circles)", fontsize=9)
    legend_outside(ax, fontsize=6)
    fig.tight_layout()
    paths = save_figure(fig, out / f"table_{table.replace('.', '_')}")
    plt.close(fig)
    return paths[0].name


#: The history figures of the report page (Figures 3.4, 3.16, 3.17, 4.5, 4.18, 5.3, 5.14).
N_HISTORY_FIGURES = 7


CONVERGENCE_TABLES = ("3.1", "3.2", "3.3", "4.2", "5.1")


def _peak_against_steps(table: str):
    """The computed peak |acceleration| (in/s^2) over the whole crossing at the table's location
    for each of its runs: ``(N values, peaks, location)`` (Tables 4.2 and 5.1)."""
    from ..case import build_case
    from ..units import IN

    ref = rp.reference_table(table)
    loc = rp._node_label(ref["location"].iloc[0])
    ns, peaks = [], []
    for _, _, value, d in rp.table_cases(table):
        res = build_case(d).run()
        v, _ = res.peak("acceleration", loc)
        ns.append(float(value))
        peaks.append(abs(v) / IN)
    return np.array(ns), np.array(peaks), ref["location"].iloc[0]


def _convergence_figure(table: str, df: pd.DataFrame, ref: pd.DataFrame, out: Path):
    """A convergence table (values at given front-axle positions against N or n1): per location
    a panel, one curve per position (computed lines, published circles); for Tables 4.2 and 5.1
    also the peak over the whole crossing against N, which is what converges."""
    from ..plotting import legend_outside, pyplot, save_figure

    plt = pyplot()
    pub = pd.to_numeric(ref["value"], errors="coerce") if "value" in ref else pd.Series(np.nan, index=ref.index)
    locs = list(dict.fromkeys(df["location"]))
    peak_panel = table in ("4.2", "5.1")
    n = len(locs) + int(peak_panel)
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n + 1.6, 4.0), squeeze=False)
    axes = axes[0]
    xs_all = pd.to_numeric(df["x_over_Lb"], errors="coerce")
    positions = sorted(xs_all.dropna().unique())
    cmap = plt.get_cmap("viridis")
    colors = {p: cmap(i / max(len(positions) - 1, 1)) for i, p in enumerate(positions)}
    varied = df["varied"].iloc[0]
    for ax, loc in zip(axes, locs, strict=False):
        m = df["location"] == loc
        for p in positions:
            mm = (m & (xs_all == p)).to_numpy()
            x = pd.to_numeric(df["varied_value"][mm], errors="coerce").to_numpy(dtype=float)
            o = np.argsort(x)
            y = np.abs(df["value"].to_numpy(dtype=float)[mm])[o]
            ax.plot(x[o], y, "-", color=colors[p], lw=1.2, label=f"x/L_b = {p:g}")
            py = np.abs(pub[df.index[mm]].to_numpy(dtype=float))[o]
            if np.any(np.isfinite(py)):
                ax.plot(x[o], py, "o", ms=3.5, color=colors[p], mfc="none")
        ax.set_xlabel(varied)
        ax.set_title(str(loc), fontsize=8)
    unit = "dimensionless" if table in ("3.1", "3.2", "3.3") else "in/s$^2$"
    axes[0].set_ylabel(f"|acceleration| at the given position ({unit})")
    if peak_panel:
        ax = axes[-1]
        ns, peaks, loc = _peak_against_steps(table)
        o = np.argsort(ns)
        ax.plot(ns[o], peaks[o], "o-", color="crimson", lw=1.5, label="peak over the crossing")
        last = peaks[o][-1]
        for nv, pv in zip(ns[o], peaks[o], strict=True):
            ax.annotate(f"{pv / last - 1:+.1%}", (nv, pv), textcoords="offset points", xytext=(0, 6), fontsize=7)
        ax.set_xlabel(varied)
        ax.set_ylabel("peak |acceleration| over the crossing (in/s$^2$)")
        ax.set_title(f"{loc}: peak against N (change relative to the finest N)", fontsize=8)
        ax.set_ylim(bottom=0.0, top=1.2 * float(np.max(peaks)))
    legend_outside(axes[len(locs) - 1], fontsize=7)
    fig.suptitle(
        f"Table {table}: convergence; computed (lines), published (circles), one colour per front-axle position",
        fontsize=9,
    )
    fig.tight_layout()
    paths = save_figure(fig, out / f"table_{table.replace('.', '_')}")
    plt.close(fig)
    return paths[0].name


def _history_figures(out: Path, bar=None) -> list[tuple[str, str]]:
    """The report's history figures, from the engines (each counted on ``bar``)."""
    from ..case import build_case
    from ..plotting import legend_below, plot_history, pyplot, save_figure

    plt = pyplot()
    figs = []
    specs = [
        (
            "Figure 4.5: three-span 64-80-64 ft, HS 20-44, 60 mph, level: midspan nodes",
            dict(THREE),
            "acceleration",
            ["node 2", "node 5", "node 8"],
            "fig_4_5",
        ),
        (
            "Figure 4.18: three-span, four half-sine waves of 0.5 in: node 5",
            _with(THREE, surface={"type": "half_sine", "waves_per_span": 4, "amplitude_in": 0.5}),
            "acceleration",
            ["node 5"],
            "fig_4_18",
        ),
        (
            "Figure 5.3: two-span 60-60 ft, HS 20-44, 60 mph, level: midspan nodes",
            dict(TWO),
            "acceleration",
            ["node 2", "node 5"],
            "fig_5_3",
        ),
        (
            "Figure 5.14: two-span, four half-sine waves of 0.5 in: node 5",
            _with(TWO, surface={"type": "half_sine", "waves_per_span": 4, "amplitude_in": 0.5}),
            "acceleration",
            ["node 5"],
            "fig_5_14",
        ),
    ]
    plate60 = {
        "engine": "plate",
        "bridge": {"preset": "five-girder-60ft", "girder": "36WF230"},
        "vehicle": {"preset": "HS20-44", "speed_mph": 60.0, "wheel_positions_ft": [0.0, 6.0]},
        "solver": {"n_steps": 400, "n1": 6},
    }
    specs = [
        (
            "Figure 3.4: 60 ft B.P.R. bridge, 44 ft roadway, HS 20-44 right wheel over beam 2",
            {
                "engine": "plate",
                "bridge": {"preset": "BPR-44", "span_ft": 60.0},
                "vehicle": {"preset": "HS20-44", "speed_mph": 60.0, "wheel_positions_ft": [1.8, 7.8]},
                "solver": {"n_steps": 400, "n1": 6},
            },
            "acceleration",
            None,
            "fig_3_4",
        )
    ] + specs
    for title, q, loc, stem in [
        (
            "Figure 3.16: interacting force of wheel 1; level, 7 and 12 half-sine waves of 0.5 in",
            "interacting_force",
            "wheel 1",
            "fig_3_16",
        ),
        (
            "Figure 3.17: acceleration of beam 5; level, 7 and 12 half-sine waves of 0.5 in",
            "acceleration",
            "beam 5",
            "fig_3_17",
        ),
    ]:
        fig = None
        for waves in (0, 7, 12):
            case = _with(plate60, surface={"type": "half_sine", "waves_per_span": waves, "amplitude_in": 0.5})
            res = build_case(case).run()
            if fig is None:
                fig = plot_history(res, quantity=q, locations=[loc], units="us", comfort_bands=False)
            else:
                plot_history(res, quantity=q, locations=[loc], units="us", comfort_bands=False, ax=fig.axes[0])
            [ln for ln in fig.axes[0].get_lines() if ln.get_gid() == "curve"][-1].set_label(f"{waves} half-sine waves")
        legend_below(fig.axes[0])
        fig.axes[0].set_title(title, fontsize=8)
        p = save_figure(fig, out / stem)
        plt.close(fig)
        figs.append((title, p[0].name))
        if bar is not None:
            bar.update(1)
    for title, case, q, locs, stem in specs:
        res = build_case(case).run()
        fig = plot_history(res, quantity=q, locations=locs, units="us")
        fig.axes[0].set_title(title, fontsize=8)
        p = save_figure(fig, out / stem)
        plt.close(fig)
        figs.append((title, p[0].name))
        if bar is not None:
            bar.update(1)
    return figs


def write_report(tables, directory, jobs: int = 1, progress: bool = False) -> Path:
    """Compute ``tables`` and write the Markdown page with its PNGs into ``directory``
    (``progress``: a bar on stderr, when it is a terminal)."""
    from ..progress import progress_bar

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    bar = progress_bar(len(tables) + N_HISTORY_FIGURES, desc="report", unit="step", enabled=progress)
    computed = {}
    for t in tables:
        bar.set_description_str(f"table {t}")
        computed[t] = rp.compute_table(t, jobs=jobs)
        bar.update(1)
    summary = summary_table(computed)
    summary.to_csv(out / "summary.csv", index=False)
    lines = [
        "# Reproduction of Aramraks (1975), Chapters III to V",
        "",
        "Computed by `bridgevib reproduce all --report DIR`. Deviations are "
        "|computed/published - 1| with the peaks compared by magnitude; positions are the "
        "front-axle x/L_b of the signed peak. Withheld tables have no published numbers here.",
        "",
        "## Summary",
        "",
        summary_markdown(summary),
        "",
    ]
    for t, df in computed.items():
        ref = rp.reference_table(t)
        lines += [f"## Table {t}", ""]
        note = _notes(t)
        if note:
            lines += [f"*Note:* {note}", ""]
        if "value" not in df:
            cols = list(df.columns)
            lines += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
            lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in df.itertuples(index=False)]
            lines.append("")
            continue
        a = rp.agreement(df, t)
        if not a["withheld"]:
            lines += [
                f"median {_fmt(a['median_dev'])}, worst {_fmt(a['worst_dev'])}, signs "
                f"{_fmt(a['sign_agreement'], True)}, positions within 0.05: "
                f"{_fmt(a['position_within_0.05'], True)} ({a['cells']} cells)",
                "",
            ]
        try:
            png = (_convergence_figure if t in CONVERGENCE_TABLES else _effect_figure)(t, df, ref, out)
            lines += [f"![Table {t}]({png})", ""]
        except Exception as e:  # a figure must not hide the numbers
            lines += [f"(figure not drawn: {e})", ""]
        pub = ref["value"] if "value" in ref else pd.Series([""] * len(df))
        pubx = ref["x_over_Lb"] if "x_over_Lb" in ref else pd.Series([""] * len(df))
        lines += [
            "| case | varied | location | computed | x/L_b | published | x/L_b |",
            "|---|---|---|---|---|---|---|",
        ]
        for (_, c), p, px in zip(df.iterrows(), pub, pubx, strict=True):
            lines.append(
                f"| {c['case']} | {c['varied']}={c['varied_value']} | {c['location']} | "
                f"{c['value']:.6g} | {c['x_over_Lb']:.2f} | {p} | {px} |"
            )
        lines.append("")
    lines += ["## History curves", ""]
    bar.set_description_str("history figures")
    for title, png in _history_figures(out, bar):
        lines += [f"### {title}", "", f"![{title}]({png})", ""]
    bar.close()
    page = out / "index.md"
    page.write_text("\n".join(lines))
    return page
