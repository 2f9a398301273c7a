"""Closed-form limits and structural properties of the plate engine."""

import math

import numpy as np
import pytest

from bridgevib.plate import (
    PlateBridge,
    PlateSolver,
    PlateVehicle,
    five_girder_bridge,
    natural_frequencies_Hz,
    simulate_plate,
    standard_vehicle,
    static_response,
)
from bridgevib.plate.simulate import coupled_system as _system
from bridgevib.surface import HalfSineProfile
from bridgevib.units import IN, KIP, G

L, EI, M = 20.0, 4.0e9, 3000.0  # m, N m^2, kg/m


def single_girder(D_ratio=1e-9, mu_ratio=1e-9):
    """One girder on the centre line, slab with vanishing stiffness and mass."""
    b = 2.0
    return PlateBridge(
        span_m=L,
        width_m=b,
        n_girders=1,
        slab_D_N_m=D_ratio * EI / b,
        slab_mass_kg_m2=mu_ratio * M / b,
        EI_interior_N_m2=EI,
        mass_interior_kg_m=M,
    )


def test_single_girder_static_deflection_PL3_48EI():
    P = 1.0e5
    br = single_girder()
    exact = P * L**3 / (48 * EI)
    d15 = static_response(br, [(P, 0.5, 0.5)], 0.5, m0=15, n0=4)["deflection_m"][0, 0]
    d199 = static_response(br, [(P, 0.5, 0.5)], 0.5, m0=199, n0=4)["deflection_m"][0, 0]
    assert d15 == pytest.approx(exact, rel=2e-4)
    assert d199 == pytest.approx(exact, rel=1e-6)
    # off-centre load and section: beam formula P b x (L^2 - b^2 - x^2) / (6 L EI), x <= a
    a, x = 0.7 * L, 0.3 * L
    bb = L - a
    d = static_response(br, [(P, 0.7, 0.5)], 0.3, m0=199, n0=4)["deflection_m"][0, 0]
    assert d == pytest.approx(P * bb * x * (L**2 - bb**2 - x**2) / (6 * L * EI), rel=1e-6)


def test_single_girder_static_moment():
    P = 1.0e5
    br = single_girder()
    # quarter-point moment from a central load: P L / 8 (series converges fast away from the load)
    m = static_response(br, [(P, 0.5, 0.5)], 0.25, m0=15, n0=4)["moment_N_m"][0, 0]
    assert m == pytest.approx(P * L / 8, rel=5e-3)
    m = static_response(br, [(P, 0.5, 0.5)], 0.5, m0=199, n0=4)["moment_N_m"][0, 0]
    assert m == pytest.approx(P * L / 4, rel=4e-3)  # 1/m^2 series under the load


def test_single_girder_first_frequency():
    br = single_girder()
    f1 = math.pi / 2 * math.sqrt(EI / M) / L**2
    f = natural_frequencies_Hz(br, n1=1)
    assert f[0] == pytest.approx(f1, rel=1e-8)
    assert br.beam_frequency_Hz == pytest.approx(f1, rel=1e-8)
    fs = natural_frequencies_Hz(br, n1=4)
    assert np.min(np.abs(fs / f1 - 1)) < 1e-7


def test_moving_force_single_mode_matches_fryba_first_term():
    """A very soft sprung mass transmits a constant force W: Fryba's first-mode term."""
    br = single_girder()
    v = 30.0
    W = 1.0e4
    veh = PlateVehicle(axle_load_N=W, speed_m_s=v, wheel_eta=(0.5,), tire_stiffness_N_m=1e-7 * W, unsprung_ratio=0.0)
    N = 2000
    r = simulate_plate(br, veh, None, PlateSolver(n_steps=N, n1=1, n0=1, n2=1, m0=1))
    t = r.time_s
    Om = math.pi * v / L
    K = math.pi**4 * (EI + br.slab_D_N_m * br.width_m) / (2 * L**3)
    Mg = L / 2 * (M + br.slab_mass_kg_m2 * br.width_m)
    w1 = math.sqrt(K / Mg)
    al = Om / w1
    a_exact = (W / K) * (np.sin(Om * t) - al * np.sin(w1 * t)) / (1 - al**2)
    acc_exact = (W / K) * (-(Om**2) * np.sin(Om * t) + al * w1**2 * np.sin(w1 * t)) / (1 - al**2)
    acc = r.history("acceleration", "beam 1")
    assert np.max(np.abs(acc - acc_exact)) < 2e-3 * np.max(np.abs(acc_exact))
    # with m0 = n0 = 1 the force-method deflection is the generalised coordinate itself
    d = r.history("deflection", "beam 1")
    assert np.max(np.abs(d - a_exact)) < 1e-4 * np.max(np.abs(a_exact))


def test_force_method_equals_generalised_coordinates_when_bases_agree():
    """m0 = 1 and n0 = n2 = n1: deflection from wheel + inertia forces == sin(pi xi) sum a_s Y_s."""
    from bridgevib.plate import y_functions
    from bridgevib.plate._kernels.step import Histories, Path, Stepping, integrate_plate

    br = five_girder_bridge()
    veh = standard_vehicle("HS20-44", (0.0, 0.1875))
    sol = PlateSolver(n_steps=400, m0=1, n0=6, n1=6, n2=6)
    r = simulate_plate(br, veh, HalfSineProfile(5, 0.5 * IN), sol)
    s = _system(br, veh, 6)
    N = 400
    T = br.span_m / veh.speed_m_s
    tau = np.linspace(0, 1, N + 1)
    x = tau * br.span_m
    prof = HalfSineProfile(5, 0.5 * IN).bind([br.span_m])
    w1 = np.repeat(-prof.elevation(x)[:, None], 2, axis=1)
    w1dd = np.repeat(-(veh.speed_m_s**2) * prof.curvature(x)[:, None], 2, axis=1)
    q = np.zeros((N + 1, 8))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    P = np.zeros((N + 1, 2))
    it = np.zeros(N + 1, dtype=np.int64)
    S = np.sin(np.pi * tau)
    st = integrate_plate(
        s,
        Path(S, np.pi / T * np.cos(np.pi * tau), -((np.pi / T) ** 2) * S, w1, w1dd),
        Stepping(T / N, 1e-10, 1e-300, 100),
        Histories(q, qd, qdd, P, it),
    )
    assert st == 0
    gen = q[:, :6] @ y_functions(6, br.girder_eta).T
    for i in range(5):
        d = r.history("deflection", f"beam {i + 1}")
        assert np.max(np.abs(d - gen[:, i])) < 1e-6 * np.max(np.abs(gen))
        a = r.history("acceleration", f"beam {i + 1}")
        np.testing.assert_allclose(a, qdd[:, :6] @ y_functions(6, br.girder_eta)[i], rtol=1e-9, atol=1e-8)


def test_centreline_load_gives_symmetric_girders():
    br = five_girder_bridge()
    veh = standard_vehicle("HS20-44", (13 / 32, 19 / 32))
    r = simulate_plate(br, veh, HalfSineProfile(7, 0.5 * IN))
    for q in ("acceleration", "deflection", "moment", "static_deflection", "static_moment"):
        for i, j in ((1, 5), (2, 4)):
            a, b = r.history(q, f"beam {i}"), r.history(q, f"beam {j}")
            assert np.max(np.abs(a - b)) <= 1e-8 * np.max(np.abs(a))
        assert np.max(np.abs(r.history(q, "beam 1") - r.history(q, "beam 3"))) > 1e-3 * np.max(
            np.abs(r.history(q, "beam 3"))
        )
    np.testing.assert_allclose(
        r.history("interacting_force", "wheel 1"), r.history("interacting_force", "wheel 2"), rtol=1e-9
    )
    # single-girder-like check: static edge load is not symmetric
    d = static_response(br, [(1e5, 0.5, 0.0)], 0.5)["deflection_m"][0]
    assert d[0] > 2 * d[4]


def test_static_series_converge_with_m0_and_n0():
    br = five_girder_bridge()
    P = 1.0e5
    for eta in (0.0, 0.25, 0.5):
        ref = static_response(br, [(P, 0.5, eta)], 0.5, m0=61, n0=20)
        base = static_response(br, [(P, 0.5, eta)], 0.5, m0=15, n0=8)
        np.testing.assert_allclose(base["deflection_m"], ref["deflection_m"], rtol=5e-3)
        # girder moments converge more slowly under the load (a 1/m^2 series): 5 % for the loaded
        # girder, 1 % for the others
        loaded = int(np.argmin(np.abs(br.girder_eta - eta)))
        e = np.abs(base["moment_N_m"][0] / ref["moment_N_m"][0] - 1)
        assert e[loaded] < 0.05
        assert np.delete(e, loaded).max() < 0.01
        coarse = static_response(br, [(P, 0.5, eta)], 0.5, m0=3, n0=3)
        assert np.max(np.abs(coarse["deflection_m"] / ref["deflection_m"] - 1)) > np.max(
            np.abs(base["deflection_m"] / ref["deflection_m"] - 1)
        )


def test_static_reciprocity():
    br = five_girder_bridge("36WF160")
    P = 1.0
    eta = br.girder_eta
    for (xa, i), (xb, j) in [((0.3, 0), (0.6, 3)), ((0.5, 1), (0.2, 4))]:
        dij = static_response(br, [(P, xb, eta[j])], xa)["deflection_m"][0, i]
        dji = static_response(br, [(P, xa, eta[i])], xb)["deflection_m"][0, j]
        assert dij == pytest.approx(dji, rel=1e-10)


def test_crawl_speed_dynamic_equals_static():
    br = five_girder_bridge()
    veh = standard_vehicle("HS20-44", (0.0, 0.1875), speed_mph=1.0)
    r = simulate_plate(br, veh, None, PlateSolver(auto_steps=True))
    assert r.info["n_steps"] > 400  # auto_steps raised N
    # residual free vibration ~ alpha x static (alpha = 0.0026 at 1 mph): 0.5 % of the largest
    for q in ("deflection", "moment"):
        smax = max(np.max(np.abs(r.history("static_" + q, f"beam {i}"))) for i in range(1, 6))
        for i in range(1, 6):
            d = r.history(q, f"beam {i}") - r.history("static_" + q, f"beam {i}")
            assert np.max(np.abs(d)) < 5e-3 * smax, (q, i)
    fast = simulate_plate(br, standard_vehicle("HS20-44", (0.0, 0.1875), speed_mph=60.0))
    d = fast.history("deflection", "beam 1") - fast.history("static_deflection", "beam 1")
    assert np.max(np.abs(d)) > 0.03 * np.max(np.abs(fast.history("static_deflection", "beam 1")))


def test_rigid_bridge_roughness_drives_the_sprung_mass():
    """On a very stiff deck the wheel force is the forced response of the sprung mass to w1.

    Surface up (+A sin(Omega t)) => w1 = -A sin(Omega t): spring force increment
    k A beta (sin(w_v t) - beta sin(Omega t)) / (1 - beta^2), positive at first (first wave upward).
    """
    b = 2.0
    br = PlateBridge(
        span_m=L,
        width_m=b,
        n_girders=1,
        slab_D_N_m=1e-9 * 1e13 / b,
        slab_mass_kg_m2=1e-9,
        EI_interior_N_m2=1e13,
        mass_interior_kg_m=M,
    )
    W, k, v, A, m1 = 1.0e4, 2.0e5, 20.0, 0.0127, 3
    veh = PlateVehicle(axle_load_N=W, speed_m_s=v, wheel_eta=(0.5,), tire_stiffness_N_m=k)
    r = simulate_plate(br, veh, HalfSineProfile(m1, A), PlateSolver(n_steps=4000, n1=1, n0=1, n2=1))
    t = r.time_s
    wv = math.sqrt(k * G / W)
    Om = m1 * math.pi * v / L
    beta = Om / wv
    dP = k * A * beta * (np.sin(wv * t) - beta * np.sin(Om * t)) / (1 - beta**2)
    got = r.history("force_increment", "wheel 1")
    assert np.max(np.abs(got - dP)) < 2e-3 * np.max(np.abs(dP))
    assert got[5] > 0
    np.testing.assert_allclose(r.history("force_increment_ratio", "wheel 1"), got / W, rtol=1e-12)


def test_surface_sign_report_form_equals_profile_form():
    """w1 = w0 e sin(m1 pi xi) (report, down) == HalfSineProfile(m1, -w0 e) (elevation up)."""
    from bridgevib.plate import PlateParameters

    p = PlateParameters(
        n_girders=5,
        c=0.4,
        lam=12.5,
        k=0.0,
        gamma=0.05,
        rho=0.5,
        omega=0.1,
        alpha=0.15,
        nu=0.2,
        kappa=0.25,
        eta=(0.1, 0.4),
        e=(0.3, 0.3),
        m1=4,
    )
    br, veh, surfs, w0 = p.to_dimensional()
    r1 = simulate_plate(p, solver=PlateSolver(n1=4))
    r2 = simulate_plate(br, veh, HalfSineProfile(4, -0.3 * w0), PlateSolver(n1=4))
    np.testing.assert_allclose(
        r1.history("acceleration", "beam 1"), r2.history("acceleration", "beam 1"), rtol=1e-10, atol=1e-14
    )
    flat = simulate_plate(br, veh, None, PlateSolver(n1=4))
    assert np.max(np.abs(r1.history("acceleration", "beam 1") - flat.history("acceleration", "beam 1"))) > 0.1 * np.max(
        np.abs(flat.history("acceleration", "beam 1"))
    )


def test_dimensional_roundtrip_of_parameters():
    from bridgevib.plate import PlateParameters

    br = five_girder_bridge()
    veh = standard_vehicle("HS20-44", (0.0, 0.1875))
    p = PlateParameters.from_dimensional(br, veh)
    assert p.nu == pytest.approx(72.0 / (br.weight_N / KIP))
    assert p.alpha == pytest.approx(veh.speed_m_s / (2 * br.span_m * br.beam_frequency_Hz))
    r1 = simulate_plate(br, veh)
    r2 = simulate_plate(p)
    w0 = veh.axle_load_N * br.span_m**3 / br.EI[1]
    a1 = r1.history("acceleration", "beam 5") / (w0 * (veh.speed_m_s / br.span_m) ** 2)
    np.testing.assert_allclose(r2.history("acceleration_dimensionless", "beam 5"), a1, rtol=1e-8, atol=1e-12)


def test_girders_independent_when_the_slab_vanishes():
    """D -> 0: a load over girder i deflects girder i alone, by P L^3 / 48 EI (5 functions span
    the 5 girder positions, so the limit is exact)."""
    br0 = five_girder_bridge()
    br = PlateBridge(
        span_m=br0.span_m,
        width_m=br0.width_m,
        n_girders=5,
        slab_D_N_m=1e-10 * br0.slab_D_N_m,
        slab_mass_kg_m2=br0.slab_mass_kg_m2,
        EI_interior_N_m2=br0.EI_interior_N_m2,
        mass_interior_kg_m=br0.mass_interior_kg_m,
    )
    P = 1e5
    exact = P * br.span_m**3 / (48 * br.EI_interior_N_m2)
    for i, eta in enumerate(br.girder_eta):
        d = static_response(br, [(P, 0.5, eta)], 0.5, m0=199, n0=5)["deflection_m"][0]
        assert d[i] == pytest.approx(exact, rel=1e-5)
        assert np.max(np.abs(np.delete(d, i))) < 1e-5 * exact
    # and with the real slab the load spreads: the loaded girder takes less
    d = static_response(br0, [(P, 0.5, 0.0)], 0.5, m0=199, n0=8)["deflection_m"][0]
    assert 0.2 * exact < d[0] < 0.8 * exact and d[1] > 0.1 * exact


def test_global_moment_equilibrium():
    """Girder moments plus the slab moment -D w_xx integrated over the width equal the simple-beam
    moment of the load at sections away from it."""
    from bridgevib.plate.matrices import _GL_W, _GL_X, stiffness_matrix, y_functions

    br = five_girder_bridge("36WF160")
    L, P, m0, n0 = br.span_m, 1e5, 120, 12
    Yint = (y_functions(n0, _GL_X) * _GL_W[:, None]).sum(0)
    for xi, eta, xs in ((0.5, 0.0, 0.25), (0.3, 0.25, 0.7), (0.8, 0.6, 0.4)):
        girders = static_response(br, [(P, xi, eta)], xs, m0=m0, n0=n0)["moment_N_m"][0].sum()
        slab = 0.0
        for m in range(1, m0 + 1):
            a = np.linalg.solve(stiffness_matrix(br, m, n0), P * math.sin(m * math.pi * xi) * y_functions(n0, [eta])[0])
            slab += (m * math.pi / L) ** 2 * math.sin(m * math.pi * xs) * br.slab_D_N_m * br.width_m * (Yint @ a)
        exact = P * (1 - xi) * xs * L if xs <= xi else P * xi * (1 - xs) * L
        assert girders + slab == pytest.approx(exact, rel=1e-4)
        assert 0.005 < slab / exact < 0.1


def test_rigid_bridge_with_unsprung_mass():
    """Unsprung mass on a rigid deck: the wheel force gains -m w1'' (w1 = -A sin(Omega t))."""
    b = 2.0
    br = PlateBridge(
        span_m=L,
        width_m=b,
        n_girders=1,
        slab_D_N_m=1e-9 * 1e13 / b,
        slab_mass_kg_m2=1e-9,
        EI_interior_N_m2=1e13,
        mass_interior_kg_m=M,
    )
    W, k, v, A, m1, om = 1.0e4, 2.0e5, 20.0, 0.0127, 3, 0.2
    veh = PlateVehicle(axle_load_N=W, speed_m_s=v, wheel_eta=(0.5,), tire_stiffness_N_m=k, unsprung_ratio=om)
    r = simulate_plate(br, veh, HalfSineProfile(m1, A), PlateSolver(n_steps=4000, n1=1, n0=1, n2=1))
    t = r.time_s
    wv = math.sqrt(k * G / ((1 - om) * W))
    Om = m1 * math.pi * v / L
    beta = Om / wv
    dP = k * A * beta * (np.sin(wv * t) - beta * np.sin(Om * t)) / (1 - beta**2) - om * W / G * A * Om**2 * np.sin(
        Om * t
    )
    got = r.history("force_increment", "wheel 1")
    assert np.max(np.abs(got - dP)) < 3e-3 * np.max(np.abs(dP))


def test_unsprung_inertia_is_the_second_derivative_of_the_wheel_path():
    """The kernel's unsprung-mass force equals -m d2y/dt2 of the wheel's path y = S Y.a + w1,
    differentiated numerically from the computed history (checks the moving-mass terms)."""
    from bridgevib.plate._kernels.step import Histories, Path, Stepping, integrate_plate

    br = five_girder_bridge("36WF160")
    veh = standard_vehicle("HS20-44", (0.1, 0.2875), unsprung_ratio=0.15)
    s = _system(br, veh, 6)
    N = 4000
    T = br.span_m / veh.speed_m_s
    dt = T / N
    tau = np.linspace(0, 1, N + 1)
    S = np.sin(np.pi * tau)
    prof = HalfSineProfile(6, 0.5 * IN).bind([br.span_m])
    x = tau * br.span_m
    w1 = np.repeat(-prof.elevation(x)[:, None], 2, axis=1)
    w1dd = np.repeat(-(veh.speed_m_s**2) * prof.curvature(x)[:, None], 2, axis=1)
    q = np.zeros((N + 1, 8))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    P = np.zeros((N + 1, 2))
    it = np.zeros(N + 1, dtype=np.int64)
    st = integrate_plate(
        s,
        Path(S, np.pi / T * np.cos(np.pi * tau), -((np.pi / T) ** 2) * S, w1, w1dd),
        Stepping(dt, 1e-12, 0.0, 100),
        Histories(q, qd, qdd, P, it),
    )
    assert st == 0
    for j in range(2):
        y = S * (q[:, :6] @ s.Yw[j]) + w1[:, j]
        ydd_fd = (y[2:] - 2 * y[1:-1] + y[:-2]) / dt**2
        spring = s.kw[j] * (q[:, 6] + s.arm[j] * q[:, 7] - y)
        ydd_kernel = (s.Pst[j] + spring - P[:, j]) / s.mw[j]
        err = np.abs(ydd_kernel[1:-1] - ydd_fd)
        # measured 3e-6; the 2 S' Y.a' term alone is 10 % of the signal
        assert np.max(err[10:-10]) < 1e-4 * np.max(np.abs(ydd_fd))


def test_inertia_solution_converges_with_n2():
    br = five_girder_bridge()
    veh = standard_vehicle("HS20-44", (0.0, 0.1875))
    peaks = {}
    for n2 in (2, 6, 20):
        r = simulate_plate(br, veh, HalfSineProfile(12, 0.5 * IN), PlateSolver(n2=n2))
        peaks[n2] = np.array([r.peak(q, f"beam {i}")[0] for q in ("deflection", "moment") for i in range(1, 6)])
    np.testing.assert_allclose(peaks[6], peaks[20], rtol=5e-3)
    assert np.max(np.abs(peaks[2] / peaks[20] - 1)) > 0.05


def test_single_girder_torsion_under_a_midspan_torque():
    """Two opposite loads beside a lone girder twist it: dw/dy at L/2 = T L / (4 GJ), the right side
    (the downward load) going down (fork supports; a 1/m^2 series, 400 terms)."""
    from bridgevib.plate import stiffness_matrix, y_functions

    b, GJ, P, d = 2.0, 3.0e7, 1.0e4, 0.25
    br = PlateBridge(
        span_m=L,
        width_m=b,
        n_girders=1,
        slab_D_N_m=1e-9 * EI / b,
        slab_mass_kg_m2=1e-9,
        EI_interior_N_m2=EI,
        mass_interior_kg_m=M,
        GJ_interior_N_m2=GJ,
    )
    load = P * (y_functions(2, [0.5 + d])[0] - y_functions(2, [0.5 - d])[0])
    theta = 0.0
    for m in range(1, 400):
        a = np.linalg.solve(stiffness_matrix(br, m, 2), math.sin(m * math.pi / 2) * load)
        theta -= math.sin(m * math.pi / 2) * a[1] / b  # dw/dy = alpha_0 dY_0/deta / b
    T = P * 2 * d * b
    assert theta == pytest.approx(T * L / (4 * GJ), rel=2e-3)


def test_torsion_constant_input():
    from bridgevib.plate import STEEL_SHEAR_MODULUS_PA

    br = five_girder_bridge()
    b2 = PlateBridge.from_dimensions(br.span_m, br.width_m, 5, 7.5 * IN, "36WF230", interior_J_m4=20 * IN**4)
    assert b2.GJ_interior_N_m2 == pytest.approx(STEEL_SHEAR_MODULUS_PA * 20 * IN**4)
    assert b2.GJ_exterior_N_m2 == b2.GJ_interior_N_m2
    P = 1e5
    d0 = static_response(br, [(P, 0.5, 0.0)], 0.5)["deflection_m"][0]
    b3 = PlateBridge.from_dimensions(br.span_m, br.width_m, 5, 7.5 * IN, "36WF230", interior_GJ_N_m2=1e10)
    d3 = static_response(b3, [(P, 0.5, 0.0)], 0.5)["deflection_m"][0]
    assert d3[0] < 0.97 * d0[0]  # stiff girders in torsion spread an edge load
