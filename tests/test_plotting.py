"""Tests of bridgevib.plotting: figure content, not only that it ran."""

try:  # the package may not be installed in the venv: fall back to the source tree
    import bridgevib  # noqa: F401
except ModuleNotFoundError:  # pragma: no cover
    import sys as _sys
    from pathlib import Path as _Path

    _sys.path.insert(0, str(_Path(__file__).resolve().parents[1]))

import subprocess
import sys
from pathlib import Path

import matplotlib as mpl
import numpy as np
import pandas as pd
import pytest

from bridgevib.errors import InputError
from bridgevib.results import Result
from bridgevib.units import IN

mpl.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from bridgevib import plotting  # noqa: E402


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def _result():
    n = 51
    x = np.linspace(0.0, 1.25, n)
    t = np.linspace(0.0, 1.0, n)
    a1 = 1.5 * np.sin(2 * np.pi * 3 * t)  # m/s^2: peak 59 in/s^2
    a2 = -3.0 * np.sin(np.pi * t)  # peak -118 in/s^2 (beyond the limit)
    d = 0.01 * np.sin(np.pi * t)
    return Result(
        engine="plate",
        time_s=t,
        x_over_Lb=x,
        histories={
            "acceleration": (("beam 1", "beam 2"), np.column_stack([a1, a2])),
            "deflection": (("beam 1",), d[:, None]),
        },
    )


def _curves(ax):
    return [l for l in ax.get_lines() if l.get_gid() == "curve"]


def _limits(ax):
    return [l for l in ax.get_lines() if l.get_gid() == "comfort_limit"]


def test_modules_do_not_import_matplotlib():
    code = (
        "import sys, bridgevib, bridgevib.plotting, bridgevib.comfort; "
        "assert 'matplotlib' not in sys.modules, 'matplotlib imported'; "
        "assert 'bridgevib.plotting' in sys.modules; "
        "import importlib; sys.modules.pop('bridgevib.plotting'); "
        "importlib.reload(bridgevib); assert 'bridgevib.plotting' not in sys.modules"
    )
    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=str(Path(__file__).resolve().parents[1])
    )
    assert r.returncode == 0, r.stderr


def test_plot_history_acceleration_us():
    res = _result()
    fig = plotting.plot_history(res)
    ax = fig.axes[0]
    curves = _curves(ax)
    assert [c.get_label() for c in curves] == ["beam 1", "beam 2"]
    np.testing.assert_allclose(curves[0].get_xdata(), res.x_over_Lb)
    np.testing.assert_allclose(curves[1].get_ydata(), res.history("acceleration", "beam 2") / IN)
    assert ax.get_xlabel() == "axle position x/L$_b$ (from the left end)"  # a plate result: one axle
    assert "acceleration" in ax.get_ylabel() and "in/s" in ax.get_ylabel()
    lims = _limits(ax)
    assert sorted(l.get_ydata()[0] for l in lims) == pytest.approx([-100.0, 100.0])
    assert "comfort limit 100" in lims[0].get_label()
    # bands reached by +/-1.1 * 118.1 in/s^2: six bands (up to "Unpleasant to some"), both signs
    bands = [p for p in ax.patches if p.get_gid() == "ww_band"]
    assert len(bands) == 12
    texts = [t.get_text() for t in ax.texts if t.get_gid() == "ww_band_label"]
    # labels only on bands at least 5 % of the half-range tall (here from 10 in/s^2 up)
    assert texts == ["Perceptible to some", "Perceptible", "Unpleasant to few", "Unpleasant to some"]
    assert "Wright-Walker" in bands[0].get_label()
    top = 1.1 * 3.0 / IN
    assert ax.get_ylim() == pytest.approx((-top, top))


def test_plot_history_si_one_location_no_bands():
    res = _result()
    fig = plotting.plot_history(res, locations=["beam 1"], units="si", comfort_bands=False)
    ax = fig.axes[0]
    assert len(_curves(ax)) == 1 and not _limits(ax)
    assert not [p for p in ax.patches if p.get_gid() == "ww_band"]
    np.testing.assert_allclose(_curves(ax)[0].get_ydata(), res.history("acceleration", "beam 1"))
    assert "m/s" in ax.get_ylabel()


def test_plot_history_si_limit_in_m_s2_and_other_quantity():
    res = _result()
    ax = plotting.plot_history(res, units="si").axes[0]
    assert max(l.get_ydata()[0] for l in _limits(ax)) == pytest.approx(2.54)
    ax2 = plotting.plot_history(res, quantity="deflection").axes[0]
    assert not _limits(ax2)
    np.testing.assert_allclose(_curves(ax2)[0].get_ydata(), res.history("deflection", "beam 1") / IN)
    assert ax2.get_ylabel() == "deflection (in)"


def test_plot_history_on_given_axes():
    fig, (a, b) = plt.subplots(1, 2)
    out = plotting.plot_history(_result(), ax=b)
    assert out is fig and len(_curves(b)) == 2 and not _curves(a)


@pytest.mark.parametrize(
    "kw, param",
    [
        ({"quantity": "jerk"}, "quantity"),
        ({"locations": ["beam 9"]}, "locations"),
        ({"units": "imperial"}, "units"),
    ],
)
def test_plot_history_bad_input(kw, param):
    with pytest.raises(InputError, match=f"'{param}'"):
        plotting.plot_history(_result(), **kw)


def _sweep_df():
    rows = []
    for v in (50.0, 30.0, 40.0):  # unsorted on purpose
        for i, loc in enumerate(["beam 10", "beam 2", "beam 1"]):
            rows.append({"speed_mph": v, "location": loc, "acceleration_in_s2": -(v + 10 * i)})
    return pd.DataFrame(rows)


def test_plot_parameter_effect():
    df = _sweep_df()
    ax = plotting.plot_parameter_effect(df, "speed_mph", "acceleration_in_s2").axes[0]
    curves = _curves(ax)
    assert [c.get_label() for c in curves] == ["beam 1", "beam 2", "beam 10"]  # natural order
    np.testing.assert_allclose(curves[0].get_xdata(), [30, 40, 50])
    np.testing.assert_allclose(curves[0].get_ydata(), [50, 60, 70])  # |-(v + 20)|
    np.testing.assert_allclose(curves[2].get_ydata(), [30, 40, 50])
    assert ax.get_xlabel() == "speed (mph)" or "speed" in ax.get_xlabel()
    assert ax.get_ylabel() == "peak |acceleration| (in/s$^2$)"
    assert [l.get_ydata()[0] for l in _limits(ax)] == [100.0]
    ax2 = plotting.plot_parameter_effect(
        df, "speed_mph", "acceleration_in_s2", magnitude=False, comfort_limit=False
    ).axes[0]
    assert not _limits(ax2)
    np.testing.assert_allclose(_curves(ax2)[0].get_ydata(), [-50, -60, -70])


def test_plot_parameter_effect_bad_columns():
    with pytest.raises(InputError, match="'varied'"):
        plotting.plot_parameter_effect(_sweep_df(), "span_ft", "acceleration_in_s2")
    with pytest.raises(InputError, match="'df'"):
        plotting.plot_parameter_effect(pd.DataFrame(), "a", "b")
    with pytest.raises(InputError, match="'comfort_limit'"):
        plotting.plot_parameter_effect(_sweep_df(), "speed_mph", "acceleration_in_s2", comfort_limit=-1.0)


def test_plot_distribution():
    df = _sweep_df()
    ax = plotting.plot_distribution(df, "acceleration_in_s2", group_col="speed_mph").axes[0]
    curves = _curves(ax)
    assert len(curves) == 3
    assert [t.get_text() for t in ax.get_xticklabels()] == ["beam 1", "beam 2", "beam 10"]
    # speed 30: beam 1 -> 50, beam 2 -> 40, beam 10 -> 30
    np.testing.assert_allclose(curves[0].get_xdata(), [0, 1, 2])
    np.testing.assert_allclose(curves[0].get_ydata(), [50, 40, 30])
    assert curves[0].get_label() == "speed_mph = 30.0"
    assert len(_limits(ax)) == 1
    ax1 = plotting.plot_distribution(df[df.speed_mph == 40.0], "acceleration_in_s2").axes[0]
    assert len(_curves(ax1)) == 1


def test_plot_design_chart():
    alpha = np.array([0.05, 0.1, 0.15, 0.2])
    rows = [{"alpha": a, "weight_ratio": w, "acceleration_m_s2": w * 10 * a} for w in (0.2, 0.1) for a in alpha[::-1]]
    df = pd.DataFrame(rows)
    ax = plotting.plot_design_chart(df, "alpha", "weight_ratio", "acceleration_m_s2").axes[0]
    curves = _curves(ax)
    assert [c.get_label() for c in curves] == ["weight ratio 0.1", "weight ratio 0.2"]
    np.testing.assert_allclose(curves[1].get_xdata(), alpha)
    np.testing.assert_allclose(curves[1].get_ydata(), 2.0 * alpha)
    assert [l.get_ydata()[0] for l in _limits(ax)] == [pytest.approx(2.54)]
    assert "alpha" in ax.get_xlabel() and "T_b" in ax.get_xlabel()
    assert ax.get_ylabel() == "peak |acceleration| (m/s$^2$)"


def test_save_figure(tmp_path):
    fig = plotting.plot_history(_result())
    png, svg = plotting.save_figure(fig, tmp_path / "sub" / "hist")
    assert png.name == "hist.png" and svg.name == "hist.svg"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<svg" in svg.read_text()[:2000]
    with pytest.raises(InputError, match="'fig'"):
        plotting.save_figure("not a figure", tmp_path / "x")


def test_comfort_limit_for_column():
    assert plotting.comfort_limit_for_column("acceleration_in_s2") == 100.0
    assert plotting.comfort_limit_for_column("acceleration_m_s2") == pytest.approx(2.54)
    assert plotting.comfort_limit_for_column("deflection_in") is None
    assert plotting.comfort_limit_for_column("acceleration_dimensionless") is None
