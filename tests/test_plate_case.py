"""Case files of the plate engine."""

import json

import numpy as np
import pytest

from bridgevib.plate import PlateSolver, five_girder_bridge, simulate_plate, standard_vehicle
from bridgevib.plate.case import PlateCase, build
from bridgevib.units import FT, IN

EXAMPLE = {
    "engine": "plate",
    "name": "Table 3.12, seven half-sine waves",
    "bridge": {"preset": "five-girder-60ft", "girder": "36WF230"},
    "vehicle": {"preset": "HS20-44", "speed_mph": 60, "wheel_positions_ft": [0.0, 6.0]},
    "surface": {"type": "half_sine", "waves_per_span": 7, "amplitude_in": 0.5},
    "solver": {"n_steps": 400, "m0": 15, "n0": 8, "n1": 6},
    "output": {"sections_x_over_Lb": [0.5], "units": "us"},
}


def test_example_case_runs_and_matches_direct_call():
    c = build(EXAMPLE)
    assert isinstance(c, PlateCase)
    r = c.run()
    from bridgevib.surface import HalfSineProfile

    br = five_girder_bridge()
    veh = standard_vehicle("HS20-44", (0.0, 6.0 / 32.0))
    r2 = simulate_plate(br, veh, HalfSineProfile(7, 0.5 * IN), PlateSolver())
    for q in ("acceleration", "moment", "interacting_force"):
        np.testing.assert_allclose(r.histories[q][1], r2.histories[q][1], rtol=1e-12)
    assert r.engine == "plate" and r.success
    assert r.locations("acceleration") == ("beam 1", "beam 2", "beam 3", "beam 4", "beam 5")
    assert r.locations("interacting_force") == ("wheel 1", "wheel 2")


def test_dimensional_keys_equal_preset():
    d = {
        "engine": "plate",
        "bridge": {
            "span_ft": 60,
            "girder_spacing_ft": 8,
            "n_girders": 5,
            "slab_thickness_in": 7.5,
            "girder": "36WF230",
            "concrete_modulus_ksi": 4350,
            "concrete_poisson": 0.15,
            "concrete_unit_weight_pcf": 150,
            "steel_modulus_ksi": 29000,
        },
        "vehicle": {"axle_load_kip": 72, "tire_stiffness_kip_in": 6, "speed_mph": 60, "wheel_eta": [0, 0.1875]},
    }
    a = build(d).run()
    b = build({**EXAMPLE, "surface": {"type": "level"}}).run()
    np.testing.assert_allclose(a.histories["acceleration"][1], b.histories["acceleration"][1], rtol=1e-9)
    # SI girder inputs give the same bridge
    d2 = json.loads(json.dumps(d))
    br = d2["bridge"]
    br.pop("girder")
    br["interior_I_in4"] = 15000.0
    br["interior_weight_k_per_ft"] = 0.230
    c = build(d2).run()
    np.testing.assert_allclose(c.histories["acceleration"][1], a.histories["acceleration"][1], rtol=1e-9)


def test_parameters_flat_json_with_units():
    p = build(EXAMPLE).parameters()
    s = json.dumps(p)
    assert json.loads(s) == p
    assert all(not isinstance(v, (list, dict, tuple)) for v in p.values())
    assert p["bridge_span_m"] == pytest.approx(60 * FT)
    assert p["vehicle_speed_m_s"] == pytest.approx(26.8224)
    assert p["surface_amplitude_m"] == pytest.approx(0.5 * IN)
    assert p["bridge_fundamental_frequency_hz"] == pytest.approx(4.79, abs=0.006)  # one spelling, both engines
    # the keys as typed keep the unit they were typed in (wheel_positions_ft, axle_load_kip, ...)
    units = (
        "_m",
        "_m_s",
        "_N",
        "_N_m",
        "_N_m2",
        "_kg_m",
        "_kg_m2",
        "_hz",
        "_m3",
        "_mph",
        "_in",
        "_ft",
        "_kip",
        "_kip_in",
    )
    dimless = {
        "engine",
        "name",
        "bridge_name",
        "input_form",
        "bridge_n_girders",
        "vehicle_name",
        "vehicle_n_wheels",
        "vehicle_wheel_eta",
        "vehicle_unsprung_ratio",
        "vehicle_roll_inertia_ratio",
        "surface_type",
        "surface_waves_per_span",
        "bridge_preset",  # text keys, as typed
        "bridge_girder",
        "vehicle_preset",
        "output_units",
        "speed_parameter_alpha",
        "weight_ratio",
    }
    assert p["vehicle_speed_mph"] == pytest.approx(60.0) and p["surface_amplitude_in"] == 0.5
    assert p["speed_parameter_alpha"] == p["dimensionless_alpha"] and p["weight_ratio"] == p["dimensionless_nu"]
    for k in p:
        if k in dimless or k.startswith(("dimensionless_", "solver_", "output_sections_x_over_Lb")):
            continue
        assert k.endswith(units), k


def test_dimensionless_case_reproduces_table_3_1_cell():
    d = {
        "engine": "plate",
        "dimensionless": {
            "n_girders": 5,
            "c": 0.4,
            "lambda": 12.5,
            "k": 0,
            "gamma": 0.05,
            "rho": 0.5,
            "omega": 0,
            "alpha": 0.15,
            "nu": 0.2,
            "kappa": 0.25,
            "eta": [0.35, 0.65],
        },
        "solver": {"n1": 4, "n_steps": 400},
    }
    c = build(d)
    r = c.run()
    assert r.history("acceleration_dimensionless", "beam 3")[200] == pytest.approx(-0.515064, abs=5e-6)
    assert c.parameters()["input_form"] == "dimensionless"
    with pytest.raises(Exception) as e:
        build({**d, "surface": {"type": "level"}})
    assert "surface must be absent when a [dimensionless] table is given" in str(e.value)
    bad = json.loads(json.dumps(d))
    bad["dimensionless"]["lamda"] = 3
    with pytest.raises(Exception) as e:
        build(bad)
    assert "[dimensionless] lamda is not a key of [dimensionless]; did you mean 'lambda'?" in str(e.value)


def test_one_wheel_and_measured_surface():
    x = np.linspace(0, 60 * FT, 31)
    d = {
        "engine": "plate",
        "bridge": {"preset": "five-girder-60ft"},
        "vehicle": {"axle_load_kip": 72, "tire_stiffness_kip_in": 12, "speed_mph": 60, "wheel_positions_ft": [16]},
        "surface": {
            "type": "measured",
            "stations_m": x.tolist(),
            "elevations_m": (0.005 * np.sin(3 * np.pi * x / x[-1])).tolist(),
        },
    }
    r = build(d).run()
    assert r.locations("interacting_force") == ("wheel 1",)
    a = r.histories["acceleration"][1]
    np.testing.assert_allclose(a[:, 0], a[:, 4], rtol=1e-9, atol=1e-12)
    p = build(d).parameters()
    assert p["vehicle_n_wheels"] == 1 and isinstance(p["surface_stations_m"], str)


def test_run_without_raising_returns_failed_result():
    d = json.loads(json.dumps(EXAMPLE))
    d["solver"]["max_iterations"] = 1
    d["solver"]["step_solution"] = "iteration"  # the report's iteration; one pass cannot converge
    d["solver"]["tolerance"] = 1e-12
    r = build(d).run(raise_on_failure=False)
    assert r.status == 1 and not r.success and "did not converge" in r.message


def test_casefile_dispatch():
    import bridgevib.case as casefile

    c = casefile.build_case(EXAMPLE)
    assert isinstance(c, PlateCase)


def test_documented_examples_build_and_run():
    import re
    import tomllib
    from pathlib import Path

    doc = Path(__file__).resolve().parents[1] / "docs" / "plate_case.md"
    if not doc.exists():
        pytest.skip("docs not present")
    blocks = re.findall(r"```toml\n(.*?)```", doc.read_text(), re.S)
    assert len(blocks) == 2
    r = build(tomllib.loads(blocks[0])).run()
    ref = build(EXAMPLE).run()
    np.testing.assert_allclose(r.histories["acceleration"][1], ref.histories["acceleration"][1], rtol=1e-9)
    r2 = build(tomllib.loads(blocks[1])).run()
    assert r2.history("acceleration_dimensionless", "beam 3")[200] == pytest.approx(-0.515064, abs=5e-6)


def test_result_info_json_and_parquet(tmp_path):
    r = build(EXAMPLE).run()
    json.dumps(dict(r.info))
    p1, p2 = r.to_parquet(tmp_path, "plate")
    import pandas as pd

    peaks = pd.read_parquet(p1)
    assert "acceleration_m_s2" in peaks.columns and len(peaks) == 7  # 5 beams + 2 wheels
