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
    forward).  Axles off the bridge (x <= 0 or x >= L_b) get zero coefficients.  Every entry
    of the outputs is written (the caller may pass them uninitialised).  Q and G of shape
    (S, 0, na) are not kept (a crossing without statics needs neither): G is then formed one
    step at a time for Hpp alone, whose every entry is the same, bit for bit.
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
    keep = Q.shape[1] > 0  # Q and G for every step (the statics), or G of this step alone
    Gs = np.empty((N + 1, n_ax))
    for s in range(n_s):
        for i in range(n_ax):
            x = axle_x[s, i]
            panel[i] = 0
            if x <= 0.0 or x >= L_b:
                if keep:
                    for r in range(N + 1):  # off the bridge: zero coefficients
                        G[s, r, i] = 0.0
                        Q[s, r, i] = 0.0
                for r in range(N + 1):
                    Gs[r, i] = 0.0
                for k in range(nb):
                    QfB[s, k, i] = 0.0
                    HyB[s, i, k] = 0.0
                for k in range(n_ax):
                    Hpp[s, i, k] = 0.0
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
                Gs[r, i] = FA * GA[p, r] + FB * GB[p, r]
            if keep:
                for r in range(N + 1):
                    G[s, r, i] = Gs[r, i]
                    Q[s, r, i] = FA * QA[p, r] + FB * QB[p, r]
                Q[s, p - 1, i] += b / hp
                Q[s, p, i] += a / hp
            si = a / hp
            # deflection at the axle of the simply supported panel under end moments
            # (sagging +): y = h^2/6 [M_A (2s - 3s^2 + s^3) + M_B (s - s^3)]
            h0 = hp * hp / 6.0 * (2.0 * si - 3.0 * si * si + si**3)
            h1 = hp * hp / 6.0 * (si - si**3)
            hm0[i] = h0
            hm1[i] = h1
            ri = 1.0 - si
            for k in range(nb):  # the chord's two products once for both sums
                c0 = ri * B[p - 1, k]
                c1 = si * B[p, k]
                QfB[s, k, i] = FA * QAB[p, k] + FB * QBB[p, k] + c0 + c1
                HyB[s, i, k] = h0 * JB[p - 1, k] + h1 * JB[p, k] + c0 + c1 if couple_nodes else 0.0
        for i in range(n_ax):
            p = panel[i]
            if p == 0:
                continue
            hp = h[p]
            ai = axle_x[s, i] - node_x[p - 1]
            for k in range(n_ax):
                v = hm0[i] * Gs[p - 1, k] + hm1[i] * Gs[p, k]
                xk = axle_x[s, k]
                if panel[k] == p and xk < node_x[p]:
                    v += simple_beam_deflection(hp, ai, xk - node_x[p - 1])
                Hpp[s, i, k] = v


# ----------------------------------------------------------------------- non-prismatic members
# The kernels below carry the flexural rigidity of every panel (EI piecewise constant within a
# panel) and work in true units (N m, m): they are the general path of a beam with per-span EI,
# segments, damage or elastic supports; a prismatic beam on rigid supports keeps the kernels
# above (EI = 1, scaled by the caller).
#
# A panel p (nodes p-1..p, length h) is a member; on its local axis x in [0, h] the pieces of
# equal EI are q = ptr[p]..ptr[p+1]-1, from x0[q] to x1[q], of 1/EI inv[q].  Its flexibilities
# F11 = int (1 - x/h)^2 / EI, F12 = int (1 - x/h)(x/h) / EI, F22 = int (x/h)^2 / EI give, for the
# clockwise end moments M_A, M_B (slope-deflection convention) and the sagging moment diagram
# M(x) = M_A (1 - x/h) - M_B x/h, the end rotations theta_A = F11 M_A - F12 M_B and
# theta_B = -F12 M_A + F22 M_B; inverted, the member stiffnesses
# k_AA = F22 / D, k_AB = F12 / D, k_BB = F11 / D with D = F11 F22 - F12^2 (4EI/h, 2EI/h, 4EI/h
# for a prismatic panel).


class Members(NamedTuple):
    """The panels as members of piecewise-constant EI: ``ptr`` (N+2,) int, the pieces of panel
    p are ``ptr[p]..ptr[p+1]-1`` (panel 0 has none); per piece its local start ``x0`` and end
    ``x1`` (m, from node p-1) and 1/EI ``inv`` (1/(N m^2)); per panel (N+1,) the flexibilities
    ``F11``, ``F12``, ``F22`` (1/(N m), entry 0 unused)."""

    ptr: np.ndarray
    x0: np.ndarray
    x1: np.ndarray
    inv: np.ndarray
    F11: np.ndarray
    F12: np.ndarray
    F22: np.ndarray


_GAUSS = 0.5773502691896257  # 1/sqrt(3): the two-point Gauss rule, exact for cubics


@njit(cache=True)
def _shape(code, x, h, a, c):
    """The functions the member integrals multiply: 0 -> 1 - x/h, 1 -> x/h, 2 -> the simple
    beam's moment at x for a unit load at a, 3 -> the same for a unit load at c."""
    if code == 0:
        return 1.0 - x / h
    if code == 1:
        return x / h
    e = a if code == 2 else c
    if x <= e:
        return (1.0 - e / h) * x
    return e * (1.0 - x / h)


@njit(cache=True)
def panel_integral(ptr, x0, x1, inv, p, h, a, c, f, g):
    """int_0^h F_f(x) F_g(x) / EI(x) dx over panel p (:func:`_shape` codes ``f``, ``g``),
    exactly: the integrand is a polynomial of degree <= 2 between the breaks of EI and the
    kinks at ``a`` and ``c``, integrated by two-point Gauss on each piece."""
    total = 0.0
    for q in range(ptr[p], ptr[p + 1]):
        lo = x0[q]
        hi = x1[q]
        w = inv[q]
        # the breaks inside the piece: a and c (ascending)
        b1 = a if a < c else c
        b2 = c if a < c else a
        u = lo
        for k in range(3):
            v = b1 if k == 0 else (b2 if k == 1 else hi)
            if v <= u or (k < 2 and v >= hi):
                continue
            mid = 0.5 * (u + v)
            half = 0.5 * (v - u)
            xa = mid - half * _GAUSS
            xb = mid + half * _GAUSS
            fa = _shape(f, xa, h, a, c) * _shape(g, xa, h, a, c)
            fb = _shape(f, xb, h, a, c) * _shape(g, xb, h, a, c)
            total += w * half * (fa + fb)
            u = v
    return total


@njit(cache=True)
def member_flexibilities(h, ptr, x0, x1, inv, F11, F12, F22):
    """Fill F11, F12, F22 (N+1,) of every panel (entry 0 unused) from its pieces of EI."""
    N = h.shape[0] - 1
    F11[0] = 0.0
    F12[0] = 0.0
    F22[0] = 0.0
    for p in range(1, N + 1):
        hp = h[p]
        F11[p] = panel_integral(ptr, x0, x1, inv, p, hp, 0.0, 0.0, 0, 0)
        F12[p] = panel_integral(ptr, x0, x1, inv, p, hp, 0.0, 0.0, 0, 1)
        F22[p] = panel_integral(ptr, x0, x1, inv, p, hp, 0.0, 0.0, 1, 1)


@njit(cache=True)
def member_effective_coefficients(F11, F12, F22, kAA, kAB, kBB, S_L, S_R, d, cof_L, cof_R):
    """The members' stiffnesses k_AA, k_AB, k_BB (N m) and the effective stiffnesses, distribution
    and carry-over factors of eqs. 2-64 to 2-68 for members of any EI (true units).

    S_L[r] = k_BB - k_AB^2 / (k_AA + S_L[r-1]) through panel r (its far end held by the
    effective stiffness of the beam beyond it); S_R likewise from the right end;
    cof_L[r] = k_AB S_L[r-1] / (k_BB (k_AA + S_L[r-1]) - k_AB^2) the carry-over from node r
    to node r-1, cof_R[r] = k_AB S_R[r] / (k_AA (k_BB + S_R[r]) - k_AB^2) from node r-1 to
    node r.  For a prismatic panel these are the expressions of :func:`effective_coefficients`
    times EI (its carry-overs exactly).
    """
    N = F11.shape[0] - 1
    kAA[0] = 0.0
    kAB[0] = 0.0
    kBB[0] = 0.0
    for p in range(1, N + 1):
        D = F11[p] * F22[p] - F12[p] * F12[p]
        kAA[p] = F22[p] / D
        kAB[p] = F12[p] / D
        kBB[p] = F11[p] / D
    S_L[0] = 0.0
    for r in range(1, N + 1):
        S_L[r] = kBB[r] - kAB[r] * kAB[r] / (kAA[r] + S_L[r - 1])
    S_R[N] = 0.0
    for r in range(N - 1, -1, -1):
        p = r + 1
        S_R[r] = kAA[p] - kAB[p] * kAB[p] / (kBB[p] + S_R[r + 1])
    for r in range(N + 1):
        d[r] = S_R[r] / (S_L[r] + S_R[r])
    cof_L[0] = 0.0
    cof_R[0] = 0.0
    for r in range(1, N + 1):
        cof_L[r] = kAB[r] * S_L[r - 1] / (kBB[r] * (kAA[r] + S_L[r - 1]) - kAB[r] * kAB[r])
        cof_R[r] = kAB[r] * S_R[r] / (kAA[r] * (kBB[r] + S_R[r]) - kAB[r] * kAB[r])


@njit(cache=True)
def member_moment_deflection_coefficients(h, kAA, kAB, kBB, d, cof_L, cof_R, J):
    """J[r, j]: bending moment at node r (N m) per unit deflection of node j (m), every
    column j = 0..N (the ends too: an elastic support deflects), for members of any EI.

    A unit deflection of node j rotates the chords of its panels by psi = +1/h_j (panel j) and
    -1/h_{j+1} (panel j+1); the fixed-end moments of a chord rotation psi are
    M_A = -(k_AA + k_AB) psi, M_B = -(k_AB + k_BB) psi (-6 EI psi / h for a prismatic panel).
    """
    N = h.shape[0] - 1
    Ma = np.zeros(N + 2)
    Mb = np.zeros(N + 2)
    for j in range(0, N + 1):
        Ma[:] = 0.0
        Mb[:] = 0.0
        if j >= 1:
            psi = 1.0 / h[j]
            Ma[j] += -(kAA[j] + kAB[j]) * psi
            Mb[j] += -(kAB[j] + kBB[j]) * psi
        if j <= N - 1:
            psi = -1.0 / h[j + 1]
            Ma[j + 1] += -(kAA[j + 1] + kAB[j + 1]) * psi
            Mb[j + 1] += -(kAB[j + 1] + kBB[j + 1]) * psi
        _distribute(Ma, Mb, d, cof_L, cof_R)
        J[0, j] = Ma[1]
        for r in range(1, N + 1):
            J[r, j] = -Mb[r]


@njit(cache=True)
def member_fixed_end_moments(F11, F12, F22, p, hm0, hm1):
    """Clockwise fixed-end moments (M_A, M_B) of panel p under a unit downward load whose
    simple-beam moment diagram m gives hm0 = int m (1 - x/h) / EI, hm1 = int m (x/h) / EI:
    the end rotations of the simply supported member cancelled,
    M_A = (F12 hm1 - F22 hm0) / D, M_B = (F11 hm1 - F12 hm0) / D (-a b^2 / h^2, a^2 b / h^2
    for a prismatic panel)."""
    D = F11[p] * F22[p] - F12[p] * F12[p]
    return (F12[p] * hm1 - F22[p] * hm0) / D, (F11[p] * hm1 - F12[p] * hm0) / D


@njit(cache=True)
def crossing_axle_coefficients_members(panels, members, responses, basis, axle_x, couple_nodes, out):
    """:func:`crossing_axle_coefficients` for members of any EI, in true units: the same
    outputs (Hpp in m/N, HyB with ``basis.JB`` = J B in N m per coordinate), the loaded panel's
    fixed-end moments from :func:`member_fixed_end_moments`, its bending under the axle from the
    end moments (int m_a (1 - x/h) / EI and int m_a (x/h) / EI) and the deflection under axle i
    of a load at axle k in the same panel int m_a m_c / EI, all exact for piecewise EI
    (:func:`panel_integral`); a panel of one EI takes the prismatic closed forms over its EI
    (the same integrals, without the quadrature)."""
    h, node_x = panels.h, panels.node_x
    ptr, x0, x1, inv = members.ptr, members.x0, members.x1, members.inv
    F11, F12, F22 = members.F11, members.F12, members.F22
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
                for r in range(N + 1):  # off the bridge: zero coefficients
                    G[s, r, i] = 0.0
                    Q[s, r, i] = 0.0
                for k in range(nb):
                    QfB[s, k, i] = 0.0
                    HyB[s, i, k] = 0.0
                for k in range(n_ax):
                    Hpp[s, i, k] = 0.0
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
            si = a / hp
            if ptr[p + 1] - ptr[p] == 1:  # one EI in the panel: the prismatic closed forms over EI
                hm0[i] = inv[ptr[p]] * hp * hp / 6.0 * (2.0 * si - 3.0 * si * si + si**3)
                hm1[i] = inv[ptr[p]] * hp * hp / 6.0 * (si - si**3)
                FA = -a * b * b / (hp * hp)
                FB = a * a * b / (hp * hp)
            else:
                hm0[i] = panel_integral(ptr, x0, x1, inv, p, hp, a, a, 2, 0)
                hm1[i] = panel_integral(ptr, x0, x1, inv, p, hp, a, a, 2, 1)
                FA, FB = member_fixed_end_moments(F11, F12, F22, p, hm0[i], hm1[i])
            for r in range(N + 1):
                G[s, r, i] = FA * GA[p, r] + FB * GB[p, r]
                Q[s, r, i] = FA * QA[p, r] + FB * QB[p, r]
            Q[s, p - 1, i] += b / hp
            Q[s, p, i] += a / hp
            h0 = hm0[i]
            h1 = hm1[i]
            ri = 1.0 - si
            for k in range(nb):  # the chord's two products once for both sums
                c0 = ri * B[p - 1, k]
                c1 = si * B[p, k]
                QfB[s, k, i] = FA * QAB[p, k] + FB * QBB[p, k] + c0 + c1
                HyB[s, i, k] = h0 * JB[p - 1, k] + h1 * JB[p, k] + c0 + c1 if couple_nodes else 0.0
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
                    if ptr[p + 1] - ptr[p] == 1:
                        v += inv[ptr[p]] * simple_beam_deflection(hp, ai, xk - node_x[p - 1])
                    else:
                        v += panel_integral(ptr, x0, x1, inv, p, hp, ai, xk - node_x[p - 1], 2, 3)
                Hpp[s, i, k] = v


@njit(cache=True)
def panel_influences(ptr, x0, x1, inv, p, h, a, cs, inside, out):
    """out[k] = int m_a m_c / EI over panel p for c = cs[k] where ``inside[k]`` (else 0): the
    simple-beam deflection at ``a`` per unit load at each c, exact for piecewise EI."""
    for k in range(cs.shape[0]):
        out[k] = panel_integral(ptr, x0, x1, inv, p, h, a, cs[k], 2, 3) if inside[k] else 0.0
