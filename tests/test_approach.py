"""The approach before the bridge ([surface] approach_<unit>, bridgevib.surface.WithApproach).

* a level approach (and a half-sine's, which is level) of any length gives the result without
  one, bit for bit, in both engines and both step solutions;
* the state in which the vehicle enters equals that of the vehicle alone on rigid ground over
  the same road, computed independently by scipy's solve_ivp (tight tolerances) on the
  vehicle's equations written out here;
* the crossing starts from that state (a plate crossing without approach from the same state
  is identical), and in the continuous engine the axles still before the bridge roll on the
  approach road;
* bad input is refused before computing, in the InputError format.
"""

from __future__ import annotations

import copy
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bridgevib.continuous import simulate_continuous
from bridgevib.continuous.beam import beam_preset
from bridgevib.continuous.case import build as cbuild
from bridgevib.continuous.initial import InitialConditions
from bridgevib.continuous.solver import SolverSettings
from bridgevib.continuous.traffic import Traffic, VehicleEntry
from bridgevib.continuous.vehicle import vehicle_preset
from bridgevib.errors import InputError
from bridgevib.plate import simulate_plate
from bridgevib.plate.case import build as pbuild
from bridgevib.plate.solver import PlateSolver
from bridgevib.surface import ISO8608Profile, LevelSurface, MeasuredProfile, WithApproach
from bridgevib.units import FT, MPH, G

PLATE = {
    "engine": "plate",
    "bridge": {"preset": "five-girder-60ft"},
    "vehicle": {"preset": "HS20-44", "speed_mph": 60, "wheel_positions_ft": [10, 16]},
}
CONT = {
    "engine": "continuous",
    "bridge": {"preset": "three-span 64-80-64"},
    "vehicle": {"preset": "HS20-44", "speed_mph": 60},
}
# a short-band random road: the step resolves it, so the scheme's error is that of the vehicle
ROAD = {"n_max_cycles_m": 0.5, "n_harmonics": 40}


def _same(r0, r1):
    assert r0.histories.keys() == r1.histories.keys()
    for q, (lab, v) in r0.histories.items():
        assert r1.histories[q][0] == lab
        np.testing.assert_array_equal(r1.histories[q][1], v, err_msg=q)


@pytest.mark.parametrize("step_solution", ["direct", "iteration"])
@pytest.mark.parametrize(
    "surface", [{"type": "level"}, {"type": "half_sine", "waves_per_span": 2, "amplitude_in": 0.5}]
)
def test_level_approach_changes_nothing_plate(surface, step_solution):
    d = copy.deepcopy(PLATE)
    d["surface"] = surface
    d["solver"] = {"step_solution": step_solution}
    r0 = pbuild(d).run()
    for a in ({"approach_m": 3.3}, {"approach_ft": 250.0}):
        d1 = copy.deepcopy(d)
        d1["surface"].update(a)
        r1 = pbuild(d1).run()
        assert r1.info["approach_n_steps"] > 1
        _same(r0, r1)


@pytest.mark.parametrize("step_solution", ["direct", "iteration"])
@pytest.mark.parametrize(
    "surface", [{"type": "level"}, {"type": "half_sine", "waves_per_span": 2, "amplitude_in": 0.5}]
)
def test_level_approach_changes_nothing_continuous(surface, step_solution):
    d = copy.deepcopy(CONT)
    d["surface"] = surface
    d["solver"] = {"step_solution": step_solution}
    d["initial"] = {"initial_friction_ratio": 0.05}  # mu_i applies at the approach's start
    r0 = cbuild(d).run()
    for a in ({"approach_m": 0.7}, {"approach_ft": 333.0}):
        d1 = copy.deepcopy(d)
        d1["surface"].update(a)
        r1 = cbuild(d1).run()
        assert r1.info["approach_n_steps"] >= 1
        _same(r0, r1)


def test_zero_approach_is_no_approach():
    """approach_m = 0 on a random road: the same crossing as without the key (the rear axles
    before the bridge stay on level ground)."""
    d = copy.deepcopy(CONT)
    d["surface"] = {"type": "iso8608", "road_class": "C", "seed": 4, **ROAD}
    r0 = cbuild(d).run()
    d["surface"]["approach_m"] = 0.0
    r1 = cbuild(d).run()
    _same(r0, r1)
    assert "entry_state" not in r1.info


# ----------------------------------------------------------------------- the entry state
def _iso_road(profile: ISO8608Profile, a: float):
    """The approach road of an ISO 8608 profile as documented, written out: the profile's sum of
    cosines minus its line through the abutments, held level behind x = -a; and its slope."""
    n, amp, phase = profile._components()
    L = profile.length_m
    k = 2 * np.pi * n

    def raw(x, deriv=0):
        arg = np.multiply.outer(np.atleast_1d(x), k) + phase
        return (amp * np.cos(arg)).sum(-1) if deriv == 0 else (-k * amp * np.sin(arg)).sum(-1)

    r0, r1 = raw(0.0)[0], raw(L)[0]

    def road(x):
        xa = np.maximum(x, -a)
        return raw(xa) - (r0 + (r1 - r0) * xa / L), np.where(x >= -a, raw(xa, 1) - (r1 - r0) / L, 0.0)

    return road


def _plate_reference(vehicle, roads, a):
    """solve_ivp of the sprung mass on rigid ground: Mv z'' = -sum s_j, Mr u'' = -sum arm_j s_j,
    s_j = k (z + arm_j u - w1_j(x)), w1 = -elevation, x = -a + v t; from springs at rest."""
    k = vehicle.tire_stiffness_N_m
    Mv = vehicle.sprung_mass_kg
    Mr = vehicle.roll_inertia_ratio * Mv
    arm = np.array([-1.0, 1.0])
    v = vehicle.speed_m_s

    def w1(x):
        return np.array([-road(x)[0][0] for road in roads])

    def w1d(x):
        return np.array([-v * road(x)[1][0] for road in roads])

    def rhs(t, y):
        z, u, zd, ud = y
        s = k * (z + arm * u - w1(-a + v * t))
        return [zd, ud, -s.sum() / Mv, -(arm * s).sum() / Mr]

    w0, wd0 = w1(-a), w1d(-a)
    y0 = [0.5 * (w0[0] + w0[1]), 0.5 * (w0[1] - w0[0]), 0.5 * (wd0[0] + wd0[1]), 0.5 * (wd0[1] - wd0[0])]
    sol = solve_ivp(rhs, (0.0, a / v), y0, method="DOP853", rtol=1e-11, atol=1e-13, max_step=5e-3)
    return sol.y[:, -1]


@pytest.mark.parametrize("step_solution", ["direct", "iteration"])
def test_plate_entry_state_is_the_vehicle_alone_on_rigid_ground(step_solution):
    d = copy.deepcopy(PLATE)
    case = pbuild(d)
    a = 60.0
    # a different road under each wheel, so that roll is excited too
    profiles = [ISO8608Profile("C", seed, **ROAD).bind([case.bridge.span_m]) for seed in (11, 12)]
    solver = PlateSolver(n_steps=1200, step_solution=step_solution)
    r = simulate_plate(case.bridge, case.vehicle, tuple(WithApproach(p, a) for p in profiles), solver)
    e = r.info["entry_state"]
    got = np.array([e["z_m"], e["u_m"], e["z_rate_m_s"], e["u_rate_m_s"]])
    ref = _plate_reference(case.vehicle, [_iso_road(p, a) for p in profiles], a)
    assert np.abs(ref[:2]).max() > 2e-3  # a real oscillation (m)
    # linear acceleration at dt = 5.7e-4 s: phase error ~ (omega dt)^2 omega T / 24 ~ 1e-5
    np.testing.assert_allclose(got[:2], ref[:2], rtol=0, atol=2e-4 * np.abs(ref[:2]).max())
    np.testing.assert_allclose(got[2:], ref[2:], rtol=0, atol=2e-4 * np.abs(ref[2:]).max())
    # the crossing starts from that state: the same as no approach with it as the initial state
    nq = solver.n1 + 2
    q0, qd0 = np.zeros(nq), np.zeros(nq)
    q0[-2:], qd0[-2:] = got[:2], got[2:]
    r0 = simulate_plate(case.bridge, case.vehicle, tuple(profiles), solver, initial_state=(q0, qd0))
    _same(r0, r)


def _continuous_reference(vehicle, road, a, k):
    """solve_ivp of the vehicle's axles on rigid ground with linear springs k (F' = 0: tire and
    suspension in series; F' = inf: the tire): z'' = -Bv (k (z + d_P(x_i))), from u = 0, u' = 0."""
    Bv = np.linalg.inv(vehicle.mass_coefficients) * G / vehicle.weight_N
    off = vehicle.axle_offsets_m
    v = vehicle.speed_m_s
    n = vehicle.n_axles

    def rhs(t, y):
        d = road(-a + v * t - off)[0]
        return np.concatenate([y[n:], -Bv @ (k * (y[:n] + d))])

    e0, s0 = road(-a - off)
    sol = solve_ivp(
        rhs, (0.0, a / v), np.concatenate([-e0, -v * s0]), method="DOP853", rtol=1e-11, atol=1e-13, max_step=5e-3
    )
    return sol.y[:n, -1], sol.y[n:, -1]


@pytest.mark.parametrize(("friction", "step_solution"), [(0.0, "direct"), (np.inf, "iteration"), (0.0, "iteration")])
def test_continuous_entry_state_is_the_vehicle_alone_on_rigid_ground(friction, step_solution):
    beam = beam_preset("three-span 64-80-64")
    veh = replace(vehicle_preset("HS20-44"), interleaf_friction=(friction,) * 3)
    a = 40.0  # longer than the vehicle (12.8 m): the rear axles start on the held level road
    iso = ISO8608Profile("C", 21, **ROAD).bind(beam.span_lengths_m)
    road = WithApproach(iso, a)
    solver = SolverSettings(n_steps=4000, step_solution=step_solution)
    r = simulate_continuous(beam, veh, road, solver=solver)
    e = r.info["entry_state"]
    active = "series" if friction == 0 else "tire"
    k = veh.series_stiffness_N_m if friction == 0 else veh.tire_stiffness_N_m
    z_ref, zd_ref = _continuous_reference(veh, _iso_road(iso, a), a, k)
    assert np.abs(z_ref).max() > 1e-3  # a real oscillation (m)
    # linear acceleration's phase error over the approach, omega T (omega dt)^2 / 24, twice
    w = 2 * np.pi * veh.frequencies_hz(active).max()
    dt = r.info["approach_dt_s"]
    rel = 2 * w * (a / veh.speed_m_s) * (w * dt) ** 2 / 24
    assert rel < 3e-3
    np.testing.assert_allclose(e["z_m"], z_ref, rtol=0, atol=rel * np.abs(z_ref).max())
    np.testing.assert_allclose(e["z_rate_m_s"], zd_ref, rtol=0, atol=rel * np.abs(zd_ref).max())
    # the crossing starts from it
    np.testing.assert_array_equal(r.histories["vehicle_displacement"][1][0], e["z_m"])
    # axles still before the bridge roll on the approach road: P_i = P_st,i + k (z_i + d_P(x_i))
    x_axle = r.x_over_Lb[:, None] * beam.length_m - veh.axle_offsets_m[None, :]
    P = r.histories["interacting_force"][1]
    Z = r.histories["vehicle_displacement"][1]
    before = x_axle < 0
    assert before[:, 2].sum() > 10
    dP = k[np.nonzero(before)[1]] * (Z[before] + _iso_road(iso, a)(x_axle[before])[0])
    np.testing.assert_allclose((P - veh.static_axle_loads_N)[before], dP, rtol=1e-9, atol=1e-6)
    assert np.abs(dP - k[np.nonzero(before)[1]] * Z[before]).max() > 1e3  # N: not the level road


def test_approach_slopes_are_the_derivatives():
    """The start state's rates use d_P'; checked against central differences of d_P."""
    iso = ISO8608Profile("D", 3).bind([60.0])
    meas = MeasuredProfile((-40.0, -25.0, -10.0, 0.0, 30.0), (0.0, 0.004, -0.002, 0.001, 0.0))
    x = np.linspace(-39.0, -0.5, 41)
    h = 1e-5
    for p in (iso, meas):
        fd = (p.approach_elevation(x + h) - p.approach_elevation(x - h)) / (2 * h)
        np.testing.assert_allclose(p.approach_slope(x), fd, rtol=1e-5, atol=1e-9)
    # the ISO road continues: the approach formula at x >= 0 is the bridge's profile
    xb = np.linspace(0.0, 60.0, 7)
    np.testing.assert_allclose(iso.approach_elevation(xb), iso.elevation(xb), rtol=0, atol=1e-15)


# ----------------------------------------------------------------------- bad input
def test_bad_approach_refused_before_computing():
    d = copy.deepcopy(PLATE)
    d["surface"] = {"type": "level", "approach_m": -2.0}
    with pytest.raises(InputError, match=r"\[surface\] approach_m must be >= 0; got -2.0"):
        pbuild(d)
    d = copy.deepcopy(CONT)
    d["surface"] = {"type": "iso8608", "approach_ft": -1}
    with pytest.raises(InputError, match=r"\[surface\] approach_ft must be >= 0; got -1"):
        cbuild(d)
    d["surface"] = {"type": "measured", "stations_m": [-5, 0, 30], "elevations_m": [0, 0.01, 0], "approach_m": 8}
    with pytest.raises(InputError, match=r"approach_m must be <= 5 m \(16.4042 ft\): a measured profile must cover"):
        cbuild(d)
    # typed in feet: the limit and the first station are given in feet too
    d["surface"] = {"type": "measured", "stations_ft": [0, 100, 208], "elevations_in": [0, 0.5, 0], "approach_ft": 50}
    with pytest.raises(InputError, match=r"approach_ft must be <= 0 m \(0 ft\).*first station is at 0 m = 0 ft;"):
        cbuild(d)
    d["surface"] = {"type": "iso8608", "approach_m": 50}
    d["initial"] = {"C": 0.2, "theta_deg": 90}
    with pytest.raises(InputError, match=r"approach_m must be 0 with \[initial\] C = \[0.2\]"):
        cbuild(d)
    with pytest.raises(InputError, match=r"The 'approach_m' parameter must be >= 0; got -1"):
        WithApproach(LevelSurface(), -1.0)
    beam = beam_preset("two-span 60-60")
    veh = vehicle_preset("HS20-44")
    two = Traffic((VehicleEntry(veh), VehicleEntry(veh, entry_time_s=3.0)))
    with pytest.raises(InputError, match="approach_m.*several vehicles"):
        simulate_continuous(beam, two, WithApproach(LevelSurface(), 10.0))
    with pytest.raises(InputError, match="approach_m.*with \\[initial\\] C"):
        simulate_continuous(beam, veh, WithApproach(LevelSurface(), 10.0), InitialConditions(C=0.1))
    case = pbuild(PLATE)
    nq = PlateSolver().n1 + 2
    with pytest.raises(InputError, match="initial_state"):
        simulate_plate(
            case.bridge, case.vehicle, WithApproach(LevelSurface(), 5.0), initial_state=(np.zeros(nq), np.zeros(nq))
        )


def test_parameters_carry_the_approach():
    d = copy.deepcopy(CONT)
    d["surface"] = {"type": "iso8608", "approach_ft": 100}
    p = cbuild(d).parameters()
    assert p["surface_approach_m"] == pytest.approx(100 * FT, rel=1e-15)
    assert p["surface_approach_ft"] == 100.0
    assert "surface_approach_m" not in cbuild(CONT).parameters()
    d = copy.deepcopy(PLATE)
    d["surface"] = {"type": "level", "approach_m": 12.5}
    assert pbuild(d).parameters()["surface_approach_m"] == 12.5
    assert pbuild(d).vehicle.speed_m_s == pytest.approx(60 * MPH)


def test_continuous_entry_state_with_coulomb_friction():
    """The report's interleaf friction (mu = 0.15) on a rough road, where the suspensions slip:
    against solve_ivp of the vehicle alone with the friction regularised (the suspension
    deforms at rate (|F| - F')_+ sign(F) / eta), whose solution tends to the rigid-plastic law
    linearly in eta: two etas, extrapolated to eta = 0."""
    beam = beam_preset("three-span 64-80-64")
    veh = vehicle_preset("HS20-44")
    a = 40.0
    iso = ISO8608Profile("D", 21, **ROAD).bind(beam.span_lengths_m)
    r = simulate_continuous(beam, veh, WithApproach(iso, a), solver=SolverSettings(n_steps=4000))
    e = r.info["entry_state"]
    got = np.array(e["z_m"])
    assert np.abs(e["suspension_deformation_m"]).min() > 1e-3  # every suspension has slipped
    road = _iso_road(iso, a)
    Bv = np.linalg.inv(veh.mass_coefficients) * G / veh.weight_N
    off, v, n = veh.axle_offsets_m, veh.speed_m_s, veh.n_axles
    kt, ks, Fp = veh.tire_stiffness_N_m, veh.suspension_stiffness_N_m, veh.friction_limit_N
    e0, s0 = road(-a - off)
    err = {}
    for eta_rel in (4e-3, 2e-3):  # relaxation time eta / k_s, s

        def rhs(t, y, eta=eta_rel * ks):
            z, zd, ds = y[:n], y[n : 2 * n], y[2 * n :]
            u = z + road(-a + v * t - off)[0]
            F = kt * (u - ds) - ks * ds
            return np.concatenate([zd, -Bv @ (kt * (u - ds)), np.sign(F) * np.maximum(np.abs(F) - Fp, 0) / eta])

        y0 = np.concatenate([-e0, -v * s0, np.zeros(n)])
        sol = solve_ivp(rhs, (0.0, a / v), y0, method="LSODA", rtol=1e-8, atol=1e-11, max_step=5e-3)
        err[eta_rel] = sol.y[:n, -1] - got
    amp = np.abs(got).max()
    assert np.abs(err[2e-3]).max() < 0.6 * np.abs(err[4e-3]).max()  # converging to the kernel's
    extrapolated = 2 * err[2e-3] - err[4e-3]
    assert np.abs(extrapolated).max() < 1.5e-2 * amp  # measured 0.7 %; each eta alone 10 %, 5 %
