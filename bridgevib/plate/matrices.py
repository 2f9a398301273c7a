"""Levy series x Rayleigh-Ritz (report eqs. 2-2 to 2-19): the transverse functions Y_n,
the stiffness and mass matrices of the slab and girders, the girders' influence
coefficients and the static response (:func:`static_response`)."""

from __future__ import annotations

import functools
import math

import numpy as np

from ..errors import check_finite, check_int, check_range
from .bridge import PlateBridge, read_only
from .solver import MAX_FUNCTIONS, MAX_TERMS

__all__ = [
    "y_functions",
    "stiffness_matrix",
    "mass_matrix",
    "natural_frequencies_Hz",
    "influence_coefficients",
    "static_response",
]


@functools.cache
def _gauss_400():
    """The 400-point Gauss-Legendre rule on [0, 1] (points, weights), made on first use: its
    eigenvalue solve (400 x 400) was part of every import, plate case or not."""
    x, w = np.polynomial.legendre.leggauss(400)
    return 0.5 * (x + 1.0), 0.5 * w


def __getattr__(name: str):
    """``_GL_X`` and ``_GL_W`` (the rule's points and weights), made when first read."""
    if name in ("_GL_X", "_GL_W"):
        return _gauss_400()[name == "_GL_W"]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# --------------------------------------------------------------------------- Y functions
def y_functions(n_functions: int, eta, derivative: int = 0) -> np.ndarray:
    """Transverse functions Y_-1 = 1, Y_0 = 0.5 - eta, Y_n = sin(n pi eta) (eq. 2-5).

    Parameters
    ----------
    n_functions : int
        Number of functions (the report's n0, n1 or n2): Y_-1 ... Y_{n_functions-2}.
    eta : array_like
        Transverse coordinate y / b (the report's eta), 0 at beam 1.
    derivative : {0, 1, 2}
        Derivative with respect to eta.

    Returns
    -------
    ndarray, shape (len(eta), n_functions)
    """
    eta = np.atleast_1d(np.asarray(eta, dtype=float))
    out = np.zeros((eta.size, n_functions))
    for k in range(n_functions):
        n = k - 1
        if n == -1:
            out[:, k] = 1.0 if derivative == 0 else 0.0
        elif n == 0:
            out[:, k] = (0.5 - eta) if derivative == 0 else (-1.0 if derivative == 1 else 0.0)
        else:
            a = n * math.pi
            if derivative == 0:
                out[:, k] = np.sin(a * eta)
            elif derivative == 1:
                out[:, k] = a * np.cos(a * eta)
            else:
                out[:, k] = -a * a * np.sin(a * eta)
    return out


@functools.cache
def _y_integrals(nf: int):
    """int_0^1 Y Y^T, Y' Y'^T, Y'' Y''^T d eta (400-point Gauss), read-only; they depend on
    nf alone, so they are computed once per process."""
    gl_x, gl_w = _gauss_400()
    Y = y_functions(nf, gl_x)
    Y1 = y_functions(nf, gl_x, 1)
    Y2 = y_functions(nf, gl_x, 2)
    w = gl_w[:, None]
    return tuple(read_only(a) for a in (Y.T @ (w * Y), Y1.T @ (w * Y1), Y2.T @ (w * Y2)))


# --------------------------------------------------------------------------- matrices
def stiffness_matrix(bridge: PlateBridge, m: int, nf: int) -> np.ndarray:
    """K_m (N/m) of the Levy term m in nf functions: V_m = 1/2 alpha^T K_m alpha.

    K_m = m^4 pi^4 D b / (2 L^3) [F_m] with [F_m] of eq. 2-17.  (Computed once per bridge,
    term and size in a process; a fresh copy is returned.)
    """
    return _stiffness_matrix(bridge, int(m), int(nf)).copy()


@functools.lru_cache(maxsize=1024)
def _stiffness_matrix(bridge: PlateBridge, m: int, nf: int) -> np.ndarray:
    L, b, D = bridge.span_m, bridge.width_m, bridge.slab_D_N_m
    I0, I1, I2 = _y_integrals(nf)
    Y = y_functions(nf, bridge.girder_eta)
    Y1 = y_functions(nf, bridge.girder_eta, 1)
    mc2 = (m * b / L) ** 2
    slab = D * b * (I0 + 2.0 / (math.pi**2 * mc2) * I1 + 1.0 / (math.pi**4 * mc2**2) * I2)
    beams = (Y.T * bridge.EI) @ Y
    tors = (Y1.T * bridge.GJ) @ Y1 * (L / (m * math.pi * b)) ** 2
    return m**4 * math.pi**4 / (2.0 * L**3) * (slab + beams + tors)


def mass_matrix(bridge: PlateBridge, nf: int, nf2: int | None = None) -> np.ndarray:
    """Generalised mass M_ns (kg) of the shapes sin(pi xi) Y_n: T = 1/2 a'^T M a'.

    M_ns = L/2 [mu b int Y_n Y_s d eta + sum_i (m_b)_i Y_n(eta_i) Y_s(eta_i)];
    rectangular (nf x nf2) when nf2 is given.
    """
    nf2 = nf if nf2 is None else nf2
    n = max(nf, nf2)
    I0, _, _ = _y_integrals(n)
    Y = y_functions(n, bridge.girder_eta)
    M = 0.5 * bridge.span_m * (bridge.slab_mass_kg_m2 * bridge.width_m * I0 + (Y.T * bridge.girder_mass) @ Y)
    return M[:nf, :nf2]


def natural_frequencies_Hz(bridge: PlateBridge, n1: int = 6) -> np.ndarray:
    """Natural frequencies (Hz) of the bridge alone in the shapes sin(pi xi) Y_n, n1 functions."""
    K = stiffness_matrix(bridge, 1, n1)
    M = mass_matrix(bridge, n1)
    ev = np.linalg.eigvals(np.linalg.solve(M, K)).real
    return np.sort(np.sqrt(np.abs(ev))) / (2 * math.pi)


def influence_coefficients(bridge: PlateBridge, eta_load, m0: int, n0: int):
    """G[m, i, j] = Y(eta_i)^T K_m^-1 Y(eta_j) for m = 1..m0 (m/N); once per bridge, load
    positions and sizes in a process (a fresh copy is returned)."""
    eta = tuple(float(e) for e in np.atleast_1d(np.asarray(eta_load, dtype=float)))
    return _influence_cached(bridge, eta, int(m0), int(n0)).copy()


@functools.lru_cache(maxsize=256)
def _influence_cached(bridge: PlateBridge, eta_load: tuple, m0: int, n0: int):
    Yb = y_functions(n0, bridge.girder_eta)
    Yl = y_functions(n0, eta_load)
    G_ = np.empty((m0, bridge.n_girders, Yl.shape[0]))
    for m in range(1, m0 + 1):
        K = stiffness_matrix(bridge, m, n0)
        G_[m - 1] = Yb @ np.linalg.solve(K, Yl.T)
    return G_


def static_response(bridge: PlateBridge, loads, section_x_over_L: float = 0.5, m0: int = 15, n0: int = 8) -> dict:
    """Static deflections and moments of every girder (eqs. 2-16 to 2-19).

    Parameters
    ----------
    bridge : PlateBridge
    loads : sequence of (P_N, xi, eta)
        Concentrated loads P (N, downward) at xi = x/L, eta = y/b.
    section_x_over_L : float or array
        Section(s) xi at which the girders are evaluated.
    m0, n0 : int
        Levy terms and Y_n functions.

    Returns
    -------
    dict
        ``deflection_m`` and ``moment_N_m``, arrays (n_sections, n_girders).
    """
    check_int("m0", m0, lo=1, hi=MAX_TERMS)
    check_int("n0", n0, lo=1, hi=MAX_FUNCTIONS)
    loads = [tuple(map(float, ld)) for ld in loads]
    for P, xi, eta in loads:
        check_finite("P_N", P)
        check_range("xi", xi, 0.0, 1.0)
        check_range("eta", eta, 0.0, 1.0)
    xs = np.atleast_1d(np.asarray(section_x_over_L, dtype=float))
    G_ = influence_coefficients(bridge, [e for _, _, e in loads], m0, n0)
    m = np.arange(1, m0 + 1)
    sx = np.sin(np.outer(xs, m) * math.pi)  # (ns, m0)
    defl = np.zeros((xs.size, bridge.n_girders))
    mom = np.zeros_like(defl)
    for j, (P, xi, _) in enumerate(loads):
        c = P * np.sin(m * math.pi * xi)  # (m0,)
        defl += (sx * c) @ G_[:, :, j]
        mom += (sx * c * (m * math.pi / bridge.span_m) ** 2) @ G_[:, :, j]
    return {"deflection_m": defl, "moment_N_m": mom * bridge.EI}
