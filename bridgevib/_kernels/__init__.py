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


def compiled(*dispatchers) -> bool:
    """Whether every ``@njit(cache=True)`` kernel given has a compiled version in Numba's cache
    for the current source (so that a call loads it instead of compiling); True when Numba's
    cache cannot be read (no notice then)."""
    try:
        return all(bool(d._cache._cache_file._load_index()) for d in dispatchers)
    except Exception:  # noqa: BLE001 - a private Numba interface: assume compiled
        return True


#: The one-line notice of a first run (printed on stderr by the command line).
COMPILE_NOTICE = "compiling the numerical kernels (first run only; they are cached for the next runs) ..."
