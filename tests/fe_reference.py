"""Slow, obvious references for the continuous-beam tests (independent of the package).

Euler-Bernoulli beam elements with (deflection, rotation) at every panel point, assembled
and condensed by plain linear algebra; y positive down, rotation clockwise positive.
"""

import numpy as np


def element_stiffness(EI, h):
    # dofs (y_a, theta_a, y_b, theta_b) with y DOWN and theta = dy/dx (clockwise)
    return (
        EI
        / h**3
        * np.array(
            [
                [12.0, 6 * h, -12.0, 6 * h],
                [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                [-12.0, -6 * h, 12.0, -6 * h],
                [6 * h, 2 * h * h, -6 * h, 4 * h * h],
            ]
        )
    )


def assemble(node_x, EI):
    n = node_x.size
    K = np.zeros((2 * n, 2 * n))
    for e in range(n - 1):
        h = node_x[e + 1] - node_x[e]
        idx = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3]
        K[np.ix_(idx, idx)] += element_stiffness(EI, h)
    return K


def condensed_translational_stiffness(node_x, EI):
    """Stiffness on the deflections of all panel points with rotations condensed out."""
    K = assemble(node_x, EI)
    n = node_x.size
    t = np.arange(0, 2 * n, 2)
    r = np.arange(1, 2 * n, 2)
    return K[np.ix_(t, t)] - K[np.ix_(t, r)] @ np.linalg.solve(K[np.ix_(r, r)], K[np.ix_(r, t)])


def static_solution(node_x, EI, supports, loads):
    """Exact static deflections (y, theta) for point loads at panel points.

    loads: dict node index -> downward force.  Supports fixed against deflection.
    """
    K = assemble(node_x, EI)
    n = node_x.size
    F = np.zeros(2 * n)
    for k, P in loads.items():
        F[2 * k] += P
    fixed = [2 * s for s in supports]
    free = np.setdiff1d(np.arange(2 * n), fixed)
    u = np.zeros(2 * n)
    u[free] = np.linalg.solve(K[np.ix_(free, free)], F[free])
    return u


def element_moments(node_x, EI, u):
    """Sagging bending moments at every panel point from a displacement vector."""
    n = node_x.size
    M = np.zeros(n)
    for e in range(n - 1):
        h = node_x[e + 1] - node_x[e]
        idx = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3]
        f = element_stiffness(EI, h) @ u[idx]
        if e == 0:
            M[0] = f[1]  # clockwise end moment at a left end = sagging moment
        M[e + 1] = -f[3]  # at a right end the sign flips
    return M
