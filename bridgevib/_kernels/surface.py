"""Road profiles evaluated under every axle at every step."""

import numpy as np
from numba import njit


@njit(cache=True)
def half_sine_elevation(x, edges, amplitude, waves, out):
    """out[s, i] = a sin(n pi (x - x_k) / L_k) in the span k that holds x[s, i] (spans
    between ``edges``), 0 off the bridge: the profile of HalfSineProfile, in one pass."""
    S, na = x.shape
    n_sp = edges.shape[0] - 1
    end = edges[n_sp]
    for i in range(na):
        k = 0
        for s in range(S):
            xi = x[s, i]
            if xi < 0.0 or xi > end:
                out[s, i] = 0.0
                continue
            while k < n_sp - 1 and xi >= edges[k + 1]:
                k += 1
            while k > 0 and xi < edges[k]:
                k -= 1
            out[s, i] = amplitude * np.sin(waves * np.pi * (xi - edges[k]) / (edges[k + 1] - edges[k]))


# --------------------------------------------------------------------------------------------
# A sum of cosines f(x) = sum_k a_k w_k^d Re(i^d exp(i (w_k x + phi_k))) (the ISO 8608 profile
# and its derivatives d = 0, 1, 2; w_k = 2 pi n_k) at the positions of a crossing.
#
# The axles of a crossing at constant speed stand at uniform steps: on its longest run of
# uniform steps a column of positions is x_ref + j h, j = 0 .. J-1, where the sum is
# F(j) = sum_k c_k exp(i j theta_k), c_k = a_k (i w_k)^d exp(i (phi_k + w_k x_ref)),
# theta_k = w_k h: a non-uniform discrete Fourier sum, evaluated by the Gaussian-gridding
# NUFFT (Dutt and Rokhlin; Greengard and Lee, SIAM Review 46 (2004) 443): each source spread
# onto an oversampled grid of Mr points by a Gaussian of width tau, one FFT (NumPy's, between
# the two kernels below) and the Gaussian's Fourier factor divided out.  Its error is a fixed
# fraction of sum |c_k| set by the spreading half-width (tests/test_surface.py measures it
# against the sum evaluated term by term).  Columns whose runs lie on one grid (axles whose
# spacings are whole steps) share one evaluation.  Points off the runs, or more than a few
# rounding units off their grid, are summed term by term.


@njit(cache=True)
def cosine_sum_runs(x, lo, hi, min_run, start, length):
    """The longest run of consecutive rows of each column of ``x`` (S, m) inside [lo, hi]
    whose steps are uniform to rounding: its first row ``start[c]`` and ``length[c]`` (0 when
    shorter than ``min_run``)."""
    S, m = x.shape
    for c in range(m):
        best_s = 0
        best_n = 0
        run_s = 0
        run_n = 0
        for s in range(S):
            xs = x[s, c]
            if not (xs >= lo and xs <= hi):
                run_n = 0
                continue
            if run_n >= 2:
                tol = 64.0 * 2.220446049250313e-16 * (abs(xs) + abs(x[s - 1, c]) + abs(x[s - 2, c]))
                dd = xs - 2.0 * x[s - 1, c] + x[s - 2, c]
                step = x[s - 1, c] - x[s - 2, c]
                if abs(dd) > tol or step == 0.0:
                    run_s = s - 1
                    run_n = 1
            if run_n == 0:
                run_s = s
            run_n += 1
            if run_n > best_n:
                best_n = run_n
                best_s = run_s
        if best_n < min_run:
            best_n = 0
        start[c] = best_s
        length[c] = best_n


@njit(cache=True)
def cosine_sum_spread(x_ref, h, omega, amp, phase, deriv, half_width, tau, M, grid):
    """Spread the sources of each uniform grid x_ref[g] + j h[g] (j = 0 .. M-1) onto row g of
    ``grid`` (G, 2 Mr): the real and imaginary parts, interleaved, of a complex grid of Mr
    points (zeroed here)."""
    m = grid.shape[0]
    Mr = grid.shape[1] // 2
    two_pi = 2.0 * np.pi
    delta = two_pi / Mr
    K = omega.shape[0]
    W = 2 * half_width
    e3 = np.empty(W)
    for i in range(W):
        l = i - half_width + 1
        e3[i] = np.exp(-((l * delta) ** 2) / (4.0 * tau))
    for c in range(m):
        for q in range(2 * Mr):
            grid[c, q] = 0.0
    wt = np.empty(W)
    for k in range(K):
        w = omega[k]
        scale = amp[k]
        for _ in range(deriv):
            scale *= w
        h_done = np.nan
        theta = 0.0
        q0 = 0
        for c in range(m):
            if h[c] != h_done:
                # the weights exp(-(xi - l delta)^2 / 4 tau), l = -half_width + 1 .. half_width,
                # as e1 e2^l e3[l] (fast Gaussian gridding); the same for columns of one step
                h_done = h[c]
                theta = (w * h[c]) % two_pi
                y = (two_pi - theta) % two_pi
                m0 = int(np.floor(y / delta))
                xi = y - m0 * delta
                e1 = np.exp(-xi * xi / (4.0 * tau))
                e2 = np.exp(xi * delta / (2.0 * tau))
                p = e1
                for i in range(half_width - 1, W):
                    wt[i] = p * e3[i]
                    p *= e2
                p = e1
                inv = 1.0 / e2
                for i in range(half_width - 2, -1, -1):
                    p *= inv
                    wt[i] = p * e3[i]
                q0 = m0 - half_width + 1
            psi = phase[k] + w * x_ref[c] + 0.5 * M * theta + 0.5 * np.pi * deriv
            cr = scale * np.cos(psi)
            ci = scale * np.sin(psi)
            g = grid[c]
            if q0 >= 0 and q0 + W <= Mr:
                for i in range(W):
                    g[2 * (q0 + i)] += cr * wt[i]
                    g[2 * (q0 + i) + 1] += ci * wt[i]
            else:
                for i in range(W):
                    q = (q0 + i) % Mr
                    g[2 * q] += cr * wt[i]
                    g[2 * q + 1] += ci * wt[i]


@njit(cache=True)
def _direct(xs, omega, n, amp, phase, deriv):
    acc = 0.0
    two_pi = 2.0 * np.pi
    for k in range(n.shape[0]):
        arg = two_pi * (xs * n[k]) + phase[k]
        if deriv == 0:
            acc += amp[k] * np.cos(arg)
        elif deriv == 1:
            acc += -omega[k] * amp[k] * np.sin(arg)
        else:
            acc += -(omega[k] * omega[k]) * amp[k] * np.cos(arg)
    return acc


@njit(cache=True)
def cosine_sum_gather(
    x, lo, hi, ends, start, length, group, offset, x_ref, h, omega, n, amp, phase, deriv, spectrum, tau, M, out
):
    """out[s, c]: the sum at x[s, c] inside [lo, hi] (0 outside).  On column c's run (rows
    start[c] .. start[c] + length[c] - 1) from the FFT of the spread grid of its group
    (``spectrum[group[c]]``, the grid x_ref + j h of the group, the run's first row at
    j = offset[c]), where the position is that grid's to rounding; term by term elsewhere and
    at lo and hi, or there ``ends[0]``, ``ends[1]`` where they are not NaN (the sums at lo and
    hi taken term by term before)."""
    S, m = x.shape
    Mr = spectrum.shape[1]
    norm = np.sqrt(np.pi / tau) / Mr
    # the Gaussian's Fourier factor, divided out: sqrt(pi / tau) exp(j'^2 tau) / Mr, j' = j - M/2
    factor = np.empty(M)
    for j in range(M):
        jp = j - M // 2
        factor[j] = norm * np.exp(jp * jp * tau)
    eps = 2.220446049250313e-16
    for c in range(m):
        nrun = length[c]
        s0 = start[c]
        g = group[c]
        for s in range(S):
            xs = x[s, c]
            if not (xs >= lo and xs <= hi):
                out[s, c] = 0.0
                continue
            if xs == lo and not np.isnan(ends[0]):
                out[s, c] = ends[0]
                continue
            if xs == hi and not np.isnan(ends[1]):
                out[s, c] = ends[1]
                continue
            j = s - s0
            # the ends lo, hi (a bridge's abutments) term by term, as the line through them is
            if nrun > 0 and j >= 0 and j < nrun and xs != lo and xs != hi:
                J = offset[c] + j
                line = x_ref[g] + J * h[g]
                if abs(xs - line) <= 8.0 * eps * (abs(xs) + abs(x_ref[g]) + abs(h[g]) * J):
                    q = J - M // 2  # j' in [-M/2, M/2): its FFT bin, j' mod Mr
                    if q < 0:
                        q += Mr
                    out[s, c] = spectrum[g, q].real * factor[J]
                    continue
            out[s, c] = _direct(xs, omega, n, amp, phase, deriv)
