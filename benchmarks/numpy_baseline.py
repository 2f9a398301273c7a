"""The continuous engine's crossing written the obvious way in plain NumPy: the baseline of
``bridgevib bench``.

The same model and method as the Numba kernels (report section 2.3; linear acceleration,
eqs. 2-79 and 2-80; every equation of motion satisfied at the end of each step; the
stick/slip friction law of Fig. 2.14), from the same prepared arrays
(:func:`bridgevib.continuous.prepare_crossing` with ``basis="nodal"``), but in nodal coordinates and with a
Python loop over the steps: at each step the bridge's accelerations and the axle forces
are solved together as one (n + n_a) linear system with ``numpy.linalg.solve``, for the
axles' stick/slip pattern of the previous step, and the pattern is re-read from the return
map until it holds.  No modes, no precomputed step matrices, no compiled code.

It is also an independent check of the kernels: ``tests/test_benchmarks.py`` compares its
histories with the engine's.
"""

from __future__ import annotations

import numpy as np


def crossing(arrays: dict, tol: float = 1e-10, max_trials: int = 50) -> dict:
    """Integrate one crossing.

    Parameters
    ----------
    arrays : dict
        From ``cases.prepared_arrays(d)`` (``prepare_crossing(..., basis="nodal")``, SI units):
        dt (s), m (kg), c (N s/m), K (N/m), Bv (1/kg), Pst, kt, ks, Fp (N, N/m),
        Qf (S, n, na), Hy (S, na, n), Hpp (S, na, na) (m/N), dprof (S, na) (m), the
        initial state and ``rigid_forces``.
    tol : float
        The forces must agree with the friction law to ``tol`` x max P_st.
    max_trials : int
        Stick/slip patterns tried per step before giving up.

    Returns
    -------
    dict
        ``y`` (S, n) deflections (m), ``a`` (S, n) accelerations (m/s^2), ``P`` (S, na)
        interacting forces (N).
    """
    dt = arrays["dt"]
    m, c, K, Bv = arrays["m"], arrays["c"], arrays["K"], arrays["Bv"]
    Pst, kt, ks, Fp = arrays["Pst"], arrays["kt"], arrays["ks"], arrays["Fp"]
    Qf, Hy, Hpp, d = arrays["Qf"], arrays["Hy"], arrays["Hpp"], arrays["dprof"]
    rigid = arrays["rigid_forces"]
    S, n, na = Qf.shape
    beta = dt * dt / 6.0
    y = np.zeros((S, n))
    v = np.zeros((S, n))
    a = np.zeros((S, n))
    z = np.zeros((S, na))
    zd = np.zeros((S, na))
    zdd = np.zeros((S, na))
    P = np.zeros((S, na))
    ds = np.zeros((S, na))
    y[0], v[0], z[0], zd[0], ds[0], P[0] = (
        arrays["y0"],
        arrays["v0"],
        arrays["z0"],
        arrays["zd0"],
        arrays["ds0"],
        arrays["P0"],
    )
    a[0] = (Qf[0] @ P[0] - c * v[0] - K @ y[0]) / m
    zdd[0] = 0.0 if rigid else -Bv @ (P[0] - Pst)
    E = np.diag(m + 0.5 * dt * c) + beta * K  # the bridge's step matrix
    kts = kt * ks / (kt + ks)
    slip_offset = np.where(np.isfinite(Fp), kt * np.where(np.isfinite(Fp), Fp, 0.0) / (kt + ks), 0.0)
    state = np.zeros(na)  # 0 stick, +1 / -1 slip
    ptol = tol * max(np.abs(Pst).max(), 1.0)
    for s in range(S - 1):
        yb = y[s] + dt * v[s] + dt * dt / 3.0 * a[s]
        vb = v[s] + 0.5 * dt * a[s]
        zb = z[s] + dt * zd[s] + dt * dt / 3.0 * zdd[s]
        rhs_bridge = -c * vb - K @ yb
        if rigid:
            p = P[0]
            anew = np.linalg.solve(E, rhs_bridge + Qf[s + 1] @ p)
            dsn = ds[s]
        else:
            for _ in range(max_trials):
                cc = np.where(state == 0, kt, kts)
                ee = np.where(state == 0, Pst - kt * ds[s], Pst + state * slip_offset)
                A = np.zeros((n + na, n + na))
                A[:n, :n] = E
                A[:n, n:] = -Qf[s + 1]
                A[n:, :n] = cc[:, None] * beta * Hy[s + 1]
                A[n:, n:] = np.eye(na) + cc[:, None] * (beta * Bv + Hpp[s + 1])
                b = np.concatenate([rhs_bridge, ee + cc * (zb + beta * Bv @ Pst + d[s + 1] - Hy[s + 1] @ yb)])
                x = np.linalg.solve(A, b)
                anew, p = x[:n], x[n:]
                u = zb + beta * (-Bv @ (p - Pst)) + d[s + 1] - Hy[s + 1] @ (yb + beta * anew) - Hpp[s + 1] @ p
                F = kt * (u - ds[s]) - ks * ds[s]
                stick = np.abs(F) <= Fp
                sgn = np.sign(F)
                p_law = np.where(stick, Pst + kt * (u - ds[s]), Pst + kts * u + sgn * slip_offset)
                state = np.where(stick, 0.0, sgn)
                if np.max(np.abs(p_law - p)) <= ptol:
                    break
            else:
                raise RuntimeError(f"step {s + 1}: no consistent stick/slip pattern in {max_trials} trials")
            dsn = np.where(stick, ds[s], u - (p_law - Pst) / kt)
        a[s + 1] = anew
        y[s + 1] = yb + beta * anew
        v[s + 1] = vb + 0.5 * dt * anew
        zdd[s + 1] = 0.0 if rigid else -Bv @ (p - Pst)
        z[s + 1] = zb + beta * zdd[s + 1]
        zd[s + 1] = zd[s] + 0.5 * dt * (zdd[s] + zdd[s + 1])
        P[s + 1] = p
        ds[s + 1] = dsn
    return {"y": y, "a": a, "P": P}
