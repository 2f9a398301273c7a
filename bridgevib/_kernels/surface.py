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
# onto an oversampled grid of N points (a power of 2) by a Gaussian of width tau
# (:func:`cosine_sum_spread`, from the sources' windows, :func:`cosine_sum_windows`, on the
# grids of the runs, :func:`cosine_sum_layout`), one inverse real FFT by the caller (NumPy's),
# then the Gaussian's Fourier factor (:func:`cosine_sum_factors`) divided out and the values
# copied to the runs' positions (:func:`cosine_sum_gather`; the positions the grids do not
# give, :func:`cosine_sum_off`, summed term by term).  The layout, the factors and the
# windows depend on the positions and the frequencies alone: the caller keeps them for the
# next draw of phases at the same positions.
# Each source is placed on the grid from theta itself (not from 2 pi - theta, whose rounding
# the phase j theta multiplies by up to M/2).  Its error is a fixed fraction of sum |c_k| set
# by the spreading half-width and the oversampling (tests/test_surface.py measures it against
# the sum in extended precision).  Columns whose runs lie on one grid (axles whose spacings
# are whole steps) share one evaluation.  Points off the runs, or more than a few rounding
# units off their grid, are summed term by term.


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
        x1 = 0.0  # x[s - 1, c], x[s - 2, c] and their magnitudes, carried
        x2 = 0.0
        a1 = 0.0
        a2 = 0.0
        for s in range(S):
            xs = x[s, c]
            ax = abs(xs)
            if not (xs >= lo and xs <= hi):
                run_n = 0
            else:
                if run_n >= 2:
                    tol = 64.0 * 2.220446049250313e-16 * (ax + a1 + a2)
                    dd = xs - 2.0 * x1 + x2
                    if abs(dd) > tol or x1 - x2 == 0.0:
                        run_s = s - 1
                        run_n = 1
                if run_n == 0:
                    run_s = s
                run_n += 1
                if run_n > best_n:
                    best_n = run_n
                    best_s = run_s
            x2 = x1
            x1 = xs
            a2 = a1
            a1 = ax
        if best_n < min_run:
            best_n = 0
        start[c] = best_s
        length[c] = best_n


@njit(cache=True)
def cosine_sum_windows(omega, x_ref, h, half_width, tau, M, Mr, k0, conj, psi0, psi1, wt):
    """The sources' windows on the uniform grids x_ref[g] + j h[g] (j = 0 .. M-1), oversampled
    to Mr points: for source k on grid g its window's first point ``k0[k, g] - half_width``,
    ``conj[k, g]`` (1 where theta = w h mod 2 pi, taken into (-pi, pi], is negative: the
    source spread as its conjugate), the phase's parts ``psi0[k, g]`` = w x_ref and
    ``psi1[k, g]`` = 0.5 M theta, and the Gaussian's weights ``wt[k, g, :]`` (2 half_width
    points): all that the spreading needs but the amplitudes and phases (the same for every
    seed of a spectrum).

    A source c exp(i j theta) (the same for every whole j, and 0.5 M theta the same mod 2 pi
    for M even) adds c G(e delta - theta) at the points e of its window, G the Gaussian
    exp(-u^2 / 4 tau), delta = 2 pi / Mr; with theta < 0 it is its conjugate,
    conj(c) G(e delta + theta), at the points near -theta.  Theta itself locates the source:
    2 pi - theta would round a small theta to 2 pi's unit, which the phase j theta multiplies
    by up to M/2."""
    n_grids = k0.shape[1]
    two_pi = 2.0 * np.pi
    delta = two_pi / Mr
    K = omega.shape[0]
    W = 2 * half_width
    # the window e = k0 - half_width .. k0 + half_width - 1 about a source at k0 delta - xi
    # (0 <= xi < delta): G = exp(-(l delta + xi)^2 / 4 tau) = e1 e2^-l e3[l], l = e - k0
    inv_delta = 1.0 / delta
    c4 = 1.0 / (4.0 * tau)
    c2 = delta / (2.0 * tau)
    e3 = np.empty(W)
    for i in range(W):
        l = i - half_width
        e3[i] = np.exp(-((l * delta) ** 2) * c4)
    for k in range(K):
        w = omega[k]
        for c in range(n_grids):
            wk = wt[k, c]
            theta = w * h[c]
            if not (theta > -np.pi and theta <= np.pi):
                theta = theta - two_pi * np.round(theta / two_pi)
            neg = theta < 0.0
            t = -theta if neg else theta
            kk = int(np.ceil(t * inv_delta))
            xi = kk * delta - t
            if xi < 0.0 or xi >= delta:  # rounding at a grid point
                d0 = int(np.floor(xi * inv_delta))
                kk -= d0
                xi -= d0 * delta
            k0[k, c] = kk
            conj[k, c] = 1 if neg else 0
            psi0[k, c] = w * x_ref[c]
            psi1[k, c] = 0.5 * M * theta
            # four chains each way, so that no product waits for the one before
            e1 = np.exp(-xi * xi * c4)
            e2 = np.exp(xi * c2)
            inv = np.exp(-xi * c2)
            e2_2 = e2 * e2
            e2_4 = e2_2 * e2_2
            iv2 = inv * inv
            iv4 = iv2 * iv2
            u0 = e1
            u1 = e1 * inv
            u2 = e1 * iv2
            u3 = u1 * iv2
            v0 = e1 * e2
            v1 = e1 * e2_2
            v2 = v0 * e2_2
            v3 = v1 * e2_2
            for b in range(0, half_width, 4):
                i = half_width + b  # l = b .. b + 3
                j = half_width - 1 - b  # l = -1 - b .. -4 - b
                wk[i] = u0 * e3[i]
                wk[j] = v0 * e3[j]
                if b + 1 < half_width:
                    wk[i + 1] = u1 * e3[i + 1]
                    wk[j - 1] = v1 * e3[j - 1]
                if b + 2 < half_width:
                    wk[i + 2] = u2 * e3[i + 2]
                    wk[j - 2] = v2 * e3[j - 2]
                if b + 3 < half_width:
                    wk[i + 3] = u3 * e3[i + 3]
                    wk[j - 3] = v3 * e3[j - 3]
                u0 *= iv4
                u1 *= iv4
                u2 *= iv4
                u3 *= iv4
                v0 *= e2_4
                v1 *= e2_4
                v2 *= e2_4
                v3 *= e2_4


@njit(cache=True)
def cosine_sum_spread(k0, conj, psi0, psi1, wt, omega, amp, phase, deriv, Mr, grid):
    """Add the sources (amplitudes ``amp``, phases ``phase``; their windows from
    :func:`cosine_sum_windows`) of each grid g onto row g of ``grid`` (n_grids,
    2 (Mr // 2 + 1)): the hermitian half X[0 .. Mr/2] (real and imaginary parts interleaved)
    of the spectrum whose inverse real FFT of Mr points, times Mr, is the Gaussian-smoothed
    sum's real part, twice, on the grid of Mr points.  A point e < 0 (or past Mr/2) of a
    window is the conjugate's image: conj(c) G at -e (at Mr - e)."""
    m = grid.shape[0]
    nh = grid.shape[1] // 2
    last = nh - 1
    K = omega.shape[0]
    W = wt.shape[2]
    half_width = W // 2
    dphi = 0.5 * np.pi * deriv
    for k in range(K):
        w = omega[k]
        scale = amp[k]
        for _ in range(deriv):
            scale *= w
        for c in range(m):
            psi = phase[k] + psi0[k, c] + psi1[k, c] + dphi
            cr = scale * np.cos(psi)
            ci = scale * np.sin(psi)
            if conj[k, c]:
                ci = -ci
            e0 = k0[k, c] - half_width
            if W == 32 and e0 >= 1 and e0 + W - 1 < last:
                # the whole window inside the grid, of the default half-width: a loop of a known
                # length (it unrolls and pairs the real and imaginary parts; the same sums)
                gg = grid[c, 2 * e0 : 2 * e0 + 64]
                wk = wt[k, c, :32]
                for i in range(32):
                    t = wk[i]
                    gg[2 * i] += cr * t
                    gg[2 * i + 1] += ci * t
            elif e0 + W - 1 < last:
                i1 = 0
                if e0 < 1:
                    # the points e < 0 are the conjugate's at -e; e = 0 takes both (its real part twice)
                    for i in range(min(-e0, W)):
                        qd = -(e0 + i)
                        t = wt[k, c, i]
                        grid[c, 2 * qd] += cr * t
                        grid[c, 2 * qd + 1] -= ci * t
                    i1 = -e0
                    if i1 < W:
                        t = wt[k, c, i1]
                        grid[c, 0] += cr * t
                        grid[c, 1] += ci * t
                        grid[c, 0] += cr * t
                        grid[c, 1] -= ci * t
                    i1 += 1
                b = 2 * e0
                for i in range(i1, W):
                    t = wt[k, c, i]
                    grid[c, b + 2 * i] += cr * t
                    grid[c, b + 2 * i + 1] += ci * t
            else:
                for i in range(W):
                    e = e0 + i
                    pe = e % Mr
                    t = wt[k, c, i]
                    if pe <= last:
                        grid[c, 2 * pe] += cr * t
                        grid[c, 2 * pe + 1] += ci * t
                    qd = (Mr - pe) % Mr
                    if qd <= last:
                        grid[c, 2 * qd] += cr * t
                        grid[c, 2 * qd + 1] -= ci * t


@njit(cache=True)
def cosine_sum_spread_grid(x, x_words, omega_words, k0, conj, psi0, psi1, wt, omega, amp, phase, deriv, Mr):
    """:func:`cosine_sum_spread` onto a grid of zeros made here (n_grids, 2 (Mr // 2 + 1)),
    returned; when the positions ``x`` do not hold the bits ``x_words`` or ``omega`` the bits
    ``omega_words`` (those its layout and windows were made of; not checked where empty), an
    empty grid (0, 0) instead."""
    if (x_words.shape[0] > 0 and not same_bits(x, x_words)) or (
        omega_words.shape[0] > 0 and not same_bits(omega, omega_words)
    ):
        return np.zeros((0, 0))
    grid = np.zeros((k0.shape[1], 2 * (Mr // 2 + 1)))
    cosine_sum_spread(k0, conj, psi0, psi1, wt, omega, amp, phase, deriv, Mr, grid)
    return grid


@njit(cache=True)
def cosine_sum_gathered(x, lo, hi, ends, line, runs, off, n_grids, M, spectrum, ea, omega, n, amp, phase, deriv):
    """:func:`cosine_sum_gather` into an array made here (the shape of ``x``), returned."""
    out = np.empty(x.shape)
    cosine_sum_gather(x, lo, hi, ends, line, runs, off, n_grids, M, spectrum, ea, omega, n, amp, phase, deriv, out)
    return out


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
def _off_grid(xs, lo, hi, ends, omega, n, amp, phase, deriv):
    """The sum at a point off the grids: 0 outside [lo, hi], ``ends`` at lo and hi where not
    NaN, else term by term."""
    if not (xs >= lo and xs <= hi):
        return 0.0
    if xs == lo and not np.isnan(ends[0]):
        return ends[0]
    if xs == hi and not np.isnan(ends[1]):
        return ends[1]
    return _direct(xs, omega, n, amp, phase, deriv)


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
def cosine_sum_terms(x, omega, n, amp, phase, deriv, out):
    """out[i]: the sum (or its derivative ``deriv``) at x[i], term by term."""
    for i in range(x.shape[0]):
        out[i] = _direct(x[i], omega, n, amp, phase, deriv)


@njit(cache=True)
def cosine_sum_layout(x, lo, hi, min_run, runs, grids):
    """The uniform runs of the columns of ``x`` (S, m) and their grids (:func:`cosine_sum_runs`,
    :func:`cosine_sum_grids`; none when S < ``min_run``), written into ``runs`` (4, m): start,
    length, group, offset, and ``grids`` (2, m): x_ref, h.  Returns the number of grids and M."""
    m = x.shape[1]
    start, length, group, offset = runs[0], runs[1], runs[2], runs[3]
    if x.shape[0] < min_run:
        for c in range(m):
            start[c] = 0
            length[c] = 0
            group[c] = 0
            offset[c] = 0
        return 0, 0
    cosine_sum_runs(x, lo, hi, min_run, start, length)
    return cosine_sum_grids(x, start, length, group, offset, grids[0], grids[1])


@njit(cache=True)
def cosine_sum_factors(M, tau, ea):
    """ea[a] (a = 0 .. M/2): the Gaussian's Fourier factor that :func:`cosine_sum_gather`
    divides out, sqrt(pi / tau) exp(a^2 tau) with the inverse FFT's 1 / N and the hermitian
    sum's 2 taken (a = |j - M/2| on a grid of M points)."""
    # exp(a^2 tau) for a = |j'| by exp((a + 1)^2 tau) = exp(a^2 tau) exp((2 a + 1) tau), taken
    # afresh every 32 values
    norm = 0.5 * np.sqrt(np.pi / tau)
    half = M // 2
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


@njit(cache=True)
def cosine_sum_off(x, lo, hi, runs, grids, M, off):
    """The positions inside [lo, hi] that the grids do not give, as flat indices s m + c of
    ``x`` (S, m) written into ``off`` (S m); returns how many.  ``runs`` and ``grids`` from
    :func:`cosine_sum_layout`.  Off column c's run (rows start[c] .. start[c] + length[c] - 1),
    and on it where the position is not its group's grid x_ref + j h (the run's first row at
    j = offset[c]) to rounding of positions of the grid's size (an axle's x = front - offset
    carries the rounding of the front's), and at lo and hi (a bridge's abutments: summed term
    by term, as the line through them is, or given)."""
    S, m = x.shape
    start, length, group, offset = runs[0], runs[1], runs[2], runs[3]
    x_ref, h = grids[0], grids[1]
    tol8 = 8.0 * 2.220446049250313e-16
    n_off = 0
    for c in range(m):
        nrun = length[c]
        s0 = start[c] if nrun > 0 else S
        for r in range(S - nrun):
            s = r if r < s0 else r + nrun  # the rows before the run, then after it
            xs = x[s, c]
            if xs >= lo and xs <= hi:
                off[n_off] = s * m + c
                n_off += 1
        if nrun == 0:
            continue
        g = group[c]
        xr = x_ref[g]
        hg = h[g]
        axr = abs(xr)
        ahm = abs(hg) * M
        J0 = offset[c]
        for j in range(nrun):
            xs = x[s0 + j, c]
            if not (lo < xs < hi and abs(xs - (xr + (J0 + j) * hg)) <= tol8 * (abs(xs) + axr + ahm)):
                off[n_off] = (s0 + j) * m + c
                n_off += 1
    return n_off


@njit(cache=True)
def cosine_sum_gather(x, lo, hi, ends, line, runs, off, n_grids, M, spectrum, ea, omega, n, amp, phase, deriv, out):
    """out[s, c]: the sum at x[s, c] inside [lo, hi] (0 outside), less the line
    ``line[0] + (line[1] - line[0]) x / line[2]`` where ``line[2]`` is not NaN.  ``runs`` from
    :func:`cosine_sum_layout` (``n_grids`` grids of M points; none when M = 0), ``spectrum``
    (n_grids, N) the inverse real FFTs of N points of the grids spread by
    :func:`cosine_sum_spread`, ``ea`` the Gaussian's factors (:func:`cosine_sum_factors`).  On
    column c's run (rows start[c] .. start[c] + length[c] - 1) from its group's grid (the run's
    first row at j = offset[c]); at the positions ``off`` (:func:`cosine_sum_off`) term by
    term, or at lo and hi ``ends[0]``, ``ends[1]`` where they are not NaN (the sums at lo and
    hi taken term by term before)."""
    S, m = x.shape
    start, length, group, offset = runs[0], runs[1], runs[2], runs[3]
    N = spectrum.shape[1] if M > 0 else 1
    half = M // 2
    for c in range(m):
        nrun = length[c]
        s0 = start[c] if nrun > 0 else S
        for s in range(s0):
            out[s, c] = 0.0
        for s in range(s0 + nrun, S):
            out[s, c] = 0.0
        if nrun == 0:
            continue
        # the grid's values at j = J0 .. J0 + nrun - 1: x[j' mod N] times the factor, j' = j - M/2
        # (j' < 0, then j' >= 0: two loops without a branch)
        sg = spectrum[group[c]]
        J0 = offset[c]
        split = min(nrun, max(0, half - J0))
        ov = out[s0 : s0 + nrun, c]
        for j in range(split):
            ov[j] = sg[J0 + j - half + N] * ea[half - J0 - j]
        for j in range(split, nrun):
            ov[j] = sg[J0 + j - half] * ea[J0 + j - half]
    for i in range(off.shape[0]):
        f = off[i]
        s = f // m
        c = f - s * m
        out[s, c] = _off_grid(x[s, c], lo, hi, ends, omega, n, amp, phase, deriv)
    if not np.isnan(line[2]):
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
def positions_fingerprint(x):
    """A 64-bit hash of the bits of ``x`` (float64, C-contiguous), to find a layout kept for
    equal positions (equality is then checked bit for bit, :func:`same_bits`): the sums of
    the words and of the words times their index + 1 (mod 2^64, in a loop that vectorises),
    mixed."""
    a = x.reshape(-1).view(np.uint64)
    s0 = np.uint64(0)
    s1 = np.uint64(0)
    for i in range(a.shape[0]):
        v = a[i]
        s0 += v
        s1 += v * np.uint64(i + 1)
    m = np.uint64(0x9E3779B97F4A7C15)
    h = (s0 * m) ^ s1
    h ^= h >> np.uint64(31)
    return (h * m) ^ np.uint64(a.shape[0])


@njit(cache=True)
def same_bits(x, words):
    """True when ``x`` (float64, C-contiguous) holds the bits ``words`` (uint64, 1-D)."""
    a = x.reshape(-1).view(np.uint64)
    if a.shape[0] != words.shape[0]:
        return False
    acc = np.uint64(0)
    for i in range(a.shape[0]):  # no exit inside: the loop vectorises
        acc |= a[i] ^ words[i]
    return acc == np.uint64(0)
