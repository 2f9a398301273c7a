"""The continuous engine's statics kernel alone (``crossing_statics``), on the arguments of real
crossings.

    PYTHONPATH=<tree> python benchmarks/statics_kernel.py [--calls 200] [--rounds 5]

Runs a crossing of each benchmark bridge (N = 2000, the rough road), keeps the arguments its
call of ``crossing_statics`` got, and times the kernel on them: with the static response
(``with_static=True``, the first case of each speed in a sweep) and without (the others), the
fastest of ``rounds`` rounds of ``calls`` calls, in ms per call.  Alternate two trees to compare
them: a timing on this shared machine means little alone.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import cases  # noqa: E402

BRIDGES = ("three-span 64-80-64", "three-span 40-50-40", "two-span 80-80")


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--calls", type=int, default=200)
    p.add_argument("--rounds", type=int, default=5)
    a = p.parse_args(argv)

    import numpy as np

    from bridgevib.continuous import simulate
    from bridgevib.continuous._kernels import step

    kernel = step.crossing_statics
    seen = []

    def spy(*args):
        seen.append(args)
        return kernel(*args)

    for bridge in BRIDGES:
        seen.clear()
        simulate._cs.crossing_statics = spy
        try:
            cases.run_case(cases.continuous_case(bridge, True))
        finally:
            simulate._cs.crossing_statics = kernel
        coeffs, Y, P, Pst, out, _ = seen[-1]
        out = step.Statics(*(np.empty_like(x) for x in out))
        line = [f"{bridge}:"]
        for with_static in (True, False):
            best = float("inf")
            for _ in range(a.rounds):
                t = time.perf_counter()
                for _ in range(a.calls):
                    kernel(coeffs, Y, P, Pst, out, with_static)
                best = min(best, (time.perf_counter() - t) / a.calls)
            line.append(f"with_static={with_static} {best * 1e3:.3f} ms")
        print(" ".join(line), flush=True)


if __name__ == "__main__":
    main()
