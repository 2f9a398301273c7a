"""Numba kernels of the continuous engine: moment distribution (:mod:`.moment_distribution`) and
the step-by-step integration (:mod:`.step`)."""
