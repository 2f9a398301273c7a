"""Modified moment distribution (T. Y. Lin; report eqs. 2-62 to 2-70) for a prismatic
continuous beam whose panel points 0..N are all held against deflection, the two ends
(0 and N) pinned, every panel point free to rotate.

Conventions inside the kernels: EI = 1 (callers scale by EI); member end moments
clockwise-positive (slope-deflection); bending moments sagging-positive; deflections
and loads positive downward; reactions positive upward.

Effective stiffness of the part of the beam left of node r, seen from r
(eq. 2-64 applied recursively, eq. 2-66):
    S_L[0] = 0,  S_L[r] = 4/h_r - 4 / (h_r (4 + S_L[r-1] h_r))
and likewise S_R from the right end.  Effective distribution factor to the right
(eq. 2-67): d_r = S_R[r] / (S_L[r] + S_R[r]).  Effective carry-over from node r
to node r-1 through panel r (eq. 2-65/2-68, clockwise convention, hence positive):
    cof_L[r] = S_L[r-1] / (6/h_r + 2 S_L[r-1])
and from node r-1 to node r: cof_R[r] = S_R[r] / (6/h_r + 2 S_R[r]).
Because the effective stiffnesses already contain the rest of the beam, one pass of
distribution and carry-over per unbalanced joint is exact (no iteration).
"""

from typing import NamedTuple

import numpy as np
from numba import njit


class Panels(NamedTuple):
    """The beam's panels: h (N+1,) the length of panel r (h[0] unused), node_x (N+1,) the
    panel points' positions from the first abutment."""

    h: np.ndarray
    node_x: np.ndarray


class PanelResponses(NamedTuple):
    """Nodal moments GA, GB and reactions QA, QB (N+1, N+1) of the held beam for a unit
    fixed-end moment at the left (A) or right (B) end of each panel, distributed
    (:func:`panel_end_moment_responses`)."""

    GA: np.ndarray
    GB: np.ndarray
    QA: np.ndarray
    QB: np.ndarray


class Basis(NamedTuple):
    """The coordinates of the nodal deflections y = B c: B (N+1, nb) with zero rows at the
    supports (the free nodes, or the modes), and QA B, QB B, J B (N+1, nb)."""

    B: np.ndarray
    QAB: np.ndarray
    QBB: np.ndarray
    JB: np.ndarray


class AxleCoefficients(NamedTuple):
    """Filled by :func:`crossing_axle_coefficients` for every step: Q, G (S, N+1, na)
    reactions and nodal moments per unit axle load with the nodes held; QfB (S, nb, na)
    generalised forces; HyB (S, na, nb) and Hpp (S, na, na) deflections under the axles."""

    Q: np.ndarray
    G: np.ndarray
    QfB: np.ndarray
    HyB: np.ndarray
    Hpp: np.ndarray


@njit(cache=True)
def simple_beam_deflection(h, a, c):
    """Deflection at ``a`` of a simple beam of span ``h`` under a unit load at ``c`` (EI = 1)."""
    if a <= c:
        b = h - c
        return b * a * (h * h - b * b - a * a) / (6.0 * h)
    b = h - a
    return c * b * (h * h - c * c - b * b) / (6.0 * h)


@njit(cache=True)
def effective_coefficients(h, S_L, S_R, d, cof_L, cof_R):
    """Fill effective stiffnesses, distribution and carry-over factors (EI = 1).

    h : (N+1,) panel lengths, h[0] unused, h[r] = length of panel r (nodes r-1..r).
    Outputs sized (N+1,); cof_* index panels (entry 0 unused).
    """
    N = h.shape[0] - 1
    S_L[0] = 0.0
    for r in range(1, N + 1):
        hr = h[r]
        S_L[r] = 4.0 / hr - 4.0 / (hr * (4.0 + S_L[r - 1] * hr))
    S_R[N] = 0.0
    for r in range(N - 1, -1, -1):
        hr = h[r + 1]
        S_R[r] = 4.0 / hr - 4.0 / (hr * (4.0 + S_R[r + 1] * hr))
    for r in range(N + 1):
        d[r] = S_R[r] / (S_L[r] + S_R[r])
    cof_L[0] = 0.0
    cof_R[0] = 0.0
    for r in range(1, N + 1):
        cof_L[r] = S_L[r - 1] / (6.0 / h[r] + 2.0 * S_L[r - 1])
        cof_R[r] = S_R[r] / (6.0 / h[r] + 2.0 * S_R[r])


@njit(cache=True)
def _distribute(Ma, Mb, d, cof_L, cof_R):
    """Balance every joint once, carrying over with the effective factors (in place).

    Ma[p], Mb[p]: clockwise end moments of panel p at its left (node p-1) and right
    (node p) ends, p = 1..N (index 0 and N+1 unused padding: arrays sized N+2).
    """
    N = d.shape[0] - 1
    U = np.empty(N + 1)
    for r in range(N + 1):
        U[r] = Mb[r] + Ma[r + 1]
    for r in range(N + 1):
        u = U[r]
        if u == 0.0:
            continue
        # to the left, into panel r
        if r >= 1:
            m = -(1.0 - d[r]) * u
            Mb[r] += m
            k = r
            while k >= 1:
                far = cof_L[k] * m
                if far == 0.0:
                    break
                Ma[k] += far
                m = -far
                if k - 1 >= 1:
                    Mb[k - 1] += m
                k -= 1
        # to the right, into panel r+1
        if r <= N - 1:
            m = -d[r] * u
            Ma[r + 1] += m
            k = r + 1
            while k <= N:
                far = cof_R[k] * m
                if far == 0.0:
                    break
                Mb[k] += far
                m = -far
                if k + 1 <= N:
                    Ma[k + 1] += m
                k += 1


@njit(cache=True)
def moment_deflection_coefficients(h, d, cof_L, cof_R, J):
    """J[r, j]: bending moment at node r due to a unit deflection of node j (EI = 1).

    J has shape (N+1, N+1); columns j = 0 and N (the pinned ends) stay zero.
    """
    N = h.shape[0] - 1
    Ma = np.zeros(N + 2)
    Mb = np.zeros(N + 2)
    for j in range(1, N):
        Ma[:] = 0.0
        Mb[:] = 0.0
        # fixed-end moments of the chord rotations: panel j (node j at its right end)
        # psi = +1/h_j, panel j+1 (node j at its left end) psi = -1/h_{j+1}
        Ma[j] += -6.0 / h[j] ** 2
        Mb[j] += -6.0 / h[j] ** 2
        Ma[j + 1] += 6.0 / h[j + 1] ** 2
        Mb[j + 1] += 6.0 / h[j + 1] ** 2
        _distribute(Ma, Mb, d, cof_L, cof_R)
        J[0, j] = Ma[1]
        for r in range(1, N + 1):
            J[r, j] = -Mb[r]


@njit(cache=True)
def reactions_from_moments(h, BM, R):
    """Upward reactions at nodes 0..N from nodal bending moments (eq. 2-69)."""
    N = h.shape[0] - 1
    for r in range(N + 1):
        v = 0.0
        if r >= 1:
            v += (BM[r - 1] - BM[r]) / h[r]
        if r <= N - 1:
            v -= (BM[r] - BM[r + 1]) / h[r + 1]
        R[r] = v


@njit(cache=True)
def reaction_deflection_coefficients(h, J, R):
    """R[r, j]: upward reaction at node r due to a unit deflection of node j (EI = 1)."""
    N = h.shape[0] - 1
    col = np.empty(N + 1)
    out = np.empty(N + 1)
    for j in range(N + 1):
        for r in range(N + 1):
            col[r] = J[r, j]
        reactions_from_moments(h, col, out)
        for r in range(N + 1):
            R[r, j] = out[r]


@njit(cache=True)
def unit_load_coefficients(h, d, cof_L, cof_R, panel, a, G, Qr):
    """Moments G[r] and upward reactions Qr[r] at nodes 0..N for a unit downward load
    at distance ``a`` from node ``panel-1`` inside ``panel`` (all nodes held; EI = 1)."""
    N = h.shape[0] - 1
    Ma = np.zeros(N + 2)
    Mb = np.zeros(N + 2)
    hp = h[panel]
    b = hp - a
    Ma[panel] = -a * b * b / (hp * hp)
    Mb[panel] = a * a * b / (hp * hp)
    _distribute(Ma, Mb, d, cof_L, cof_R)
    G[0] = Ma[1]
    for r in range(1, N + 1):
        G[r] = -Mb[r]
    reactions_from_moments(h, G, Qr)
    Qr[panel - 1] += b / hp
    Qr[panel] += a / hp


@njit(cache=True)
def panel_end_moment_responses(h, d, cof_L, cof_R, GA, GB, QA, QB):
    """Responses of the held beam to a unit fixed-end moment of one panel, distributed.

    GA[p, r], QA[p, r]: nodal bending moments (sagging +) and upward reactions at nodes
    r = 0..N when the clockwise end moment of panel p at its left end is 1; GB, QB the
    same for its right end.  Distribution is linear, so a load anywhere in panel p gives
    G = M_A GA[p] + M_B GB[p] (and the same for Q, plus the panel's statical reactions):
    the same numbers as :func:`unit_load_coefficients` without one distribution per load.
    Shapes (N+1, N+1); row 0 unused.
    """
    N = h.shape[0] - 1
    Ma = np.zeros(N + 2)
    Mb = np.zeros(N + 2)
    col = np.empty(N + 1)
    out = np.empty(N + 1)
    for p in range(1, N + 1):
        for left in (True, False):
            Ma[:] = 0.0
            Mb[:] = 0.0
            if left:
                Ma[p] = 1.0
            else:
                Mb[p] = 1.0
            _distribute(Ma, Mb, d, cof_L, cof_R)
            col[0] = Ma[1]
            for r in range(1, N + 1):
                col[r] = -Mb[r]
            reactions_from_moments(h, col, out)
            for r in range(N + 1):
                if left:
                    GA[p, r] = col[r]
                    QA[p, r] = out[r]
                else:
                    GB[p, r] = col[r]
                    QB[p, r] = out[r]


@njit(cache=True)
def crossing_axle_coefficients(panels, responses, basis, axle_x, couple_nodes, out):
    """Everything the step loop needs about where the axles are, for every step (EI = 1).

    ``panels`` (:class:`Panels`), ``responses`` (:class:`PanelResponses`), ``basis``
    (:class:`Basis`), ``axle_x`` (S, na) the axles' positions, ``out``
    (:class:`AxleCoefficients`).

    Q[s, r, i], G[s, r, i]: reactions and nodal moments at nodes 0..N for a unit load at
    axle i, all nodes held (as :func:`unit_load_coefficients` gives for one load); GA, GB, QA, QB from
    :func:`panel_end_moment_responses`.
    Hpp[s, i, k]: deflection under axle i per unit load at axle k with the nodes held (the
    nodal moments the load causes, G, plus the simple-beam deflection when both axles are
    inside the same panel); divide by EI.

    The deflections of the nodes are written y = B c in a basis B (N+1, nb) with zero rows
    at the supports (the free nodes themselves, or the bridge's modes), and
    QfB[s, b, i] = (B^T Q)[b, i] is the generalised force per unit load at axle i;
    HyB[s, i, b] the deflection under axle i per unit c_b (the chord between the panel's
    end nodes, eq. 2-77, plus the bending of the panel by the nodal moments J B c), zero if
    ``couple_nodes`` is False.  QAB = QA B, QBB = QB B and JB = J B (N+1, nb) are computed
    once by the caller.

    Panels are found by walking forward from the previous step's panel (the axles move
    forward).  Axles off the bridge (x <= 0 or x >= L_b) get zero coefficients.
    """
    h, node_x = panels.h, panels.node_x
    GA, GB, QA, QB = responses.GA, responses.GB, responses.QA, responses.QB
    B, QAB, QBB, JB = basis.B, basis.QAB, basis.QBB, basis.JB
    Q, G, QfB, HyB, Hpp = out.Q, out.G, out.QfB, out.HyB, out.Hpp
    n_s = axle_x.shape[0]
    n_ax = axle_x.shape[1]
    N = h.shape[0] - 1
    nb = B.shape[1]
    L_b = node_x[N]
    panel = np.zeros(n_ax, dtype=np.int64)
    walk = np.ones(n_ax, dtype=np.int64)
    hm0 = np.zeros(n_ax)
    hm1 = np.zeros(n_ax)
    for s in range(n_s):
        for i in range(n_ax):
            x = axle_x[s, i]
            panel[i] = 0
            if x <= 0.0 or x >= L_b:
                continue
            p = walk[i]
            while p > 1 and x <= node_x[p - 1]:
                p -= 1
            while p < N and x > node_x[p]:
                p += 1
            walk[i] = p
            panel[i] = p
            hp = h[p]
            a = x - node_x[p - 1]
            b = hp - a
            FA = -a * b * b / (hp * hp)
            FB = a * a * b / (hp * hp)
            for r in range(N + 1):
                G[s, r, i] = FA * GA[p, r] + FB * GB[p, r]
                Q[s, r, i] = FA * QA[p, r] + FB * QB[p, r]
            Q[s, p - 1, i] += b / hp
            Q[s, p, i] += a / hp
            si = a / hp
            for k in range(nb):
                QfB[s, k, i] = FA * QAB[p, k] + FB * QBB[p, k] + (1.0 - si) * B[p - 1, k] + si * B[p, k]
            # deflection at the axle of the simply supported panel under end moments
            # (sagging +): y = h^2/6 [M_A (2s - 3s^2 + s^3) + M_B (s - s^3)]
            hm0[i] = hp * hp / 6.0 * (2.0 * si - 3.0 * si * si + si**3)
            hm1[i] = hp * hp / 6.0 * (si - si**3)
            if couple_nodes:
                for k in range(nb):
                    HyB[s, i, k] = hm0[i] * JB[p - 1, k] + hm1[i] * JB[p, k] + (1.0 - si) * B[p - 1, k] + si * B[p, k]
        for i in range(n_ax):
            p = panel[i]
            if p == 0:
                continue
            hp = h[p]
            ai = axle_x[s, i] - node_x[p - 1]
            for k in range(n_ax):
                v = hm0[i] * G[s, p - 1, k] + hm1[i] * G[s, p, k]
                xk = axle_x[s, k]
                if panel[k] == p and xk < node_x[p]:
                    v += simple_beam_deflection(hp, ai, xk - node_x[p - 1])
                Hpp[s, i, k] = v
