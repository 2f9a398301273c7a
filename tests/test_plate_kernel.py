"""The Numba kernel against a slow NumPy reference of the same step, and energy conservation."""

import math

import numpy as np
import pytest

from bridgevib.plate import five_girder_bridge, standard_vehicle
from bridgevib.plate._kernels.step import Histories, Path, Stepping, integrate_plate, lu_factor, lu_solve
from bridgevib.plate.simulate import coupled_system as _system
from bridgevib.surface import HalfSineProfile
from bridgevib.units import IN


def reference_integrate(s, S, Sd, Sdd, w1, w1dd, dt, tol, q0, qd0, max_iter=100):
    """Obvious NumPy version of report sec. 2.2.3 steps 1-5 (same equations as the kernel)."""
    nb = s.Mb.shape[0]
    nq = nb + 2
    N = S.size - 1

    def mass(r):
        M = np.zeros((nq, nq))
        M[:nb, :nb] = s.Mb + S[r] ** 2 * sum(s.mw[j] * np.outer(s.Yw[j], s.Yw[j]) for j in range(len(s.kw)))
        M[nb, nb], M[nb + 1, nb + 1] = s.Mv, s.Mr
        return M

    def forces(r, q, qd):
        a, ad, z, u = q[:nb], qd[:nb], q[nb], q[nb + 1]
        f = np.zeros(nq)
        f[:nb] = -s.Kb @ a
        R = np.zeros(len(s.kw))
        for j in range(len(s.kw)):
            y = S[r] * s.Yw[j] @ a + w1[r, j]
            spring = s.kw[j] * (z + s.arm[j] * u - y)
            R[j] = s.Pst[j] + spring - s.mw[j] * (2 * Sd[r] * s.Yw[j] @ ad + Sdd[r] * s.Yw[j] @ a + w1dd[r, j])
            f[:nb] += S[r] * s.Yw[j] * R[j]
            f[nb] -= spring
            f[nb + 1] -= s.arm[j] * spring
        return f, R

    q = np.zeros((N + 1, nq))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    q[0], qd[0] = q0, qd0
    qdd[0] = np.linalg.solve(mass(0), forces(0, q[0], qd[0])[0])
    for r in range(N):
        M = mass(r + 1)
        qdd[r + 1] = qdd[r]
        for _ in range(max_iter):
            qd[r + 1] = qd[r] + dt / 2 * (qdd[r] + qdd[r + 1])
            q[r + 1] = q[r] + dt * qd[r] + dt**2 / 3 * qdd[r] + dt**2 / 6 * qdd[r + 1]
            new = np.linalg.solve(M, forces(r + 1, q[r + 1], qd[r + 1])[0])
            done = np.max(np.abs(new - qdd[r + 1])) <= tol * np.max(np.abs(new))
            qdd[r + 1] = new
            if done:
                break
        qd[r + 1] = qd[r] + dt / 2 * (qdd[r] + qdd[r + 1])
        q[r + 1] = q[r] + dt * qd[r] + dt**2 / 3 * qdd[r] + dt**2 / 6 * qdd[r + 1]
    return q, qd, qdd


def _setup(N=300, m1=7, nw=2):
    br = five_girder_bridge("36WF170")
    eta = (0.1, 0.3) if nw == 2 else (0.2,)
    veh = standard_vehicle("HS20-44", eta, n_wheels=nw, unsprung_ratio=0.12)
    s = _system(br, veh, 5)
    T = br.span_m / veh.speed_m_s
    tau = np.linspace(0.0, 1.0, N + 1)
    S = np.sin(np.pi * tau)
    prof = HalfSineProfile(m1, 0.4 * IN).bind([br.span_m])
    x = tau * br.span_m
    w1 = np.stack([-prof.elevation(x) * (1 + 0.3 * j) for j in range(nw)], axis=1)
    w1dd = np.stack([-(veh.speed_m_s**2) * prof.curvature(x) * (1 + 0.3 * j) for j in range(nw)], axis=1)
    return s, S, np.pi / T * np.cos(np.pi * tau), -((np.pi / T) ** 2) * S, w1, w1dd, T / N


@pytest.mark.parametrize("nw", [1, 2])
def test_kernel_matches_numpy_reference(nw):
    s, S, Sd, Sdd, w1, w1dd, dt = _setup(nw=nw)
    N = S.size - 1
    nq = s.Mb.shape[0] + 2
    q0 = np.zeros(nq)
    q0[0] = 1e-3
    qd0 = np.zeros(nq)
    qd0[nq - 2] = 0.01
    q = np.zeros((N + 1, nq))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    q[0], qd[0] = q0, qd0
    P = np.zeros((N + 1, nw))
    it = np.zeros(N + 1, dtype=np.int64)
    st = integrate_plate(s, Path(S, Sd, Sdd, w1, w1dd), Stepping(dt, 1e-12, 0.0, 100), Histories(q, qd, qdd, P, it))
    assert st == 0
    qr, qdr, qddr = reference_integrate(s, S, Sd, Sdd, w1, w1dd, dt, 1e-12, q0, qd0)
    for a, b in ((q, qr), (qd, qdr), (qdd, qddr)):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.max(np.abs(b)))
    # interacting force = R_j - m_j S Y_j . a''
    nb = s.Mb.shape[0]
    for j in range(nw):
        y = S * (q[:, :nb] @ s.Yw[j]) + w1[:, j]
        R = (
            s.Pst[j]
            + s.kw[j] * (q[:, nb] + s.arm[j] * q[:, nb + 1] - y)
            - s.mw[j] * (2 * Sd * (qd[:, :nb] @ s.Yw[j]) + Sdd * (q[:, :nb] @ s.Yw[j]) + w1dd[:, j])
        )
        np.testing.assert_allclose(P[:, j], R - s.mw[j] * S * (qdd[:, :nb] @ s.Yw[j]), rtol=1e-9)
    assert it[1:].max() > 1


def test_lu_solve():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(9, 9)) + 4 * np.eye(9)
    b = rng.normal(size=9)
    LU = A.copy()
    piv = np.zeros(9, dtype=np.int64)
    assert lu_factor(LU, piv)
    x = np.zeros(9)
    lu_solve(LU, piv, b, x)
    np.testing.assert_allclose(A @ x, b, atol=1e-12)


def _energy(s, S, q, qd):
    nb = s.Mb.shape[0]
    E = np.empty(q.shape[0])
    Mmass = s.Mb + S**2 * sum(s.mw[j] * np.outer(s.Yw[j], s.Yw[j]) for j in range(len(s.kw)))
    for r in range(q.shape[0]):
        a, ad, z, u = q[r, :nb], qd[r, :nb], q[r, nb], q[r, nb + 1]
        T = 0.5 * ad @ Mmass @ ad + 0.5 * s.Mv * qd[r, nb] ** 2 + 0.5 * s.Mr * qd[r, nb + 1] ** 2
        V = 0.5 * a @ s.Kb @ a
        for j in range(len(s.kw)):
            y = S * s.Yw[j] @ a
            V += 0.5 * s.kw[j] * (z + s.arm[j] * u - y) ** 2 - s.Pst[j] * y
        E[r] = T + V
    return E


def test_energy_conserved_for_a_stationary_vehicle():
    """Vehicle parked at xi = 0.37 (S const, S' = S'' = 0), level deck, released from rest away from
    equilibrium: undamped, so bridge + vehicle energy (strain + springs + kinetic - work of the
    static wheel loads) stays constant up to the scheme's O((omega dt)^2) oscillation."""
    s, _, _, _, _, _, _ = _setup()
    N = 6000
    Sv = math.sin(math.pi * 0.37)
    S = np.full(N + 1, Sv)
    Z = np.zeros(N + 1)
    w1 = np.zeros((N + 1, 2))
    nq = s.Mb.shape[0] + 2
    wmax = math.sqrt(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(s.Mb, s.Kb)))))
    dt = 0.02 * 2 * math.pi / wmax  # 50 steps per period of the highest mode
    q = np.zeros((N + 1, nq))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    q[0, 0] = 0.01
    q[0, 2] = 0.003
    q[0, nq - 2] = -0.02
    q[0, nq - 1] = 0.01
    P = np.zeros((N + 1, 2))
    it = np.zeros(N + 1, dtype=np.int64)
    st = integrate_plate(s, Path(S, Z, Z, w1, w1), Stepping(dt, 1e-13, 0.0, 200), Histories(q, qd, qdd, P, it))
    assert st == 0
    E = _energy(s, Sv, q, qd)
    swing = np.max(np.abs(E - E[0]))
    scale = np.max(np.abs(0.5 * np.einsum("ri,ij,rj->r", q[:, :-2], s.Kb, q[:, :-2])))
    assert swing < 5e-5 * scale  # measured 6.4e-6 (it scales as dt^2)
    # no drift: the last tenth stays in the band of the first tenth
    assert abs(E[-N // 10 :].mean() - E[: N // 10].mean()) < 5e-5 * scale
    # and the check can fail: a wrong spring sign breaks it
    q2 = q.copy()
    q2[:, nq - 2] *= -1
    assert np.max(np.abs(_energy(s, Sv, q2, qd) - E[0])) > 10 * swing
