"""What the user reads: a failed case shown without numbers, every location with its
coordinates, every quantity in SI and US units, reports that do not slice silently, whole
reproduction tables, the CLI conventions, and figures whose legends and labels stay off the data."""

import io
import subprocess
import sys
from pathlib import Path

import matplotlib as mpl
import numpy as np
import pandas as pd
import pytest

from bridgevib.case import build_case
from bridgevib.cli import main
from bridgevib.errors import InputError
from bridgevib.results import Result, signed_peak
from bridgevib.units import FT, IN, KIP

mpl.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from bridgevib import plotting  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

TWO_SPAN = {
    "engine": "continuous",
    "bridge": {"preset": "two-span 60-60"},
    "vehicle": {"preset": "HS20-44", "speed_mph": 60.0},
    "solver": {"n_steps": 300},
}
FAILING = """
engine = "continuous"
name = "two-span, one iteration only"
[bridge]
preset = "two-span 60-60"
[vehicle]
preset = "HS20-44"
speed_mph = 60.0
[solver]
n_steps = 300
step_solution = "iteration"
max_iterations = 1
"""


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def failed():
    import tomllib

    res = build_case(tomllib.loads(FAILING)).run(raise_on_failure=False)
    assert not res.success
    return res


@pytest.fixture(scope="module")
def three_span():
    """The example's bridge, n = m = 4 panels, with a section at midspan and one between nodes."""
    d = {
        "engine": "continuous",
        "bridge": {"preset": "three-span 64-80-64"},
        "vehicle": {"preset": "HS20-44", "speed_mph": 60.0},
        "surface": {"type": "half_sine", "waves_per_span": 4, "amplitude_in": 0.5},
        "solver": {"n_steps": 1000},
        "output": {"sections_x_over_Lb": [0.5, 0.45]},
    }
    return build_case(d).run()


# ----------------------------------------------------------------------- 1. a failed case
def test_bridgevib_run_of_a_failed_case_prints_the_reason_and_no_numbers(tmp_path, capsys):
    f = tmp_path / "fail.toml"
    f.write_text(FAILING)
    rc = main(["run", str(f), "--out", str(tmp_path / "out")])
    text = capsys.readouterr().out
    assert rc == 1
    assert "status: failed" in text and "did not converge" in text
    assert "node 1" not in text and "axle 1" not in text and "kip" not in text  # no peak table
    pk = pd.read_parquet(tmp_path / "out" / "fail_peaks.parquet")
    assert (pk["status"] == "failed").all() and pk["error"].str.contains("did not converge").all()
    values = [c for c in pk if c.endswith(("_m_s2", "_in_s2", "_N", "_kip", "_N_m", "_kip_ft"))]
    assert "acceleration_m_s2" in values and "interacting_force_N" in values
    assert pk[values].isna().all().all()  # main wrote 0 and 7.989 / 31.99 / 32.03 kip here
    h = pd.read_parquet(tmp_path / "out" / "fail_histories.parquet")
    assert h["acceleration_m_s2"].isna().all() and (h["status"] == "failed").all()


def test_a_failed_result_has_no_numbers_anywhere(failed):
    pk = failed.peaks("us")
    assert (pk["status"] == "failed").all()
    peak_cols = [c for c in pk if c.startswith(("acceleration", "deflection", "moment", "interacting_force"))]
    assert pk[peak_cols].isna().all().all()
    assert np.isnan(failed.peak("acceleration", "node 2")[0])
    assert failed.history_frame()["acceleration_m_s2"].isna().all()
    part = failed.history_frame(partial=True)  # for diagnosis, asked for by name
    assert part["acceleration_m_s2"].notna().any() and (part["status"] == "failed").all()
    table = failed.peak_table("acceleration")
    assert "failed" in table and "did not converge" in table and "node" not in table
    with pytest.raises(InputError, match="failed"):
        plotting.plot_history(failed)


def test_plots_of_a_dataset_leave_failed_cases_out_and_say_so():
    df = pd.DataFrame(
        {
            "case_id": ["a", "a", "b", "c"],
            "location": ["node 1", "node 2", None, "node 1"],
            "speed_mph": [30.0, 30.0, 40.0, 50.0],
            "acceleration_in_s2": [10.0, 20.0, np.nan, 30.0],
            "status": ["ok", "ok", "failed", "ok"],
        }
    )
    ax = plotting.plot_parameter_effect(df, "speed_mph", "acceleration_in_s2").axes[0]
    xs = np.concatenate([ln.get_xdata() for ln in ax.get_lines() if ln.get_gid() == "curve"])
    assert 40.0 not in xs
    notes = [t.get_text() for t in ax.texts if t.get_gid() == "failed_note"]
    assert notes == ["1 failed case(s) not shown"]


# ----------------------------------------------------------------------- 2. where a location is
def test_continuous_locations_carry_their_coordinates(three_span):
    pk = three_span.peaks("us").set_index("location")
    n5 = pk.loc["node 5"]
    assert n5["location_label"] == "span 2 midspan" and n5["location_span"] == 2
    assert n5["location_x_m"] == pytest.approx(104 * FT, rel=1e-12)
    assert n5["location_x_ft"] == pytest.approx(104.0, rel=1e-12)
    assert n5["location_x_over_Lb"] == pytest.approx(0.5, rel=1e-12)
    assert pk.loc["node 1", "location_label"] == "span 1 at 0.25 of the span"
    assert pk.loc["node 1", "location_x_ft"] == pytest.approx(16.0)
    assert pk.loc["support 2", "location_label"] == "pier 1" and pd.isna(pk.loc["support 2", "location_span"])
    assert pk.loc["support 4", "location_x_ft"] == pytest.approx(208.0)
    assert pk.loc["section x/L_b=0.5", "location_label"] == "span 2 midspan"
    assert "moves with" in pk.loc["axle 1", "location_label"]
    # the labels the users know are kept
    assert {"node 5", "support 1", "axle 1", "section x/L_b=0.45"} <= set(pk.index)


def test_a_requested_section_gets_an_acceleration(three_span):
    """At a panel point it is the node's; between two, the chord's, whose second time difference
    agrees with the chord of the nodal deflections (the integrator's accelerations)."""
    r = three_span
    a_mid, a5 = r.history("acceleration", "section x/L_b=0.5"), r.history("acceleration", "node 5")
    np.testing.assert_allclose(a_mid, a5, rtol=0, atol=1e-9 * np.abs(a5).max())
    # x/L_b = 0.45 lies between node 4 (0.4038) and node 5 (0.5), s = (0.45 Lb - x4) / (x5 - x4)
    x4, x5 = 84.0, 104.0
    s = (0.45 * 208.0 - x4) / (x5 - x4)
    a = r.history("acceleration", "section x/L_b=0.45")
    a4 = r.history("acceleration", "node 4")
    np.testing.assert_allclose(a, (1 - s) * a4 + s * a5, rtol=1e-12, atol=1e-12)
    y = (1 - s) * r.history("deflection", "node 4") + s * r.history("deflection", "node 5")
    dt = r.time_s[1] - r.time_s[0]
    second = (y[2:] - 2 * y[1:-1] + y[:-2]) / dt**2
    # the linear-acceleration method: y_{k+1} - 2 y_k + y_{k-1} = dt^2 (a_{k-1} + 4 a_k + a_{k+1}) / 6
    avg = (a[:-2] + 4 * a[1:-1] + a[2:]) / 6
    np.testing.assert_allclose(second, avg, rtol=0, atol=1e-6 * np.abs(a).max())
    assert signed_peak(a)[0] != 0 and np.isfinite(a).all()


def test_plate_girders_and_wheels_carry_their_coordinates():
    d = {
        "engine": "plate",
        "bridge": {"preset": "five-girder-60ft", "girder": "36WF230"},
        "vehicle": {"preset": "HS20-44", "wheel_positions_ft": [0.0, 6.0], "speed_mph": 60.0},
        "solver": {"n_steps": 100, "n1": 4},
    }
    pk = build_case(d).run().peaks("us").set_index("location")
    b = 32.0  # ft, five girders at 8 ft
    for i in range(5):
        r = pk.loc[f"beam {i + 1}"]
        assert r["location_eta"] == pytest.approx(i / 4)
        assert r["location_y_ft"] == pytest.approx(8.0 * i)
        assert r["location_y_from_centerline_ft"] == pytest.approx(8.0 * i - b / 2)
        assert r["location_x_from_midspan_m"] == 0.0 and r["location_x_ft"] == pytest.approx(30.0)
    assert pk.loc["beam 1", "location_label"] == "beam 1 (left edge girder) at midspan"
    assert pk.loc["wheel 2", "location_y_ft"] == pytest.approx(6.0)


# ----------------------------------------------------------------------- 3. units
def test_every_quantity_in_si_and_with_us_also_in_us_units(three_span):
    si = three_span.peaks("si")
    us = three_span.peaks("us")
    assert not any(c.endswith(("_in", "_kip", "_kip_ft", "_in_s2", "_ft")) for c in si)
    pairs = {
        "acceleration_m_s2": ("acceleration_in_s2", IN),
        "deflection_m": ("deflection_in", IN),
        "static_deflection_m": ("static_deflection_in", IN),
        "moment_N_m": ("moment_kip_ft", KIP * FT),
        "static_moment_N_m": ("static_moment_kip_ft", KIP * FT),
        "reaction_N": ("reaction_kip", KIP),
        "interacting_force_N": ("interacting_force_kip", KIP),
        "vehicle_displacement_m": ("vehicle_displacement_in", IN),
        "location_x_m": ("location_x_ft", FT),
    }
    for c_si, (c_us, size) in pairs.items():
        assert c_si in us and c_us in us, c_us
        np.testing.assert_array_equal(us[c_si].to_numpy(float), si[c_si].to_numpy(float))  # SI unchanged
        np.testing.assert_allclose(us[c_us], us[c_si] / size, rtol=1e-14)
    h = three_span.history_frame("us")
    assert {"deflection_m", "deflection_in", "moment_N_m", "moment_kip_ft", "location_x_ft"} <= set(h)


def test_a_sweep_gives_us_columns_for_every_quantity(tmp_path):
    import sweeps

    g = tmp_path / "g.toml"
    g.write_text(
        'name = "u"\n[base]\nengine = "continuous"\nbridge = {preset = "two-span 60-60"}\n'
        'vehicle = {preset = "HS20-44"}\nsolver = {n_steps = 300}\n[product]\n"vehicle.speed_mph" = [40, 60]\n'
    )
    sweeps.run(g, out=tmp_path / "out", jobs=1, quiet=True)
    df = sweeps.load(tmp_path / "out")
    for c_si, c_us, size in [
        ("deflection_m", "deflection_in", IN),
        ("moment_N_m", "moment_kip_ft", KIP * FT),
        ("interacting_force_N", "interacting_force_kip", KIP),
        ("location_x_m", "location_x_ft", FT),
    ]:
        np.testing.assert_allclose(df[c_us], df[c_si] / size, rtol=1e-14, err_msg=c_us)
    n5 = df[df["location"] == "node 5"]
    assert (n5["location_label"] == "span 2 midspan").all()


# ----------------------------------------------------------------------- 4. reports
def _synthetic_sweep(tmp_path):
    """Two bridges x speeds x waves; the worst case at the last wave count and a middle speed,
    where main's report held the other inputs at their first value."""
    rows = []
    k = 0
    for b, nu in (("40-50-40 ft", 0.10), ("80-100-80 ft", 0.045)):
        for v in (20.0, 40.0, 60.0):
            for w in (0, 2, 4):
                k += 1
                a = (10 + v / 4) * (1 + w) * (2.0 if b.startswith("80") else 1.0)
                for j, loc in enumerate(("node 1", "node 2")):
                    rows.append(
                        {
                            "case_index": k,
                            "case_id": f"c{k:02d}",
                            "study": "",
                            "engine": "continuous",
                            "bridge_name": b,
                            "bridge_length_m": 40.0 if b.startswith("40") else 80.0,
                            "vehicle_speed_mph": v,
                            "vehicle_speed_m_s": v * 0.44704,
                            "surface_waves_per_span": w,
                            "speed_parameter_alpha": v / 100 * (1.0 if b.startswith("40") else 0.7),
                            "weight_ratio": nu,
                            "location": loc,
                            "location_label": f"span 1 point {j}",
                            "acceleration_in_s2": a * (0.5 + j / 2),
                            "acceleration_front_axle_x_over_Lb_at_peak": 0.5,
                            "comfort_band": "x",
                            "exceeds_comfort_limit": a > 100,
                            "status": "ok",
                            "error": None,
                        }
                    )
    rows.append({**rows[-1], "case_id": "cfail", "status": "failed", "error": "did not converge"})
    rows[-1]["acceleration_in_s2"] = np.nan
    df = pd.DataFrame(rows)
    df["study"] = None
    d = tmp_path / "sweep"
    d.mkdir()
    from bridgevib.io import write_parquet  # with checksums, as a sweep writes it

    write_parquet(df, d / "results.parquet")
    return d, df


def test_sweep_report_shows_the_envelope_per_bridge_and_the_worst_case(tmp_path):
    from sweeps.report import write_sweep_report

    d, df = _synthetic_sweep(tmp_path)
    page = write_sweep_report(d, tmp_path / "rep")
    text = page.read_text()
    ok = df[df["status"] == "ok"]
    worst = ok["acceleration_in_s2"].abs().max()  # 80-100-80 ft, 60 mph, 4 waves: 250
    assert f"worst: {worst:.2f} in/s^2" in text and "on 80-100-80 ft" in text
    # one figure per bridge and input; the speed and its m/s twin and alpha are one input
    rep = tmp_path / "rep"
    pngs = sorted(p.name for p in rep.glob("*.png"))
    for b in ("40-50-40_ft", "80-100-80_ft"):
        assert f"all_cases_{b}_vehicle_speed_mph.png" in pngs
        assert f"all_cases_{b}_surface_waves_per_span.png" in pngs
    assert not any("speed_m_s" in p or "speed_parameter_alpha" in p for p in pngs if "design" not in p)
    # the envelope holds the worst case; the caption says it is an envelope over the other input
    env = pd.read_csv(rep / "all_cases_80-100-80_ft_surface_waves_per_span.csv")
    assert env["worst_acceleration_in_s2"].max() == pytest.approx(worst)
    assert (env["n_cases"] == 3).all()
    assert "envelope over the other inputs (vehicle_speed_mph)" in text
    env_v = pd.read_csv(rep / "all_cases_80-100-80_ft_vehicle_speed_mph.csv")
    assert env_v["worst_acceleration_in_s2"].max() == pytest.approx(worst)
    assert env_v["median_acceleration_in_s2"].tolist() == pytest.approx([90.0, 120.0, 150.0])  # 2 (10 + v/4) x 3 waves
    # the design chart names its bridges; the failed case is listed, without numbers
    chart = pd.read_csv(rep / "all_cases_design_chart.csv")
    assert set(chart["bridge_name"]) == {"40-50-40 ft", "80-100-80 ft"}
    assert "cfail" in text and "did not converge" in text


def test_design_chart_legend_names_the_bridges():
    df = pd.DataFrame(
        {
            "alpha": [0.1, 0.2, 0.1, 0.2],
            "nu": [0.05, 0.05, 0.1, 0.1],
            "bridge": ["80-100-80 ft", "80-100-80 ft", "40-50-40 ft", "40-50-40 ft"],
            "acceleration_in_s2": [10.0, 20.0, 30.0, 40.0],
        }
    )
    ax = plotting.plot_design_chart(df, "alpha", "nu", "acceleration_in_s2", bridge_col="bridge").axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "weight ratio 0.05: 80-100-80 ft" in labels and "weight ratio 0.1: 40-50-40 ft" in labels


# ----------------------------------------------------------------------- 5. reproduction tables
def test_reproduce_text_tables_are_whole():
    from bridgevib.reproduction import tables as rp

    for t in ("4.9", "3.1", "3.8"):
        ref = rp.reference_table(t)
        computed = ref[rp.OUT_COLUMNS[:-2]].copy()
        computed["value"] = pd.to_numeric(ref["value"], errors="coerce")
        computed["x_over_Lb"] = pd.to_numeric(ref["x_over_Lb"], errors="coerce")
        text = rp.format_table(t, computed)
        for case in set(ref["case"]) - {""}:
            assert case in text, case  # main cut it to 23 characters
        for v in set(ref["varied_value"]):
            assert f"{ref['varied'].iloc[0]} = {v}" in text  # main printed '...=2' for 20 and 25


def test_reproduce_csv_with_published_adds_the_comparison_after_the_others(capsys):
    from bridgevib.reproduction import tables as rp

    assert main(["reproduce", "4.5", "--format", "csv", "--quiet"]) == 0
    plain = pd.read_csv(io.StringIO(capsys.readouterr().out), dtype=str, keep_default_na=False)
    assert list(plain.columns) == rp.OUT_COLUMNS + ["value_unit"]
    assert set(plain["value_unit"]) == {"in/s^2"}
    assert main(["reproduce", "4.5", "--format", "csv", "--with-published", "--quiet"]) == 0
    withp = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert list(withp.columns) == rp.OUT_COLUMNS + [
        "value_unit",
        "published",
        "deviation",
        "signed_deviation",
        "sign_agrees",
    ]
    ref = rp.reference_table("4.5")
    np.testing.assert_allclose(withp["published"], pd.to_numeric(ref["value"]))
    dev = withp["value"].abs() / withp["published"].abs() - 1
    np.testing.assert_allclose(withp["deviation"], dev, rtol=1e-4, atol=1e-5)


# ----------------------------------------------------------------------- 6. the CLI
def test_versions_and_python_m():
    for cmd in (["bridgevib", "--version"], ["sweep", "--version"]):
        mod = "bridgevib" if cmd[0] == "bridgevib" else "sweeps"
        r = subprocess.run([sys.executable, "-m", mod, "--version"], capture_output=True, text=True, cwd=ROOT)
        assert r.returncode == 0 and "0." in r.stdout, r.stderr
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0


def test_help_texts_have_no_markup():
    import argparse

    from bridgevib.cli import _parser
    from sweeps.cli import _parser as sweep_parser

    for p in (_parser(), sweep_parser()):
        parsers = [p] + [s for a in p._actions if isinstance(a, argparse._SubParsersAction) for s in a.choices.values()]
        for q in parsers:
            text = q.format_help()
            assert "``" not in text and ":func:" not in text and ":class:" not in text, q.prog


def test_examples_run_by_name_from_anywhere(tmp_path, monkeypatch, capsys):
    from bridgevib.examples import list_examples, resolve_case_file

    monkeypatch.chdir(tmp_path)
    assert "three_span_rough" in [e.stem for e in list_examples()]
    for name in ("three_span_rough", "three_span_rough.toml", "examples/three_span_rough.toml"):
        assert resolve_case_file(name).name == "three_span_rough.toml"
    assert '"data/examples/*.toml"' in (ROOT / "pyproject.toml").read_text()  # installed as package data
    with pytest.raises(InputError, match="shipped example"):
        resolve_case_file("no_such_case")
    assert main(["examples"]) == 0
    assert "three_span_rough" in capsys.readouterr().out


def test_reproduce_shows_a_progress_bar_on_a_terminal(monkeypatch, capsys):
    import bridgevib.progress as pg

    monkeypatch.setattr(pg, "is_terminal", lambda stream: True)
    assert main(["reproduce", "4.3"]) == 0
    err = capsys.readouterr().err
    assert "table 4.3" in err and "100%" in err and "1/1" in err


def test_the_compile_notice_follows_numbas_cache(tmp_path, monkeypatch, capsys):
    """A kernel not yet in the cache: the notice; once compiled: none."""
    from bridgevib import _kernels, cli

    mod = tmp_path / "tiny_kernel_mod.py"
    mod.write_text("from numba import njit\n@njit(cache=True)\ndef f(x):\n    return x + 1.0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    import tiny_kernel_mod

    assert not _kernels.compiled(tiny_kernel_mod.f)
    tiny_kernel_mod.f(1.0)
    assert _kernels.compiled(tiny_kernel_mod.f)
    monkeypatch.setattr(cli, "_engine_kernels", lambda e, s="direct": (tiny_kernel_mod.f,))
    assert cli.compile_notice("continuous") is None
    monkeypatch.setattr(_kernels, "compiled", lambda *d: False)
    cli.notice_and_compile([("continuous", "direct")])
    assert capsys.readouterr().err.strip() == _kernels.COMPILE_NOTICE


def test_the_sweep_progress_bar_is_tqdm():
    from sweeps import progress

    src = Path(progress.__file__).read_text()
    assert "tqdm" in src
    deps = (ROOT / "pyproject.toml").read_text()
    assert '"tqdm' in deps and "tqdm" in (ROOT / "README.md").read_text()


# ----------------------------------------------------------------------- 7. figures
def _history_result():
    n = 201
    t = np.linspace(0.0, 1.0, n)
    curves = [3.0 * np.sin(2 * np.pi * k * t) * np.sin(np.pi * t) for k in range(1, 7)]
    return Result(
        "continuous", t, 1.2 * t, {"acceleration": (tuple(f"node {k}" for k in range(1, 7)), np.column_stack(curves))}
    )


def test_history_legend_and_band_labels_stay_off_the_data():
    fig = plotting.plot_history(_history_result())
    ax = fig.axes[0]
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    box = ax.get_window_extent(r)
    leg = (ax.get_legend() or fig.legends[0]).get_window_extent(r)  # the figure's legend, made here
    assert leg.y1 <= box.y0 or leg.x0 >= box.x1  # below or beside the axes, not on the curves
    labels = [t for t in ax.texts if t.get_gid() == "ww_band_label"]
    assert labels
    for t in labels:
        assert t.get_window_extent(r).x0 >= box.x1  # right of the data


def test_table_4_2_figure_shows_the_peak_converging_with_n(tmp_path):
    from bridgevib.reproduction import report
    from bridgevib.reproduction import tables as rp

    df = rp.compute_table("4.2")
    report._convergence_figure("4.2", df, rp.reference_table("4.2"), tmp_path)
    ns, peaks, _ = report._peak_against_steps("4.2")
    assert sorted(ns) == [600, 1000, 1600, 2000, 2200]
    o = np.argsort(ns)
    change = np.abs(np.diff(peaks[o])) / peaks[o][1:]
    assert change[-1] < 0.005 and change[-1] < change[0]  # converging
    assert (tmp_path / "table_4_2.png").stat().st_size > 10_000


def test_one_run_per_case_is_drawn_across_the_locations(tmp_path, monkeypatch):
    """Table 3.8: one wheel position per case; main drew every point at one x tick."""
    from bridgevib.reproduction import report
    from bridgevib.reproduction import tables as rp

    ref = rp.reference_table("3.8")
    computed = ref[rp.OUT_COLUMNS[:-2]].copy()
    computed["value"] = pd.to_numeric(ref["value"])
    computed["x_over_Lb"] = pd.to_numeric(ref["x_over_Lb"])
    captured = {}
    real = plt.Figure.savefig

    def grab(self, *a, **k):
        captured["ticks"] = [t.get_text() for t in self.axes[0].get_xticklabels()]
        captured["n_lines"] = len(self.axes[0].get_lines())
        return real(self, *a, **k)

    monkeypatch.setattr(plt.Figure, "savefig", grab)
    report._effect_figure("3.8", computed, ref, tmp_path)
    assert captured["ticks"] == ["beam 1", "beam 2", "beam 3", "beam 4", "beam 5"]
    assert captured["n_lines"] == 12  # six cases, computed and published


def test_readme_worked_example_is_the_one_that_was_run(tmp_path, capsys):
    """The README's peak table is what `bridgevib run three_span_rough` prints, line for line."""
    text = (ROOT / "README.md").read_text()
    assert main(["run", "three_span_rough", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    table = [ln for ln in out if ln.startswith(("location", "node", "section", "axle"))]
    assert len(table) == 19
    for ln in table:
        assert ln in text, ln
    assert "bridgevib run three_span_rough" in text
    assert 'df["location_label"] == "span 2 midspan"' in text and "80-100-80" in text
