"""What a cold start compiles, and how long each compile takes.

    python benchmarks/compile_times.py [--case three_span_rough] [--opt 3] [--quantities acceleration]

Runs one case (an example shipped with the package, N = 2000) in a fresh process with an empty
Numba cache (a temporary ``NUMBA_CACHE_DIR``) and ``NUMBA_OPT`` as given, and prints every
compile that numba reports (``numba.core.event``, kind ``numba:compile``), nested as numba
nests them: when it started after the process began, how long it took (its nested compiles
included), the function and its first argument types.  Then the import time, the case's
whole time and the total.  ``--quantities`` sets ``[output] quantities`` (e.g.
``acceleration``: the statics kernel is then never compiled).

For the cold start of a one-case ``sweep run`` (``startup.cold_s``), this shows where the
compile time goes, kernel by kernel.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import sys, time
t_start = time.perf_counter()
from numba.core import event
records = []

class Listener(event.Listener):
    def on_start(self, ev):
        records.append(("start", time.perf_counter(), ev.data["dispatcher"].py_func.__qualname__, str(ev.data["args"])))

    def on_end(self, ev):
        records.append(("end", time.perf_counter(), None, None))

event.register("numba:compile", Listener())
import bridgevib
from bridgevib.examples import resolve_case_file
t_import = time.perf_counter() - t_start
d = bridgevib.load_case(resolve_case_file(sys.argv[1]))
d.setdefault("solver", {})["n_steps"] = 2000
if sys.argv[2]:
    d.setdefault("output", {})["quantities"] = sys.argv[2].split(",")
t = time.perf_counter()
bridgevib.build_case(d).run()
t_case = time.perf_counter() - t
stack, top = [], 0.0
for kind, when, name, args in records:
    if kind == "start":
        stack.append((when, name, args))
    else:
        t0, name, args = stack.pop()
        if not stack:
            top += when - t0
        print(f"{'  ' * len(stack)}{t0 - t_start:7.2f} s  +{when - t0:6.2f} s  {name}  {args[:70]}")
print(f"import {t_import:.2f} s; the case {t_case:.2f} s, of which compiling {top:.2f} s; "
      f"total {time.perf_counter() - t_start:.2f} s")
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="three_span_rough")
    ap.add_argument("--opt", default="3", help="NUMBA_OPT (0-3)")
    ap.add_argument("--quantities", default="", help="comma-separated [output] quantities")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, NUMBA_OPT=a.opt)
        subprocess.run([sys.executable, "-c", CHILD, a.case, a.quantities], env=env, check=True)


if __name__ == "__main__":
    main()
