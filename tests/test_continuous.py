"""The continuous engine against closed forms, energy balance and a slow reference solver."""

import dataclasses

import numpy as np
import pytest

from bridgevib.continuous import MovingForces, OutputRequest, prepare_crossing, simulate_continuous
from bridgevib.continuous._kernels.step import friction_force
from bridgevib.continuous.beam import ContinuousBeam, beam_preset
from bridgevib.continuous.initial import InitialConditions
from bridgevib.continuous.solver import SolverSettings
from bridgevib.continuous.vehicle import vehicle_preset
from bridgevib.errors import ConvergenceError, InputError, StabilityError
from bridgevib.surface import HalfSineProfile
from bridgevib.units import IN, KIP, G

EI, MASS, L = 7.0e9, 9000.0, 24.0


def nodal_arrays(cr) -> dict:
    """The nodal arrays of a :class:`bridgevib.continuous.Crossing` (``basis="nodal"``) under
    the names of the report's equations, for the plain reference implementations."""
    b, c, a, s = cr.bridge, cr.coupling, cr.axles, cr.start
    return dict(
        dt=cr.stepping.dt,
        m=b.m,
        c=b.c,
        K=b.K,
        Bv=a.Bv,
        Pst=a.Pst,
        kt=a.kt,
        ks=a.ks,
        Fp=a.Fp,
        Qf=c.Q,
        Hy=c.H,
        Hpp=c.Hpp,
        dprof=c.dprof,
        rigid_forces=a.rigid,
        y0=s.q,
        v0=s.qd,
        z0=s.z,
        zd0=s.zd,
        ds0=s.ds,
        P0=s.P,
    )


def fryba_midspan(P, v, t, n_terms=60):
    """Deflection at midspan of an undamped simple beam under a constant moving force."""
    w0 = 2 * P * L**3 / (np.pi**4 * EI)
    w1 = (np.pi / L) ** 2 * np.sqrt(EI / MASS)
    Om = np.pi * v / L
    al = Om / w1
    w = np.zeros_like(t)
    for n in range(1, n_terms + 1):
        wn = n * n * w1
        w += (np.sin(n * Om * t) - al / n * np.sin(wn * t)) / (n * n * (n * n - al * al)) * np.sin(n * np.pi / 2)
    return w0 * w


@pytest.mark.parametrize("v", [15.0, 35.0])
def test_moving_force_converges_to_closed_form(v):
    P = 300e3
    errs = []
    for n in (4, 16):
        beam = ContinuousBeam((L,), (n,), EI, MASS, 0.0)
        r = simulate_continuous(
            beam,
            MovingForces((P,), (0.0,), v),
            solver=SolverSettings(n_steps=4000, auto_steps=True),
            output=OutputRequest((0.5,)),
        )
        w = r.history("deflection", "section x/L_b=0.5")
        on = r.x_over_Lb < 1.0
        exact = fryba_midspan(P, v, r.time_s[on])
        errs.append(np.max(np.abs(w[on] - exact)) / np.max(np.abs(exact)))
    assert errs[1] < errs[0]
    assert errs[1] < 0.01


def test_energy_balance_undamped_moving_forces():
    beam = ContinuousBeam((20.0, 26.0), (6, 8), EI, MASS, 0.0)
    loads = MovingForces((100e3, 200e3), (0.0, 5.0), 25.0)
    arr = nodal_arrays(prepare_crossing(beam, loads, solver=SolverSettings(n_steps=6000), basis="nodal"))
    r = simulate_continuous(beam, loads, solver=SolverSettings(n_steps=6000))
    y = np.column_stack([r.history("deflection", k) for k in beam.node_labels])
    c = beam.coefficients
    # velocities by the trapezoidal rule of the scheme: recover from accelerations
    a = np.column_stack([r.history("acceleration", k) for k in beam.node_labels])
    dt = r.info["dt_s"]
    v = np.vstack([np.zeros(a.shape[1]), np.cumsum(0.5 * dt * (a[1:] + a[:-1]), axis=0)])
    E = 0.5 * np.einsum("si,i,si->s", v, c.masses_kg, v) + 0.5 * np.einsum("si,ij,sj->s", y, c.K, y)
    F = np.einsum("sri,i->sr", arr["Qf"], arr["Pst"])
    power = np.einsum("sr,sr->s", v, F)
    W = np.concatenate([[0.0], np.cumsum(0.5 * dt * (power[1:] + power[:-1]))])
    assert np.max(np.abs(E - W)) < 2e-3 * np.max(E)


def _reference_newmark(arr, S):
    """Slow, obvious solver: at every step solve the coupled linear-acceleration equations
    as one linear system (elastic vehicle, stick or slip everywhere), by probing the
    residual on unit vectors."""
    m, c, K, Bv = arr["m"], arr["c"], arr["K"], arr["Bv"]
    Pst, kt, ks, Fp = arr["Pst"], arr["kt"], arr["ks"], arr["Fp"]
    k_eff = np.where(np.isinf(Fp), kt, kt * ks / (kt + ks))
    dt = arr["dt"]
    n, na = m.size, Pst.size
    Minv_v = np.linalg.inv(Bv)  # (W/g) A
    y = np.zeros((S, n))
    v = np.zeros((S, n))
    a = np.zeros((S, n))
    z = np.zeros((S, na))
    zd = np.zeros((S, na))
    zdd = np.zeros((S, na))
    P = np.zeros((S, na))
    P[0] = Pst
    a[0] = (arr["Qf"][0] @ P[0]) / m
    for s in range(S - 1):

        def state(x):
            aa, zz = x[:n], x[n:]
            yy = y[s] + dt * v[s] + dt * dt * (a[s] / 3 + aa / 6)
            vv = v[s] + dt / 2 * (a[s] + aa)
            zq = z[s] + dt * zd[s] + dt * dt * (zdd[s] / 3 + zz / 6)
            zdq = zd[s] + dt / 2 * (zdd[s] + zz)
            Hy, Hpp, d = arr["Hy"][s + 1], arr["Hpp"][s + 1], arr["dprof"][s + 1]
            # P = Pst + k (z + d - Hy y - Hpp P)
            PP = np.linalg.solve(np.eye(na) + k_eff[:, None] * Hpp, Pst + k_eff * (zq + d - Hy @ yy))
            return aa, zz, yy, vv, zq, zdq, PP

        def resid(x):
            aa, zz, yy, vv, zq, zdq, PP = state(x)
            r1 = m * aa + c * vv + K @ yy - arr["Qf"][s + 1] @ PP
            r2 = Minv_v @ zz + (PP - Pst)
            return np.concatenate([r1 / m, r2])

        r0 = resid(np.zeros(n + na))
        Jm = np.column_stack([resid(e) - r0 for e in np.eye(n + na)])
        x = np.linalg.solve(Jm, -r0)
        aa, zz, yy, vv, zq, zdq, PP = state(x)
        a[s + 1], zdd[s + 1], y[s + 1], v[s + 1], z[s + 1], zd[s + 1], P[s + 1] = aa, zz, yy, vv, zq, zdq, PP
    return a, P


@pytest.mark.parametrize("mu", [float("inf"), 0.0])
def test_kernel_matches_direct_coupled_solution(mu):
    beam = beam_preset("two-span 60-60")
    veh = vehicle_preset("HS20-44", interleaf_friction=(mu, mu, mu))
    surf = HalfSineProfile(3, 0.5 * IN)
    solver = SolverSettings(n_steps=600, tolerance=1e-13)
    arr = nodal_arrays(prepare_crossing(beam, veh, surf, solver=solver, basis="nodal"))
    r = simulate_continuous(beam, veh, surf, solver=solver)
    a_ref, P_ref = _reference_newmark(arr, arr["Qf"].shape[0])
    a = np.column_stack([r.history("acceleration", k) for k in beam.node_labels])
    P = np.column_stack([r.history("interacting_force", f"axle {i + 1}") for i in range(3)])
    assert np.max(np.abs(a - a_ref)) < 1e-7 * np.max(np.abs(a_ref))
    assert np.max(np.abs(P - P_ref)) < 1e-7 * np.max(np.abs(P_ref))


def test_friction_law_hysteresis():
    kt, ks, Pst, Fp = 5e6, 3e6, 1e5, 1.5e4
    kts = kt * ks / (kt + ks)
    us = np.concatenate(
        [np.linspace(0, 0.02, 201), np.linspace(0.02, -0.02, 401)[1:], np.linspace(-0.02, 0.0, 201)[1:]]
    )
    ds = 0.0
    P = []
    Fs = []
    for u in us:
        p, ds = friction_force(u, ds, Pst, kt, ks, Fp)
        P.append(p)
        Fs.append((p - Pst) - ks * ds)
    P = np.array(P)
    Fs = np.array(Fs)
    assert np.all(np.abs(Fs) <= Fp * (1 + 1e-12))
    slopes = np.diff(P) / np.diff(us)
    # every step is either on the tire spring alone or on the springs in series
    assert np.all(
        np.isclose(slopes, kt, rtol=1e-6) | np.isclose(slopes, kts, rtol=1e-6) | ((slopes < kt) & (slopes > kts))
    )
    # first loading path: stick until F' then slip
    u_slip = Fp / kt
    assert P[10] == pytest.approx(Pst + kt * us[10])  # u = 0.001 < u_slip = 0.003
    assert P[100] == pytest.approx(Pst + Fp + kts * (us[100] - u_slip))
    # unloading from the top reverses on the tire spring, by 2F' before slipping again
    top = 200
    assert P[top + 5] == pytest.approx(P[top] - kt * (us[top] - us[top + 5]))
    # mu = 0: linear on k_ts; mu = inf: linear on k_t
    for Fpl, k in ((0.0, kts), (np.inf, kt)):
        ds = 0.0
        for u in (0.01, -0.004, 0.02):
            p, ds = friction_force(u, ds, Pst, kt, ks, Fpl)
            assert p == pytest.approx(Pst + k * u)


def test_vehicle_mass_matrix_from_rigid_body_kinetic_energy():
    v = vehicle_preset("HS20-44")
    W = v.weight_N
    l1, l2 = v.axle_spacings_m
    r1, r2 = v.sprung_weight_ratios
    i1, i2 = v.dynamic_indices
    a1, a3, a5 = v.a1, v.a3, v.a5
    rng = np.random.default_rng(1)
    for _ in range(5):
        zd = rng.normal(size=3)
        # tractor: rigid bar through axles 1 (s = 0) and 2 (s = l1); CG a1*l1 ahead of axle 2
        tr = lambda s: zd[0] + (zd[1] - zd[0]) * s / l1
        s_cg1 = l1 - a1 * l1
        om1 = (zd[1] - zd[0]) / l1
        I1 = r1 * W / G * i1 * (a1 * l1) * ((1 - a1) * l1)
        s_p = l1 - a5 * l1
        zp = tr(s_p)
        D = l2 + a5 * l1
        s_cg2 = D - a3 * D  # measured from the pivot toward axle 3
        om2 = (zd[2] - zp) / D
        vcg2 = zp + om2 * s_cg2
        I2 = r2 * W / G * i2 * (a3 * D) * ((1 - a3) * D)
        T = 0.5 * r1 * W / G * tr(s_cg1) ** 2 + 0.5 * I1 * om1**2 + 0.5 * r2 * W / G * vcg2**2 + 0.5 * I2 * om2**2
        T += 0.5 * W / G * sum(w * z * z for w, z in zip(v.unsprung_weight_ratios, zd, strict=True))
        assert 0.5 * zd @ v.mass_matrix_kg @ zd == pytest.approx(T, rel=1e-12)


def test_static_axle_loads_balance_the_vehicle():
    for name in ("HS20-44", "H20-44", "typical 2-axle", "typical 1-axle"):
        v = vehicle_preset(name)
        assert v.static_axle_loads_N.sum() == pytest.approx(v.weight_N, rel=1e-12)
    v = vehicle_preset("HS20-44")
    np.testing.assert_allclose(v.static_axle_loads_N / KIP, [8, 32, 32], atol=0.03)  # Table 4.1's P_st


def test_oscillating_vehicle_initial_force_follows_eq_4_2():
    beam = beam_preset("three-span 64-80-64")
    veh = vehicle_preset("HS20-44")
    ini = InitialConditions(C=(0.3,), theta_deg=(0.0, 60.0, 120.0), initial_friction_ratio=(0.0,))
    r = simulate_continuous(beam, veh, initial=ini, solver=SolverSettings(n_steps=2000))
    P0 = [r.history("interacting_force", f"axle {i + 1}")[0] for i in range(3)]
    expect = veh.static_axle_loads_N * (1 + 0.3 * np.cos(np.deg2rad([0, 60, 120])))
    np.testing.assert_allclose(P0, expect, rtol=1e-12)


def test_smooth_vehicle_on_level_surface_starts_in_equilibrium():
    r = simulate_continuous(beam_preset("two-span 60-60"), vehicle_preset("HS20-44"))
    assert r.history("acceleration", "node 1")[0] == 0.0
    np.testing.assert_allclose(
        r.history("interacting_force", "axle 3")[:5], vehicle_preset("HS20-44").static_axle_loads_N[2]
    )


def test_crawl_speed_dynamic_response_tends_to_static():
    beam = beam_preset("two-span 60-60")
    r = simulate_continuous(beam, vehicle_preset("HS20-44", speed_m_s=0.5), solver=SolverSettings(n_steps=20000))
    d, s = r.history("deflection", "node 2"), r.history("static_deflection", "node 2")
    assert np.max(np.abs(d - s)) < 0.01 * np.max(np.abs(s))
    m, ms = r.history("moment", "support 2"), r.history("static_moment", "support 2")
    assert np.max(np.abs(m - ms)) < 0.01 * np.max(np.abs(ms))


def test_report_convergence_with_N_table_4_2():
    # Table 4.2: node 5 acceleration at given positions; N = 2000 and 2200 agree closely
    beam = beam_preset("three-span 64-80-64")
    veh = vehicle_preset("HS20-44")
    xs = np.round(np.arange(0.1, 1.21, 0.1), 2)
    vals = {}
    for N in (1000, 2000, 4000):
        r = simulate_continuous(beam, veh, solver=SolverSettings(n_steps=N))
        vals[N] = np.interp(xs, r.x_over_Lb, r.history("acceleration", "node 5") / IN)
    peak = np.max(np.abs(vals[4000]))
    assert np.max(np.abs(vals[2000] - vals[4000])) < np.max(np.abs(vals[1000] - vals[4000]))
    assert np.max(np.abs(vals[2000] - vals[4000])) < 0.05 * peak


def test_too_few_steps_is_a_clear_error_or_an_automatic_choice():
    beam = beam_preset("three-span 64-80-64")
    with pytest.raises(StabilityError, match=r"'n_steps' parameter must be >= \d+"):
        simulate_continuous(beam, vehicle_preset("HS20-44"), solver=SolverSettings(n_steps=50))
    r = simulate_continuous(beam, vehicle_preset("HS20-44"), solver=SolverSettings(n_steps=50, auto_steps=True))
    assert r.info["n_steps"] == r.info["steps_required"] > 50


@pytest.mark.parametrize("method", ["iteration", "direct"])
def test_non_convergent_step_is_an_error(method):
    # one iteration never converges for the report's iteration; for the direct solution
    # one trial fails at the first stick -> slip change of an axle (rough road)
    beam, veh, surf = beam_preset("two-span 60-60"), vehicle_preset("HS20-44"), HalfSineProfile(7, 0.5 * IN)
    solver = SolverSettings(max_iterations=1, step_solution=method)
    with pytest.raises(ConvergenceError, match="did not converge"):
        simulate_continuous(beam, veh, surf, solver=solver)
    r = simulate_continuous(beam, veh, surf, solver=solver, raise_on_failure=False)
    assert not r.success and r.status == 1 and "did not converge" in r.message
    assert np.isnan(r.history("acceleration", "node 1")[-1])
    assert simulate_continuous(
        beam,
        veh,
        surf,
        solver=SolverSettings(max_iterations=3, step_solution=method)
        if method == "direct"
        else SolverSettings(step_solution=method),
    ).success


@pytest.mark.parametrize(
    "kw,param",
    [
        (dict(speed_m_s=0.0), "speed_m_s"),
        (dict(speed_m_s=-3.0), "speed_m_s"),
        (dict(interleaf_friction=(-0.1, 0.15, 0.15)), "interleaf_friction"),
        (dict(tire_frequencies_hz=(3.0, 0.0, 3.0)), "tire_frequencies_hz"),
        (dict(series_frequencies_hz=(4.0, 2.0, 2.0)), "series_frequencies_hz[0]"),
        (dict(weight_N=-1.0), "weight_N"),
        (dict(axle_spacings_m=(3.0,)), "axle_spacings_m"),
    ],
)
def test_bad_vehicle_input(kw, param):
    with pytest.raises(InputError, match=f"'{param.replace('[', '.').replace(']', '.')}' parameter must be"):
        vehicle_preset("HS20-44", **kw)


def test_unknown_vehicle_preset():
    with pytest.raises(InputError, match="'preset' parameter must be one of"):
        vehicle_preset("HS 99")


def test_a_vehicle_state_kept_is_the_callers_own_and_a_bad_one_raises_every_time():
    v = vehicle_preset("HS20-44")
    ini = InitialConditions(C=(0.3,), theta_deg=(0.0, 60.0, 120.0), initial_friction_ratio=(0.0,))
    first = ini.vehicle_state(v)
    expected = ini._vehicle_state(v)  # computed afresh
    for a, b in zip(first, expected, strict=True):
        np.testing.assert_array_equal(a, b)
        a[:] = np.nan  # the caller's own: the state kept is unchanged
    for a, b in zip(ini.vehicle_state(v), expected, strict=True):
        np.testing.assert_array_equal(a, b)
    # another vehicle object of other loads: its own state, not the first one's
    heavy = dataclasses.replace(v, weight_N=2 * v.weight_N)
    assert not np.array_equal(ini.vehicle_state(heavy)[3], expected[3])
    np.testing.assert_array_equal(ini.vehicle_state(heavy)[3], ini._vehicle_state(heavy)[3])
    bad = InitialConditions(initial_friction_ratio=(5.0,))  # |F(0)| beyond F' = mu P_st
    for _ in range(2):
        with pytest.raises(InputError, match="initial_friction_ratio"):
            bad.vehicle_state(v)
