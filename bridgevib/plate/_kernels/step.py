"""Numba kernels of the simple-span multi-girder (plate) engine.

They see only arrays and scalars, in SI (m, kg, N, s), and write into
preallocated outputs.  The model they integrate is derived in
``docs/plate_derivation.md``; in short, with the bridge coordinates ``a_s`` (m,
the midspan amplitude of the transverse function Y_s), the sprung-mass bounce
``z`` (m, down) and roll ``u`` (m, the roll rotation times a reference arm):

    (Mb + S^2 sum_j m_j Y_j Y_j^T) a'' + Kb a = S sum_j Y_j R_j
    Mv z'' = - sum_j s_j,        Mr u'' = - sum_j arm_j s_j
    s_j = k_j (z + arm_j u - y_j),  y_j = S Y_j.a + w1_j
    R_j = Pst_j + s_j - m_j (2 S' Y_j.a' + S'' Y_j.a + w1''_j)

(S = sin(pi x(t) / L), x = v t at constant speed, and its time derivatives are given per step), and the
interacting force of wheel j is P_j = R_j - m_j S Y_j.a''.  The step is the
report's linear-acceleration scheme (eqs. 2-49, 2-50) iterated per steps 1-5 of
section 2.2.3 until the change of every second derivative is below ``tol``
times the largest second derivative (or an absolute floor ``atol``).

The entry kernels take their arrays grouped by concept, as the typed named tuples below:
the coupled system, the axle's path over the bridge at every step, the step settings, and
the histories the kernel fills.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..._kernels.linalg import lu_factor, lu_solve


class System(NamedTuple):
    """The coupled bridge-vehicle system: the bridge's generalised mass Mb (kg) and stiffness
    Kb (N/m) (nb, nb); Yw (nw, nb) Y_s at the wheel paths; per wheel the tire stiffness kw
    (N/m), unsprung mass mw (kg), static load Pst (N) and roll arm ratio arm (nw,); the
    sprung mass Mv (kg) and roll mass Mr = J / r_ref^2 (kg); per wheel the tire damper cw (N s/m,
    0: none), beside the tire spring; its rate over a step is the change of the spring's
    shortening over the step divided by dt."""

    Mb: np.ndarray
    Kb: np.ndarray
    Yw: np.ndarray
    kw: np.ndarray
    mw: np.ndarray
    Pst: np.ndarray
    arm: np.ndarray
    Mv: float
    Mr: float
    cw: np.ndarray


class Path(NamedTuple):
    """The axle's path at every instant (N+1,): the shape value S = sin(pi x(t) / L) and its
    first and second time derivatives Sd, Sdd; (N+1, nw) the surface deviation w1 (m, down)
    under each wheel and its second time derivative w1dd (m/s^2)."""

    S: np.ndarray
    Sd: np.ndarray
    Sdd: np.ndarray
    w1: np.ndarray
    w1dd: np.ndarray


class Stepping(NamedTuple):
    """The time step dt (s); for the iteration its relative tolerance, absolute floor atol
    (m/s^2) and the most iterations per step (the direct solution uses dt only)."""

    dt: float
    tolerance: float
    atol: float
    max_iterations: int


class Histories(NamedTuple):
    """Filled by the step kernels: q, qd, qdd (N+1, nb+2) the coordinates [a..., z, u], their
    rates and accelerations (row 0 of q and qd holds the initial state); P (N+1, nw) the
    interacting forces (N); iters (N+1,) the iterations of every step."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    P: np.ndarray
    iters: np.ndarray


@njit(cache=True)
def mass_matrix(Mb, Yw, mw, Mv, Mr, S, out):
    """Mass matrix of the coupled system at a step with shape value S."""
    nb = Mb.shape[0]
    nw = Yw.shape[0]
    nq = nb + 2
    for i in range(nq):
        for c in range(nq):
            out[i, c] = 0.0
    for i in range(nb):
        for c in range(nb):
            s = Mb[i, c]
            for j in range(nw):
                s += S * S * mw[j] * Yw[j, i] * Yw[j, c]
            out[i, c] = s
    out[nb, nb] = Mv
    out[nb + 1, nb + 1] = Mr


@njit(cache=True)
def right_hand_side(Kb, Yw, kw, mw, Pst, arm, S, Sd, Sdd, w1, w1dd, q, qd, rhs, R, ctd, e_old):
    """Forces of the equations of motion except the mass terms; R_j per wheel.  ``ctd``: each
    wheel's tire damper over dt, ``e_old`` its spring's shortening at the start of the step."""
    nb = Kb.shape[0]
    nw = Yw.shape[0]
    z = q[nb]
    u = q[nb + 1]
    fz = 0.0
    fu = 0.0
    for i in range(nb):
        s = 0.0
        for c in range(nb):
            s -= Kb[i, c] * q[c]
        rhs[i] = s
    for j in range(nw):
        ya = 0.0
        yad = 0.0
        for c in range(nb):
            ya += Yw[j, c] * q[c]
            yad += Yw[j, c] * qd[c]
        y = S * ya + w1[j]
        spring = kw[j] * (z + arm[j] * u - y)
        if ctd[j] != 0.0:
            spring += ctd[j] * ((z + arm[j] * u - y) - e_old[j])
        Rj = Pst[j] + spring - mw[j] * (2.0 * Sd * yad + Sdd * ya + w1dd[j])
        R[j] = Rj
        fz -= spring
        fu -= arm[j] * spring
        for i in range(nb):
            rhs[i] += S * Yw[j, i] * Rj
    rhs[nb] = fz
    rhs[nb + 1] = fu


@njit(cache=True)
def _advance(q, qd, qdd, r, dt):
    """Velocities and displacements at step r+1 from the second derivatives at r and r+1
    (linear variation within the step, eqs. 2-49 and 2-50)."""
    for i in range(q.shape[1]):
        qd[r + 1, i] = qd[r, i] + 0.5 * dt * (qdd[r, i] + qdd[r + 1, i])
        q[r + 1, i] = q[r, i] + dt * qd[r, i] + dt * dt / 3.0 * qdd[r, i] + dt * dt / 6.0 * qdd[r + 1, i]


@njit(cache=True)
def _interacting_forces(Kb, Yw, kw, mw, Pst, arm, S, Sd, Sdd, w1, w1dd, q, qd, qdd, r, P, rhs, R, ctd, e_old):
    """P[r, j] = R_j - m_j S Y_j.a'' at instant r (rhs and R are work arrays)."""
    right_hand_side(Kb, Yw, kw, mw, Pst, arm, S[r], Sd[r], Sdd[r], w1[r], w1dd[r], q[r], qd[r], rhs, R, ctd, e_old)
    _forces_from_R(Yw, mw, S[r], qdd, r, R, P)


@njit(cache=True)
def _forces_from_R(Yw, mw, Sr, qdd, r, R, P):
    nb = Yw.shape[1]
    for j in range(Yw.shape[0]):
        ya = 0.0
        for c in range(nb):
            ya += Yw[j, c] * qdd[r, c]
        P[r, j] = R[j] - mw[j] * Sr * ya


@njit(cache=True)
def _tire_dampers_over_dt(cw, dt):
    """Each wheel's tire damper over dt (N/m), and whether any wheel has one (the springs'
    shortenings are kept step by step only then)."""
    ctd = np.empty(cw.shape[0])
    damped = False
    for j in range(cw.shape[0]):
        ctd[j] = cw[j] / dt
        if ctd[j] != 0.0:
            damped = True
    return ctd, damped


@njit(cache=True)
def _shortenings(Yw, arm, S, w1, q, out):
    """Each tire spring's shortening z + arm_j u - (S Y_j.a + w1_j) at one instant."""
    nb = Yw.shape[1]
    for j in range(Yw.shape[0]):
        ya = 0.0
        for c in range(nb):
            ya += Yw[j, c] * q[c]
        out[j] = q[nb] + arm[j] * q[nb + 1] - (S * ya + w1[j])


@njit(cache=True)
def _initial_state(
    Mb, Kb, Yw, kw, mw, Pst, arm, Mv, Mr, S, Sd, Sdd, w1, w1dd, q, qd, qdd, P, A, piv, rhs, R, new, ctd, e_old
):
    """Second derivatives and interacting forces at t = 0 from the equations of motion
    (A, piv, rhs, R, new are work arrays; the dampers carry no force at t = 0: e_old is
    filled with the shortenings at t = 0)."""
    _shortenings(Yw, arm, S[0], w1[0], q[0], e_old)
    mass_matrix(Mb, Yw, mw, Mv, Mr, S[0], A)
    lu_factor(A, piv)
    right_hand_side(Kb, Yw, kw, mw, Pst, arm, S[0], Sd[0], Sdd[0], w1[0], w1dd[0], q[0], qd[0], rhs, R, ctd, e_old)
    lu_solve(A, piv, rhs, new)
    for i in range(new.shape[0]):
        qdd[0, i] = new[i]
    _forces_from_R(Yw, mw, S[0], qdd, 0, R, P)


@njit(cache=True)
def integrate_plate(system, path, stepping, out):
    """Integrate the crossing step by step (report sec. 2.2.3, steps 1-5).

    Parameters
    ----------
    system : System
    path : Path
    stepping : Stepping
        dt, and the iteration's control: relative tolerance, absolute floor, most iterations.
    out : Histories
        q, qd with the initial state in row 0; filled.

    Returns
    -------
    int
        0 when every step converged, else the index (>= 1) of the failing step.
    """
    Mb, Kb, Yw, kw, mw, Pst, arm, Mv, Mr, cw = system
    S, Sd, Sdd, w1, w1dd = path
    dt, tol, atol, max_iter = stepping
    q, qd, qdd, P, iters = out
    nb = Mb.shape[0]
    nw = Yw.shape[0]
    nq = nb + 2
    n = S.shape[0] - 1
    A = np.empty((nq, nq))
    piv = np.zeros(nq, dtype=np.int64)
    rhs = np.empty(nq)
    R = np.empty(nw)
    new = np.empty(nq)
    ctd, damped = _tire_dampers_over_dt(cw, dt)
    e_old = np.empty(nw)
    _initial_state(
        Mb, Kb, Yw, kw, mw, Pst, arm, Mv, Mr, S, Sd, Sdd, w1, w1dd, q, qd, qdd, P, A, piv, rhs, R, new, ctd, e_old
    )
    iters[0] = 0
    for r in range(n):
        mass_matrix(Mb, Yw, mw, Mv, Mr, S[r + 1], A)
        lu_factor(A, piv)
        # step 1: assume the second derivatives unchanged
        for i in range(nq):
            qdd[r + 1, i] = qdd[r, i]
        converged = False
        it = 0
        while it < max_iter:
            it += 1
            # steps 1/3: velocities and displacements from eqs. 2-49, 2-50
            _advance(q, qd, qdd, r, dt)
            # steps 2/4: improved second derivatives
            right_hand_side(
                Kb,
                Yw,
                kw,
                mw,
                Pst,
                arm,
                S[r + 1],
                Sd[r + 1],
                Sdd[r + 1],
                w1[r + 1],
                w1dd[r + 1],
                q[r + 1],
                qd[r + 1],
                rhs,
                R,
                ctd,
                e_old,
            )
            lu_solve(A, piv, rhs, new)
            # step 5: compare
            dmax = 0.0
            amax = 0.0
            for i in range(nq):
                d = abs(new[i] - qdd[r + 1, i])
                if d > dmax:
                    dmax = d
                if abs(new[i]) > amax:
                    amax = abs(new[i])
                qdd[r + 1, i] = new[i]
            if not np.isfinite(dmax):
                break
            if dmax <= tol * amax or dmax <= atol:
                converged = True
                break
        # final state consistent with the accepted second derivatives
        _advance(q, qd, qdd, r, dt)
        _interacting_forces(Kb, Yw, kw, mw, Pst, arm, S, Sd, Sdd, w1, w1dd, q, qd, qdd, r + 1, P, rhs, R, ctd, e_old)
        if damped:
            _shortenings(Yw, arm, S[r + 1], w1[r + 1], q[r + 1], e_old)
        iters[r + 1] = it
        if not converged:
            return r + 1
    return 0


@njit(cache=True)
def integrate_plate_direct(system, path, stepping, out):
    """Integrate the crossing with each step's equations solved directly (no iteration).

    The same equations and step as :func:`integrate_plate`.  The right-hand side is
    affine in the coordinates and velocities at the end of the step,
    rhs = f - Kt q - Ct q' (Kt, Ct and f depend on S, S', S'' and the surface there), and
    linear acceleration gives q = qb + dt^2/6 q'', q' = vb + dt/2 q'' (qb, vb from the
    start of the step), so q'' solves (M + dt^2/6 Kt + dt/2 Ct) q'' = f - Kt qb - Ct vb:
    one LU per step.  Inputs and outputs as :func:`integrate_plate` (``iters`` = 1; of
    ``stepping`` only dt is used).  Returns 0, or the index of a step whose matrix is singular.
    """
    Mb, Kb, Yw, kw, mw, Pst, arm, Mv, Mr, cw = system
    S, Sd, Sdd, w1, w1dd = path
    dt = stepping.dt
    q, qd, qdd, P, iters = out
    nb = Mb.shape[0]
    nw = Yw.shape[0]
    nq = nb + 2
    n = S.shape[0] - 1
    beta = dt * dt / 6.0
    hdt = 0.5 * dt
    qb = np.empty(nq)
    vb = np.empty(nq)
    A = np.empty((nq, nq))
    Kt = np.empty((nq, nq))
    Ct = np.empty((nq, nq))
    f = np.empty(nq)
    b = np.empty(nq)
    piv = np.zeros(nq, dtype=np.int64)
    rhs = np.empty(nq)
    R = np.empty(nw)
    new = np.empty(nq)
    ctd, damped = _tire_dampers_over_dt(cw, dt)
    e_old = np.empty(nw)
    _initial_state(
        Mb, Kb, Yw, kw, mw, Pst, arm, Mv, Mr, S, Sd, Sdd, w1, w1dd, q, qd, qdd, P, A, piv, rhs, R, new, ctd, e_old
    )
    iters[0] = 0
    for r in range(n):
        s1 = S[r + 1]
        sd1 = Sd[r + 1]
        sdd1 = Sdd[r + 1]
        # Kt, Ct, f of rhs = f - Kt q - Ct q' at t_{r+1}
        for i in range(nq):
            f[i] = 0.0
            for c in range(nq):
                Kt[i, c] = 0.0
                Ct[i, c] = 0.0
        for i in range(nb):
            for c in range(nb):
                Kt[i, c] = Kb[i, c]
        for j in range(nw):
            kj = kw[j]
            hj = 0.0
            if ctd[j] != 0.0:  # the damper: (k + c/dt) e - (c/dt) e_old
                kj = kw[j] + ctd[j]
                hj = ctd[j] * e_old[j]
            cz = s1 * (kj * s1 + mw[j] * sdd1)  # bridge-bridge stiffness weight
            cv = s1 * 2.0 * mw[j] * sd1  # bridge-bridge damping weight
            fj = s1 * (Pst[j] - kj * w1[r + 1, j] - mw[j] * w1dd[r + 1, j])
            if ctd[j] != 0.0:
                fj -= s1 * hj
            for i in range(nb):
                yi = Yw[j, i]
                for c in range(nb):
                    Kt[i, c] += cz * yi * Yw[j, c]
                    Ct[i, c] += cv * yi * Yw[j, c]
                Kt[i, nb] -= s1 * yi * kj
                Kt[i, nb + 1] -= s1 * yi * kj * arm[j]
                Kt[nb, i] -= s1 * kj * yi
                Kt[nb + 1, i] -= s1 * kj * arm[j] * yi
                f[i] += yi * fj
            Kt[nb, nb] += kj
            Kt[nb, nb + 1] += kj * arm[j]
            Kt[nb + 1, nb] += kj * arm[j]
            Kt[nb + 1, nb + 1] += kj * arm[j] * arm[j]
            f[nb] += kj * w1[r + 1, j]
            f[nb + 1] += kj * arm[j] * w1[r + 1, j]
            if ctd[j] != 0.0:
                f[nb] += hj
                f[nb + 1] += arm[j] * hj
        # the matrix and right-hand side of the step
        mass_matrix(Mb, Yw, mw, Mv, Mr, s1, A)
        for c in range(nq):
            qb[c] = q[r, c] + dt * qd[r, c] + 2.0 * beta * qdd[r, c]
            vb[c] = qd[r, c] + hdt * qdd[r, c]
        for i in range(nq):
            acc = f[i]
            for c in range(nq):
                acc -= Kt[i, c] * qb[c] + Ct[i, c] * vb[c]
                A[i, c] += beta * Kt[i, c] + hdt * Ct[i, c]
            b[i] = acc
        if not lu_factor(A, piv):
            return r + 1
        lu_solve(A, piv, b, new)
        for i in range(nq):
            qdd[r + 1, i] = new[i]
        # the state at t_{r+1} and the interacting forces
        _advance(q, qd, qdd, r, dt)
        _interacting_forces(Kb, Yw, kw, mw, Pst, arm, S, Sd, Sdd, w1, w1dd, q, qd, qdd, r + 1, P, rhs, R, ctd, e_old)
        if damped:
            _shortenings(Yw, arm, S[r + 1], w1[r + 1], q[r + 1], e_old)
        iters[r + 1] = 1
    return 0
