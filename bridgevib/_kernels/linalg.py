"""Small dense linear algebra shared by the kernels (no allocation, no BLAS: the systems
are a few unknowns, solved once or more per step)."""

from numba import njit


@njit(cache=True)
def lu_factor(A, piv):
    """In-place LU factorisation with partial pivoting (A = P L U)."""
    n = A.shape[0]
    for k in range(n):
        p = k
        amax = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > amax:
                amax = abs(A[i, k])
                p = i
        piv[k] = p
        if p != k:
            for c in range(n):
                tmp = A[k, c]
                A[k, c] = A[p, c]
                A[p, c] = tmp
        if A[k, k] == 0.0:
            return False
        for i in range(k + 1, n):
            A[i, k] /= A[k, k]
            f = A[i, k]
            for c in range(k + 1, n):
                A[i, c] -= f * A[k, c]
    return True


@njit(cache=True)
def lu_solve(LU, piv, b, x):
    """Solve with the factors of :func:`lu_factor`; ``b`` is left unchanged."""
    n = LU.shape[0]
    for i in range(n):
        x[i] = b[i]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = x[k]
            x[k] = x[p]
            x[p] = tmp
    for i in range(n):
        s = x[i]
        for c in range(i):
            s -= LU[i, c] * x[c]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i]
        for c in range(i + 1, n):
            s -= LU[i, c] * x[c]
        x[i] = s / LU[i, i]
