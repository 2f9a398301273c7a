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
def cosine_sum_spread(x_ref, h, omega, amp, phase, deriv, half_width, tau, M, Mr, grid):
    """Spread the sources of each uniform grid x_ref[g] + j h[g] (j = 0 .. M-1) onto row g of
    ``grid`` (G, 2 (Mr // 2 + 1)), zeroed here.  With g the complex grid of Mr points the
    sources are spread onto, the row holds the real and imaginary parts, interleaved, of
    conj(g[q] + conj(g[-q])) for q = 0 .. Mr // 2: its inverse real FFT of Mr points, times
    Mr, is twice the real part of the FFT of g, the sum's real part on the grid."""
    m = grid.shape[0]
    nh = grid.shape[1] // 2
    last = nh - 1
    two_pi = 2.0 * np.pi
    delta = two_pi / Mr
    K = omega.shape[0]
    W = 2 * half_width
    e3 = np.empty(W)
    for i in range(W):
        l = i - half_width + 1
        e3[i] = np.exp(-((l * delta) ** 2) / (4.0 * tau))
    for c in range(m):
        for q in range(2 * nh):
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
                # theta = (w h) mod 2 pi and y = (2 pi - theta) mod 2 pi, the remainders taken
                # only where they change the number (a forward crossing's steps need neither)
                theta = w * h[c]
                if not (theta > 0.0 and theta < two_pi):
                    theta = theta % two_pi
                y = two_pi - theta
                if not (y > 0.0 and y < two_pi):
                    y = y % two_pi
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
            # the window q0 .. q0 + W - 1, taken mod Mr, in at most two runs of consecutive points
            g = grid[c]
            if q0 < 0:
                _spread_points(g, q0 + Mr, 0, -q0, cr, ci, wt, last, Mr)
                _spread_points(g, 0, -q0, W + q0, cr, ci, wt, last, Mr)
            elif q0 + W > Mr:
                _spread_points(g, q0, 0, Mr - q0, cr, ci, wt, last, Mr)
                _spread_points(g, 0, Mr - q0, W - (Mr - q0), cr, ci, wt, last, Mr)
            else:
                _spread_points(g, q0, 0, W, cr, ci, wt, last, Mr)


@njit(cache=True)
def _spread_points(g, qa, ia, n, cr, ci, wt, last, Mr):
    """Add c wt[ia + t] at the points q = qa + t, t = 0 .. n - 1 (0 <= q < Mr) of the complex grid
    whose hermitian half ``g`` holds (real and imaginary parts interleaved, points 0 .. last):
    conj(c w) at q <= last, c w at its mirror image Mr - q <= last (and at 0 for q = 0).  A
    point that takes both (q and Mr - q in the run) takes q's first, as q < Mr - q."""
    qb = qa + n - 1
    d = ia - qa
    for q in range(qa, min(qb, last) + 1):
        t = wt[q + d]
        g[2 * q] += cr * t
        g[2 * q + 1] -= ci * t
    if qa == 0:
        t = wt[ia]
        g[0] += cr * t
        g[1] += ci * t
    for q in range(max(qa, Mr - last, 1), qb + 1):
        t = wt[q + d]
        qm = Mr - q
        g[2 * qm] += cr * t
        g[2 * qm + 1] += ci * t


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
    x, lo, hi, ends, line, start, length, group, offset, x_ref, h, omega, n, amp, phase, deriv, spectrum, tau, M, out
):
    """out[s, c]: the sum at x[s, c] inside [lo, hi] (0 outside), less the line
    ``line[0] + (line[1] - line[0]) x / line[2]`` where ``line[2]`` is not NaN.  On column c's
    run (rows start[c] .. start[c] + length[c] - 1) from the inverse real FFT of the spread
    grid of its group (``spectrum[group[c]]``, the grid x_ref + j h of the group, the run's
    first row at j = offset[c]), where the position is that grid's to rounding; term by term
    elsewhere and at lo and hi, or there ``ends[0]``, ``ends[1]`` where they are not NaN (the
    sums at lo and hi taken term by term before)."""
    S, m = x.shape
    Mr = spectrum.shape[1]
    norm = 0.5 * np.sqrt(np.pi / tau)
    # the Gaussian's Fourier factor, divided out: sqrt(pi / tau) exp(j'^2 tau) / Mr, j' = j - M/2
    # (with the inverse FFT's 1 / Mr and the hermitian sum's 2), exp(a^2 tau) for a = |j'| by
    # exp((a + 1)^2 tau) = exp(a^2 tau) exp((2 a + 1) tau), taken afresh every 32 values
    half = M // 2
    ea = np.empty(half + 1)
    e = 1.0
    r = 1.0
    r2 = np.exp(2.0 * tau)
    for a in range(half + 1):
        if a % 32 == 0:
            e = np.exp(a * a * tau)
            r = np.exp((2 * a + 1) * tau)
        ea[a] = norm * e
        e *= r
        r *= r2
    has_line = not np.isnan(line[2])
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
            v = 0.0
            if xs == lo and not np.isnan(ends[0]):
                v = ends[0]
            elif xs == hi and not np.isnan(ends[1]):
                v = ends[1]
            else:
                j = s - s0
                done = False
                # the ends lo, hi (a bridge's abutments) term by term, as the line through them is
                if nrun > 0 and j >= 0 and j < nrun and xs != lo and xs != hi:
                    J = offset[c] + j
                    grid_x = x_ref[g] + J * h[g]
                    # to rounding of positions of the grid's size (an axle's x = front - offset
                    # carries the rounding of the front's)
                    if abs(xs - grid_x) <= 8.0 * eps * (abs(xs) + abs(x_ref[g]) + abs(h[g]) * M):
                        q = J - half  # j' in [-M/2, M/2): its FFT bin, j' mod Mr
                        v = spectrum[g, q + Mr] * ea[-q] if q < 0 else spectrum[g, q] * ea[q]
                        done = True
                if not done:
                    v = _direct(xs, omega, n, amp, phase, deriv)
            out[s, c] = v
    if has_line:
        # the line, in a pass of its own over the positions in [lo, hi] (its division vectorises)
        xf = x.reshape(-1)
        of = out.reshape(-1)
        r0 = line[0]
        r1 = line[1]
        Lx = line[2]
        for i in range(xf.shape[0]):
            xs = xf[i]
            o = of[i]
            of[i] = o - (r0 + (r1 - r0) * xs / Lx) if (xs >= lo and xs <= hi) else o


@njit(cache=True)
def cosine_sum_grids(x, start, length, group, offset, x_ref, h):
    """The uniform grids x_ref[g] + j h[g], j = 0 .. M-1, that hold the columns' runs (from
    :func:`cosine_sum_runs`): a column joins a grid when its step is the grid's and its first
    position a whole number of steps from the grid's, to rounding (axles of one vehicle whose
    spacings are whole steps).  Writes each column's grid ``group`` and first index ``offset``
    on it and the grids' ``x_ref`` and ``h`` (up to one per column); returns the number of
    grids and M (even; 0 when no column has a run)."""
    m = x.shape[1]
    eps = 2.220446049250313e-16
    jlo = np.zeros(m, dtype=np.int64)
    jhi = np.zeros(m, dtype=np.int64)
    n_grids = 0
    for c in range(m):
        group[c] = 0
        offset[c] = 0
        n = length[c]
        if n == 0:
            continue
        x0 = x[start[c], c]
        hc = (x[start[c] + n - 1, c] - x0) / (n - 1)
        joined = False
        for g in range(n_grids):
            hg = h[g]
            xg = x_ref[g]
            if abs(hc - hg) > 1e-13 * abs(hg):
                continue
            k = int(round((x0 - xg) / hg))
            if abs(x0 - (xg + k * hg)) <= 8.0 * eps * (abs(x0) + abs(xg) + (abs(k) + n) * abs(hg)):
                group[c] = g
                offset[c] = k
                jlo[g] = min(jlo[g], k)
                jhi[g] = max(jhi[g], k + n - 1)
                joined = True
                break
        if not joined:
            group[c] = n_grids
            offset[c] = 0
            x_ref[n_grids] = x0
            h[n_grids] = hc
            jlo[n_grids] = 0
            jhi[n_grids] = n - 1
            n_grids += 1
    if n_grids == 0:
        return 0, 0
    for c in range(m):  # index from each grid's lowest point
        if length[c] > 0:
            offset[c] -= jlo[group[c]]
    M = 0
    for g in range(n_grids):
        x_ref[g] = x_ref[g] + jlo[g] * h[g]
        M = max(M, jhi[g] - jlo[g] + 1)
    return n_grids, 2 * ((M + 1) // 2)


@njit(cache=True)
def fft_size(n):
    """The smallest 2^a 3^b 5^c >= n (a size the FFT does fast)."""
    m = n
    while True:
        k = m
        while k % 2 == 0:
            k //= 2
        while k % 3 == 0:
            k //= 3
        while k % 5 == 0:
            k //= 5
        if k == 1:
            return m
        m += 1


@njit(cache=True)
def cosine_sum_prepare(x, lo, hi, min_run, omega, amp, phase, deriv, half_width, oversampling, runs, grids):
    """The uniform runs of the columns of ``x`` (S, m) and their grids (:func:`cosine_sum_runs`,
    :func:`cosine_sum_grids`; when S >= ``min_run``), written into ``runs`` (4, m): start,
    length, group, offset, and ``grids`` (2, m): x_ref, h; then the sources spread onto the
    grids (:func:`cosine_sum_spread`).  Returns the spread rows (G, 2 (Mr // 2 + 1)), M, Mr
    (the smallest 2^a 3^b 5^c >= ``oversampling`` M) and the Gaussian's tau; with no run,
    ``(zeros((1, 2)), 0, 1, 1.0)``."""
    m = x.shape[1]
    start, length, group, offset = runs[0], runs[1], runs[2], runs[3]
    x_ref, h = grids[0], grids[1]
    n_grids, M = 0, 0
    if x.shape[0] >= min_run:
        cosine_sum_runs(x, lo, hi, min_run, start, length)
        n_grids, M = cosine_sum_grids(x, start, length, group, offset, x_ref, h)
    else:
        for c in range(m):
            start[c] = 0
            length[c] = 0
            group[c] = 0
            offset[c] = 0
    if M == 0:
        return np.zeros((1, 2)), 0, 1, 1.0
    Mr = fft_size(oversampling * M)
    R = Mr / M
    tau = np.pi * half_width / (M * M * R * (R - 0.5))
    grid = np.empty((n_grids, 2 * (Mr // 2 + 1)))
    cosine_sum_spread(x_ref, h, omega, amp, phase, deriv, half_width, tau, M, Mr, grid)
    return grid, M, Mr, tau


@njit(cache=True)
def cosine_sum_terms(x, omega, n, amp, phase, deriv, out):
    """out[i]: the sum (or its derivative ``deriv``) at x[i], term by term."""
    for i in range(x.shape[0]):
        out[i] = _direct(x[i], omega, n, amp, phase, deriv)
