"""Private Numba kernels. They see only arrays and scalars and write into preallocated outputs.

:data:`STEP_KERNEL_REPEATS` is a switch of the benchmark suite only (docs/performance.md,
"Regression checks"): the environment variable ``BRIDGEVIB_BENCH_REPEAT_STEP_KERNEL = k``
makes every engine call its step kernel ``k`` times on the same inputs (the same results,
``k`` times the work), so that the regression check can be shown to catch a slower kernel.
"""

import os

#: The benchmark switch's environment variable.
REPEAT_ENV = "BRIDGEVIB_BENCH_REPEAT_STEP_KERNEL"


def _step_kernel_repeats() -> int:
    raw = os.environ.get(REPEAT_ENV, "1")
    try:
        k = int(raw)
    except ValueError:
        k = 0
    if not 1 <= k <= 100:
        from ..errors import InputError

        raise InputError(REPEAT_ENV, raw, "an integer in [1, 100] (a switch of the benchmark suite; unset it)")
    return k


#: Times each engine runs its step kernel per crossing (1 unless the benchmark switch is set).
STEP_KERNEL_REPEATS = _step_kernel_repeats()
