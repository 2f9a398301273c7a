"""The continuous engine's kernels other than the step loop, alone, on the arguments of real
crossings: the statics (``crossing_statics``), the axle coefficients and the modal step matrices.

    PYTHONPATH=<tree> python benchmarks/statics_kernel.py [--calls 200] [--rounds 5]

Runs a crossing of each benchmark bridge (N = 2000, the rough road), keeps the arguments its
calls got, and times on them, the fastest of ``rounds`` rounds of ``calls`` calls, in ms per
call (thread time, so that a round descheduled on this shared machine does not count):

* ``crossing_statics`` with the static response (``with_static=True``: the first case of each
  speed in a sweep, every draw of a Monte Carlo study) and without (the others);
* ``axle_coefficients``: the axle coefficients as a new speed computes them, the outputs'
  allocation included (``simulate._axle_coefficients`` with its memo emptied); and
  ``axle_coefficients_without_statics``: the same for a crossing without statics (a compact
  row's: no Q and G);
* ``modal_step_matrices``: the same for the modal step matrices (``simulate._modal_step_matrices``).

With ``--montecarlo N``, instead: N new draws of the benchmark's Monte Carlo study
(``cases.montecarlo_grid``) run the way a worker runs them (``sweeps.rows``), each of these kernels
and the step loop timed where the engine calls it (thread time per case, the round with the
fastest cases of ``rounds``; ``axle_coefficients`` with its outputs' allocation, as above).

Alternate two trees to compare them: a timing on this shared machine means little alone.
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


def _best(f, calls: int, rounds: int) -> float:
    """The fastest round's thread time per call of ``f()``, s."""
    f()
    best = float("inf")
    for _ in range(rounds):
        t = time.thread_time()
        for _ in range(calls):
            f()
        best = min(best, (time.thread_time() - t) / calls)
    return best


def montecarlo(n_cases: int, rounds: int) -> dict:
    """Thread time per case (ms) of each kernel but the step loop, and of the step loop, where a
    Monte Carlo draw's engine call runs them: the round whose cases ran fastest of ``rounds`` rounds
    of ``n_cases`` new draws."""
    import tempfile

    import sweeps
    from bridgevib.continuous import simulate
    from sweeps import rows

    with tempfile.TemporaryDirectory() as d:
        plan = sweeps.plan(cases.montecarlo_grid(3 + n_cases * rounds, Path(d)))
    specs = [rows.spec_dict(c) for c in plan.cases]
    build = rows.resolve_builder(None)
    rows.run_batch(specs[:3], None)  # load the kernels
    acc: dict = {}
    wrapped = (
        (simulate, "_axle_coefficients", "axle_coefficients"),
        (simulate._cs, "modal_step_matrices", "modal_step_matrices"),
        (simulate._cs, "crossing_statics", "crossing_statics"),
        (simulate._cs, "integrate_crossing_modal", "step_loop"),
    )
    originals = [getattr(mod, name) for mod, name, _ in wrapped]

    def timed(f, label):
        def g(*args):
            t = time.thread_time()
            r = f(*args)
            acc[label] = acc.get(label, 0.0) + time.thread_time() - t
            return r

        return g

    for (mod, name, label), f in zip(wrapped, originals, strict=True):
        setattr(mod, name, timed(f, label))
    best = None
    try:
        for r in range(rounds):
            acc.clear()
            t = time.thread_time()
            for s in specs[3 + r * n_cases : 3 + (r + 1) * n_cases]:
                rows._case_rows(s, build, False, [])
            acc["case"] = time.thread_time() - t
            if best is None or acc["case"] < best["case"]:
                best = dict(acc)
    finally:
        for (mod, name, _), f in zip(wrapped, originals, strict=True):
            setattr(mod, name, f)
    return {k: v / n_cases * 1e3 for k, v in best.items()}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--calls", type=int, default=200)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--montecarlo", type=int, default=0, metavar="N")
    a = p.parse_args(argv)
    if a.montecarlo:
        out = montecarlo(a.montecarlo, a.rounds)
        others = sum(v for k, v in out.items() if k not in ("case", "step_loop"))
        print(" ".join(f"{k} {v:.3f} ms" for k, v in out.items()), f"others/step_loop {others / out['step_loop']:.2f}")
        return

    import numpy as np

    from bridgevib.continuous import simulate
    from bridgevib.continuous._kernels import step

    kernel = step.crossing_statics
    helpers = {name: getattr(simulate, name) for name in ("_axle_coefficients", "_modal_step_matrices")}
    seen = {}

    def spy(name, f):
        def g(*args):
            seen[name] = args
            return f(*args)

        return g

    for bridge in BRIDGES:
        seen.clear()
        simulate._cs.crossing_statics = spy("statics", kernel)
        for name, f in helpers.items():
            setattr(simulate, name, spy(name, f))
        try:
            cases.run_case(cases.continuous_case(bridge, True))
        finally:
            simulate._cs.crossing_statics = kernel
            for name, f in helpers.items():
                setattr(simulate, name, f)
        coeffs, Y, P, Pst, out, _ = seen["statics"]
        out = step.Statics(*(np.empty_like(x) for x in out))
        line = [f"{bridge}:"]
        for with_static in (True, False):
            args = (coeffs, Y, P, Pst, out, with_static)
            t = _best(lambda args=args: kernel(*args), a.calls, a.rounds)
            line.append(f"with_static={with_static} {t * 1e3:.3f} ms")

        def axle_coefficients(statics=True):
            simulate._AXLE_COEFFICIENTS.clear()
            helpers["_axle_coefficients"](*seen["_axle_coefficients"][:5], statics)

        def modal_step_matrices():
            simulate._MODAL_STEP_MATRICES.clear()
            helpers["_modal_step_matrices"](*seen["_modal_step_matrices"])

        for name, f in (
            ("axle_coefficients", axle_coefficients),
            ("axle_coefficients_without_statics", lambda: axle_coefficients(False)),
            ("modal_step_matrices", modal_step_matrices),
        ):
            line.append(f"{name} {_best(f, a.calls, a.rounds) * 1e3:.3f} ms")
        print(" ".join(line), flush=True)


if __name__ == "__main__":
    main()
