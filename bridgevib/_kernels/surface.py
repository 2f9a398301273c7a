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
