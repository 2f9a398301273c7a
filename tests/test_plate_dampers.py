"""The plate engine's tire dampers: on the rigid approach a wheel is a mass on a spring and a
damper driven by the road (against solve_ivp); the iteration and the direct solution agree with
dampers on the bridge; a damping of 0 is no damper, bit for bit; a braking axle that would
stop on the span is refused unless [solver] duration_s."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bridgevib.plate import PlateSolver, five_girder_bridge, simulate_plate, standard_vehicle
from bridgevib.plate.case import build
from bridgevib.plate.simulate import approach_crossing
from bridgevib.schema import CaseError
from bridgevib.surface import HalfSineProfile, MeasuredProfile, WithApproach
from bridgevib.units import IN, G

EXAMPLE = {
    "engine": "plate",
    "bridge": {"preset": "five-girder-60ft", "girder": "36WF230"},
    "vehicle": {"preset": "HS20-44", "speed_mph": 60, "wheel_positions_ft": [0.0, 6.0]},
    "surface": {"type": "half_sine", "waves_per_span": 7, "amplitude_in": 0.5},
    "solver": {"n_steps": 400, "m0": 15, "n0": 8, "n1": 6},
}


@pytest.mark.parametrize("step_solution", ["direct", "iteration"])
def test_a_wheel_on_the_approach_is_a_damped_oscillator_driven_by_the_road(step_solution):
    a, v, c = 30.0, 20.0, 8e4
    veh = standard_vehicle("HS20-44", (0.5,), speed_mph=v / 0.44704, n_wheels=1, tire_damping_N_s_m=c / 2)
    assert veh.tire_damping_N_s_m == c  # one wheel carries both dampers, as both springs
    x = np.linspace(-a, 0.0, 601)
    bump = 0.01 * np.where((x > -25) & (x < -15), np.sin(np.pi * (x + 25) / 10) ** 2, 0.0)
    road = WithApproach(MeasuredProfile(tuple(x), tuple(bump)), a)
    n = 6000
    ap = approach_crossing(veh, (road,), a / v / n, PlateSolver(step_solution=step_solution))
    m, k = veh.sprung_mass_kg, veh.tire_stiffness_N_m

    def w(t):  # the road under the wheel, down, and its rate
        xs = -a + v * t
        on = -25 < xs < -15
        s = np.pi * (xs + 25) / 10
        return (-0.01 * np.sin(s) ** 2, -0.01 * 2 * np.sin(s) * np.cos(s) * np.pi / 10 * v) if on else (0.0, 0.0)

    def rhs(t, y):
        wv, wd = w(t)
        return [y[1], -(k * (y[0] - wv) + c * (y[1] - wd)) / m]

    ref = solve_ivp(rhs, (0.0, a / v), [0.0, 0.0], t_eval=ap["time_s"], rtol=1e-10, atol=1e-13, max_step=1e-3)
    err = np.max(np.abs(ap["z_m"] - ref.y[0])) / np.max(np.abs(ref.y[0]))
    print(f"relative difference {err:.3g}")
    assert err <= 1.5e-3, err  # first order in dt (each dashpot's rate over a step): 4.4e-4 here
    # and the damper matters: without it the wheel rings on
    free = approach_crossing(standard_vehicle("HS20-44", (0.5,), speed_mph=v / 0.44704, n_wheels=1), (road,), a / v / n)
    tail = ap["time_s"] > 0.8 * a / v
    assert np.max(np.abs(free["z_m"][tail])) > 2 * np.max(np.abs(ap["z_m"][tail]))
    assert m == pytest.approx(72e3 * 4.4482216152605 / G, rel=1e-12)


def test_the_iteration_gives_the_direct_solution_with_tire_dampers():
    br = five_girder_bridge()
    veh = standard_vehicle("HS20-44", (0.0, 0.1875), tire_damping_N_s_m=3e4)
    road = HalfSineProfile(7, 0.5 * IN)
    r = {s: simulate_plate(br, veh, road, PlateSolver(step_solution=s)) for s in ("direct", "iteration")}
    r0 = simulate_plate(br, standard_vehicle("HS20-44", (0.0, 0.1875)), road)
    for q in ("acceleration", "deflection", "interacting_force"):
        a, b = r["direct"].histories[q][1], r["iteration"].histories[q][1]
        assert np.max(np.abs(a - b)) <= 1e-8 * np.max(np.abs(b)), q
    P, P0 = r["direct"].histories["interacting_force"][1], r0.histories["interacting_force"][1]
    assert np.max(np.abs(P - P0)) > 0.05 * np.max(np.abs(P0 - P0[0]))


def test_zero_tire_damping_is_no_damper_bit_for_bit():
    for solution in ("direct", "iteration"):
        base = copy.deepcopy(EXAMPLE)
        base["solver"]["step_solution"] = solution
        zero = copy.deepcopy(base)
        zero["vehicle"]["tire_damping_kip_s_in"] = 0
        a, b = build(base).run(), build(zero).run()
        for q in a.histories:
            assert np.array_equal(a.histories[q][1], b.histories[q][1]), q


def test_a_braking_axle_that_stops_on_the_span_is_refused_without_duration_s():
    d = copy.deepcopy(EXAMPLE)
    d["vehicle"]["acceleration_m_s2"] = -20.0  # 26.82 m/s: stops 17.99 m past the entry, L = 18.29 m
    msg = r"acceleration_m_s2 must be such that the axle leaves the span.*17.99 m \(59.01 ft\)"
    with pytest.raises(CaseError, match=msg):
        build(d)
    d["solver"]["duration_s"] = 2.0
    r = build(d).run()
    assert r.info["crossing_time_s"] == 2.0 and r.x_over_Lb[-1] == pytest.approx(17.99 / 18.288, abs=1e-3)
