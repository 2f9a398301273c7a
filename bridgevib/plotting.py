"""Figures in the style of the report: histories, parameter effects, design charts.

matplotlib is imported lazily, inside the functions, never at module import (and
``bridgevib/__init__.py`` does not import this module): the numerical core runs
without it.  When there is no display (no ``DISPLAY`` / ``WAYLAND_DISPLAY`` on a
non-Windows, non-macOS system and no ``MPLBACKEND``), the Agg backend is selected.

Every function takes ``ax=None`` (a new figure is made) and returns the Figure.
Artists that carry meaning have a ``gid``: data curves ``"curve"``, the comfort
limit line(s) ``"comfort_limit"``, Wright-Walker band shading ``"ww_band"``.

Figures of the report these reproduce: histories against x/L_b (Figures 3.4, 4.5,
5.3) -> :func:`plot_history`; peak per girder / node against a parameter (Figures
3.2, 4.4, ...) -> :func:`plot_parameter_effect`; distribution of peaks across the
girders (Figure 3.3) -> :func:`plot_distribution`; Chapter VI design charts,
acceleration against alpha = v T_b / 2L per weight ratio (Figures 6.1, 6.2) ->
:func:`plot_design_chart`.
"""

from __future__ import annotations

import math
import os
import re
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .errors import InputError, check_choice
from .results import QUANTITIES
from .units import IN, OUTPUT_UNITS

__all__ = [
    "plot_history",
    "plot_parameter_effect",
    "plot_distribution",
    "plot_design_chart",
    "plot_peak_histogram",
    "save_figure",
    "comfort_limit_for_column",
    "pyplot",
]

_UNIT_TEXT = {
    "m_s2": "m/s$^2$",
    "in_s2": "in/s$^2$",
    "m": "m",
    "in": "in",
    "N_m": "N m",
    "kip_ft": "kip ft",
    "N": "N",
    "kip": "kip",
    "mph": "mph",
    "ft": "ft",
    "": "-",
}


def pyplot():
    """``matplotlib.pyplot``, imported at first use, on the Agg backend where there is no display
    (and no ``MPLBACKEND``): the one way every figure of the project gets it."""
    import matplotlib

    if "matplotlib.pyplot" not in sys.modules and not os.environ.get("MPLBACKEND"):
        headless = (sys.platform.startswith("linux") or "bsd" in sys.platform) and not (
            os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        )
        if headless:
            matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _fig_ax(ax):
    if ax is None:
        plt = pyplot()
        fig, ax = plt.subplots(figsize=(7.0, 4.5))
        return fig, ax
    return ax.figure, ax


def comfort_limit_for_column(col: str) -> float | None:
    """The report's 100 in/s^2 in the unit of an acceleration column name, else None.

    ``"acceleration_in_s2"`` -> 100.0, ``"..._m_s2"`` -> 2.54; other columns -> None.
    """
    from .comfort import COMFORT_LIMIT_IN_S2

    if not str(col).startswith("acceleration") or str(col).startswith("acceleration_dimensionless"):
        return None
    if str(col).endswith("in_s2"):
        return COMFORT_LIMIT_IN_S2
    if str(col).endswith("m_s2"):
        return COMFORT_LIMIT_IN_S2 * IN
    return None


def _resolve_limit(comfort_limit, value_col):
    if comfort_limit is True or comfort_limit is None:
        return comfort_limit_for_column(value_col)
    if comfort_limit is False:
        return None
    try:
        v = float(comfort_limit)
    except (TypeError, ValueError):
        raise InputError("comfort_limit", comfort_limit, "True, False or a number > 0") from None
    if not v > 0:
        raise InputError("comfort_limit", comfort_limit, "True, False or a number > 0")
    return v


def _draw_limit(ax, limit, unit_text, both_signs=False):
    kw = dict(color="crimson", linestyle="--", linewidth=1.2, gid="comfort_limit", zorder=3)
    ax.axhline(limit, label=f"comfort limit {limit:g} {unit_text}", **kw)
    if both_signs:
        ax.axhline(-limit, **kw)


def _check_columns(df, **cols):
    import pandas as pd

    if not isinstance(df, pd.DataFrame):
        raise InputError("df", type(df).__name__, "a pandas DataFrame")
    if df.empty:
        raise InputError("df", "empty DataFrame", "a DataFrame with at least one row")
    for arg, col in cols.items():
        if col is not None and col not in df.columns:
            raise InputError(arg, col, "a column of df (" + ", ".join(map(str, df.columns)) + ")")


def _natural_key(s):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", str(s))]


def _split_unit(col: str) -> tuple[str, str]:
    for u in sorted(_UNIT_TEXT, key=len, reverse=True):
        if u and str(col).endswith("_" + u):
            return str(col)[: -len(u) - 1], u
    return str(col), ""


def _peak_label(col: str, magnitude: bool) -> str:
    name, u = _split_unit(col)
    name = name.replace("_", " ")
    text = f"peak |{name}|" if magnitude else name
    return f"{text} ({_UNIT_TEXT[u]})" if u else text


def _limit_unit(col: str) -> str:
    return _UNIT_TEXT[_split_unit(col)[1]] if _split_unit(col)[1] else ""


def _axis_label(col: str) -> str:
    for u in sorted(_UNIT_TEXT, key=len, reverse=True):
        if u and str(col).endswith("_" + u):
            return f"{str(col)[: -len(u) - 1].replace('_', ' ')} ({_UNIT_TEXT[u]})"
    return str(col).replace("_", " ")


def _identical_groups(vals: np.ndarray, cols: list[int]) -> list[list[int]]:
    """The positions in ``cols`` grouped by identical histories (equal to 1e-9 of their largest
    value, NaN equal to NaN: the rounding of a position), in the order of their first
    appearance: one curve for locations that are one place (a requested section on a node)."""
    groups: list[list[int]] = []
    for k, j in enumerate(cols):
        for g in groups:
            a, b = vals[:, cols[g[0]]], vals[:, j]
            scale = float(np.nanmax(np.abs(a))) if np.any(np.isfinite(a)) else 0.0
            if np.allclose(a, b, rtol=0.0, atol=1e-9 * scale, equal_nan=True):
                g.append(k)
                break
        else:
            groups.append([k])
    return groups


def _curve_label(result, locs: list[str]) -> str:
    """A curve's legend entry: its location(s) and where they are ("node 5 = section
    x/L_b=0.5: span 2 midspan")."""
    info = getattr(result, "location_info", None) or {}
    where = list(dict.fromkeys(w for w in (info.get(loc, {}).get("location_label") for loc in locs) if w))
    name = " = ".join(loc.replace("x/L_b", "x/L$_b$") for loc in locs)
    if len(locs) == 1 and len(where) == 1 and where[0].startswith(locs[0]):
        return where[0]  # "beam 1 (left edge girder) at midspan" names itself
    return f"{name}: {'; '.join(where)}" if where else name


def _front_axle_label(result) -> str:
    """The x axis of a history: whose axle's position x/L_b it is."""
    if getattr(result, "engine", "") == "plate":
        return "axle position x/L$_b$ (from the left end)"
    info = getattr(result, "info", None) or {}
    n = int(info.get("n_vehicles", 1) or 1)
    if n <= 1:
        return "front axle position x/L$_b$ (from the left end)"
    direction = (info.get("vehicle_directions") or ["forward"])[0]
    entry = (info.get("vehicle_entry_times_s") or [0.0])[0]
    return (
        f"vehicle 1's front axle position x/L$_b$ (from the left end; vehicle 1 of {n}: {direction}, "
        f"enters at {entry:.3g} s)"
    )


# --------------------------------------------------------------------------- histories
def plot_history(
    result,
    quantity: str = "acceleration",
    locations: Sequence[str] | None = None,
    units: str = "us",
    comfort_bands: bool = True,
    ax=None,
):
    """History of one quantity against the front-axle position x/L_b.

    Parameters
    ----------
    result : bridgevib.results.Result
        A simulated crossing.
    quantity : str
        A key of ``result.histories`` (``"acceleration"``, ``"deflection"``, ...).
    locations : sequence of str, optional
        Locations to draw (default: all of the quantity's).
    units : {"us", "si"}
        ``"us"``: the report's units (in/s^2, in, kip ft, kip); ``"si"``.
    comfort_bands : bool
        For acceleration: shade the Wright-Walker transient bands (Table 1.1) that
        the plotted range reaches, behind the curves, and draw the 100 in/s^2 comfort
        limit at +/- the limit (accelerations are signed, positive downward).
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    check_choice("units", units, ("us", "si"))
    hist = getattr(result, "histories", None)
    if hist is None:
        raise InputError("result", type(result).__name__, "a bridgevib Result")
    if not getattr(result, "success", True):
        raise InputError(
            "result",
            f"a failed crossing ({getattr(result, 'message', '')})",
            "a crossing that finished: a failed one is not shown as numbers (its raw histories, "
            "NaN after the failed step, are in result.histories)",
        )
    check_choice("quantity", quantity, list(hist))
    labels, values = hist[quantity]
    labels = list(labels)
    if locations is None:
        locations = labels
    elif isinstance(locations, str):
        locations = [locations]
    for loc in locations:
        if loc not in labels:
            raise InputError("locations", loc, "locations of " + repr(quantity) + ": " + ", ".join(labels))
    if len(locations) == 0:
        raise InputError("locations", list(locations), "at least one location")
    dim = QUANTITIES.get(quantity, "dimensionless")
    si_u, us_u, f_us = OUTPUT_UNITS[dim]
    factor = f_us if units == "us" else 1.0
    unit = us_u if units == "us" else si_u
    unit_text = _UNIT_TEXT.get(unit, unit)
    x = np.asarray(result.x_over_Lb, dtype=float)

    vals = np.asarray(values, dtype=float)
    groups = _identical_groups(vals, [labels.index(loc) for loc in locations])
    names = [_curve_label(result, [locations[k] for k in g]) for g in groups]
    own_figure = ax is None
    if own_figure:  # room under the axes for the legend: one row per two curves, and the bands
        rows = (len(groups) + 1) // 2 + (2 if comfort_bands and quantity == "acceleration" else 0)
        fig, ax = pyplot().subplots(figsize=(7.5, 4.2 + 0.2 * rows), layout="constrained")
    else:
        fig = ax.figure
    ymax = 0.0
    for g, name in zip(groups, names, strict=True):
        y = vals[:, labels.index(locations[g[0]])] * factor
        ax.plot(x, y, label=name, gid="curve", zorder=2)
        if np.any(np.isfinite(y)):
            ymax = max(ymax, float(np.nanmax(np.abs(y))))
    ax.set_xlabel(_front_axle_label(result))
    ax.set_ylabel(f"{quantity.replace('_', ' ')} ({unit_text})" if unit else quantity.replace("_", " "))
    ax.axhline(0.0, color="0.6", linewidth=0.6, zorder=1)

    if comfort_bands and quantity == "acceleration":
        from .comfort import COMFORT_LIMIT_IN_S2, wright_walker_edges

        to_plot = 1.0 if units == "us" else IN  # in/s^2 -> plotted unit
        limit = COMFORT_LIMIT_IN_S2 * to_plot
        top = 1.1 * max(ymax, limit)
        shades = ["#f2f2f2", "#e3eef9"]
        for i, (lab, lo, hi) in enumerate(wright_walker_edges("transient", "in_s2")):
            lo, hi = lo * to_plot, hi * to_plot
            if lo >= top:
                break
            hi_c = min(hi, top)
            for sgn in (1, -1):
                a, b = sorted((sgn * lo, sgn * hi_c))
                ax.axhspan(
                    a,
                    b,
                    color=shades[i % 2],
                    alpha=0.8,
                    linewidth=0,
                    zorder=0,
                    gid="ww_band",
                    label="Wright-Walker bands (Table 1.1, transient)" if i == 0 and sgn == 1 else None,
                )
            if hi_c - lo >= 0.05 * top:  # label the bands tall enough to hold text
                # outside the data, right of the axes: a label never covers a curve
                ax.text(
                    1.01,
                    (lo + hi_c) / 2,
                    lab,
                    transform=ax.get_yaxis_transform(),
                    ha="left",
                    va="center",
                    fontsize=7,
                    color="0.35",
                    gid="ww_band_label",
                    clip_on=False,
                )
        _draw_limit(ax, limit, unit_text, both_signs=True)
        ax.set_ylim(-top, top)
    if x.size:
        ax.set_xlim(float(np.nanmin(x)), float(np.nanmax(x)))
    if own_figure:  # the figure's legend under everything of the axes: never on the x label
        handles, texts = ax.get_legend_handles_labels()
        fig.legend(handles, texts, loc="outside lower center", ncol=2, fontsize=7.5, frameon=False)
    else:
        legend_below(ax)
    return fig


def legend_below(ax, fontsize: int = 8):
    """The legend of ``ax`` under its x axis, outside the data (in as many columns as fit)."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    ncol = min(len(handles), 4 if max(len(t) for t in labels) < 30 else 2)
    return ax.legend(
        handles,
        labels,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.17),
        ncol=ncol,
        fontsize=fontsize,
        frameon=False,
    )


def legend_outside(ax, fontsize: int = 8):
    """The legend of ``ax`` right of the axes, outside the data."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    return ax.legend(
        handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=fontsize, borderaxespad=0.0
    )


def _ok_rows(df, ax=None):
    """The rows of cases that finished (``status == "ok"`` where the column exists); a note on
    ``ax`` says how many failed cases are not shown."""
    if "status" not in df.columns:
        return df
    ok = df[df["status"] == "ok"]
    if len(ok) < len(df) and ax is not None:
        n = df.loc[df["status"] != "ok", "case_id"].nunique() if "case_id" in df else len(df) - len(ok)
        ax.text(
            0.0,
            1.01,
            f"{n} failed case(s) not shown",
            transform=ax.transAxes,
            fontsize=7,
            color="crimson",
            va="bottom",
            gid="failed_note",
        )
    return ok


# --------------------------------------------------------------------------- parameter effects
def plot_parameter_effect(
    df,
    varied: str,
    value_col: str,
    location_col: str = "location",
    magnitude: bool = True,
    comfort_limit: bool | float = True,
    ax=None,
):
    """Peak per location (girder / node) against a varied parameter, one curve per location.

    Parameters
    ----------
    df : pandas.DataFrame
        One row per (parameter value, location), e.g. peaks of a sweep.
    varied : str
        Column of the varied parameter (x axis), e.g. ``"speed_mph"``.
    value_col : str
        Column of the peak (y axis), e.g. ``"acceleration_in_s2"``.
    location_col : str
        Column naming the location; one curve per distinct value.
    magnitude : bool
        Plot ``|value|`` (peaks are signed).
    comfort_limit : bool or float
        True: draw the 100 in/s^2 line when ``value_col`` is an acceleration in
        in/s^2 or m/s^2; a number: draw that value; False: none.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    _check_columns(df, varied=varied, value_col=value_col, location_col=location_col)
    if not isinstance(magnitude, (bool, np.bool_)):
        raise InputError("magnitude", magnitude, "True or False")
    limit = _resolve_limit(comfort_limit, value_col)
    fig, ax = _fig_ax(ax)
    df = _ok_rows(df, ax)
    for loc in sorted(df[location_col].unique(), key=_natural_key):
        d = df[df[location_col] == loc].sort_values(varied)
        y = d[value_col].to_numpy(dtype=float)
        ax.plot(
            d[varied].to_numpy(dtype=float),
            np.abs(y) if magnitude else y,
            marker="o",
            markersize=4,
            label=str(loc),
            gid="curve",
        )
    ax.set_xlabel(_axis_label(varied))
    ax.set_ylabel(_peak_label(value_col, magnitude))
    if limit is not None:
        _draw_limit(ax, limit, _limit_unit(value_col))
    legend_outside(ax)
    return fig


def plot_distribution(
    df,
    value_col: str,
    location_col: str = "location",
    group_col: str | None = None,
    magnitude: bool = True,
    comfort_limit: bool | float = True,
    ax=None,
):
    """Distribution of peaks across the girders (the report's Figure 3.3).

    Locations (in natural order: "beam 2" before "beam 10") on the x axis, the peak
    on the y axis, one curve per value of ``group_col`` (e.g. a case or a speed).

    Parameters
    ----------
    df : pandas.DataFrame
    value_col : str
        Column of the peak, e.g. ``"acceleration_in_s2"``.
    location_col : str
        Column naming the girder / node.
    group_col : str, optional
        One curve per distinct value; all rows one curve if None.
    magnitude : bool
        Plot ``|value|``.
    comfort_limit : bool or float
        As in :func:`plot_parameter_effect`.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    _check_columns(df, value_col=value_col, location_col=location_col, group_col=group_col)
    limit = _resolve_limit(comfort_limit, value_col)
    fig, ax = _fig_ax(ax)
    df = _ok_rows(df, ax)
    order = sorted(df[location_col].unique(), key=_natural_key)
    pos = {loc: i for i, loc in enumerate(order)}
    groups = (
        [(None, df)]
        if group_col is None
        else [(g, df[df[group_col] == g]) for g in sorted(df[group_col].unique(), key=_natural_key)]
    )
    for g, d in groups:
        d = d.assign(_pos=d[location_col].map(pos)).sort_values("_pos")
        y = d[value_col].to_numpy(dtype=float)
        ax.plot(
            d["_pos"].to_numpy(dtype=float),
            np.abs(y) if magnitude else y,
            marker="o",
            markersize=4,
            gid="curve",
            label=(f"{group_col} = {g}" if group_col is not None else _axis_label(value_col)),
        )
    ax.set_xticks(range(len(order)))
    ax.set_xticklabels([str(o) for o in order], rotation=0 if len(order) < 8 else 45)
    ax.set_xlabel(location_col.replace("_", " "))
    ax.set_ylabel(_peak_label(value_col, magnitude))
    if limit is not None:
        _draw_limit(ax, limit, _limit_unit(value_col))
    legend_outside(ax)
    return fig


# --------------------------------------------------------------------------- design chart
def plot_design_chart(
    df,
    alpha_col: str,
    weight_ratio_col: str,
    value_col: str,
    magnitude: bool = True,
    comfort_limit: bool | float = True,
    ax=None,
    bridge_col: str | None = None,
):
    """Chapter VI design chart: peak acceleration against alpha = v T_b / 2L, per weight ratio.

    Parameters
    ----------
    df : pandas.DataFrame
        One row per case.
    alpha_col : str
        Column of the speed parameter alpha = v T_b / (2 L) (dimensionless; v
        vehicle speed, T_b fundamental period of the bridge, L the span, or the
        centre span of a three-span bridge).
    weight_ratio_col : str
        Column of the vehicle-to-bridge weight ratio; one curve per distinct value.
    value_col : str
        Column of the peak acceleration, e.g. ``"acceleration_in_s2"``.
    magnitude : bool
        Plot ``|value|``.
    comfort_limit : bool or float
        True: the 100 in/s^2 line in the unit of ``value_col``; a number; False.
    ax : matplotlib Axes, optional
    bridge_col : str, optional
        Column naming the bridge of each row: every curve's label names its bridge(s).
        Several rows at one (alpha, weight ratio) point (other inputs varied) are drawn as
        their worst (largest magnitude).

    Returns
    -------
    matplotlib.figure.Figure
    """
    _check_columns(
        df, alpha_col=alpha_col, weight_ratio_col=weight_ratio_col, value_col=value_col, bridge_col=bridge_col
    )
    limit = _resolve_limit(comfort_limit, value_col)
    fig, ax = _fig_ax(ax)
    df = _ok_rows(df, ax)
    for w in sorted(df[weight_ratio_col].unique()):
        d = df[df[weight_ratio_col] == w]
        y = np.abs(d[value_col].to_numpy(dtype=float)) if magnitude else d[value_col].to_numpy(dtype=float)
        pts = d.assign(_y=y, _a=np.abs(y)).sort_values("_a").groupby(alpha_col, sort=True)["_y"].last()
        label = f"weight ratio {w:g}"
        if bridge_col is not None:
            label += ": " + ", ".join(str(b) for b in dict.fromkeys(d[bridge_col]))
        ax.plot(pts.index.to_numpy(dtype=float), pts.to_numpy(), marker="o", markersize=4, label=label, gid="curve")
    ax.set_xlabel(r"$\alpha = v\,T_b / 2L$")
    ax.set_ylabel(_peak_label(value_col, magnitude))
    if limit is not None:
        _draw_limit(ax, limit, _limit_unit(value_col))
    ax.set_xlim(left=0.0)
    if magnitude:
        ax.set_ylim(bottom=0.0)
    legend_outside(ax)
    return fig


# --------------------------------------------------------------------------- peaks histogram
def _drop_overlapping_texts(fig, texts, spans=None) -> None:
    """Remove, in order, each of ``texts`` that leaves its axes, leaves its span (``spans``:
    an (x0, x1) in data coordinates per text, or None) or overlaps one kept before it: a band
    too narrow for its label is then unlabelled, never half-labelled."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    kept = []
    for k, t in enumerate(texts):
        box = t.get_window_extent(r)
        frame = t.axes.get_window_extent(r)
        x0, x1 = frame.x0, frame.x1
        if spans is not None and spans[k] is not None:
            px = t.axes.transData.transform([(spans[k][0], 0.0), (spans[k][1], 0.0)])[:, 0]
            x0, x1 = max(x0, float(px.min())), min(x1, float(px.max()))
        inside = box.x0 >= x0 and box.x1 <= x1 and box.y0 >= frame.y0 and box.y1 <= frame.y1
        if not inside or any(box.overlaps(b) for b in kept):
            t.remove()
        else:
            kept.append(box)


def plot_peak_histogram(peaks_in_s2, title: str | None = None, ax=None):
    """Histogram of peak accelerations (one per crossing) on a log axis, over the Wright-Walker
    transient bands (Table 1.1), with the report's 100 in/s^2 limit and EN 1990 A2's 0.7 m/s^2.

    Parameters
    ----------
    peaks_in_s2 : array_like
        Peak |acceleration| of each crossing, in/s^2; NaN and values <= 0 are left out.
    title : str, optional
        The figure's title; ``"(n = ...)"``, the number of peaks drawn, is appended.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
        Band labels (gid ``"ww_band_label"``) inside the axes, each in its band, above the
        bars; a band too narrow for its label is shaded unlabelled.  The axis reads plain
        numbers (20, 50, 100, ...).  With a new figure the legend is under the axes.
    """
    from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

    from .comfort import COMFORT_LIMIT_IN_S2, EN1990_VERTICAL_LIMIT_M_S2, wright_walker_edges

    peak = np.abs(np.asarray(peaks_in_s2, dtype=float).ravel())
    peak = peak[np.isfinite(peak) & (peak > 0)]
    own_figure = ax is None
    if own_figure:
        fig, ax = pyplot().subplots(figsize=(7.5, 4.6), layout="constrained")
    else:
        fig = ax.figure
    en1990 = EN1990_VERTICAL_LIMIT_M_S2 / IN
    lo = max(min(peak.min() if peak.size else 1.0, en1990) / 1.5, 0.5)  # both limits in view
    hi = max(peak.max() if peak.size else COMFORT_LIMIT_IN_S2, COMFORT_LIMIT_IN_S2) * 1.5
    counts = np.zeros(0)
    if peak.size:
        counts, _, _ = ax.hist(peak, bins=np.geomspace(lo, hi, 50), color="C0", alpha=0.85, zorder=2, gid="curve")
    top = max(float(counts.max()) if counts.size else 1.0, 1.0)
    ax.set_ylim(0.0, 1.6 * top)  # the upper part of the axes holds the band labels, above the bars
    labels, spans = [], []
    for i, (lab, e0, e1) in enumerate(wright_walker_edges("transient", "in_s2")):
        a0, a1 = max(e0, lo), min(e1, hi)
        if a1 <= a0:
            continue
        ax.axvspan(a0, a1, color=("#f2f2f2" if i % 2 else "#e0e8f0"), zorder=0, gid="ww_band")
        spans.append((a0, a1))
        labels.append(
            ax.text(
                math.sqrt(a0 * a1),
                0.98,
                lab,
                rotation=90,
                va="top",
                ha="center",
                fontsize=7,
                transform=ax.get_xaxis_transform(),
                color="0.3",
                gid="ww_band_label",
            )
        )
    ax.axvline(
        COMFORT_LIMIT_IN_S2, color="C3", lw=1.6, zorder=3, label="report limit 100 in/s$^2$", gid="comfort_limit"
    )
    ax.axvline(
        en1990,
        color="C1",
        lw=1.2,
        ls="--",
        zorder=3,
        label=f"EN 1990 A2 {EN1990_VERTICAL_LIMIT_M_S2:g} m/s$^2$ (pedestrians)",
    )
    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    ax.xaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 3.0, 5.0)))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("worst peak |acceleration| of each crossing (in/s$^2$); bands: Table 1.1, transient")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel("cases")
    ax.set_title(f"{title + ': ' if title else ''}distribution of peaks (n = {peak.size})", fontsize=9)
    if own_figure:
        fig.legend(loc="outside lower center", ncol=2, fontsize=7.5, frameon=False)
    else:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    _drop_overlapping_texts(fig, labels, spans)
    return fig


def save_figure(fig, path_stem: str | os.PathLike) -> tuple[Path, Path]:
    """Write ``<path_stem>.png`` (150 dpi) and ``<path_stem>.svg``; returns both paths."""
    if not hasattr(fig, "savefig"):
        raise InputError("fig", type(fig).__name__, "a matplotlib Figure")
    stem = Path(path_stem)
    if stem.suffix.lower() in (".png", ".svg"):
        stem = stem.with_suffix("")
    if not stem.name:
        raise InputError("path_stem", str(path_stem), "a file path without extension")
    stem.parent.mkdir(parents=True, exist_ok=True)
    png, svg = stem.with_name(stem.name + ".png"), stem.with_name(stem.name + ".svg")
    fig.savefig(png, dpi=150, bbox_inches="tight")
    fig.savefig(svg, bbox_inches="tight")
    return png, svg
