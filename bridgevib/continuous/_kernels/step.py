"""Step-by-step integration of the continuous bridge-vehicle system (report 2.3.2).

Linear acceleration within a step (eqs. 2-79, 2-80); at each step the equations of motion
are satisfied at t_{s+1} by the iteration of steps 1-5: start from the accelerations of
t_s, sweep the nodes one at a time (eq. 2-61, latest values), then the axles one at a time
(interacting force from the friction law, eq. 2-73), until no acceleration changes by more
than the tolerance.

Units SI; deflections y, z positive downward; forces P positive pressing on the bridge.

The entry kernels take their arrays grouped by concept, as the typed named tuples below
(Numba compiles them as records): the step settings, the bridge (nodal or modal), the
coupling of the axles to the bridge at every step, the axles, the state at t = 0, and the
histories the kernel fills.  Shapes: n bridge coordinates (free nodes or modes), na axles,
S = n_steps + 1 instants.
"""

from typing import NamedTuple

import numpy as np
from numba import njit, types
from numba.extending import intrinsic

from ..._kernels.linalg import lu_factor, lu_solve


class Stepping(NamedTuple):
    """The time step dt (s), the tolerance of a step and the most iterations (``"iteration"``)
    or stick/slip trials (``"direct"``) allowed per step."""

    dt: float
    tolerance: float
    max_iterations: int


class NodalBridge(NamedTuple):
    """The lumped beam in nodal coordinates: masses m (n,), dashpots c (n,), stiffness K (n, n)."""

    m: np.ndarray
    c: np.ndarray
    K: np.ndarray


class ModalBridge(NamedTuple):
    """The lumped beam in its mass-normalised modes: omega^2 lam (n,) and the modal damping
    cm (n,) (mass-proportional dashpots: cm_k = 2 zeta omega_1)."""

    lam: np.ndarray
    cm: np.ndarray


class Coupling(NamedTuple):
    """The axles on the bridge at every instant, in the bridge's coordinates (nodal or modal):
    Q (S, n, na) generalised force per unit axle load; H (S, na, n) deflection under each axle
    per unit coordinate; Hpp (S, na, na) per unit axle force (the loaded panel's bending);
    dprof (S, na) road profile under each axle, positive up."""

    Q: np.ndarray
    H: np.ndarray
    Hpp: np.ndarray
    dprof: np.ndarray


class ModalSteps(NamedTuple):
    """What every step of the modal solution needs that the motion does not change
    (:func:`modal_step_matrices`): GQ (S, n, na), Hm (S, na, n), W (S, na, na), dprof (S, na)."""

    GQ: np.ndarray
    Hm: np.ndarray
    W: np.ndarray
    dprof: np.ndarray


class Axles(NamedTuple):
    """The vehicle at its axles: Bv (na, na) = (g/W) A^-1, static loads Pst, tire springs kt,
    suspension springs ks, friction limits Fp (na,); ``rigid``: constant forces, no vehicle;
    the viscous dampers beside the tire springs ct and beside the suspensions cs (na,), N s/m;
    ``damped``: some damper is not 0 (False: the undamped kernels' operations, bit for bit)."""

    Bv: np.ndarray
    Pst: np.ndarray
    kt: np.ndarray
    ks: np.ndarray
    Fp: np.ndarray
    rigid: bool
    ct: np.ndarray
    cs: np.ndarray
    damped: bool


class Start(NamedTuple):
    """The state at t = 0: bridge coordinates q and rates qd (n,); per axle the displacement z,
    rate zd, suspension deformation ds, force P and the tire and suspension's shortening u
    (na,; the dampers' rates over the first step start from it)."""

    q: np.ndarray
    qd: np.ndarray
    z: np.ndarray
    zd: np.ndarray
    ds: np.ndarray
    P: np.ndarray
    u: np.ndarray


class BridgeHistories(NamedTuple):
    """Bridge coordinates, rates and accelerations (S, n), filled by the step kernels."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


class AxleHistories(NamedTuple):
    """Per axle (S, na): displacement Z, rate ZD, acceleration ZDD, force P, suspension
    deformation DS; the iterations (or trials) of every step, iters (S,); and per axle the
    shortening of tire and suspension U (S, na) (0 for constant forces)."""

    Z: np.ndarray
    ZD: np.ndarray
    ZDD: np.ndarray
    P: np.ndarray
    DS: np.ndarray
    iters: np.ndarray
    U: np.ndarray


class StaticCoefficients(NamedTuple):
    """The statics of the crossing: Qall, Gall (S, N+1, na) reactions and moments per unit axle
    load with the nodes held; the free nodes and the supports; J, R (N+1, N+1) nodal moments
    and reactions per unit nodal deflection; Kinv (n, n) the free nodes' flexibility."""

    Qall: np.ndarray
    Gall: np.ndarray
    free: np.ndarray
    supports: np.ndarray
    J: np.ndarray
    R: np.ndarray
    Kinv: np.ndarray


class Statics(NamedTuple):
    """Filled by :func:`crossing_statics`: Yst (S, n) static deflections under Pst; BM, BM_st
    (S, N+1) nodal moments in the order of the results' locations (the free nodes, then the
    supports); Rs, Rs_st (S, n_sup) support reactions."""

    Yst: np.ndarray
    BM: np.ndarray
    BM_st: np.ndarray
    Rs: np.ndarray
    Rs_st: np.ndarray


@njit(cache=True)
def friction_force(u, ds_old, Pst, kt, ks, Fp):
    """Exact stick/slip return map of Fig. 2.14 for one axle.

    Tire spring kt in series with the suspension spring ks, which is held by Coulomb
    friction until |F| reaches Fp.  ``u`` total shortening from static equilibrium,
    ``ds_old`` suspension deformation at the start of the step.  Returns (P, ds_new).
    """
    dP = kt * (u - ds_old)
    F = dP - ks * ds_old
    if abs(F) <= Fp:
        return Pst + dP, ds_old
    sgn = 1.0 if F > 0.0 else -1.0
    ds = (kt * u - sgn * Fp) / (kt + ks)
    return Pst + kt * (u - ds), ds


@njit(cache=True)
def damped_friction_force(u, u_old, ds_old, Pst, kt, ks, Fp, ctd, csd):
    """The return map of :func:`friction_force` with a dashpot beside each spring.

    The tire (spring kt, dashpot ct) in series with the suspension (spring ks, dashpot cs and
    the friction element, in parallel); each dashpot's rate over a step is its elongation's
    change over the step divided by dt (docs/continuous_model.md, "Viscous dampers"):
    ``ctd = ct / dt``, ``csd = cs / dt``.  ``u``, ``u_old`` the shortening at the end and
    start of the step, ``ds_old`` the suspension's deformation at its start.
    Returns (P, ds_new).
    """
    T = kt * (u - ds_old) + ctd * (u - u_old)  # the tire's force if the suspension sticks
    F = T - ks * ds_old
    if abs(F) <= Fp:
        return Pst + T, ds_old
    sgn = 1.0 if F > 0.0 else -1.0
    ktp = kt + ctd
    ht = ctd * (u_old - ds_old)
    ds = (ktp * u - ht + csd * ds_old - sgn * Fp) / (ktp + ks + csd)
    return Pst + ktp * (u - ds) - ht, ds


@njit(cache=True)
def _dampers_over_dt(axles, dt):
    """Each axle's tire and suspension dashpot over dt, ct/dt and cs/dt (N/m; see
    :func:`damped_friction_force`)."""
    na = axles.ct.shape[0]
    ctd = np.empty(na)
    csd = np.empty(na)
    for i in range(na):
        ctd[i] = axles.ct[i] / dt
        csd[i] = axles.cs[i] / dt
    return ctd, csd


@njit(cache=True)
def _initial_axle_state(start, axles, out):
    """Row 0 of the per-axle histories; z''(0) = -Bv (P(0) - Pst) (0 for rigid forces)."""
    z0, zd0, ds0, P0 = start.z, start.zd, start.ds, start.P
    Bv, Pst, rigid_forces = axles.Bv, axles.Pst, axles.rigid
    Z, ZD, ZDD, P, DS, U = out.Z, out.ZD, out.ZDD, out.P, out.DS, out.U
    na = z0.shape[0]
    for i in range(na):
        Z[0, i] = z0[i]
        ZD[0, i] = zd0[i]
        P[0, i] = P0[i]
        DS[0, i] = ds0[i]
        U[0, i] = start.u[i]
    for i in range(na):
        acc = 0.0
        if not rigid_forces:
            for k in range(na):
                acc -= Bv[i, k] * (P0[k] - Pst[k])
        ZDD[0, i] = acc


@njit(cache=True)
def linear_acceleration(q0, qd0, qdd0, qdd1, dt):
    """Velocity and displacement at the end of a step whose acceleration varies linearly
    from qdd0 to qdd1 (eqs. 2-79, 2-80)."""
    return (qd0 + 0.5 * dt * (qdd0 + qdd1), q0 + dt * qd0 + dt * dt * (qdd0 / 3.0 + qdd1 / 6.0))


@njit(cache=True)
def integrate_crossing(stepping, bridge, coupling, axles, start, out, axle_out):
    """Integrate the crossing; fill the histories in place.

    ``stepping`` (:class:`Stepping`), ``bridge`` (:class:`NodalBridge`), ``coupling``
    (:class:`Coupling`, nodal: Q the nodal reactions per unit axle load, H the deflection
    under each axle per unit nodal deflection), ``axles`` (:class:`Axles`; ``rigid``: the
    axles are constant forces P(0), no vehicle dynamics), ``start`` (:class:`Start`), and the
    outputs ``out`` (:class:`BridgeHistories`: Y, V, A) and ``axle_out``
    (:class:`AxleHistories`).  Returns 0 on success or (s + 1) for the step s -> s+1 that
    failed to converge.
    """
    dt, tol, max_iter = stepping.dt, stepping.tolerance, stepping.max_iterations
    m, c, K = bridge.m, bridge.c, bridge.K
    Qf, Hy, Hpp, dprof = coupling.Q, coupling.H, coupling.Hpp, coupling.dprof
    Bv, Pst, kt, ks, Fp, rigid_forces = axles.Bv, axles.Pst, axles.kt, axles.ks, axles.Fp, axles.rigid
    damped = axles.damped
    y0, v0 = start.q, start.qd
    Y, V, A = out.q, out.qd, out.qdd
    Z, ZD, ZDD, P, DS, iters = axle_out.Z, axle_out.ZD, axle_out.ZDD, axle_out.P, axle_out.DS, axle_out.iters
    U = axle_out.U
    S = Qf.shape[0]
    n = m.shape[0]
    na = Pst.shape[0]
    # initial state
    for r in range(n):
        Y[0, r] = y0[r]
        V[0, r] = v0[r]
    _initial_axle_state(start, axles, axle_out)
    for r in range(n):
        f = -c[r] * V[0, r]
        for j in range(n):
            f -= K[r, j] * Y[0, j]
        for i in range(na):
            f += Qf[0, r, i] * P[0, i]
        A[0, r] = f / m[r]
    y = np.empty(n)
    v = np.empty(n)
    a = np.empty(n)
    z = np.empty(na)
    zd = np.empty(na)
    zdd = np.empty(na)
    p = np.empty(na)
    ds = np.empty(na)
    uu = np.zeros(na)
    ctd, csd = _dampers_over_dt(axles, dt)
    for s in range(S - 1):
        t1 = s + 1
        # step 2: predictor with the accelerations of t_s
        for r in range(n):
            a[r] = A[s, r]
            v[r], y[r] = linear_acceleration(Y[s, r], V[s, r], A[s, r], a[r], dt)
        for i in range(na):
            zdd[i] = ZDD[s, i]
            zd[i], z[i] = linear_acceleration(Z[s, i], ZD[s, i], ZDD[s, i], zdd[i], dt)
            p[i] = P[s, i]
            ds[i] = DS[s, i]
        converged = False
        it = 0
        while it < max_iter:
            it += 1
            change = 0.0
            scale = 1e-2  # m/s^2: floor of the relative test, far above round-off
            # step 3: nodes, one at a time, latest values
            for r in range(n):
                f = -c[r] * v[r]
                for j in range(n):
                    f -= K[r, j] * y[j]
                for i in range(na):
                    f += Qf[t1, r, i] * p[i]
                anew = f / m[r]
                d = abs(anew - a[r])
                if d > change:
                    change = d
                if abs(anew) > scale:
                    scale = abs(anew)
                a[r] = anew
                v[r], y[r] = linear_acceleration(Y[s, r], V[s, r], A[s, r], anew, dt)
            # step 4: axles, one at a time
            if not rigid_forces:
                for i in range(na):
                    yP = 0.0
                    for j in range(n):
                        yP += Hy[t1, i, j] * y[j]
                    for k in range(na):
                        yP += Hpp[t1, i, k] * p[k]
                    u = z[i] + dprof[t1, i] - yP
                    uu[i] = u
                    if damped:
                        pi, dsi = damped_friction_force(
                            u, U[s, i], DS[s, i], Pst[i], kt[i], ks[i], Fp[i], ctd[i], csd[i]
                        )
                    else:
                        pi, dsi = friction_force(u, DS[s, i], Pst[i], kt[i], ks[i], Fp[i])
                    p[i] = pi
                    ds[i] = dsi
                    acc = 0.0
                    for k in range(na):
                        acc -= Bv[i, k] * (p[k] - Pst[k])
                    d = abs(acc - zdd[i])
                    if d > change:
                        change = d
                    if abs(acc) > scale:
                        scale = abs(acc)
                    zdd[i] = acc
                    zd[i], z[i] = linear_acceleration(Z[s, i], ZD[s, i], ZDD[s, i], acc, dt)
            # step 5
            if change <= tol * scale:
                converged = True
                break
        iters[t1] = it
        if not converged:
            return s + 1
        for r in range(n):
            Y[t1, r] = y[r]
            V[t1, r] = v[r]
            A[t1, r] = a[r]
        for i in range(na):
            Z[t1, i] = z[i]
            ZD[t1, i] = zd[i]
            ZDD[t1, i] = zdd[i]
            P[t1, i] = p[i]
            DS[t1, i] = ds[i]
            U[t1, i] = uu[i]
    return 0


@njit(cache=True)
def modal_step_matrices(dt, bridge, coupling, Bv, GQ, W):
    """The parts of every step's equations that do not depend on the motion (see
    :func:`integrate_crossing_modal`), for all steps at once; fill GQ and W in place.
    ``bridge``: :class:`ModalBridge`; ``coupling``: :class:`Coupling` in modal coordinates
    (Qm = Phi^T Qf, Hm = Hy Phi).

    GQ[s, k, i] = g_k Qm[s, k, i], g_k = 1 / (1 + cm_k dt/2 + lam_k dt^2/6): the modal
    acceleration at t_s per unit force at axle i.  W[s, i, j] = -(dt^2/6) (Bv + Hm GQ)[i, j]
    - Hpp[s, i, j]: the tire shortening at axle i per unit force at axle j.
    """
    lam, cm = bridge.lam, bridge.cm
    Qm, Hm, Hpp = coupling.Q, coupling.H, coupling.Hpp
    S = Qm.shape[0]
    n = lam.shape[0]
    na = Bv.shape[0]
    beta = dt * dt / 6.0
    g = np.empty(n)
    for k in range(n):
        g[k] = 1.0 / (1.0 + 0.5 * dt * cm[k] + beta * lam[k])
    for s in range(S):
        for k in range(n):
            for i in range(na):
                GQ[s, k, i] = g[k] * Qm[s, k, i]
        for i in range(na):
            for j in range(na):
                acc = Bv[i, j]
                for k in range(n):
                    acc += Hm[s, i, k] * GQ[s, k, j]
                W[s, i, j] = -beta * acc - Hpp[s, i, j]


@njit(cache=True)
def integrate_crossing_modal(stepping, bridge, steps, axles, start, out, axle_out):
    """Integrate the crossing with each step's equations solved directly; fill in place.

    The same equations as :func:`integrate_crossing` (linear acceleration, eqs. 2-79 and
    2-80; every equation of motion satisfied at t_{s+1}; the friction law of Fig. 2.14),
    solved without the node-by-node iteration.  The bridge is linear with mass-proportional
    dashpots, so in its mass-normalised modes q (y = Phi q) the equations decouple:

        q''_k + cm_k q'_k + lam_k q_k = sum_i Qm[k, i] P_i.

    Linear acceleration makes q''(t_{s+1}) = ab + GQ P (ab from the state at t_s alone),
    and the vehicle z''(t_{s+1}) = -Bv (P - Pst); the tire shortening at every axle is
    then affine in the axle forces, u = ub + W P (GQ, W from :func:`modal_step_matrices`).
    Each axle's force is piecewise linear in u (stick: P = Pst + kt (u - ds_old); slip:
    P = Pst + kt ks / (kt + ks) u +- kt F' / (kt + ks)), so the step is a small linear
    system for P per stick/slip pattern.  Start from the pattern of the previous step,
    solve, re-read the pattern from the exact return map at the new u, and repeat until
    the forces agree with the return map to ``tol`` x max(Pst) (each trial counts as an
    iteration).

    ``stepping`` (:class:`Stepping`), ``bridge`` (:class:`ModalBridge`), ``steps``
    (:class:`ModalSteps`), ``axles``, ``start`` (modal q, qd) as in
    :func:`integrate_crossing`.  Outputs are modal, ``out`` (:class:`BridgeHistories`: Q, QD,
    QDD), and per axle, ``axle_out``.  Returns 0 on success or (s + 1) for the step s -> s+1
    whose stick/slip pattern did not settle.
    """
    dt, tol, max_iter = stepping.dt, stepping.tolerance, stepping.max_iterations
    lam, cm = bridge.lam, bridge.cm
    GQ, Hm, W, dprof = steps.GQ, steps.Hm, steps.W, steps.dprof
    Bv, Pst, kt, ks, Fp, rigid_forces = axles.Bv, axles.Pst, axles.kt, axles.ks, axles.Fp, axles.rigid
    q0, qd0, P0 = start.q, start.qd, start.P
    Q, QD, QDD = out.q, out.qd, out.qdd
    Z, ZD, ZDD, P, DS, iters = axle_out.Z, axle_out.ZD, axle_out.ZDD, axle_out.P, axle_out.DS, axle_out.iters
    U = axle_out.U
    damped = axles.damped
    S = GQ.shape[0]
    n = lam.shape[0]
    na = Pst.shape[0]
    beta = dt * dt / 6.0
    pg = np.empty(n)  # -g_k: modal acceleration per unit of the predicted forces
    for k in range(n):
        pg[k] = -1.0 / (1.0 + 0.5 * dt * cm[k] + beta * lam[k])
    c_stick = np.empty(na)
    c_slip = np.empty(na)
    e_slip = np.empty(na)
    BvPst = np.zeros(na)
    for i in range(na):
        c_stick[i] = kt[i]
        c_slip[i] = kt[i] * ks[i] / (kt[i] + ks[i])
        e_slip[i] = kt[i] * Fp[i] / (kt[i] + ks[i]) if Fp[i] < np.inf else 0.0
        for k in range(na):
            BvPst[i] += Bv[i, k] * Pst[k]
    # with dampers (damped_friction_force): ct/dt, cs/dt, kt + ct/dt, kt + ct/dt + ks + cs/dt, and
    # the slope of the force against u while the suspension slips
    ctd, csd = _dampers_over_dt(axles, dt)
    ktp = np.empty(na)
    kall = np.empty(na)
    c_slip_d = np.empty(na)
    for i in range(na):
        ktp[i] = kt[i] + ctd[i]
        kall[i] = ktp[i] + ks[i] + csd[i]
        c_slip_d[i] = ktp[i] * (ks[i] + csd[i]) / kall[i]
    pmax = 0.0
    for i in range(na):
        pmax = max(pmax, abs(Pst[i]))
    ptol = tol * max(pmax, 1.0)
    # initial state
    for k in range(n):
        Q[0, k] = q0[k]
        QD[0, k] = qd0[k]
    _initial_axle_state(start, axles, axle_out)
    # q''(0) = Qm(0) P - cm q' - lam q, with Qm = GQ / g
    for k in range(n):
        f = -cm[k] * QD[0, k] - lam[k] * Q[0, k]
        for i in range(na):
            f -= GQ[0, k, i] / pg[k] * P[0, i]
        QDD[0, k] = f
    qb = np.empty(n)
    vb = np.empty(n)
    ab = np.empty(n)
    zb = np.empty(na)
    ub = np.empty(na)
    p = np.empty(na)
    ds = np.empty(na)
    uu = np.zeros(na)
    ce = np.empty(na)
    ee = np.empty(na)
    Amat = np.empty((na, na))
    rhs = np.empty(na)
    piv = np.zeros(na, dtype=np.int64)
    state = np.zeros(na, dtype=np.int64)  # 0 stick, +1 / -1 slip in that sense
    for s in range(S - 1):
        t1 = s + 1
        # the part of the new state that does not depend on the new forces
        for k in range(n):
            qb[k] = Q[s, k] + dt * QD[s, k] + 2.0 * beta * QDD[s, k]
            vb[k] = QD[s, k] + 0.5 * dt * QDD[s, k]
            ab[k] = (cm[k] * vb[k] + lam[k] * qb[k]) * pg[k]
        for i in range(na):
            zb[i] = Z[s, i] + dt * ZD[s, i] + 2.0 * beta * ZDD[s, i]
        it = 1
        if rigid_forces:
            for i in range(na):
                p[i] = P0[i]
                ds[i] = DS[s, i]
        else:
            for i in range(na):
                acc = zb[i] + beta * BvPst[i] + dprof[t1, i]
                for k in range(n):
                    acc -= Hm[t1, i, k] * (qb[k] + beta * ab[k])
                ub[i] = acc
            settled = False
            it = 0
            while it < max_iter:
                it += 1
                for i in range(na):
                    if damped:
                        dso = DS[s, i]
                        uo = U[s, i]
                        if state[i] == 0:
                            ce[i] = ktp[i]
                            ee[i] = Pst[i] - kt[i] * dso - ctd[i] * uo
                        else:
                            ht = ctd[i] * (uo - dso)
                            ce[i] = c_slip_d[i]
                            ee[i] = (
                                Pst[i] - (ht * (ks[i] + csd[i]) + ktp[i] * (csd[i] * dso - state[i] * Fp[i])) / kall[i]
                            )
                    elif state[i] == 0:
                        ce[i] = c_stick[i]
                        ee[i] = Pst[i] - c_stick[i] * DS[s, i]
                    else:
                        ce[i] = c_slip[i]
                        ee[i] = Pst[i] + state[i] * e_slip[i]
                for i in range(na):
                    for j in range(na):
                        Amat[i, j] = -ce[i] * W[t1, i, j]
                    Amat[i, i] += 1.0
                    rhs[i] = ce[i] * ub[i] + ee[i]
                if not lu_factor(Amat, piv):
                    break
                lu_solve(Amat, piv, rhs, p)
                settled = True
                for i in range(na):
                    u = ub[i]
                    for j in range(na):
                        u += W[t1, i, j] * p[j]
                    uu[i] = u
                    dso = DS[s, i]
                    if damped:  # the exact return map with the dampers (damped_friction_force)
                        uo = U[s, i]
                        T = kt[i] * (u - dso) + ctd[i] * (u - uo)
                        F = T - ks[i] * dso
                        if abs(F) <= Fp[i]:
                            state[i] = 0
                            pt = Pst[i] + T
                            ds[i] = dso
                        else:
                            state[i] = 1 if F > 0.0 else -1
                            ht = ctd[i] * (uo - dso)
                            ds[i] = (ktp[i] * u - ht + csd[i] * dso - state[i] * Fp[i]) / kall[i]
                            pt = Pst[i] + ktp[i] * (u - ds[i]) - ht
                        if abs(pt - p[i]) > ptol:
                            settled = False
                        continue
                    # the exact return map (friction_force) at this u
                    F = kt[i] * (u - dso) - ks[i] * dso
                    if abs(F) <= Fp[i]:
                        state[i] = 0
                        pt = Pst[i] + kt[i] * (u - dso)
                        ds[i] = dso
                    else:
                        state[i] = 1 if F > 0.0 else -1
                        pt = Pst[i] + c_slip[i] * u + state[i] * e_slip[i]
                        ds[i] = u - (pt - Pst[i]) / kt[i]
                    if abs(pt - p[i]) > ptol:
                        settled = False
                if settled:
                    break
            if not settled:
                iters[t1] = it
                return s + 1
        iters[t1] = it
        # the new state
        for k in range(n):
            f = ab[k]
            for i in range(na):
                f += GQ[t1, k, i] * p[i]
            QDD[t1, k] = f
            Q[t1, k] = qb[k] + beta * f
            QD[t1, k] = vb[k] + 0.5 * dt * f
        for i in range(na):
            a1 = 0.0
            if not rigid_forces:
                for j in range(na):
                    a1 -= Bv[i, j] * (p[j] - Pst[j])
            ZDD[t1, i] = a1
            Z[t1, i] = zb[i] + beta * a1
            ZD[t1, i] = ZD[s, i] + 0.5 * dt * (ZDD[s, i] + a1)
            P[t1, i] = p[i]
            DS[t1, i] = ds[i]
            U[t1, i] = uu[i]
    return 0


@intrinsic
def _fma(typingctx, a, b, c):
    """a * b + c rounded once (IEEE 754 fusedMultiplyAdd, LLVM's ``llvm.fma.f64``): exact on
    every machine, a processor's FMA instruction where it has one, else the C library's fma."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return sig, codegen


@njit(cache=True)
def modal_to_nodal(q, Phi, out):
    """out[s, j] = sum_k Phi[j, k] q[s, k]: the nodal values of modal coordinates, in place.

    Each entry's sum starts from 0.0 and adds the terms k = 0, 1, ... one fused multiply-add
    at a time (:func:`_fma`, one rounding per term): the order of OpenBLAS's double-precision
    product kernels with FMA, so that on such a machine the numbers are NumPy's ``q @ Phi.T``
    bit for bit (and on every machine the same).  Two instants and four nodes side by side,
    eight independent chains.  q (S, m); Phi (n, m) the mode shapes at the nodes; out (S, n).
    """
    S, m = q.shape
    n = Phi.shape[0]
    s = 0
    while s + 2 <= S:
        j = 0
        while j + 4 <= n:
            a0 = 0.0
            a1 = 0.0
            a2 = 0.0
            a3 = 0.0
            b0 = 0.0
            b1 = 0.0
            b2 = 0.0
            b3 = 0.0
            for k in range(m):
                x = q[s, k]
                z = q[s + 1, k]
                c0 = Phi[j, k]
                c1 = Phi[j + 1, k]
                c2 = Phi[j + 2, k]
                c3 = Phi[j + 3, k]
                a0 = _fma(x, c0, a0)
                a1 = _fma(x, c1, a1)
                a2 = _fma(x, c2, a2)
                a3 = _fma(x, c3, a3)
                b0 = _fma(z, c0, b0)
                b1 = _fma(z, c1, b1)
                b2 = _fma(z, c2, b2)
                b3 = _fma(z, c3, b3)
            out[s, j] = a0
            out[s, j + 1] = a1
            out[s, j + 2] = a2
            out[s, j + 3] = a3
            out[s + 1, j] = b0
            out[s + 1, j + 1] = b1
            out[s + 1, j + 2] = b2
            out[s + 1, j + 3] = b3
            j += 4
        while j < n:
            a0 = 0.0
            b0 = 0.0
            for k in range(m):
                a0 = _fma(q[s, k], Phi[j, k], a0)
                b0 = _fma(q[s + 1, k], Phi[j, k], b0)
            out[s, j] = a0
            out[s + 1, j] = b0
            j += 1
        s += 2
    while s < S:
        for j in range(n):
            v = 0.0
            for k in range(m):
                v = _fma(q[s, k], Phi[j, k], v)
            out[s, j] = v
        s += 1


@njit(cache=True)
def _instant_sums(A, P, C, Y, rows, out):
    """out[s, k] = sum_i A[s, rows[k], i] P[s, i] + sum_a C[k, a] Y[s, a], in place.

    Each entry's sum starts from 0.0 and adds the terms in that order (i, then a, each
    ascending), one addition at a time.  Four instants run side by side, so that their four
    sums are independent chains (the step loop's statics, written one instant at a time,
    waited on each addition); every entry's sum is the same as one instant at a time, bit for
    bit.  A (S, N+1, na); P (S, na); C (len(rows), n); Y (S, n); out (S, len(rows)).
    """
    S = A.shape[0]
    na = A.shape[2]
    n = Y.shape[1]
    nr = rows.shape[0]
    s = 0
    while s + 4 <= S:
        for k in range(nr):
            r = rows[k]
            v0 = 0.0
            v1 = 0.0
            v2 = 0.0
            v3 = 0.0
            for i in range(na):
                v0 += A[s, r, i] * P[s, i]
                v1 += A[s + 1, r, i] * P[s + 1, i]
                v2 += A[s + 2, r, i] * P[s + 2, i]
                v3 += A[s + 3, r, i] * P[s + 3, i]
            for a in range(n):
                c = C[k, a]
                v0 += c * Y[s, a]
                v1 += c * Y[s + 1, a]
                v2 += c * Y[s + 2, a]
                v3 += c * Y[s + 3, a]
            out[s, k] = v0
            out[s + 1, k] = v1
            out[s + 2, k] = v2
            out[s + 3, k] = v3
        s += 4
    while s < S:
        for k in range(nr):
            r = rows[k]
            v = 0.0
            for i in range(na):
                v += A[s, r, i] * P[s, i]
            for a in range(n):
                v += C[k, a] * Y[s, a]
            out[s, k] = v
        s += 1


@njit(cache=True)
def _instant_sums_pair(A, P, Pst, C, Y, Yst, rows, out, out_st):
    """:func:`_instant_sums` of (A, P, C, Y) into ``out`` and of (A, Pst at every instant, C,
    Yst) into ``out_st`` together, in place: each coefficient of A and C read once for both.

    Each entry's sum is the one :func:`_instant_sums` forms (from 0.0, the terms in the same
    order), bit for bit; four instants side by side, eight independent chains.  Pst (na,) the
    static axle loads; Yst (S, n) the static deflections; out, out_st (S, len(rows)).
    """
    S = A.shape[0]
    na = A.shape[2]
    n = Y.shape[1]
    nr = rows.shape[0]
    s = 0
    while s + 4 <= S:
        for k in range(nr):
            r = rows[k]
            v0 = 0.0
            v1 = 0.0
            v2 = 0.0
            v3 = 0.0
            w0 = 0.0
            w1 = 0.0
            w2 = 0.0
            w3 = 0.0
            for i in range(na):
                p = Pst[i]
                a0 = A[s, r, i]
                a1 = A[s + 1, r, i]
                a2 = A[s + 2, r, i]
                a3 = A[s + 3, r, i]
                v0 += a0 * P[s, i]
                v1 += a1 * P[s + 1, i]
                v2 += a2 * P[s + 2, i]
                v3 += a3 * P[s + 3, i]
                w0 += a0 * p
                w1 += a1 * p
                w2 += a2 * p
                w3 += a3 * p
            for a in range(n):
                c = C[k, a]
                v0 += c * Y[s, a]
                v1 += c * Y[s + 1, a]
                v2 += c * Y[s + 2, a]
                v3 += c * Y[s + 3, a]
                w0 += c * Yst[s, a]
                w1 += c * Yst[s + 1, a]
                w2 += c * Yst[s + 2, a]
                w3 += c * Yst[s + 3, a]
            out[s, k] = v0
            out[s + 1, k] = v1
            out[s + 2, k] = v2
            out[s + 3, k] = v3
            out_st[s, k] = w0
            out_st[s + 1, k] = w1
            out_st[s + 2, k] = w2
            out_st[s + 3, k] = w3
        s += 4
    while s < S:
        for k in range(nr):
            r = rows[k]
            v = 0.0
            w = 0.0
            for i in range(na):
                v += A[s, r, i] * P[s, i]
                w += A[s, r, i] * Pst[i]
            for a in range(n):
                v += C[k, a] * Y[s, a]
                w += C[k, a] * Yst[s, a]
            out[s, k] = v
            out_st[s, k] = w
        s += 1


@njit(cache=True)
def crossing_statics(coeffs, Y, P, Pst, out, with_static=True):
    """Moments and reactions by statics at every instant, and the static response; in place.

    Qall, Gall (S, N+1, na): reactions and moments per unit axle load with the nodes held;
    J, R (N+1, N+1): nodal moments and reactions per unit nodal deflection; Kinv (n, n)
    the inverse of the free nodes' stiffness; Y (S, n) deflections of the free nodes;
    P (S, na) axle forces.  Outputs: Yst (S, n) static deflections under Pst; BM, BM_st
    (S, N+1) nodal moments, in the order of the results' locations: column k the moment at
    node order[k], order = (free, then supports); Rs, Rs_st (S, n_sup) support reactions.
    ``with_static`` False: Yst, BM_st and Rs_st are left as they are (they depend on the
    axle positions and Pst alone, so a caller that has them computes only BM and Rs; each
    output's sums are the same either way, bit for bit).

    ``coeffs``: :class:`StaticCoefficients`; ``out``: :class:`Statics`.  Every sum starts from
    0.0 and adds its terms in a fixed order (:func:`_instant_sums`; with ``with_static``,
    :func:`_instant_sums_pair` forms each moment and reaction with its static counterpart): a moment
    BM[s, k] = sum_i Gall[s, r, i] P[s, i] + sum_a J[r, free[a]] Y[s, a] with r = order[k], a reaction
    Rs[s, q] = sum_i Qall[s, sup[q], i] P[s, i] + sum_a R[sup[q], free[a]] Y[s, a], and a
    static deflection Yst[s, a] = sum_b Kinv[a, b] (sum_i Qall[s, free[b], i] Pst[i]).
    """
    Qall, Gall, free, sup = coeffs.Qall, coeffs.Gall, coeffs.free, coeffs.supports
    J, R, Kinv = coeffs.J, coeffs.R, coeffs.Kinv
    S = Qall.shape[0]
    N1 = Qall.shape[1]
    na = Qall.shape[2]
    n = free.shape[0]
    nsup = sup.shape[0]
    order = np.empty(N1, np.int64)  # the nodes in the order of the moments' columns
    # (element by element: a slice assignment's shape check compiles Numba's string formatting,
    # some 4 s of a cold start)
    for a in range(n):
        order[a] = free[a]
    for q in range(nsup):
        order[n + q] = sup[q]
    Jf = np.empty((N1, n))  # Jf[k, a] = J[order[k], free[a]]
    Rf = np.empty((nsup, n))  # Rf[q, a] = R[sup[q], free[a]]
    for a in range(n):
        for k in range(N1):
            Jf[k, a] = J[order[k], free[a]]
        for q in range(nsup):
            Rf[q, a] = R[sup[q], free[a]]
    nodes = order
    if not with_static:
        _instant_sums(Gall, P, Jf, Y, nodes, out.BM)
        _instant_sums(Qall, P, Rf, Y, sup, out.Rs)
        return
    Pst_s = np.empty((S, na))  # the static axle loads at every instant
    for s in range(S):
        for i in range(na):
            Pst_s[s, i] = Pst[i]
    # the nodal forces f[s, b] = sum_i Qall[s, free[b], i] Pst[i], then Yst[s] = Kinv f[s]: each
    # sum as _instant_sums forms it, with no deflection terms for f and no load terms for Yst
    f = np.empty((S, n))
    _instant_sums(Qall, Pst_s, np.empty((n, 0)), np.empty((S, 0)), free, f)
    _instant_sums(np.empty((S, n, 0)), np.empty((S, 0)), Kinv, f, np.arange(n), out.Yst)
    # then each moment and reaction with its static counterpart, from one reading of Gall, Qall
    _instant_sums_pair(Gall, P, Pst, Jf, Y, out.Yst, nodes, out.BM, out.BM_st)
    _instant_sums_pair(Qall, P, Pst, Rf, Y, out.Yst, sup, out.Rs, out.Rs_st)
