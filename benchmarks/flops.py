"""Operation counts of the per-step kernels, and the calibration loop that measures this
machine's rate for the same kind of arithmetic.

A kernel's floating-point bound is (its operations) / (the machine's rate).  The counts
below are read off the kernels' source, one per add, subtract, multiply or divide
(``abs`` and comparisons are not counted); loop indices and branches are free.  The
rate is measured in the same run by :func:`calibrate`.

The kernels' arithmetic is mostly short sums of products accumulated in one variable
(``acc += a[k] * b[k]``).  With ``fastmath`` off, as it stays for integrators, the
compiler may not reassociate those sums, so each addition waits for the previous one:
the kernels run at the latency of a dependent multiply-add, not at the throughput of
independent ones.  :func:`calibrate` measures both: ``dependent_flops_per_s`` is the
rate of exactly that recurrence over L1-resident vectors (the bound we report against),
and ``independent_flops_per_s`` the rate of four interleaved independent recurrences
(what a kernel could reach with reassociated sums, for reference).
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit


# ----------------------------------------------------------------------- calibration
@njit(cache=True)
def _dependent(a, b, reps):
    s = 0.0
    for _ in range(reps):
        for i in range(a.shape[0]):
            s += a[i] * b[i]
    return s


@njit(cache=True)
def _independent(a, b, reps):
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    for _ in range(reps):
        for i in range(a.shape[0]):
            x = a[i]
            s0 += x * b[i]
            s1 += x * s0
            s2 += b[i] * x
            s3 += s2 * b[i]
    return s0 + s1 + s2 + s3


def calibrate(seconds: float = 0.2, repeat: int = 5) -> dict:
    """Scalar rates of this machine (flop/s, best of ``repeat``; 2 flops per multiply-add).

    Vectors of 9 doubles (the size of the continuous kernels' inner loops) are summed
    ``reps`` times; ``reps`` is chosen so that one timing lasts about ``seconds / repeat``.
    """
    rng = np.random.default_rng(0)
    a = rng.uniform(0.5, 1.0, 9) * 1e-3
    b = rng.uniform(0.5, 1.0, 9) * 1e-3
    out = {}
    for name, fn, flops_per_elem in (("dependent", _dependent, 2), ("independent", _independent, 8)):
        fn(a, b, 10)
        reps = 1000
        while True:
            t = time.perf_counter()
            fn(a, b, reps)
            dt = time.perf_counter() - t
            if dt > seconds / repeat / 4 or reps > 1e9:
                break
            reps *= 4
        best = float("inf")
        for _ in range(repeat):
            t = time.perf_counter()
            fn(a, b, reps)
            best = min(best, time.perf_counter() - t)
        out[f"{name}_flops_per_s"] = flops_per_elem * a.size * reps / best
    return out


class RateProbe:
    """A short calibration (about ``seconds``) to run right before each timed round, so that
    a ratio kernel / bound compares two timings made within milliseconds of each other (the
    machines are shared: their speed drifts by tens of percent within a minute)."""

    def __init__(self, seconds: float = 0.002):
        rng = np.random.default_rng(0)
        self.a = rng.uniform(0.5, 1.0, 9) * 1e-3
        self.b = rng.uniform(0.5, 1.0, 9) * 1e-3
        _dependent(self.a, self.b, 10)
        self.reps = 1000
        while True:
            t = time.perf_counter()
            _dependent(self.a, self.b, self.reps)
            if time.perf_counter() - t > seconds:
                break
            self.reps *= 2

    def rate(self) -> float:
        """Dependent multiply-add rate now, flop/s (best of three)."""
        best = float("inf")
        for _ in range(3):
            t = time.perf_counter()
            _dependent(self.a, self.b, self.reps)
            best = min(best, time.perf_counter() - t)
        return 2 * self.a.size * self.reps / best


# ----------------------------------------------------------------------- counts
def _small_solve_flops(na: int) -> int:
    """:func:`bridgevib._kernels.linalg.lu_factor` then ``lu_solve`` on na unknowns."""
    f = sum((na - k - 1) * (1 + 2 * (na - k - 1)) for k in range(na))  # factor: a divide, row updates
    f += na * (na - 1)  # forward substitution
    f += na * (na - 1) + na  # back substitution, divides
    return f


def continuous_step_flops(n: int, na: int, trials: float, rigid: bool = False) -> float:
    """Operations of one step of ``integrate_crossing_modal`` (n modes, na axles, ``trials``
    stick/slip patterns tried on average)."""
    f = 10 * n  # qb, vb, ab per mode
    f += 4 * na  # zb
    if not rigid:
        f += na * (3 + 4 * n)  # ub
        per_trial = 2 * na  # the force law of each axle
        per_trial += na * na + 3 * na  # I - diag(c) W and its right-hand side
        per_trial += _small_solve_flops(na)
        per_trial += na * (2 * na + 12)  # u, F, the return map, ds
        f += trials * per_trial
    f += n * (2 * na + 4)  # q'', q, q' per mode
    f += na * (3 * na + 5)  # z'', z, z'
    return f


def continuous_matrices_flops(n: int, na: int) -> int:
    """Operations per step of ``modal_step_matrices`` (GQ and W)."""
    return n * na + na * na * (2 * n + 2)


def plate_step_flops(nb: int, nw: int, iterations: float) -> float:
    """Operations of one step of ``integrate_plate`` (nb bridge coordinates, nw wheels,
    ``iterations`` of steps 1-5 on average)."""
    nq = nb + 2
    mass = nb * nb * 5 * nw
    lu = sum((nq - k - 1) * (1 + 2 * (nq - k - 1)) for k in range(nq))  # as _small_solve_flops
    advance = 14 * nq
    rhs = 2 * nb * nb + nw * (7 * nb + 17)
    solve = 2 * nq * (nq - 1) + nq
    final = advance + rhs + nw * (2 * nb + 3)
    return mass + lu + iterations * (advance + rhs + solve) + final


def plate_direct_step_flops(nb: int, nw: int) -> int:
    """Operations of one step of ``integrate_plate_direct`` (nb bridge coordinates, nw
    wheels): the step's Kt, Ct and f, the mass matrix, the step matrix and right-hand side,
    one LU and solve, the new state and the interacting forces."""
    nq = nb + 2
    per_wheel = 12 + 6 * nb * nb + 16 * nb + 13
    mass = nb * nb * 5 * nw
    step = 8 * nq + 8 * nq * nq
    lu = sum((nq - k - 1) * (1 + 2 * (nq - k - 1)) for k in range(nq))
    solve = 2 * nq * (nq - 1) + nq
    final = 14 * nq + 2 * nb * nb + nw * (7 * nb + 17) + nw * (2 * nb + 3)
    return nw * per_wheel + mass + step + lu + solve + final
