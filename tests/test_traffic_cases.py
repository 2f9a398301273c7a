"""Several vehicles in case files and sweeps: ``[[vehicles]]`` end to end against the
Python API, its errors before any computing, grid paths into the array, the shipped grid."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from test_traffic import _no_computing, _same_result

import sweeps
from bridgevib.case import build_case, load_case
from bridgevib.continuous import (
    InitialConditions,
    SolverSettings,
    Traffic,
    VehicleEntry,
    beam_preset,
    simulate_continuous,
    vehicle_preset,
)
from bridgevib.schema import CaseError
from bridgevib.surface import HalfSineProfile
from bridgevib.units import IN, MPH
from sweeps import GridError

TWO = """
name = "two trucks"
[bridge]
preset = "three-span 64-80-64"

[[vehicles]]
preset = "HS20-44"
speed_mph = 60

[[vehicles]]
preset = "HS20-44"
speed_mph = 50
direction = "backward"
entry_time_s = 0.4
initial = {C = 0.05, theta_deg = [0, 90, 180]}

[surface]
type = "half_sine"
waves_per_span = 4
amplitude_in = 0.5

[solver]
n_steps = 400
"""

BASE = {
    "bridge": {"preset": "three-span 64-80-64"},
    "vehicles": [{"preset": "HS20-44"}, {"preset": "HS20-44", "direction": "backward"}],
    "solver": {"n_steps": 300},
}


def test_two_vehicle_case_file_is_the_python_api_bit_for_bit(tmp_path):
    f = tmp_path / "two.toml"
    f.write_text(TWO)
    case = build_case(load_case(f), str(f))
    r = case.run()
    beam = beam_preset("three-span 64-80-64")
    t1 = vehicle_preset("HS20-44", speed_m_s=60 * MPH)
    t2 = vehicle_preset("HS20-44", speed_m_s=50 * MPH)
    ini = InitialConditions(C=(0.05,), theta_deg=(0.0, 90.0, 180.0))
    traffic = Traffic((VehicleEntry(t1), VehicleEntry(t2, 0.4, "backward", ini)))
    ref = simulate_continuous(beam, traffic, HalfSineProfile(4, 0.5 * IN), solver=SolverSettings(n_steps=400))
    for q in ref.histories:
        assert r.histories[q][0] == ref.histories[q][0], q
        assert np.array_equal(r.histories[q][1], ref.histories[q][1]), q
    assert np.array_equal(r.front_axle_x_over_Lb, ref.front_axle_x_over_Lb)
    assert r.histories["interacting_force"][0][3] == "vehicle 2 axle 1"
    # the peaks: time, and every vehicle's front axle then (vehicle 2 backward, from x = L_b at 0.4 s)
    pk = r.peaks("si").set_index("location")
    t = pk.loc["node 5", "acceleration_time_s_at_peak"]
    L = beam.length_m
    assert pk.loc["node 5", "acceleration_front_axle_x_over_Lb_at_peak"] == pytest.approx(t1.speed_m_s * t / L)
    x2 = (L - t2.speed_m_s * (t - 0.4)) / L
    assert pk.loc["node 5", "acceleration_vehicle_2_front_axle_x_over_Lb_at_peak"] == pytest.approx(x2, abs=1e-12)
    table = r.peak_table("acceleration")
    assert "vehicle 1 front axle x/L_b at peak  vehicle 2 front axle x/L_b at peak" in table
    assert f"{pk.loc['node 5', 'acceleration_vehicle_2_front_axle_x_over_Lb_at_peak']:.3f}" in table
    a5 = r.history("acceleration", "node 5")
    assert abs(pk.loc["node 5", "acceleration_m_s2"]) == np.abs(a5).max()
    # parameters: per vehicle, numbered from 1, as typed
    p = case.parameters()
    assert p["n_vehicles"] == 2 and "vehicle_speed_mph" not in p and "weight_ratio" not in p
    assert p["vehicle_1_speed_mph"] == 60 and p["vehicle_2_speed_mph"] == 50
    assert (p["vehicle_1_entry_time_s"], p["vehicle_2_entry_time_s"]) == (0.0, 0.4)
    assert (p["vehicle_1_direction"], p["vehicle_2_direction"]) == ("forward", "backward")
    assert p["vehicle_2_initial_theta_deg"] == "0,90,180" and p["vehicle_1_initial_C"] == "0,0,0"


def test_one_entry_of_vehicles_is_the_vehicle_table_bit_for_bit():
    one = {"bridge": {"preset": "two-span 60-60"}, "solver": {"n_steps": 300}}
    one |= {"vehicle": {"preset": "HS20-44", "speed_mph": 55}, "initial": {"C": 0.1, "theta_deg": 30}}
    listed = copy.deepcopy(one)
    listed["vehicles"] = [dict(listed.pop("vehicle"), initial=listed.pop("initial"))]
    a, b = build_case(one), build_case(listed)
    _same_result(a.run(), b.run())
    pa = a.parameters()
    assert "n_vehicles" not in pa and pa["vehicle_speed_mph"] == 55 and pa["initial_C"] == 0.1
    assert b.parameters()["n_vehicles"] == 1


def _case_error(d, table, key, value, *allowed):
    with pytest.raises(CaseError) as e:
        build_case(d, "x.toml")
    err = e.value
    assert (err.table, err.key) == (table, key), str(err)
    if value is not None:
        assert err.value == value, str(err)
    for text in allowed:
        assert text in str(err), str(err)
    return err


def test_bad_vehicles_are_refused_before_computing_naming_the_entry(monkeypatch):
    _no_computing(monkeypatch)

    def case(**entry1):
        d = copy.deepcopy(BASE)
        d["vehicles"][1].update(entry1)
        return d

    both = copy.deepcopy(BASE) | {"vehicle": {"preset": "HS20-44"}}
    _case_error(both, None, "vehicles", None, "omitted when [vehicle] is given")
    _case_error(case(direction="sideways"), "vehicles.1", "direction", "sideways", "'forward', 'backward'")
    _case_error(case(entry_time_s=-0.5), "vehicles.1", "entry_time_s", -0.5, ">= 0")
    err = _case_error(
        case(direction="forward", entry_time_s=0.3),
        "vehicles.1",
        "entry_time_s",
        0.3,
        "vehicle 2 never overlaps vehicle 1",
        "t = 0 s",
    )
    assert str(err).startswith("x.toml: [vehicles.1] entry_time_s must be")
    _case_error(case(initial={"C": [0.1, 0.2]}), "vehicles.1.initial", "C", [0.1, 0.2], "a list of 3")
    _case_error(case(initial={"Cx": 1}), "vehicles.1.initial", "Cx", 1, "C, theta_deg")
    _case_error(case(spede_mph=60), "vehicles.1", "spede_mph", 60, "speed_<unit>")
    _case_error(copy.deepcopy(BASE) | {"initial": {"C": 0.1}}, None, "initial", None, "omitted with [[vehicles]]")
    # the plate engine has no [[vehicles]]
    plate = {"engine": "plate", "vehicles": [{}]}
    _case_error(plate, None, "vehicles", None, "absent with engine = 'plate'")


GRID = """
name = "entry times"
[base]
engine = "continuous"
bridge = {preset = "three-span 64-80-64"}
solver = {n_steps = 300, auto_steps = true}
[[base.vehicles]]
preset = "HS20-44"
[[base.vehicles]]
preset = "HS20-44"
direction = "DIRECTION"
[product]
"vehicles.1.entry_time_s" = [0.0, 0.5]
"vehicles.1.initial.C" = [0.0, 0.1]
"""


def test_grid_paths_reach_the_entries_and_overlap_is_refused_at_plan_time(tmp_path):
    g = tmp_path / "g.toml"
    g.write_text(GRID.replace("DIRECTION", "backward"))
    out = tmp_path / "out"
    s = sweeps.run(g, out=out, jobs=1)
    assert s.ok
    df = sweeps.load(out)
    # the axis columns are the parameters' own (vehicle 2 is vehicles.1)
    assert "vehicles_1_entry_time_s" not in df.columns
    got = df.groupby("case_id")[["vehicle_2_entry_time_s", "vehicle_2_initial_C"]].first()
    assert sorted(map(tuple, got.to_numpy().tolist())) == [(0.0, 0.0), (0.0, 0.1), (0.5, 0.0), (0.5, 0.1)]
    row = df[(df.vehicle_2_entry_time_s == 0.5) & (df.vehicle_2_initial_C == 0.1) & (df.location == "node 5")]
    d = copy.deepcopy(BASE)
    d["solver"]["n_steps"] = 300
    d["vehicles"][1] |= {"entry_time_s": 0.5, "initial": {"C": 0.1}}
    ref = build_case(d).run().peaks("si").set_index("location").loc["node 5"]
    assert row.acceleration_m_s2.item() == ref.acceleration_m_s2
    assert row.acceleration_vehicle_2_front_axle_x_over_Lb_at_peak.item() == (
        ref.acceleration_vehicle_2_front_axle_x_over_Lb_at_peak
    )
    # the same grid forward: the second truck entering with the first overlaps it
    g.write_text(GRID.replace("DIRECTION", "forward"))
    with pytest.raises(GridError) as e:
        sweeps.plan(g)
    msg = str(e.value)
    assert "vehicles.1.entry_time_s=0.0" in msg and "vehicle 2 never overlaps vehicle 1" in msg and "t = 0 s" in msg
    # a path past the end of the array names the list
    g.write_text(GRID.replace("DIRECTION", "backward").replace("vehicles.1.initial.C", "vehicles.2.initial.C"))
    with pytest.raises(GridError, match="has 2 items"):
        sweeps.plan(g)


RANDOM_VEHICLES = """
[base]
engine = "continuous"
bridge = {preset = "three-span 64-80-64"}
solver = {n_steps = 300, auto_steps = true}
[[base.vehicles]]
preset = "HS20-44"
[[base.vehicles]]
preset = "HS20-44"
direction = "backward"
[random]
samples = 3
seed = 5
"vehicles.0.entry_time_s" = {distribution = "uniform", low = 0.0, high = 0.5}
"vehicles.1.entry_time_s" = {distribution = "uniform", low = 0.0, high = 3.0}
"vehicles.1.speed_mph" = {distribution = "uniform", low = 40.0, high = 60.0}
"vehicles.1.initial.C" = {distribution = "uniform", low = 0.0, high = 0.2}
"""


def test_random_axes_reach_the_entries_of_vehicles(tmp_path):
    """The paths a [product] axis takes into [[vehicles]] are random axes too: each checked
    against its key's range in the schema, the draws set in the right entry."""
    g = tmp_path / "g.toml"
    g.write_text(RANDOM_VEHICLES)
    p = sweeps.plan(g)
    assert len(p) == 3
    for c in p.cases:
        v0, v1 = c.case["vehicles"]
        assert 0.0 <= v0["entry_time_s"] <= 0.5 and 0.0 <= v1["entry_time_s"] <= 3.0
        assert 40.0 <= v1["speed_mph"] <= 60.0 and 0.0 <= v1["initial"]["C"] <= 0.2
        assert "speed_mph" not in v0 and "initial" not in v0
    # the schema's range of each key holds: a speed that may be negative is refused, naming it
    g.write_text(RANDOM_VEHICLES.replace("low = 40.0, high = 60.0", "low = -10.0, high = 60.0"))
    with pytest.raises(GridError, match=r"vehicles\.1\.speed_mph.*\(0, inf\)"):
        sweeps.plan(g)
    # a key no entry has, and an entry past the end, are refused naming the path
    g.write_text(RANDOM_VEHICLES.replace('"vehicles.1.speed_mph"', '"vehicles.1.sped_mph"'))
    with pytest.raises(GridError, match=r"vehicles\.1\.sped_mph.*a key of \[vehicles\.1\]"):
        sweeps.plan(g)
    g.write_text(RANDOM_VEHICLES.replace('"vehicles.1.initial.C"', '"vehicles.2.initial.C"'))
    with pytest.raises(GridError, match=r"\[\[vehicles\]\], which has 2"):
        sweeps.plan(g)


def test_shipped_meeting_and_platoons_grid_plans():
    p = sweeps.plan("meeting_and_platoons")
    assert len(p) == 688 and p.engines == {"continuous": 688}
    L, v = beam_preset("three-span 64-80-64").length_m, 60 * MPH
    one = build_case(next(c for c in p.cases if c.study == "one truck").case)
    dt = one.steps.dt_s
    meet, heads = [], {2: [], 3: []}
    for c in p.cases:
        d = c.case
        if c.study == "one truck":
            continue
        built = build_case(d) if c.index % 50 == 0 else None  # the time step: that of one truck
        if built is not None:
            assert built.steps.dt_s == pytest.approx(dt, rel=2e-3)
        t = [e.get("entry_time_s", 0.0) for e in d["vehicles"]]
        if c.study == "meeting":
            assert [e["direction"] for e in d["vehicles"]] == ["forward", "backward"]
            meet.append(round(0.5 + v * (t[1] - t[0]) / (2 * L), 6))
        else:
            n = len(d["vehicles"])
            assert c.study == f"platoon of {n}" and np.allclose(np.diff(t), t[1])
            heads[n].append(t[1])
    assert sorted(set(meet)) == pytest.approx(np.linspace(0, 1, 201), abs=1e-6)
    for n in (2, 3):
        assert sorted(set(heads[n])) == pytest.approx(np.round(np.arange(0.5, 4.0001, 0.05), 2))
        assert len(heads[n]) == 2 * 71  # level and rough


def test_installed_two_trucks_example_builds():
    from bridgevib.examples import resolve_case_file

    case = build_case(load_case(resolve_case_file("two_trucks_meeting")))
    entries = case.traffic.entries
    assert [e.direction for e in entries] == ["forward", "backward"]
    L, v = case.beam.length_m, entries[0].speed_m_s
    # the front axles meet at x/L_b = 0.265, the worst meeting point of the shipped grid on this road
    assert 0.5 + v * (entries[1].entry_time_s - entries[0].entry_time_s) / (2 * L) == pytest.approx(0.265, abs=1e-9)
