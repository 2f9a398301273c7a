"""Column-wise signed peaks of a history array (the value of largest magnitude, with its
sign, and its row), NaN-safe, in one pass over the rows."""

import numpy as np
from numba import njit


@njit(cache=True)
def signed_peaks(values, peak, index):
    """values (S, k); fill peak (k,) and index (k,) in place; index -1 where a column is
    all NaN (its peak is NaN).  Ties keep the first row, as numpy.argmax does."""
    S, k = values.shape
    best = np.full(k, -1.0)
    for j in range(k):
        index[j] = -1
        peak[j] = np.nan
    for s in range(S):
        for j in range(k):
            v = values[s, j]
            a = abs(v)
            if a > best[j]:  # False for NaN
                best[j] = a
                index[j] = s
                peak[j] = v
