"""Numba kernels of the simple-span engine: the step-by-step integration (:mod:`.step`)."""
