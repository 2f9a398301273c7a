"""VBI-2D's analytical verification cases: a 1-DOF sprung mass (mass, spring, damper) crossing a
simple beam, against an independent modal reference written here.

The reference: the beam's sine modes sin(k pi x / L) (exact for a uniform simple beam), coupled
to the sprung mass through its spring and damper, the damper's rate the total rate of the spring's
shortening s = z + r(x) - w(x, t) (z the mass, r the road up, w the beam's deflection down, all at
the moving contact point: ds/dt = z' + v r'(x) - sum_k (q_k' phi_k + v q_k phi_k')), integrated by
scipy's solve_ivp (DOP853, tight tolerances, restarted at the road's kinks).  The engine's
midspan deflection history must agree to 0.1 % of the reference's peak.

Inputs are VBI-2D's: L = 25 m, E = 3.5e10 N/m^2, I = 1.3901 m^4, m = 18 358 kg/m, no beam
damping; m_v = 5750 kg, k_v = 1595 kN/m, c_v = 0 or 4e5 N s/m; v0 = 25 m/s, optionally accelerating
at 10 m/s^2; the ramp rises from 0 to 10 mm between x = L/3 and L/2, then stays at 10 mm.
Gravity is the engine's standard g = 9.80665 m/s^2 in both (the vehicle's weight is m_v g);
VBI-2D's 9.81 scales the static part by 1.00034.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bridgevib.continuous import simulate_continuous
from bridgevib.continuous.beam import ContinuousBeam
from bridgevib.continuous.solver import SolverSettings
from bridgevib.continuous.vehicle import sprung_mass_vehicle
from bridgevib.surface import LevelSurface, MeasuredProfile
from bridgevib.units import G

L = 25.0
EI = 3.5e10 * 1.3901
MBAR = 18358.0
MV = 5750.0
KV = 1595e3
V0 = 25.0
RAMP_M = 0.010


def ramp() -> MeasuredProfile:
    """0 to x = L/3, rising linearly to 10 mm at L/2, level to the far abutment: stations every
    5 mm, so that the natural spline is the broken line but within a few stations of each kink."""
    x = np.linspace(0.0, L, 5001)
    r = RAMP_M * np.clip((x - L / 3) / (L / 2 - L / 3), 0.0, 1.0)
    return MeasuredProfile(tuple(x), tuple(r))


def modal_reference(times, c_v, road=None, accel=0.0, n_modes=15):
    """The midspan deflection (m, down) at ``times`` of the sprung mass crossing the simple beam
    at x(t) = V0 t + accel t^2 / 2: sine modes and the 1-DOF vehicle, solve_ivp."""
    k = np.arange(1, n_modes + 1)
    beta = k * np.pi / L
    w2 = beta**4 * EI / MBAR
    mk = MBAR * L / 2  # modal mass of sin(k pi x / L)
    W = MV * G

    def r_and_slope(x):  # the broken line itself (the engine has its spline)
        if road is None or x < L / 3:
            return 0.0, 0.0
        if x < L / 2:
            return RAMP_M * (x - L / 3) / (L / 6), RAMP_M / (L / 6)
        return RAMP_M, 0.0

    def rhs(t, y):
        q, qd, z, zd = y[:n_modes], y[n_modes : 2 * n_modes], y[-2], y[-1]
        x = V0 * t + 0.5 * accel * t * t
        v = V0 + accel * t
        phi = np.sin(beta * x)
        dphi = beta * np.cos(beta * x)
        r, dr = r_and_slope(x)
        s = z + r - phi @ q
        sd = zd + v * dr - phi @ qd - v * (dphi @ q)
        f = KV * s + c_v * sd  # the spring and damper's force beyond the static weight
        P = W + f
        qdd = phi * P / mk - w2 * q
        return np.concatenate([qd, qdd, [zd, -f / MV]])

    # restart at the kinks of the road (x = L/3, L/2)
    breaks = [0.0]
    for xb in (L / 3, L / 2):
        tb = xb / V0 if accel == 0 else (-V0 + np.sqrt(V0 * V0 + 2 * accel * xb)) / accel
        breaks.append(tb)
    breaks.append(times[-1])
    y0 = np.zeros(2 * n_modes + 2)
    out = np.empty(times.size)
    phim = np.sin(beta * L / 2)
    for a, b in zip(breaks[:-1], breaks[1:], strict=True):
        sel = (times >= a) & (times <= b)
        sol = solve_ivp(rhs, (a, b), y0, method="DOP853", rtol=1e-9, atol=1e-12, dense_output=True)
        assert sol.success
        if np.any(sel):
            out[sel] = phim @ sol.sol(times[sel])[:n_modes]
        y0 = sol.y[:, -1]
    return out


def engine(c_v, road=None, accel=0.0, panels=20, n_steps=8000, step_solution="direct"):
    beam = ContinuousBeam((L,), (panels,), EI, MBAR, 0.0, "VBI-2D beam")
    veh = replace(sprung_mass_vehicle(MV, KV, c_v, V0), acceleration_m_s2=accel)
    r = simulate_continuous(
        beam,
        veh,
        road if road is not None else LevelSurface(),
        solver=SolverSettings(n_steps=n_steps, step_solution=step_solution),
    )
    return r.time_s, r.history("deflection", f"node {panels // 2}")


CASES = {
    "sprung mass": (0.0, False, 0.0),
    "sprung mass, ramp": (0.0, True, 0.0),
    "sprung mass, ramp, damper": (4e5, True, 0.0),
    "sprung mass, ramp, damper, acceleration": (4e5, True, 10.0),
}


@pytest.mark.parametrize("case", list(CASES))
def test_midspan_deflection_equals_the_modal_reference(case):
    c_v, with_ramp, accel = CASES[case]
    road = ramp() if with_ramp else None
    t, y = engine(c_v, road, accel)
    if accel:  # the crossing ends as the vehicle leaves: x(T) = L
        assert V0 * t[-1] + 0.5 * accel * t[-1] ** 2 == pytest.approx(L, rel=1e-12)
    ref = modal_reference(t, c_v, road, accel)
    err = np.max(np.abs(y - ref)) / np.max(np.abs(ref))
    print(f"{case}: max |engine - reference| / reference peak = {err:.3g}")  # shown with pytest -s
    assert err <= 1e-3, err


def test_the_report_iteration_gives_the_direct_solution_with_a_damper():
    road = ramp()
    _, y = engine(4e5, road, 10.0, n_steps=3000)
    _, y_it = engine(4e5, road, 10.0, n_steps=3000, step_solution="iteration")
    assert np.max(np.abs(y - y_it)) <= 1e-9 * np.max(np.abs(y))


def test_the_sprung_mass_preset_is_one_mass_one_spring_one_damper():
    v = sprung_mass_vehicle(MV, KV, 4e5, V0)
    assert v.n_axles == 1 and v.mass_matrix_kg[0, 0] == pytest.approx(MV, rel=1e-15)
    assert v.tire_stiffness_N_m[0] == pytest.approx(KV, rel=1e-12)
    assert v.tire_damping_N_s_m == (4e5,) and v.interleaf_friction == (float("inf"),)
