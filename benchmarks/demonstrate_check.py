"""Demonstration that the regression check (``bridgevib bench --quick --check``) passes a
correct build and fails a slow one, with one core of the machine kept busy.

    python benchmarks/demonstrate_check.py [--runs 3]

Starts a process that keeps one core busy (a Python busy loop), then runs the check
``--runs`` times as it is, and ``--runs`` times with the benchmark switch
``BRIDGEVIB_BENCH_REPEAT_STEP_KERNEL=2`` (every step kernel does its work twice).  Prints
each run's exit status and the lines the check wrote; exits 0 when every plain run passed
and every switched run failed.  docs/performance.md, "Regression checks", shows its output.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--no-busy", action="store_true", help="do not keep a core busy")
    a = ap.parse_args()
    busy = None if a.no_busy else subprocess.Popen([sys.executable, "-c", "while True: pass"])
    ok = True
    try:
        for switch in ("1", "2"):
            env = dict(os.environ, BRIDGEVIB_BENCH_REPEAT_STEP_KERNEL=switch)
            for i in range(a.runs):
                t = time.perf_counter()
                p = subprocess.run(
                    [sys.executable, "-m", "bridgevib.cli", "bench", "--quick", "--check"],
                    capture_output=True,
                    text=True,
                    env=env,
                )
                wall = time.perf_counter() - t
                expect = 0 if switch == "1" else 1
                ok &= p.returncode == expect
                print(
                    f"switch {switch} run {i + 1}: exit {p.returncode} "
                    f"({'as expected' if p.returncode == expect else 'NOT as expected'}), {wall:.0f} s",
                    flush=True,
                )
                for line in p.stderr.splitlines():
                    if line.startswith(("checked", "regression", "measurement", "no ratio")):
                        print("    " + line, flush=True)
    finally:
        if busy is not None:
            busy.kill()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
