"""Accelerating and braking vehicles (continuous engine): the front axle at x = v0 t + a t^2 / 2,
the time axis ending as the last axle leaves; a braking vehicle that stops stands still for
``duration_s`` while the bridge rings down to the static deflection under it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from bridgevib.continuous import simulate_continuous
from bridgevib.continuous.beam import beam_preset
from bridgevib.continuous.solver import SolverSettings
from bridgevib.continuous.vehicle import vehicle_preset
from bridgevib.errors import InputError


@pytest.mark.parametrize("a", [2.0, -1.5])
def test_the_front_axle_follows_constant_acceleration_until_the_last_axle_leaves(a):
    beam = beam_preset("three-span 64-80-64")
    veh = vehicle_preset("HS20-44", acceleration_m_s2=a)
    r = simulate_continuous(beam, veh, solver=SolverSettings(auto_steps=True))
    t = r.time_s
    x = r.x_over_Lb * beam.length_m
    v0 = veh.speed_m_s
    assert np.max(np.abs(x - (v0 * t + 0.5 * a * t * t))) <= 1e-9 * beam.length_m
    assert x[-1] - veh.length_m == pytest.approx(beam.length_m, rel=1e-12)  # the last axle leaves at the end
    # and the crossing takes the time that constant speed would not
    assert t[-1] != pytest.approx((beam.length_m + veh.length_m) / v0, rel=1e-3)


def test_a_vehicle_that_stops_stands_still_and_the_bridge_settles_under_it():
    beam = beam_preset("three-span 64-80-64")
    v0 = 10.0
    veh = vehicle_preset(
        "HS20-44", speed_m_s=v0, acceleration_m_s2=-2.0, interleaf_friction=(0.0,) * 3, suspension_damping_N_s_m=2e5
    )
    with pytest.raises(InputError, match="it stops 25 m"):
        simulate_continuous(beam, veh)
    r = simulate_continuous(beam, veh, solver=SolverSettings(auto_steps=True, duration_s=20.0))
    t = r.time_s
    x = r.x_over_Lb * beam.length_m
    assert t[-1] == pytest.approx(20.0, rel=1e-12)
    stopped = t >= v0 / 2.0
    assert np.all(x[stopped] == pytest.approx(25.0, rel=1e-12))
    y = r.history("deflection", "node 5")
    y_st = r.history("static_deflection", "node 5")
    end = t > 18.0
    assert np.max(np.abs(y[end] - y_st[end])) <= 1e-3 * np.max(np.abs(y_st))
    # the dynamic part rang down: right after the stop it was much larger
    after = (t > v0 / 2.0) & (t < v0 / 2.0 + 2.0)
    assert np.max(np.abs(y[after] - y_st[after])) > 10 * np.max(np.abs(y[end] - y_st[end]))


def test_several_vehicles_must_keep_their_speed():
    from bridgevib.continuous.traffic import Traffic, VehicleEntry

    v = vehicle_preset("HS20-44")
    traffic = Traffic((VehicleEntry(v), VehicleEntry(replace(v, acceleration_m_s2=1.0), 5.0)))
    with pytest.raises(InputError, match="acceleration_m_s2"):
        simulate_continuous(beam_preset("three-span 64-80-64"), traffic)


def test_cases_differing_in_acceleration_share_no_positions():
    beam = beam_preset("two-span 60-60")
    v = vehicle_preset("HS20-44")
    solver = SolverSettings(auto_steps=True)
    first = simulate_continuous(beam, v, solver=solver)
    other = simulate_continuous(beam, replace(v, acceleration_m_s2=1.0), solver=solver)
    again = simulate_continuous(beam, replace(v, acceleration_m_s2=0.0), solver=solver)
    for q in first.histories:
        assert np.array_equal(first.histories[q][1], again.histories[q][1]), q
    assert other.time_s[-1] < first.time_s[-1]
    n = min(first.time_s.size, other.time_s.size)
    assert not np.array_equal(first.x_over_Lb[:n], other.x_over_Lb[:n])
