"""Case files, the CLI and the reproduction of the continuous tables."""

import copy

import numpy as np
import pandas as pd
import pytest

from bridgevib.case import build_case, load_case, run_case
from bridgevib.cli import main
from bridgevib.errors import InputError, StabilityError
from bridgevib.io import read_metadata
from bridgevib.reproduction import tables as rp
from bridgevib.reproduction.report import THREE, TWO, _with

BASE = {
    "engine": "continuous",
    "bridge": {"preset": "three-span 64-80-64"},
    "vehicle": {"preset": "HS20-44", "speed_mph": 60.0},
}


def case(**tables):
    d = copy.deepcopy(BASE)
    for t, kv in tables.items():
        if kv is None:
            d.pop(t, None)
        else:
            d.setdefault(t, {}).update(kv)
    return d


@pytest.mark.parametrize(
    "d,said",
    [
        # every error names the table, the key as typed (with its list index) and the value as typed
        (
            case(bridge={"spans_ft": [64, -80, 64], "panels": 4, "girder": "36WF170"}),
            "[bridge] spans_ft[1] must be > 0; got -80.",
        ),
        (
            case(bridge={"preset": "three-span 64-80-64", "panels": [4, 0, 4]}),
            "[bridge] panels[1] must be in [1, 500]; got 0.",
        ),
        (case(bridge={"preset": "three-span 64-80-64", "EI_N_m2": -1.0}), "[bridge] EI_N_m2 must be > 0; got -1.0."),
        (case(bridge={"preset": "three-span 64-80-64", "mass_kg_m": 0.0}), "[bridge] mass_kg_m must be > 0; got 0.0."),
        (
            case(bridge={"preset": "three-span 64-80-64", "damping_ratio": 1.2}),
            "[bridge] damping_ratio must be in [0, 1); got 1.2.",
        ),
        (case(vehicle={"speed_mph": 0.0}), "[vehicle] speed_mph must be > 0; got 0.0."),
        (case(vehicle={"speed_mph": -30}), "[vehicle] speed_mph must be > 0; got -30."),
        (
            case(vehicle={"interleaf_friction": [-0.1, 0.15, 0.15]}),
            '[vehicle] interleaf_friction[0] must be >= 0 or "inf"; got -0.1.',
        ),
        (case(vehicle={"preset": "HS25"}), "[vehicle] preset must be one of 'HS20-44', "),
        (
            case(bridge={"preset": "three-span 64-80-64", "spanz_ft": [1]}),
            "[bridge] spanz_ft is not a key of [bridge]; did you mean 'spans_ft'?",
        ),
        (case(vehicle={"sped_mph": 60}), "[vehicle] sped_mph is not a key of [vehicle]; did you mean 'speed_mph'?"),
        (case(vehicle={"speed_kmh": 60}), "[vehicle] speed_kmh is not a key of [vehicle]; did you mean 'speed_km_h'?"),
        (
            case(surface={"type": "measured", "stations_m": [0, 5, 4], "elevations_m": [0, 0, 0]}),
            "[surface] stations_m must be strictly increasing (station 2 = 4.0 follows 5.0); got [0, 5, 4].",
        ),
        (
            case(surface={"type": "half_sine", "waves": 3, "amplitude_in": 0.5}),
            "[surface] waves is not a key of a 'half_sine' [surface]; did you mean 'waves_per_span'?",
        ),
        (case(solver={"n_steps": 100}), "[solver] n_steps must be >= 239 for dt <= 0.389 T_min"),
        (case(initial={"C": [-0.1]}), "[initial] C[0] must be >= 0; got -0.1."),
        ({**BASE, "engine": "truss"}, "x.toml: engine must be one of 'continuous', 'plate'; got 'truss'."),
        ({**BASE, "bridges": {}}, "x.toml: bridges is not a key of a case file; did you mean 'bridge'?"),
    ],
)
def test_bad_case_input_is_rejected_before_computing(d, said):
    with pytest.raises(InputError) as e:
        build_case(d, "x.toml")
    msg = str(e.value)
    assert msg.startswith("x.toml: ") and said in msg, msg


def test_too_few_steps_names_the_needed_count():
    with pytest.raises(StabilityError, match=r"n_steps.*>= \d+"):
        build_case(case(solver={"n_steps": 100}))


def test_us_and_si_inputs_give_the_same_case():
    a = build_case(
        case(vehicle={"speed_mph": 60.0}, surface={"type": "half_sine", "waves_per_span": 2, "amplitude_in": 0.5})
    )
    d = copy.deepcopy(BASE)
    d["vehicle"] = {"preset": "HS20-44", "speed_m_s": 26.8224}
    d["surface"] = {"type": "half_sine", "waves_per_span": 2, "amplitude_m": 0.0127}
    b = build_case(d)
    assert a.parameters() == b.parameters()
    ra, rb = a.run(), b.run()
    np.testing.assert_allclose(ra.history("acceleration", "node 5"), rb.history("acceleration", "node 5"), rtol=1e-12)


def test_explicit_bridge_equals_preset():
    a = build_case(BASE).parameters()
    d = copy.deepcopy(BASE)
    d["bridge"] = {
        "spans_ft": [64, 80, 64],
        "panels": 4,
        "I_in4": 82800,
        "E_ksi": 29000,
        "weight_k_per_ft": 5.77,
        "damping_ratio": 0.02,
    }
    b = build_case(d).parameters()
    for k in ("bridge_length_m", "bridge_EI_N_m2", "bridge_mass_per_length_kg_m", "bridge_fundamental_frequency_hz"):
        assert a[k] == pytest.approx(b[k], rel=1e-9)


def test_cli_run_writes_parquet_and_prints_peaks(tmp_path, capsys):
    f = tmp_path / "c.toml"
    f.write_text(
        'engine = "continuous"\n[bridge]\npreset = "two-span 60-60"\n[vehicle]\npreset = "HS20-44"\nspeed_mph = 60\n'
    )
    assert main(["run", str(f), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "acceleration_in_s2" in out and "node 5" in out
    peaks = pd.read_parquet(tmp_path / "o" / "c_peaks.parquet")
    hist = pd.read_parquet(tmp_path / "o" / "c_histories.parquet")
    res = run_case(load_case(f))
    v, x = res.peak("acceleration", "node 2")
    row = peaks.set_index("location").loc["node 2"]
    assert row["acceleration_m_s2"] == pytest.approx(v) and row[
        "acceleration_front_axle_x_over_Lb_at_peak"
    ] == pytest.approx(x)
    assert {"time_s", "front_axle_x_over_Lb", "location", "acceleration_m_s2", "interacting_force_N"} <= set(
        hist.columns
    )
    meta = read_metadata(tmp_path / "o" / "c_peaks.parquet")
    assert meta["parameters"]["vehicle_speed_mph"] == pytest.approx(60.0)


def test_cli_error_is_one_line(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text('[bridge]\npreset = "two-span 60-60"\ndamping = 0.02\n[vehicle]\npreset = "HS20-44"\n')
    assert main(["run", str(f)]) == 2
    err = capsys.readouterr().err
    assert f"{f}: [bridge] damping is not a key of [bridge]; did you mean 'damping_ratio'?" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_toml_syntax_error_gives_line_and_column(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text('[bridge]\npreset = "two-span 60-60"\ndamping_ratio 0.02\n')
    assert main(["run", str(f)]) == 2
    err = capsys.readouterr().err
    assert str(f) in err and "valid TOML" in err and "line 3, column" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_reproduce_csv_has_the_reference_rows(capsys):
    assert main(["reproduce", "4.13", "--format", "csv"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[0] == "table,case,varied,varied_value,location,value,x_over_Lb,value_unit"
    ref = rp.reference_table("4.13")
    assert len(out) - 1 == len(ref)
    df = pd.read_csv(__import__("io").StringIO("\n".join(out)), dtype=str)
    assert list(df["location"]) == list(ref["location"]) and list(df["varied_value"]) == list(ref["varied_value"])
    assert pd.to_numeric(df["value"]).notna().all()


@pytest.mark.parametrize(
    "table,median",
    [
        ("4.4", 0.05),
        ("4.9", 0.05),
        ("4.10", 0.05),
        ("4.12", 0.09),
        ("5.2", 0.08),
        ("5.3", 0.11),
        ("5.4", 0.10),
        ("5.6", 0.11),
    ],
)
def test_reproduced_tables_agree_with_published(table, median):
    a = rp.agreement(rp.compute_table(table), table)
    assert a["median_dev"] < median


def test_table_4_3_frequencies():
    df = rp.compute_table("4.3")
    ref = rp.reference_table("4.3")
    np.testing.assert_allclose(df["freq_cps"], ref["freq_cps"].astype(float), rtol=0.01)


def test_report_page_from_a_subset(tmp_path):
    from bridgevib.reproduction.report import write_report

    page = write_report(["4.9", "5.8"], tmp_path)
    text = page.read_text()
    assert "## Table 4.9" in text and "## Table 5.8" in text and "| 5.8 | withheld |" in text
    assert (tmp_path / "table_4_9.png").exists() and (tmp_path / "fig_4_5.png").exists()
    assert (tmp_path / "fig_3_4.png").exists() and (tmp_path / "fig_3_17.svg").exists()
    assert "Figure 3.16" in text and "Figure 5.14" in text
    summ = pd.read_csv(tmp_path / "summary.csv")
    assert summ.set_index("table").loc[4.9, "median_dev"] < 0.05


def test_two_span_emulation_is_what_the_report_computed():
    # Table 5.1 (80-80 ft, node 5, N = 2000): the report's history at x/L_b = 0.1 ... 1.2
    ref = rp.reference_table("5.1")
    ref = ref[ref["varied_value"] == "2000"]
    xs = ref["x_over_Lb"].astype(float).to_numpy()
    pub = ref["value"].astype(float).to_numpy()
    rms = {}
    for emulate in (False, True):
        d = copy.deepcopy(TWO)
        d["bridge"]["preset"] = "two-span 80-80"
        d["model"]["axles_feel_nodal_deflections"] = not emulate
        r = build_case(d).run()
        a = np.interp(xs, r.x_over_Lb, r.history("acceleration", "node 5") / 0.0254)
        rms[emulate] = np.sqrt(np.mean((a - pub) ** 2))
    assert rms[True] < 3.0 < 8.0 < rms[False]


def test_two_span_emulation_is_refused_on_three_spans():
    with pytest.raises(InputError, match=r"\[model\] axles_feel_nodal_deflections must be true on a bridge of 3 spans"):
        build_case(case(model={"axles_feel_nodal_deflections": False}))


@pytest.mark.parametrize(
    "table,key,overrides",
    [
        ("4.9", ("", "trailer_axle_spacing_ft", "20"), {"vehicle": {"axle_spacings_ft": [12.0, 20.0]}}),
        ("4.7", ("", "vehicle", "H 20-44"), {"vehicle": {"preset": "H20-44"}}),
        (
            "4.17",
            ("B: 4 half sine waves", "roughness_amplitude_in", "0.75"),
            {"surface": {"type": "half_sine", "waves_per_span": 4, "amplitude_in": 0.75}},
        ),
        (
            "4.13",
            ("", "phase_diff_deg", "90"),
            {"initial": {"C": [0.15], "theta_deg": [0.0, 0.0, 90.0], "initial_friction_ratio": [0.0]}},
        ),
        ("5.8", ("", "C_i", "0.30"), {"initial": {"C": [0.3], "theta_deg": [0.0], "initial_friction_ratio": [0.0]}}),
    ],
)
def test_table_grids_hold_the_table_conditions(table, key, overrides):
    # the reproduction runs each table from its grid, matched to the reference rows by order:
    # the matched case must be the case built here from the table's stated conditions
    base = TWO if table.startswith("5.") else THREE
    direct = build_case(_with(base, **overrides)).run()
    runs = {(c, v, vv): d for c, v, vv, d in rp.table_cases(table)}
    via_grid = build_case(runs[key]).run()
    for node in direct.locations("acceleration"):
        assert via_grid.peak("acceleration", node)[0] == pytest.approx(direct.peak("acceleration", node)[0], rel=1e-12)
