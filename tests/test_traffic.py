"""Several vehicles at once on a continuous bridge: a one-vehicle traffic is the
vehicle alone, bit for bit; mirror symmetry; superposition of moving forces; separation in
time; energy balance; the stacked kernels against slow references; bad input refused before
any computing, naming the vehicle."""

from dataclasses import replace

import numpy as np
import pytest
from test_continuous import _reference_newmark, nodal_arrays
from test_step_solution import _reference_axle_coefficients

import bridgevib.continuous.simulate as sim
from bridgevib.continuous import (
    ContinuousBeam,
    InitialConditions,
    MovingForces,
    OutputRequest,
    SolverSettings,
    Traffic,
    VehicleEntry,
    beam_preset,
    check_crossing,
    platoon,
    prepare_crossing,
    simulate_continuous,
    vehicle_preset,
)
from bridgevib.continuous._kernels import moment_distribution as md
from bridgevib.continuous.traffic import _first_overlap, as_traffic, check_vehicle_tables, traffic_from_entries
from bridgevib.errors import InputError
from bridgevib.stepping import TimeSteps
from bridgevib.surface import HalfSineProfile
from bridgevib.units import IN

INF = float("inf")
EI, MASS = 7.0e9, 9000.0
TIMING = ("kernel_wall_time_s", "kernels_wall_time_s")


def _same_result(a, b):
    """Every number, label and message of two results equal, bit for bit (timings aside)."""
    assert np.array_equal(a.time_s, b.time_s)
    assert np.array_equal(a.x_over_Lb, b.x_over_Lb)
    assert list(a.histories) == list(b.histories)
    for q in a.histories:
        assert a.histories[q][0] == b.histories[q][0], q
        assert np.array_equal(a.histories[q][1], b.histories[q][1], equal_nan=True), q
    assert {k: v for k, v in a.info.items() if k not in TIMING} == {k: v for k, v in b.info.items() if k not in TIMING}
    assert (a.status, a.message) == (b.status, b.message)
    assert a.front_axle_x_over_Lb is None and b.front_axle_x_over_Lb is None


def _stack(r, q):
    return r.histories[q][1]


# --------------------------------------------------------------- one vehicle
@pytest.mark.parametrize(
    "bridge,load,step_solution",
    [
        ("three-span 64-80-64", "oscillating", "direct"),
        ("two-span 60-60", "oscillating", "iteration"),
        ("two-span 60-60", "forces", "direct"),
    ],
)
def test_one_vehicle_traffic_is_the_vehicle_bit_for_bit(bridge, load, step_solution):
    beam = beam_preset(bridge)
    surf = HalfSineProfile(4, 0.5 * IN)
    solver = SolverSettings(n_steps=800, step_solution=step_solution)
    out = OutputRequest((0.3, 0.5))
    if load == "forces":
        veh, ini = MovingForces((1e5, 2e5), (0.0, 6.0), 20.0), InitialConditions()
        entry = VehicleEntry(veh)
    else:
        veh, ini = vehicle_preset("HS20-44"), InitialConditions(C=(0.2,), theta_deg=(0.0, 90.0, 180.0))
        entry = VehicleEntry(veh, initial=ini)
    alone = simulate_continuous(beam, veh, surf, ini, solver, out)
    traffic = simulate_continuous(beam, Traffic((entry,)), surf, solver=solver, output=out)
    _same_result(alone, traffic)
    assert check_crossing(beam, veh, solver) == check_crossing(beam, Traffic((entry,)), solver)
    # the clock starts at the first entry: a later entry shifts the time axis only
    later = simulate_continuous(beam, Traffic((replace(entry, entry_time_s=0.75),)), surf, solver=solver, output=out)
    np.testing.assert_array_equal(later.time_s, 0.75 + alone.time_s)
    for q in alone.histories:
        assert np.array_equal(alone.histories[q][1], later.histories[q][1], equal_nan=True)


# ------------------------------------------------------------ mirror symmetry
def _mirror_columns(beam, labels):
    """For each location label (node, support), the index of its mirror image."""
    co = beam.coefficients
    L = beam.length_m
    x = dict(zip(beam.node_labels, co.node_x_m[co.free], strict=True))
    x.update(zip(beam.support_labels, co.node_x_m[co.supports], strict=True))
    out = []
    for lab in labels:
        (j,) = [k for k, other in enumerate(labels) if abs(x[other] - (L - x[lab])) < 1e-9 * L]
        out.append(j)
    return np.array(out)


def test_trucks_meeting_on_a_symmetric_bridge_give_mirror_histories():
    beam = beam_preset("three-span 64-80-64")
    truck = vehicle_preset("HS20-44")
    r = simulate_continuous(beam, Traffic((VehicleEntry(truck), VehicleEntry(truck, direction="backward"))))
    assert r.locations("interacting_force") == tuple(f"vehicle {k} axle {i}" for k in (1, 2) for i in (1, 2, 3))
    for q in ("acceleration", "deflection", "moment", "reaction", "static_moment"):
        labels, v = r.histories[q]
        m = _mirror_columns(beam, labels)
        assert np.max(np.abs(v - v[:, m])) < 1e-11 * np.max(np.abs(v)), q
    for q in ("interacting_force", "vehicle_displacement"):
        v = _stack(r, q)
        assert np.max(np.abs(v[:, :3] - v[:, 3:])) < 1e-11 * np.max(np.abs(v)), q
    # x/L_b: the backward truck's front axle's distance from the left end, falling from 1
    f = r.front_axle_x_over_Lb
    assert f.shape == (r.time_s.size, 2) and np.array_equal(f[:, 0], r.x_over_Lb)
    assert f[0, 1] == 1.0 and np.all(np.diff(f[:, 1]) < 0)
    np.testing.assert_allclose(f[:, 0] + f[:, 1], 1.0, rtol=0, atol=1e-13)
    # the peak table gives both trucks' positions at each peak
    p = r.peaks().set_index("location")
    i = int(np.argmax(np.abs(r.history("acceleration", "node 5"))))
    assert p.loc["node 5", "acceleration_vehicle_2_front_axle_x_over_Lb_at_peak"] == f[i, 1]
    assert r.info["n_vehicles"] == 2 and r.info["vehicle_directions"] == ["forward", "backward"]
    # the meeting loads the bridge more than one truck does
    one = simulate_continuous(beam, truck)
    assert np.abs(_stack(r, "static_deflection")).max() > 1.5 * np.abs(_stack(one, "static_deflection")).max()


def test_one_backward_vehicle_is_the_mirror_of_the_forward_one():
    beam = beam_preset("three-span 64-80-64")
    truck = vehicle_preset("typical 2-axle")
    solver = SolverSettings(n_steps=600)
    fwd = simulate_continuous(beam, truck, solver=solver)
    back = simulate_continuous(beam, Traffic((VehicleEntry(truck, direction="backward"),)), solver=solver)
    assert back.locations("interacting_force") == ("axle 1", "axle 2")
    np.testing.assert_allclose(back.x_over_Lb, 1.0 - fwd.x_over_Lb, rtol=0, atol=1e-13)
    for q in ("acceleration", "moment", "reaction"):
        labels, v = back.histories[q]
        m = _mirror_columns(beam, labels)
        ref = _stack(fwd, q)
        assert np.max(np.abs(v - ref[:, m])) < 1e-11 * np.max(np.abs(ref)), q
    ref = _stack(fwd, "interacting_force")
    assert np.max(np.abs(_stack(back, "interacting_force") - ref)) < 1e-11 * np.max(np.abs(ref))


# -------------------------------------------------------------- superposition
def _groups():
    """Three groups of constant forces: different entry times, directions and speeds."""
    return [
        VehicleEntry(MovingForces((1.0e5, 2.0e5), (0.0, 5.0), 25.0), 0.0, "forward"),
        VehicleEntry(MovingForces((1.5e5,), (0.0,), 18.0), 0.4, "backward"),
        VehicleEntry(MovingForces((0.8e5, 0.6e5, 1.1e5), (0.0, 2.5, 7.0), 30.0), 1.2, "forward"),
    ]


def _only(groups, g):
    """The same traffic with every force but group g's set to zero."""
    out = []
    for k, e in enumerate(groups):
        f = e.vehicle.forces_N if k == g else (0.0,) * e.n_axles
        out.append(replace(e, vehicle=replace(e.vehicle, forces_N=f)))
    return Traffic(tuple(out))


def test_moving_forces_superpose():
    beam = ContinuousBeam((20.0, 26.0), (6, 8), EI, MASS, 0.03)
    groups = _groups()
    solver = SolverSettings(n_steps=1500)
    out = OutputRequest((0.2, 0.61))
    every = Traffic(tuple(groups))
    steps = check_crossing(beam, every, solver)
    all_r = simulate_continuous(beam, every, solver=solver, output=out)
    parts = [simulate_continuous(beam, _only(groups, g), solver=solver, output=out) for g in range(3)]
    for q in ("acceleration", "deflection", "moment", "reaction", "static_deflection"):
        total = sum(_stack(p, q) for p in parts)
        ref = _stack(all_r, q)
        assert np.max(np.abs(ref - total)) < 1e-11 * np.max(np.abs(ref)), q
        # each group's part is really there
        assert min(np.abs(_stack(p, q)).max() for p in parts) > 0.05 * np.abs(ref).max(), q
    # group 1 (the first to enter) on its own, on the same time axis: the zero forces of the
    # other groups change nothing
    alone = simulate_continuous(beam, groups[0].vehicle, solver=solver, output=out, steps=steps)
    for q in ("acceleration", "moment"):
        ref = _stack(parts[0], q)
        assert np.max(np.abs(_stack(alone, q) - ref)) < 1e-12 * np.max(np.abs(ref)), q
    # the crossing lasts until the last force of the last group has left
    L = beam.length_m
    assert steps.duration_s == pytest.approx(max(e.entry_time_s + (L + e.length_m) / e.speed_m_s for e in groups))


# ------------------------------------------------------------ separation in time
def test_a_truck_that_enters_after_the_first_has_left_changes_nothing_before():
    beam = replace(beam_preset("two-span 60-60"), damping_ratio=0.5)
    surf = HalfSineProfile(4, 0.5 * IN)
    truck = vehicle_preset("HS20-44")
    one = check_crossing(beam, truck)
    T, dt = one.duration_s, 2.0e-3
    m = int(round((T + 1.5) / dt))  # truck 2 enters 1.5 s after truck 1 has left, on a step
    t2 = m * dt
    n = m + int(np.ceil(T / dt))
    steps = TimeSteps(n, dt, n * dt, one.shortest_period_s, one.steps_required)
    both = simulate_continuous(beam, Traffic((VehicleEntry(truck), VehicleEntry(truck, t2))), surf, steps=steps)
    assert both.success
    first = simulate_continuous(beam, truck, surf, steps=TimeSteps(m, dt, m * dt, one.shortest_period_s, 1))
    second = simulate_continuous(beam, truck, surf, steps=TimeSteps(n - m, dt, (n - m) * dt, one.shortest_period_s, 1))
    # until truck 2 enters: truck 1's crossing, as if alone, bit for bit (truck 2's axles
    # off the bridge have zero coefficients, and its block of the step equations is apart)
    for q in ("acceleration", "deflection", "moment", "reaction"):
        assert np.array_equal(_stack(both, q)[: m + 1], _stack(first, q)), q
    P = _stack(both, "interacting_force")
    assert np.array_equal(P[: m + 1, :3], _stack(first, "interacting_force"))
    # truck 2 waits on the level approach at rest, exactly
    assert np.all(P[: m + 1, 3:] == truck.static_axle_loads_N) and np.all(
        _stack(both, "vehicle_displacement")[:m, 3:] == 0
    )
    # then, the bridge at rest again (heavy damping), truck 2's crossing as if alone
    for q in ("acceleration", "moment"):
        ref = _stack(second, q)
        assert np.max(np.abs(_stack(both, q)[m:] - ref)) < 1e-7 * np.max(np.abs(ref)), q
    np.testing.assert_allclose(both.time_s[m:], t2 + second.time_s, rtol=0, atol=1e-12)


# ------------------------------------------------------------- energy balance
def test_energy_balance_undamped_two_vehicles_suspension_locked():
    """Undamped, level, mu = inf: the energy of bridge, vehicles, tire springs and gravity
    changes only by the work of the moving contact points (the time rate of the coupling
    coefficients at fixed deflections and forces)."""
    beam = ContinuousBeam((20.0, 26.0), (6, 8), EI, MASS, 0.0)
    v1 = vehicle_preset("HS20-44", interleaf_friction=(INF,) * 3, speed_m_s=22.0)
    v2 = vehicle_preset("typical 2-axle", interleaf_friction=(INF,) * 2, speed_m_s=17.0)
    traffic = Traffic((VehicleEntry(v1), VehicleEntry(v2, 0.3, "backward")))
    solver = SolverSettings(n_steps=3000)
    cr = prepare_crossing(beam, traffic, solver=solver, basis="nodal")
    r = simulate_continuous(beam, traffic, solver=solver)
    dt = r.info["dt_s"]
    co = beam.coefficients

    def integrate(x, x0):  # the scheme's own velocity update (trapezoid of accelerations)
        return np.vstack([x0, x0 + np.cumsum(0.5 * dt * (x[1:] + x[:-1]), axis=0)])

    y, a = _stack(r, "deflection")[:, : co.free.size], _stack(r, "acceleration")
    v = integrate(a, np.zeros(co.free.size))
    P, Z = _stack(r, "interacting_force"), _stack(r, "vehicle_displacement")
    Mv = np.zeros((5, 5))  # the vehicles' own mass matrices, Pst and k_t: not the engine's arrays
    Mv[:3, :3], Mv[3:, 3:] = v1.mass_matrix_kg, v2.mass_matrix_kg
    Pst = np.concatenate([v1.static_axle_loads_N, v2.static_axle_loads_N])
    kt = np.concatenate([v1.tire_stiffness_N_m, v2.tire_stiffness_N_m])
    zd = integrate(-np.linalg.solve(Mv, (P - Pst).T).T, np.zeros(5))
    Hy, Hpp, Qf = cr.coupling.H, cr.coupling.Hpp, cr.coupling.Q
    E = (
        0.5 * np.einsum("si,i,si->s", v, co.masses_kg, v)
        + 0.5 * np.einsum("si,ij,sj->s", y, co.K, y)
        + 0.5 * np.einsum("si,sik,sk->s", P, Hpp, P)  # the loaded panels' own bending
        + 0.5 * np.einsum("si,ij,sj->s", zd, Mv, zd)
        - Z @ Pst  # gravity on the vehicles
        + 0.5 * np.sum(P**2 / kt, axis=1)  # tire springs
    )
    power = (
        np.einsum("sr,sri,si->s", v, Qf, P)
        - np.einsum("si,sir,sr->s", P, Hy, v)
        - np.einsum("si,sir,sr->s", P, np.gradient(Hy, dt, axis=0), y)
        - 0.5 * np.einsum("si,sik,sk->s", P, np.gradient(Hpp, dt, axis=0), P)
    )
    W = np.concatenate([[0.0], np.cumsum(0.5 * dt * (power[1:] + power[:-1]))])
    dE = E - E[0]
    assert np.abs(dE).max() > 1e3  # J: the vehicles do work on the bridge
    assert np.max(np.abs(dE - W)) < 3e-4 * np.max(np.abs(dE))


# ---------------------------------------------------- kernels against references
def test_axle_coefficients_of_vehicles_moving_both_ways_equal_the_slow_reference():
    beam = ContinuousBeam((9.0, 13.0, 7.0), (3, 5, 2), 3e9, 5000.0, 0.02)
    co = beam.coefficients
    traffic = Traffic(
        (
            VehicleEntry(MovingForces((1.0, 1.0, 1.0), (0.0, 1.2, 4.0), 11.0)),
            VehicleEntry(MovingForces((1.0, 1.0), (0.0, 3.1), 7.0), 0.2, "backward"),
            VehicleEntry(MovingForces((1.0,), (0.0,), 9.0), 0.5, "backward"),
        )
    )
    elapsed = np.linspace(0.0, 4.5, 400)
    axle_x = traffic.axle_positions_m(traffic.front_positions_m(elapsed, beam.length_m))
    # and vehicle 2 (moving left) with its front axle exactly on every panel point
    on_nodes = axle_x[np.searchsorted(elapsed, 1.0) + np.arange(co.node_x_m.size - 2)].copy()
    on_nodes[:, 3], on_nodes[:, 4] = co.node_x_m[1:-1], co.node_x_m[1:-1] + 3.1
    axle_x = np.vstack([axle_x, on_nodes])
    assert np.any(np.diff(axle_x[:400, 3]) < 0) and np.any((axle_x[:, 3] > 0) & (axle_x[:, 3] < beam.length_m))
    Q0, G0, Hy0, Hpp0 = _reference_axle_coefficients(beam, axle_x, 1.0)
    S, na = axle_x.shape
    N, n = co.node_x_m.size - 1, co.free.size
    out = md.AxleCoefficients(
        np.zeros((S, N + 1, na)),
        np.zeros((S, N + 1, na)),
        np.zeros((S, n, na)),
        np.zeros((S, na, n)),
        np.zeros((S, na, na)),
    )
    md.crossing_axle_coefficients(
        md.Panels(co.panel_lengths_m, co.node_x_m), beam.panel_responses, beam.nodal_basis, axle_x, True, out
    )
    np.testing.assert_allclose(out.Q, Q0, atol=1e-12)
    np.testing.assert_allclose(out.G, G0, atol=1e-12 * np.abs(G0).max())
    np.testing.assert_allclose(out.Hpp, Hpp0, atol=1e-12 * np.abs(Hpp0).max())
    Bf = beam.nodal_basis.B[co.free]
    np.testing.assert_allclose(out.HyB, Hy0 @ Bf, atol=1e-12 * np.abs(Hy0).max())
    np.testing.assert_allclose(
        out.QfB, np.einsum("rb,sri->sbi", Bf, Q0[:, co.free, :]), atol=1e-12 * np.abs(out.QfB).max()
    )


@pytest.mark.parametrize("mu", [INF, 0.0])
def test_stacked_vehicles_match_the_direct_coupled_solution(mu):
    beam = beam_preset("two-span 60-60")
    v1 = vehicle_preset("HS20-44", interleaf_friction=(mu,) * 3)
    v2 = vehicle_preset("typical 2-axle", interleaf_friction=(mu,) * 2, speed_m_s=20.0)
    traffic = Traffic((VehicleEntry(v1), VehicleEntry(v2, 0.25, "backward")))
    surf = HalfSineProfile(3, 0.5 * IN)
    solver = SolverSettings(n_steps=500, tolerance=1e-13)
    arr = nodal_arrays(prepare_crossing(beam, traffic, surf, solver=solver, basis="nodal"))
    r = simulate_continuous(beam, traffic, surf, solver=solver)
    a_ref, P_ref = _reference_newmark(arr, arr["Qf"].shape[0])
    assert np.max(np.abs(_stack(r, "acceleration") - a_ref)) < 1e-7 * np.max(np.abs(a_ref))
    assert np.max(np.abs(_stack(r, "interacting_force") - P_ref)) < 1e-7 * np.max(np.abs(P_ref))
    # the reference's vehicle arrays: each vehicle its own block
    Bv = arr["Bv"]
    assert np.all(Bv[:3, 3:] == 0) and np.all(Bv[3:, :3] == 0)
    np.testing.assert_allclose(np.linalg.inv(Bv[3:, 3:]), v2.mass_matrix_kg, rtol=1e-12)


def test_direct_solution_equals_the_report_iteration_with_three_vehicles():
    beam = beam_preset("three-span 64-80-64")
    truck = vehicle_preset("HS20-44")
    ini = InitialConditions(C=(0.2,), theta_deg=(0.0, 120.0, 240.0))
    traffic = Traffic(
        (
            VehicleEntry(truck, 0.0, "forward", ini),
            VehicleEntry(vehicle_preset("H20-44", speed_m_s=22.0), 0.4, "backward"),
            VehicleEntry(truck, 0.7, "forward"),
        )
    )
    surf = HalfSineProfile(4, 0.5 * IN)
    r = {
        m: simulate_continuous(beam, traffic, surf, solver=SolverSettings(n_steps=1000, step_solution=m))
        for m in ("direct", "iteration")
    }
    for q in ("acceleration", "interacting_force", "moment"):
        ref = _stack(r["iteration"], q)
        assert np.max(np.abs(_stack(r["direct"], q) - ref)) < 1e-9 * np.max(np.abs(ref)), q


# --------------------------------------------------------------------- platoons
def test_platoon_and_overlap_time():
    truck = vehicle_preset("HS20-44")
    p = platoon(truck, 3, 0.5, first_entry_time_s=0.2)
    assert [e.entry_time_s for e in p.entries] == [0.2, 0.7, 1.2] and p.n_axles == 9
    p.check(beam_preset("three-span 64-80-64").length_m)
    with pytest.raises(InputError) as e:
        platoon(truck, 2, 0.4)
    assert e.value.parameter == "headway_s" and "0.477" in str(e.value)
    # the first overlap of two vehicles in one lane, against a dense sampling
    rng = np.random.default_rng(5)
    for _ in range(200):
        a = VehicleEntry(MovingForces((1.0, 1.0), (0.0, rng.uniform(0, 15)), rng.uniform(5, 40)), rng.uniform(0, 3))
        b = VehicleEntry(MovingForces((1.0, 1.0), (0.0, rng.uniform(0, 15)), rng.uniform(5, 40)), rng.uniform(0, 3))
        t0, t1 = min(a.entry_time_s, b.entry_time_s), 8.0
        ts = np.linspace(t0, t1, 20001)
        d = a.speed_m_s * (ts - a.entry_time_s) - b.speed_m_s * (ts - b.entry_time_s)
        hit = (d >= -b.length_m) & (d <= a.length_m)
        t = _first_overlap(a, b, t0, t1)
        step = ts[1] - ts[0]
        if hit.any():
            assert t is not None and ts[np.argmax(hit)] - step <= t <= ts[np.argmax(hit)]
        if t is not None:
            dt_ = a.speed_m_s * (t - a.entry_time_s) - b.speed_m_s * (t - b.entry_time_s)
            assert t0 <= t <= t1 and -b.length_m - 1e-9 <= dt_ <= a.length_m + 1e-9
            assert not hit[ts < t - step].any()


# ------------------------------------------------------------------ bad input
def _no_computing(monkeypatch):
    def refuse(*a, **k):
        raise AssertionError("a kernel ran before the input was refused")

    monkeypatch.setattr(sim._md, "crossing_axle_coefficients", refuse)
    monkeypatch.setattr(sim._cs, "integrate_crossing_modal", refuse)
    monkeypatch.setattr(sim._cs, "integrate_crossing", refuse)


def _refused(fn, parameter, value, *allowed, where="vehicle 2 (vehicles.1)"):
    with pytest.raises(InputError) as e:
        fn()
    err = e.value
    assert err.parameter == parameter and err.where == where, str(err)
    if value is not None:
        assert err.value == value, str(err)
    for text in allowed:
        assert text in str(err), str(err)
    return err


def test_bad_traffic_is_refused_naming_the_vehicle(monkeypatch):
    _no_computing(monkeypatch)
    beam = beam_preset("three-span 64-80-64")
    truck = vehicle_preset("HS20-44")
    L = beam.length_m
    two = [truck, truck]
    # [vehicle] and [[vehicles]] both given
    err = _refused(
        lambda: check_vehicle_tables({"vehicle": {"preset": "HS20-44"}, "vehicles": [{}, {}]}),
        "vehicles",
        None,
        "omitted when [vehicle] is given",
        where="case",
    )
    assert "2 entries" in str(err)
    assert check_vehicle_tables({"vehicles": [{}]}) == "vehicles" and check_vehicle_tables({}) == "vehicle"
    # an unknown direction
    _refused(
        lambda: traffic_from_entries(two, [{}, {"direction": "sideways"}]),
        "direction",
        "sideways",
        "'forward'",
        "'backward'",
    )
    # a negative entry time
    _refused(lambda: traffic_from_entries(two, [{}, {"entry_time_s": -0.5}]), "entry_time_s", -0.5, ">= 0")
    # overlapping vehicles in the same direction: the later one named, with the other and the time
    err = _refused(
        lambda: traffic_from_entries(two, [{}, {"entry_time_s": 0.3}], bridge_length_m=L),
        "entry_time_s",
        0.3,
        "vehicle 2 never overlaps vehicle 1",
        "t = 0 s",
        "more than 0.4773 s after vehicle 1",
    )
    # ... also when a faster one catches up on the bridge (truck 2 at 80 mph, 1 s behind)
    fast = vehicle_preset("HS20-44", speed_m_s=80 * 0.44704)
    t_meet = (fast.speed_m_s * 1.0 - truck.length_m) / (fast.speed_m_s - truck.speed_m_s)
    err = _refused(
        lambda: simulate_continuous(beam, traffic_from_entries([truck, fast], [{}, {"entry_time_s": 1.0}])),
        "entry_time_s",
        1.0,
        f"t = {t_meet:.4g} s",
    )
    # ... and not in opposite directions, nor when the first has gone far enough
    traffic_from_entries(two, [{}, {"entry_time_s": 0.3, "direction": "backward"}], bridge_length_m=L)
    traffic_from_entries([fast, truck], [{}, {"entry_time_s": 1.0}], bridge_length_m=L)
    # an initial table whose lists do not match that vehicle's axle count
    _refused(
        lambda: traffic_from_entries(
            [truck, vehicle_preset("H20-44")],
            [{"initial": {"C": [0.1, 0.2, 0.3]}}, {"initial": {"C": [0.1, 0.2, 0.3]}}],
        ),
        "initial.C",
        (0.1, 0.2, 0.3),
        "a list of 2",
    )
    _refused(lambda: traffic_from_entries(two, [{}, {"initial": {"theta": 1.0}}]), "initial.theta", 1.0, "C, theta_deg")
    _refused(
        lambda: traffic_from_entries(two, [{}, {"initial": {"initial_friction_ratio": 0.5}}]),
        "initial.initial_friction_ratio[0]",
        0.5,
        "|mu_i| <= 0.15",
    )
    # an unknown key of an entry; a mixture of vehicles and moving forces
    _refused(lambda: traffic_from_entries(two, [{}, {"entry_time": 1.0}]), "entry_time", 1.0, "entry_time_s")
    forces = MovingForces((1e5,), (0.0,), 20.0)
    _refused(lambda: Traffic((VehicleEntry(truck), VehicleEntry(forces))), "vehicle", "MovingForces", "all Vehicles")
    # the Python API: a Traffic takes its initial conditions per entry
    tr = Traffic((VehicleEntry(truck),))
    with pytest.raises(InputError, match="each VehicleEntry carries"):
        simulate_continuous(beam, tr, initial=InitialConditions(C=(0.1,)))
    with pytest.raises(InputError, match="moving forces"):
        VehicleEntry(forces, initial=InitialConditions(C=(0.1,)))
    with pytest.raises(InputError, match="a Vehicle, MovingForces or Traffic"):
        as_traffic("HS20-44")
    with pytest.raises(InputError, match="at least one"):
        Traffic(())


def test_the_traffic_of_one_vehicle_is_made_once_per_vehicle_and_initial_conditions():
    # a case's checks and its crossing share one Traffic; another vehicle or other initial
    # conditions (equal or not) get their own, equal to a fresh one
    truck = vehicle_preset("HS20-44")
    ini = InitialConditions(C=(0.1, 0.0, 0.0))
    a = as_traffic(truck, ini)
    assert as_traffic(truck, ini) is a
    assert a == Traffic((VehicleEntry(truck, initial=ini),))
    b = as_traffic(truck)
    assert b is not a and b.entries[0].initial == InitialConditions()
    other = replace(truck, speed_m_s=truck.speed_m_s / 2)
    c = as_traffic(other, ini)
    assert c is not a and c.entries[0].vehicle.speed_m_s == truck.speed_m_s / 2
    forces = MovingForces((1e5, 1e5), (0.0, 4.0), 20.0)
    assert as_traffic(forces) is as_traffic(forces) and as_traffic(forces).entries[0].vehicle is forces


# ------------------------------------------------------ positions at the steps
def test_one_vehicle_at_constant_speed_stands_at_the_same_positions_at_every_speed():
    """N steps over one vehicle's crossing: k (L_b + length) / N, the same bytes at every speed
    (so crossings at different speeds share their load coefficients), equal to v k dt to
    rounding; a vehicle moving left, and a time axis the crossing does not set, keep v k dt."""
    beam = beam_preset("three-span 64-80-64")
    L = beam.length_m
    xs = []
    for mph in (31.0, 47.3, 60.0, 88.9):
        v = replace(vehicle_preset("HS20-44"), speed_m_s=mph * 0.44704)
        traffic = as_traffic(v)
        steps = check_crossing(beam, traffic, SolverSettings(n_steps=500))
        x = traffic.step_front_positions_m(500, steps.dt_s, L)
        vkdt = traffic.front_positions_m(np.arange(501) * steps.dt_s, L)
        assert x.shape == (501, 1)
        np.testing.assert_allclose(x, vkdt, rtol=0, atol=4e-15 * (L + v.length_m))
        assert x[0, 0] == 0.0 and abs(x[-1, 0] - (L + v.length_m)) < 1e-13 * L
        xs.append(x)
        back = Traffic((VehicleEntry(v, direction="backward"),))
        np.testing.assert_array_equal(back.step_front_positions_m(500, steps.dt_s, L), L - x)
        # a time step the crossing does not set (a longer duration): v k dt as it is
        dt = 1.25 * steps.dt_s
        np.testing.assert_array_equal(
            traffic.step_front_positions_m(500, dt, L), traffic.front_positions_m(np.arange(501) * dt, L)
        )
    assert all(x.tobytes() == xs[0].tobytes() for x in xs)
    # and the crossings at two speeds share one entry of load coefficients
    a, b = (
        prepare_crossing(beam, replace(vehicle_preset("HS20-44"), speed_m_s=s), steps=None, statics=False)
        for s in (20.0, 27.5)
    )
    assert a.coupling.Q is b.coupling.Q and a.coupling.Hpp is b.coupling.Hpp


# ------------------------------------------------------------ the stability bound
def test_the_highest_frequency_skips_only_vehicles_that_cannot_set_it():
    """T_min's highest frequency: max(bridge, vehicles on their tire springs, a tire spring on
    the lightest node).  A vehicle's eigenvalues are skipped when a bound of its frequencies
    (the square root of the trace of M^-1 K_t) is below the others: the bound holds for random
    Table 4.1 vehicles, and the frequency equals the full maximum, bit for bit, whether the
    bridge's or a vehicle's is the highest."""
    import bridgevib.continuous.vehicle as vm

    def full(beam, vehicles):
        fv = max(v.frequencies_hz("tire")[-1] for v in vehicles)
        kt = sum(v.tire_stiffness_N_m.max() for v in vehicles)
        c = beam.coefficients
        fn = np.sqrt((np.diag(c.K) + kt) / c.masses_kg).max() / (2 * np.pi)
        return float(max(beam.frequencies_hz[-1], fv, fn))

    rng = np.random.default_rng(4)
    vehicles = [vm.vehicle_preset(name) for name in vm.VEHICLE_PRESETS]
    for _ in range(200):
        v = vehicles[rng.integers(len(vehicles))]
        ft = rng.uniform(3.13, 3.72, v.n_axles)
        vehicles.append(
            replace(
                v,
                weight_N=v.weight_N * rng.uniform(0.5, 1.5),
                tire_frequencies_hz=tuple(ft),
                series_frequencies_hz=tuple(ft * rng.uniform(0.3, 0.95, v.n_axles)),
            )
        )
    for v in vehicles:
        assert sim._tire_frequency_bound_hz(v) >= v.frequencies_hz("tire")[-1]
    beams = [beam_preset("three-span 64-80-64"), ContinuousBeam((30.0,), (4,), 3e10, 200.0, 0.02)]
    for beam in beams:
        for v in vehicles[:20]:
            assert sim._highest_frequency(beam, (v,)) == full(beam, (v,))
        assert sim._highest_frequency(beam, tuple(vehicles[:3])) == full(beam, tuple(vehicles[:3]))
    # a vehicle stiffer than the bridge: its eigenvalues set the highest frequency
    stiff = replace(vehicles[0], tire_frequencies_hz=(400.0, 410.0, 420.0), series_frequencies_hz=(300.0, 310.0, 320.0))
    soft = ContinuousBeam((30.0,), (2,), 1e8, 5e5, 0.02)
    f = sim._highest_frequency(soft, (stiff,))
    assert f == full(soft, (stiff,)) and f == stiff.frequencies_hz("tire")[-1] > soft.frequencies_hz[-1]
