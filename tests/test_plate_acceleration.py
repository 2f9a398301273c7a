"""An accelerating or braking axle on the plate engine: the engine's histories against its
modal equations (docs/plate_derivation.md, the module docstring of the step kernels) written
out here with x(t) = v0 t + a t^2 / 2 and integrated by solve_ivp; a braking axle that stops
on the span stands while the bridge rings down; a = 0 is the constant-speed crossing bit for bit."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bridgevib.plate import PlateSolver, PlateVehicle, five_girder_bridge, simulate_plate
from bridgevib.plate.case import build
from bridgevib.plate.matrices import y_functions
from bridgevib.plate.simulate import coupled_system
from bridgevib.surface import HalfSineProfile
from bridgevib.units import IN, KIP, MPH


def _reference(bridge, vehicle, amp, m1, t_eval):
    """solve_ivp (DOP853) of the coupled equations with the axle at x(t) = v t + a t^2 / 2
    (standing once a braking axle stops), the road r = amp sin(m1 pi x / L) under both wheels;
    returns the bridge coordinates' second derivatives, the wheel forces and the sprung mass's
    bounce and roll accelerations at ``t_eval``."""
    s = coupled_system(bridge, vehicle, 6)
    nb = s.Mb.shape[0]
    L, v0, a = bridge.span_m, vehicle.speed_m_s, vehicle.acceleration_m_s2
    t_stop = v0 / -a if a < 0 else np.inf
    kx = m1 * np.pi / L

    def path(t):
        ts = min(t, t_stop)
        x, xd, xdd = v0 * ts + 0.5 * a * ts * ts, v0 + a * ts, (a if t < t_stop else 0.0)
        p = np.pi / L
        S = np.sin(p * x)
        Sd = p * xd * np.cos(p * x)
        Sdd = p * xdd * np.cos(p * x) - p * p * xd * xd * S
        r, r1, r2 = amp * np.sin(kx * x), amp * kx * np.cos(kx * x), -amp * kx * kx * np.sin(kx * x)
        return S, Sd, Sdd, -r, -(xd * xd * r2 + xdd * r1)

    def accelerations(t, y):
        q, qd = y[: nb + 2], y[nb + 2 :]
        S, Sd, Sdd, w1, w1dd = path(t)
        A, ad = q[:nb], qd[:nb]
        z, u = q[nb], q[nb + 1]
        M = s.Mb.copy()
        f = -s.Kb @ A
        fz = fu = 0.0
        R = np.empty(len(s.kw))
        for j in range(len(s.kw)):
            Y = s.Yw[j]
            spring = s.kw[j] * (z + s.arm[j] * u - (S * Y @ A + w1))
            R[j] = s.Pst[j] + spring - s.mw[j] * (2 * Sd * Y @ ad + Sdd * Y @ A + w1dd)
            M += S * S * s.mw[j] * np.outer(Y, Y)
            f += S * Y * R[j]
            fz -= spring
            fu -= s.arm[j] * spring
        add = np.linalg.solve(M, f)
        P = R - s.mw * S * (s.Yw @ add)
        return add, fz / s.Mv, fu / s.Mr, P

    def rhs(t, y):
        add, zdd, udd, _ = accelerations(t, y)
        return np.concatenate([y[nb + 2 :], add, [zdd, udd]])

    sol = solve_ivp(
        rhs, (0.0, t_eval[-1]), np.zeros(2 * (nb + 2)), "DOP853", t_eval=t_eval, rtol=1e-11, atol=1e-14, max_step=2e-3
    )
    assert sol.success
    out = [accelerations(t, sol.y[:, k]) for k, t in enumerate(t_eval)]
    add = np.array([o[0] for o in out])
    return add, np.array([o[3] for o in out]), np.array([o[1] for o in out]), np.array([o[2] for o in out]), s


def _vehicle(acc, speed_mph):
    return PlateVehicle(72 * KIP, speed_mph * MPH, (0.0, 0.1875), unsprung_ratio=0.1, acceleration_m_s2=acc)


@pytest.mark.parametrize(
    ("acc", "speed_mph", "duration_s"),
    [(3.0, 40.0, None), (-8.0, 50.0, None), (-8.0, 30.0, 1.6)],
    ids=["accelerating", "braking across", "braking to a stop"],
)
def test_an_accelerating_axle_against_solve_ivp_of_the_modal_equations(acc, speed_mph, duration_s):
    br = five_girder_bridge()
    veh = _vehicle(acc, speed_mph)
    amp, m1 = 0.5 * IN, 7
    r = simulate_plate(br, veh, HalfSineProfile(m1, amp), PlateSolver(n_steps=4000, duration_s=duration_s))
    t = r.time_s
    add, P, zdd, udd, s = _reference(br, veh, amp, m1, t)
    # the axle's path: x = v0 t + a t^2 / 2 until it leaves (or stops)
    x_ref = np.minimum(veh.speed_m_s * t + 0.5 * acc * t * t, br.span_m)
    if acc < 0:
        ts = np.minimum(t, veh.speed_m_s / -acc)
        x_ref = veh.speed_m_s * ts + 0.5 * acc * ts * ts
    assert np.max(np.abs(r.x_over_Lb * br.span_m - x_ref)) <= 1e-9 * br.span_m
    if duration_s is None:
        assert r.x_over_Lb[-1] == 1.0 and r.info["crossing_time_s"] == pytest.approx(veh.crossing_time_s(br.span_m))
    else:
        assert r.info["crossing_time_s"] == duration_s and r.x_over_Lb[-1] < 1.0
    acc_ref = add @ y_functions(s.Mb.shape[0], br.girder_eta).T  # at midspan, sin(pi / 2) = 1
    errs = {}
    for name, eng, ref in (
        ("acceleration", r.histories["acceleration"][1], acc_ref),
        ("interacting_force", r.histories["interacting_force"][1], P),
        ("vehicle_acceleration", r.histories["vehicle_acceleration"][1], np.stack([zdd - udd, zdd + udd], axis=1)),
    ):
        errs[name] = np.max(np.abs(eng - ref)) / np.max(np.abs(ref - ref[0]))
    print({k: f"{v:.3g}" for k, v in errs.items()})
    # second order in dt (a quarter with 8000 steps); measured with 4000 steps, of the range of
    # each history: bridge acceleration 4.0e-4, 5.5e-4, 2.0e-3 (the stop's kink in x''), wheel
    # forces 3.0e-5 to 7.7e-5, the sprung mass's accelerations 3.2e-6 to 1.6e-5
    assert errs["acceleration"] <= 4e-3 and errs["interacting_force"] <= 3e-4, errs
    assert errs["vehicle_acceleration"] <= 1e-4, errs


def test_acceleration_changes_the_crossing():
    br = five_girder_bridge()
    road = HalfSineProfile(7, 0.5 * IN)
    r0 = simulate_plate(br, _vehicle(0.0, 40.0), road)
    r1 = simulate_plate(br, _vehicle(3.0, 40.0), road)
    assert r1.info["crossing_time_s"] < r0.info["crossing_time_s"]
    P0, P1 = r0.histories["interacting_force"][1], r1.histories["interacting_force"][1]
    assert abs(np.max(P1) - np.max(P0)) > 1e-3 * np.max(P0)


EXAMPLE = {
    "engine": "plate",
    "bridge": {"preset": "five-girder-60ft", "girder": "36WF230"},
    "vehicle": {"preset": "HS20-44", "speed_mph": 60, "wheel_positions_ft": [0.0, 6.0]},
    "surface": {"type": "half_sine", "waves_per_span": 7, "amplitude_in": 0.5},
    "solver": {"n_steps": 400},
}


def test_zero_acceleration_is_the_constant_speed_crossing_bit_for_bit():
    zero = copy.deepcopy(EXAMPLE)
    zero["vehicle"]["acceleration_ft_s2"] = 0
    a, b = build(EXAMPLE).run(), build(zero).run()
    assert np.array_equal(a.time_s, b.time_s) and np.array_equal(a.x_over_Lb, b.x_over_Lb)
    for q in a.histories:
        assert np.array_equal(a.histories[q][1], b.histories[q][1]), q
    assert "vehicle_acceleration_m_s2" not in build(EXAMPLE).parameters()


def test_the_acceleration_and_the_duration_are_case_keys_in_si():
    d = copy.deepcopy(EXAMPLE)
    d["vehicle"]["acceleration_ft_s2"] = -10
    d["solver"]["duration_s"] = 1.5
    c = build(d)
    assert c.vehicle.acceleration_m_s2 == pytest.approx(-3.048, rel=1e-12)
    assert c.solver.duration_s == 1.5 and c.steps.duration_s == 1.5
    p = c.parameters()
    assert p["vehicle_acceleration_m_s2"] == pytest.approx(-3.048) and p["solver_duration_s"] == 1.5


def test_the_acceleration_and_the_tire_damping_are_sweep_axes_of_the_plate_engine(tmp_path):
    import sweeps
    from bridgevib.case import build_case

    g = tmp_path / "grid.toml"
    g.write_text(
        '[base]\nengine = "plate"\nbridge = {preset = "five-girder-60ft"}\n'
        'vehicle = {preset = "HS20-44", speed_mph = 60, wheel_positions_ft = [0, 6]}\n'
        '[product]\n"vehicle.acceleration_m_s2" = [-2.0, 0.0, 1.5]\n"vehicle.tire_damping_kN_s_m" = [0, 5]\n'
    )
    p = sweeps.plan(g)
    assert len(p) == 6
    cases = [build_case(c.case) for c in p.cases]
    assert sorted({c.vehicle.acceleration_m_s2 for c in cases}) == [-2.0, 0.0, 1.5]
    assert sorted({c.vehicle.tire_damping_N_s_m for c in cases}) == [0.0, 5e3]
    fast = next(c for c in cases if c.vehicle.acceleration_m_s2 == 1.5)
    slow = next(c for c in cases if c.vehicle.acceleration_m_s2 == -2.0)
    assert fast.steps.duration_s < 18.288 / (60 * MPH) < slow.steps.duration_s
