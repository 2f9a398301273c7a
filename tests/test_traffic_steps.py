"""Several vehicles take the time step one vehicle of the list would get alone, by default."""

try:  # the package may not be installed in the venv: fall back to the source tree
    import bridgevib  # noqa: F401
except ModuleNotFoundError:  # pragma: no cover
    import sys as _sys
    from pathlib import Path as _Path

    _sys.path.insert(0, str(_Path(__file__).resolve().parents[1]))

import math

import numpy as np
import pytest

from bridgevib.case import build_case, load_case
from bridgevib.continuous import (
    SolverSettings,
    Traffic,
    VehicleEntry,
    beam_preset,
    check_crossing,
    simulate_continuous,
    vehicle_preset,
)
from bridgevib.errors import InputError, StabilityError
from bridgevib.surface import HalfSineProfile
from bridgevib.units import IN, MPH


def _travel(beam, truck):
    return (beam.length_m + truck.length_m) / truck.speed_m_s


def test_two_trucks_take_one_trucks_time_step():
    beam = beam_preset("three-span 64-80-64")
    fast = vehicle_preset("HS20-44", speed_m_s=60 * MPH)
    slow = vehicle_preset("HS20-44", speed_m_s=45 * MPH)
    traffic = Traffic((VehicleEntry(slow), VehicleEntry(fast, entry_time_s=0.7, direction="backward")))
    steps = check_crossing(beam, traffic, SolverSettings(n_steps=2000))
    t_fast = _travel(beam, fast)  # the shorter crossing alone: the smaller time step
    assert t_fast < _travel(beam, slow)
    dt_alone = t_fast / 2000
    total = max(_travel(beam, slow), 0.7 + t_fast)
    assert steps.duration_s == pytest.approx(total, rel=1e-14)
    assert steps.n_steps == math.ceil(total / dt_alone - 1e-6)
    assert steps.dt_s <= dt_alone * (1 + 1e-9) and steps.dt_s > dt_alone * (1 - 1.0 / steps.n_steps)
    # the whole crossing in 2000 steps: the old, coarser step
    whole = check_crossing(beam, traffic, SolverSettings(n_steps=2000, n_steps_over="crossing"))
    assert whole.n_steps == 2000 and whole.dt_s == pytest.approx(total / 2000, rel=1e-14)
    assert whole.dt_s > 1.3 * steps.dt_s


def test_one_vehicle_is_the_same_either_way():
    beam = beam_preset("two-span 60-60")
    truck = vehicle_preset("HS20-44")
    surf = HalfSineProfile(4, 0.5 * IN)
    runs = [
        simulate_continuous(beam, truck, surf, solver=SolverSettings(n_steps=600, n_steps_over=o))
        for o in ("vehicle", "crossing")
    ]
    runs.append(simulate_continuous(beam, Traffic((VehicleEntry(truck),)), surf, solver=SolverSettings(n_steps=600)))
    for r in runs[1:]:
        assert r.info["n_steps"] == 600
        np.testing.assert_array_equal(r.histories["acceleration"][1], runs[0].histories["acceleration"][1])


def test_info_says_whose_time_step_it_is():
    beam = beam_preset("two-span 60-60")
    truck = vehicle_preset("HS20-44")
    traffic = Traffic((VehicleEntry(truck), VehicleEntry(truck, entry_time_s=1.0)))
    r = simulate_continuous(beam, traffic, solver=SolverSettings(n_steps=400))
    assert r.info["n_steps_over"] == "vehicle"
    t1 = _travel(beam, truck)
    n = math.ceil((1.0 + t1) / (t1 / 400) - 1e-6)
    assert r.info["n_steps"] == n
    assert r.info["time_step_of"].startswith(f"vehicle 1 alone (n_steps over its crossing of {t1:.4g} s")
    assert f"{n} steps over the crossing" in r.info["time_step_of"]
    r2 = simulate_continuous(beam, traffic, solver=SolverSettings(n_steps=400, n_steps_over="crossing"))
    assert r2.info["n_steps"] == 400 and r2.info["time_step_of"].startswith("the whole crossing")


def test_too_few_steps_are_named_for_one_vehicle():
    beam = beam_preset("three-span 64-80-64")
    truck = vehicle_preset("HS20-44")
    traffic = Traffic((VehicleEntry(truck), VehicleEntry(truck, entry_time_s=1.5)))
    with pytest.raises(StabilityError, match=r"n_steps.*>= 239 .*crossing 2.841 s"):
        check_crossing(beam, traffic, SolverSettings(n_steps=100))
    auto = check_crossing(beam, traffic, SolverSettings(n_steps=100, auto_steps=True))
    assert auto.dt_s <= 2.841 / 239 * 1.0001


def test_the_example_of_two_trucks_meeting_takes_2783_steps():
    case = build_case(load_case("two_trucks_meeting"))
    assert case.steps.n_steps == 2783  # one truck at N = 2000, over the longer crossing
    assert case.parameters()["solver_n_steps_over"] == "vehicle"


def test_n_steps_over_is_checked():
    with pytest.raises(InputError, match="n_steps_over"):
        SolverSettings(n_steps_over="each")
    d = load_case("two_trucks_meeting")
    d["solver"] = {"n_steps_over": "truck"}
    with pytest.raises(InputError, match=r"n_steps_over .*'vehicle', 'crossing'.*'truck'"):
        build_case(d)
