"""The Wk filter and the exponential average: this package's compiled kernels against
``scipy.signal.sosfilt`` and ``scipy.signal.lfilter``, and what importing scipy.signal costs.

    python benchmarks/comfort_filters.py

Prints, for one location of 2001 samples (a continuous crossing's N = 2000) and for nine
side by side, the fastest of 30 calls of each, whether the numbers are the same bit for bit,
the import time of ``scipy.signal`` in a fresh interpreter (what a sweep worker would pay
once) and ``comfort_metrics`` of nine locations.
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np


def _best(f, n=30):
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return min(ts)


def main() -> int:
    import scipy.signal as ss

    from bridgevib import comfort as cf

    dt = 0.0015
    sos = cf.wk_sos(1.0 / dt)
    a = np.random.default_rng(0).standard_normal((2001, 9)) * 0.1
    x = np.ascontiguousarray(a[:, 0])
    g = np.exp(-dt / 1.0)
    sq = x * x
    cf.comfort_metrics(a, dt)
    same_sos = np.array_equal(cf.sos_filter(sos, x), ss.sosfilt(sos, x))
    same_exp = np.array_equal(cf._exp_average(sq, g), ss.lfilter([1 - g], [1, -g], sq))
    rows = [
        ("Wk filter, 1 location: kernel", _best(lambda: cf._sosfilt_kernel(sos, x, np.empty_like(x)))),
        ("Wk filter, 1 location: scipy.signal.sosfilt", _best(lambda: ss.sosfilt(sos, x))),
        ("Wk filter, 9 locations: scipy.signal.sosfilt(axis=0)", _best(lambda: ss.sosfilt(sos, a, axis=0))),
        ("exponential average: kernel", _best(lambda: cf._exp_average(sq, g))),
        ("exponential average: scipy.signal.lfilter", _best(lambda: ss.lfilter([1 - g], [1, -g], sq))),
        ("comfort_metrics, 9 locations", _best(lambda: cf.comfort_metrics(a, dt))),
    ]
    code = "import time; t = time.perf_counter(); import scipy.signal; print(time.perf_counter() - t)"
    imp = min(
        float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout) for _ in range(3)
    )
    for name, t in rows:
        print(f"{name:<55} {t * 1e6:9.1f} us")
    print(f"{'import scipy.signal in a fresh interpreter (best of 3)':<55} {imp:9.2f} s")
    print(f"same numbers: sosfilt {same_sos}, lfilter {same_exp}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
