"""The vehicles' viscous dampers (tire and suspension): the energy they dissipate balances the
system's energy; the report's iteration gives the direct solution with them and friction; at 0
they change nothing, bit for bit."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from bridgevib.case import build_case
from bridgevib.continuous import simulate_continuous
from bridgevib.continuous._kernels import step as cs
from bridgevib.continuous.beam import beam_preset
from bridgevib.continuous.simulate import _axle_histories, _modal_step_matrices, prepare_crossing
from bridgevib.continuous.solver import SolverSettings
from bridgevib.continuous.vehicle import vehicle_preset
from bridgevib.surface import HalfSineProfile
from bridgevib.units import IN

INF = float("inf")


def _energy_balance(beam, veh, surface, n_steps):
    """(change of the system's energy, work of the moving loads, work of the dampers), J.

    Bridge: E_b = (q'^T q' + q^T Lam q) / 2 in its mass-normalised modes, dE_b/dt = q'^T Qm P.
    Vehicle: E_v = z'^T M z' / 2 with M z'' = -(P - P_st).  Axle elements: E_e = k_t e^2 / 2 +
    k_s ds^2 / 2 (e = u - ds the tire's shortening) with (P - P_st) u' = dE_e/dt + c_t e'^2 +
    c_s ds'^2 (no friction: the suspension always slips with F = 0, mu = 0, or is locked, mu = inf).
    So d(E_b + E_v + E_e)/dt = q'^T Qm P + (P - P_st) (u - z)' - D: the work of the loads moving on
    the deflected bridge and the road, less the dampers' (each dashpot's backward-difference rate
    over a step, as the kernel has it: D dt = c (increment)^2 / dt)."""
    cr = prepare_crossing(beam, veh, surface, solver=SolverSettings(n_steps=n_steps))
    S, n, na = n_steps + 1, cr.bridge.lam.size, veh.n_axles
    ax = _axle_histories(S, na)
    h = cs.BridgeHistories(np.empty((S, n)), np.empty((S, n)), np.empty((S, n)))
    GQ, Wm, _ = _modal_step_matrices(cr.stepping.dt, cr.bridge, cr.coupling, cr.axles.Bv)
    steps = cs.ModalSteps(GQ, cr.coupling.H, Wm, cr.coupling.dprof)
    assert cs.integrate_crossing_modal(cr.stepping, cr.bridge, steps, cr.axles, cr.start, h, ax) == 0
    dt = cr.stepping.dt
    E_b = 0.5 * (h.qd**2 + cr.bridge.lam * h.q**2).sum(1)
    E_v = 0.5 * np.einsum("si,ij,sj->s", ax.ZD, veh.mass_matrix_kg, ax.ZD)
    e = ax.U - ax.DS
    E_e = 0.5 * (veh.tire_stiffness_N_m * e**2 + veh.suspension_stiffness_N_m * ax.DS**2).sum(1)
    E = E_b + E_v + E_e
    power = np.einsum("sk,ski,si->s", h.qd, cr.coupling.Q, ax.P)
    f = ax.P - veh.static_axle_loads_N
    work = 0.5 * np.sum(power[1:] + power[:-1]) * dt + np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(ax.U - ax.Z, axis=0))
    ct, csus = np.array(veh.tire_damping_N_s_m), np.array(veh.suspension_damping_N_s_m)
    damper = np.sum(ct * np.diff(e, axis=0) ** 2 + csus * np.diff(ax.DS, axis=0) ** 2) / dt
    return E[-1] - E[0], work, damper


@pytest.mark.parametrize("mu,c_t,c_s", [(0.0, 2e4, 5e4), (INF, 2e4, 0.0)])
def test_the_dampers_work_balances_the_energy_lost(mu, c_t, c_s):
    beam = replace(beam_preset("two-span 60-60"), damping_ratio=0.0)
    veh = vehicle_preset(
        "typical 2-axle", interleaf_friction=(mu, mu), tire_damping_N_s_m=c_t, suspension_damping_N_s_m=c_s
    )
    dE, work, damper = _energy_balance(beam, veh, HalfSineProfile(5, 0.25 * IN), 4000)
    print(f"mu = {mu}: (dE + damper work - loads' work) / loads' work = {(dE + damper - work) / work:.3g}")
    assert damper > 0.3 * work  # the dampers take a good part of the work
    # measured 1.3e-4 and 5e-5 of the work at 4000 steps (half that at 8000: the integrator's error)
    assert abs(dE + damper - work) <= 3e-4 * work


def test_without_dampers_the_balance_has_no_damper_term():
    beam = replace(beam_preset("two-span 60-60"), damping_ratio=0.0)
    veh = vehicle_preset("typical 2-axle", interleaf_friction=(0.0, 0.0))
    dE, work, damper = _energy_balance(beam, veh, HalfSineProfile(5, 0.25 * IN), 4000)
    assert damper == 0.0
    assert abs(dE - work) <= 3e-5 * work


@pytest.mark.parametrize("mu", [0.15, 0.0, INF])
def test_the_iteration_gives_the_direct_solution_with_dampers_and_friction(mu):
    beam = beam_preset("three-span 64-80-64")
    veh = vehicle_preset(
        "HS20-44",
        interleaf_friction=(mu,) * 3,
        tire_damping_N_s_m=(2e3, 8e3, 8e3),
        suspension_damping_N_s_m=(5e3, 2e4, 2e4),
    )
    road = HalfSineProfile(7, 0.5 * IN)
    r = {
        m: simulate_continuous(beam, veh, road, solver=SolverSettings(step_solution=m)) for m in ("direct", "iteration")
    }
    for q in ("acceleration", "interacting_force", "vehicle_displacement"):
        a, b = r["direct"].histories[q][1], r["iteration"].histories[q][1]
        assert np.max(np.abs(a - b)) <= 1e-10 * np.max(np.abs(b))
    # and the dampers change the forces: the test is not of two undamped runs
    r0 = simulate_continuous(beam, vehicle_preset("HS20-44", interleaf_friction=(mu,) * 3), road)
    P, P0 = r["direct"].histories["interacting_force"][1], r0.histories["interacting_force"][1]
    assert np.max(np.abs(P - P0)) > 0.05 * np.max(np.abs(P0 - veh.static_axle_loads_N))


def test_zero_dampers_and_acceleration_change_nothing_bit_for_bit():
    base = {
        "bridge": {"preset": "three-span 64-80-64"},
        "vehicle": {"preset": "HS20-44"},
        "surface": {"type": "half_sine", "waves_per_span": 7, "amplitude_in": 0.5},
    }
    zero = {
        **base,
        "vehicle": {
            "preset": "HS20-44",
            "tire_damping_N_s_m": 0,
            "suspension_damping_kip_s_in": [0, 0, 0],
            "acceleration_m_s2": 0,
        },
    }
    for solution in ("direct", "iteration"):
        a = build_case({**base, "solver": {"step_solution": solution}}).run()
        b = build_case({**zero, "solver": {"step_solution": solution}}).run()
        assert a.histories.keys() == b.histories.keys()
        for q in a.histories:
            assert np.array_equal(a.histories[q][1], b.histories[q][1]), q


def test_the_vehicle_acceleration_and_the_damper_forces_are_the_vehicle_s():
    from bridgevib.continuous.beam import ContinuousBeam
    from bridgevib.continuous.vehicle import sprung_mass_vehicle
    from bridgevib.surface import MeasuredProfile

    beam = ContinuousBeam((25.0,), (20,), 3.5e10 * 1.3901, 18358.0, 0.0)
    m, k, c = 5750.0, 1595e3, 4e4
    veh = sprung_mass_vehicle(m, k, c, 25.0)
    x = np.linspace(0.0, 25.0, 501)
    road = MeasuredProfile(tuple(x), tuple(0.005 * np.sin(2 * np.pi * x / 6.0) ** 2))
    r = simulate_continuous(beam, veh, road, solver=SolverSettings(n_steps=4000))
    dt = r.info["dt_s"]
    a = r.history("vehicle_acceleration", "axle 1")
    z = r.history("vehicle_displacement", "axle 1")
    dP = r.history("interacting_force", "axle 1") - veh.static_axle_loads_N[0]
    fd = r.history("tire_damper_force", "axle 1")
    assert np.max(np.abs(a + dP / m)) <= 1e-9 * np.max(np.abs(a))  # m z'' = -(P - P_st)
    # linear acceleration: z_{k+1} - 2 z_k + z_{k-1} = dt^2 (a_{k-1} + 4 a_k + a_{k+1}) / 6
    lhs = z[2:] - 2 * z[1:-1] + z[:-2]
    rhs = dt * dt * (a[:-2] + 4 * a[1:-1] + a[2:]) / 6
    assert np.max(np.abs(lhs - rhs)) <= 1e-9 * np.max(np.abs(rhs))
    # the spring carries the rest, k e, and the damper's force is c times e's change over a step
    e = (dP - fd) / k
    assert fd[0] == 0.0 and np.max(np.abs(fd[1:] - c * np.diff(e) / dt)) <= 1e-6 * np.max(np.abs(fd))
    assert np.max(np.abs(fd)) > 0.05 * np.max(np.abs(dP))
    assert np.all(r.history("suspension_damper_force", "axle 1") == 0.0)  # the suspension is locked
