"""Every figure the command lines make reads cleanly: no text on another, nothing cut off.

Each figure is rendered as the command makes it, and the window extents (matplotlib's
``get_window_extent``) of its texts are compared: the title, the axis labels, the tick
labels, the texts placed on the axes (band labels), and the legend (its frame as one box).
"""

from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from bridgevib import plotting  # noqa: E402
from bridgevib.cli import main  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

PLATE_CASE = """
engine = "plate"
name = "Table 3.12, seven half-sine waves"
[bridge]
span_ft = 60
n_girders = 5
girder_spacing_ft = 8
slab_thickness_in = 7.5
girder = "36WF230"
[vehicle]
axle_load_kip = 72
speed_mph = 60
wheel_positions_ft = [0.0, 6.0]
[surface]
type = "half_sine"
waves_per_span = 7
amplitude_in = 0.5
[solver]
n_steps = 400
"""


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def _texts(fig):
    """(name, box) of every visible, non-empty text of ``fig``, a legend as one box."""
    r = fig.canvas.get_renderer()
    out = []

    def add(name, t):
        if t.get_visible() and t.get_text().strip():
            out.append((f"{name} {t.get_text()!r}", t.get_window_extent(r)))

    for i, ax in enumerate(fig.axes):
        add(f"axes {i} title", ax.title)
        add(f"axes {i} x label", ax.xaxis.label)
        add(f"axes {i} y label", ax.yaxis.label)
        lo, hi = sorted(ax.get_xlim())
        for t in ax.get_xticklabels():
            if lo <= t.get_position()[0] <= hi:
                add(f"axes {i} x tick", t)
        lo, hi = sorted(ax.get_ylim())
        for t in ax.get_yticklabels():
            if lo <= t.get_position()[1] <= hi:
                add(f"axes {i} y tick", t)
        for t in ax.texts:
            add(f"axes {i} text", t)
        if ax.get_legend() is not None:
            out.append((f"axes {i} legend", ax.get_legend().get_window_extent(r)))
    for k, leg in enumerate(fig.legends):
        out.append((f"figure legend {k}", leg.get_window_extent(r)))
    if getattr(fig, "_suptitle", None) is not None:
        add("suptitle", fig._suptitle)
    return out


def assert_text_clear(fig, saved_tight: bool = False):
    """No two texts of ``fig`` overlap, none leaves the figure, and no legend covers the data.

    ``saved_tight``: the figure is saved with ``bbox_inches="tight"`` (the saved image grows to
    hold every text), so leaving the canvas cuts nothing off and is not checked."""
    fig.canvas.draw()
    texts = _texts(fig)
    assert texts
    page = fig.bbox
    for name, b in [] if saved_tight else texts:
        assert b.x0 >= page.x0 - 0.5 and b.x1 <= page.x1 + 0.5, f"{name} is cut off by the figure: {b} in {page}"
        assert b.y0 >= page.y0 - 0.5 and b.y1 <= page.y1 + 0.5, f"{name} is cut off by the figure: {b} in {page}"
    for i, (n1, b1) in enumerate(texts):
        for n2, b2 in texts[i + 1 :]:
            assert not b1.overlaps(b2), f"{n1} overlaps {n2}"
    r = fig.canvas.get_renderer()
    for name, b in texts:
        if "legend" in name:
            for ax in fig.axes:
                assert not b.overlaps(ax.get_window_extent(r)), f"{name} covers the data of an axes"


def test_the_checker_sees_an_overlap_and_a_cut_off_text():
    fig, ax = plt.subplots()
    ax.text(0.5, 0.5, "one label", transform=ax.transAxes)
    ax.text(0.52, 0.5, "another label", transform=ax.transAxes)
    with pytest.raises(AssertionError, match="overlaps"):
        assert_text_clear(fig)
    fig, ax = plt.subplots()
    ax.text(1.05, 0.5, "a band label far out of the figure", transform=ax.transAxes, clip_on=False)
    with pytest.raises(AssertionError, match="cut off"):
        assert_text_clear(fig)
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1], label="a curve")
    ax.legend()
    with pytest.raises(AssertionError, match="covers the data"):
        assert_text_clear(fig)


def _cli_figure(monkeypatch, tmp_path, argv):
    """The figure ``bridgevib run ... --plot`` saves."""
    saved = []
    real = plotting.save_figure

    def keep(fig, stem):
        saved.append(fig)
        return real(fig, stem)

    monkeypatch.setattr(plotting, "save_figure", keep)
    assert main([*argv, "--plot", "--out", str(tmp_path / "out")]) == 0
    assert len(saved) == 1
    return saved[0]


def _curve_labels(fig):
    return [ln.get_label() for ln in fig.axes[0].get_lines() if ln.get_gid() == "curve"]


def test_run_plot_continuous_one_curve_per_place_named_by_its_labels(monkeypatch, tmp_path, capsys):
    fig = _cli_figure(monkeypatch, tmp_path, ["run", "three_span_rough"])
    labels = _curve_labels(fig)
    # node 5 and the requested section x/L_b = 0.5 are one place: one curve, both names
    assert "node 5 = section x/L$_b$=0.5: span 2 midspan" in labels
    assert len(labels) == 9
    assert "node 1: span 1 at 0.25 of the span" in labels
    assert fig.axes[0].get_xlabel().startswith("front axle position x/L$_b$")
    assert_text_clear(fig)
    assert (tmp_path / "out" / "three_span_rough_acceleration.png").stat().st_size > 20_000


def test_run_plot_several_vehicles_says_whose_front_axle(monkeypatch, tmp_path, capsys):
    fig = _cli_figure(monkeypatch, tmp_path, ["run", "two_trucks_meeting"])
    assert fig.axes[0].get_xlabel().startswith("vehicle 1's front axle position x/L$_b$")
    assert "vehicle 1 of 2" in fig.axes[0].get_xlabel()
    assert_text_clear(fig)


def test_run_plot_plate(monkeypatch, tmp_path, capsys):
    case = tmp_path / "plate.toml"
    case.write_text(PLATE_CASE)
    fig = _cli_figure(monkeypatch, tmp_path, ["run", str(case)])
    labels = _curve_labels(fig)
    assert labels[0] == "beam 1 (left edge girder) at midspan"  # each with where it is
    assert fig.axes[0].get_xlabel().startswith("axle position x/L$_b$")
    assert_text_clear(fig)


def test_identical_histories_are_one_curve_and_different_ones_are_not():
    from bridgevib.results import Result

    t = np.linspace(0.0, 1.0, 101)
    a = np.sin(2 * np.pi * 3 * t)
    b = a * (1.0 + 1e-12)  # the same place, rounded differently
    c = a * 1.001  # another place
    res = Result("continuous", t, 1.2 * t, {"acceleration": (("node 1", "section x", "node 2"), np.c_[a, b, c])})
    fig = plotting.plot_history(res)
    assert _curve_labels(fig) == ["node 1 = section x", "node 2"]


@pytest.mark.parametrize(
    "peaks",
    [
        np.geomspace(25.0, 300.0, 100),  # the leftmost band partly in view
        np.geomspace(3.0, 2500.0, 300),  # every band
        np.full(40, 120.0),  # one bar
        np.array([]),  # nothing finished
    ],
    ids=["common", "wide", "one-bar", "empty"],
)
def test_peak_histogram_reads_cleanly(peaks):
    fig = plotting.plot_peak_histogram(peaks, title="64-80-64 ft 36WF170")
    ax = fig.axes[0]
    assert_text_clear(fig)
    fig.canvas.draw()
    ticks = [t.get_text() for t in ax.get_xticklabels() if ax.get_xlim()[0] <= t.get_position()[0] <= ax.get_xlim()[1]]
    assert "100" in ticks and all("times" not in t and "^" not in t for t in ticks), ticks
    bands = [t for t in ax.texts if t.get_gid() == "ww_band_label"]
    assert bands  # at least the widest band is labelled
    for t in bands:  # whole words of Table 1.1, each inside the axes
        assert t.get_text()[0].isupper()
    assert f"(n = {peaks.size})" in ax.get_title()


def test_peak_histogram_counts_the_peaks():
    peaks = np.array([30.0, 45.0, 120.0, 130.0, 140.0, np.nan, -150.0])
    fig = plotting.plot_peak_histogram(peaks)
    bars = [p for p in fig.axes[0].patches if p.get_gid() == "curve"]
    assert bars and sum(p.get_height() for p in bars) == 6  # NaN left out; the magnitude of -150
    assert "(n = 6)" in fig.axes[0].get_title()


def _check_every_saved_figure(monkeypatch) -> list[str]:
    """Check every figure as it is saved (saved tight: no cut-off check); the names saved."""
    checked: list[str] = []
    real = plt.Figure.savefig

    def check(self, path, *a, **k):
        assert_text_clear(self, saved_tight=k.get("bbox_inches") == "tight")
        checked.append(Path(path).name)
        return real(self, path, *a, **k)

    monkeypatch.setattr(plt.Figure, "savefig", check)
    return checked


def test_sweep_report_figures_read_cleanly(tmp_path, monkeypatch):
    """Every figure `sweep report` draws of a small sweep of both engines (saved tight)."""
    import sweeps
    from sweeps.report import write_sweep_report

    base = {"vehicle": {"preset": "HS20-44", "speed_mph": 50}, "surface": {"type": "half_sine", "amplitude_in": 0.5}}
    grid = {
        "name": "small",
        "base": base,
        "product": {"vehicle.speed_mph": [30, 50, 70], "surface.waves_per_span": [0, 4]},
        "cases": [
            {"bridge": {"preset": "two-span 60-60"}},
            {"bridge": {"preset": "three-span 64-80-64"}},
        ],
    }
    assert sweeps.run(grid, out=tmp_path / "sweep").ok
    checked = _check_every_saved_figure(monkeypatch)
    write_sweep_report(tmp_path / "sweep", tmp_path / "report")
    assert len([p for p in checked if p.endswith(".png")]) >= 2, checked


def test_sweep_assess_figures_read_cleanly(tmp_path, monkeypatch):
    """Every figure `sweep assess` draws (peaks, convergence, sensitivity) of the shipped
    Monte Carlo sample, one bridge."""
    from sweeps.assess import assess_sweep, write_assessment

    checked = _check_every_saved_figure(monkeypatch)
    a = assess_sweep(ROOT / "notebooks" / "serviceability_small.parquet")
    write_assessment(a, tmp_path / "assess")
    stems = {p.split("_")[0] for p in checked}
    assert {"peaks", "convergence", "sensitivity"} <= stems, checked
