"""Where a Monte Carlo case's time goes, in this process, phase by phase.

    python benchmarks/montecarlo_breakdown.py [--cases 120] [--rounds 3]

Plans the benchmark's Monte Carlo study (``cases.montecarlo_grid``: the three-span crossing,
a new ISO 8608 road of 400 harmonics, speed, weight, suspension and friction each draw) and
runs ``--cases`` new draws per round the way a worker does (``sweeps.rows``), timing each
phase of every case: the build, ``parameters()``, the engine call (and within it the step
loop, ``info["kernel_wall_time_s"]``, and all compiled kernels,
``info["kernels_wall_time_s"]``), the peak columns, the comfort columns (``comfort``, and
within it the compiled kernel, ``comfort_kernel``) and the compact row; then the whole row of
the same case again (``case_again``: the memos of its speed now kept, as a deterministic
sweep's cases find them), and at the end of the round the batch's Arrow table of those rows
(``batch_table``, per case).  ``rows_python`` is the worker's Python around the engine call
that these phases measure: peaks, comfort without its kernel, compact row and batch table.
Prints the round with the fastest total, per case in ms (load only ever lengthens a timing).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cases  # noqa: E402

PHASES = (
    "build",
    "parameters",
    "call",
    "step_loop",
    "kernels",
    "peaks",
    "comfort",
    "comfort_kernel",
    "compact_row",
    "case_again",
    "batch_table",
)
#: the phases of a new case, one after another
NEW_CASE = ("build", "parameters", "call", "peaks", "comfort", "compact_row")


def _timed_comfort_kernel(acc: dict):
    """Wrap the comfort metrics' compiled kernel so that its time adds to ``acc``."""
    import bridgevib.comfort as comfort

    kernel = comfort._comfort_metrics_kernel

    def timed(*args):
        t = time.perf_counter()
        kernel(*args)
        acc["comfort_kernel"] += time.perf_counter() - t

    return kernel, timed


def breakdown(n_cases: int = 120, rounds: int = 3) -> dict:
    import bridgevib.comfort as comfort
    import sweeps
    from sweeps import rows

    # a tree whose compact rows are made from the peaks of their quantities alone and kept as
    # one record per case, the batch's columns made from all of them
    compact_peaks = getattr(rows, "_compact_peaks", None)
    compact_row = getattr(rows, "_compact_row", None) or rows._compact_block

    with tempfile.TemporaryDirectory() as d:
        plan = sweeps.plan(cases.montecarlo_grid(3 + n_cases * rounds, Path(d)))
    specs = [rows.spec_dict(c) for c in plan.cases]
    build = rows.resolve_builder(None)
    rows.run_batch(specs[:3], None)  # load the kernels
    passes = []
    for r in range(rounds):
        acc = dict.fromkeys(PHASES, 0.0)
        previous: list = []
        blocks = []
        kernel, comfort._comfort_metrics_kernel = _timed_comfort_kernel(acc)
        for s in specs[3 + r * n_cases : 3 + (r + 1) * n_cases]:
            t0 = time.perf_counter()
            c = rows._build(s, build, previous)
            t1 = time.perf_counter()
            head = rows._head(s, c.parameters())
            c = build.reporting_only(c, rows.COMPACT_QUANTITIES)  # what a compact row asks for
            t2 = time.perf_counter()
            res = c.run(raise_on_failure=True)
            t3 = time.perf_counter()
            if compact_peaks is not None:
                locations, cols = compact_peaks(res, {})
            else:
                locations, cols = res.peak_columns("si", {}, arrays=True)
            t4 = time.perf_counter()
            cols.update(rows._comfort_columns(res, locations))
            t5 = time.perf_counter()
            compact_row(head, locations, cols)
            t6 = time.perf_counter()
            comfort._comfort_metrics_kernel = kernel  # the case again: its kernel not timed
            blocks.append(rows._case_rows(s, build, False, [])[0])
            comfort._comfort_metrics_kernel = _timed_comfort_kernel(acc)[1]
            t7 = time.perf_counter()
            for k, v in zip(PHASES[:3], (t1 - t0, t2 - t1, t3 - t2), strict=True):
                acc[k] += v
            for k, v in zip(
                ("peaks", "comfort", "compact_row", "case_again"), (t4 - t3, t5 - t4, t6 - t5, t7 - t6), strict=True
            ):
                acc[k] += v
            acc["step_loop"] += res.info["kernel_wall_time_s"]
            acc["kernels"] += res.info["kernels_wall_time_s"]
        comfort._comfort_metrics_kernel = kernel
        t = time.perf_counter()
        rows._batch_table(blocks)
        acc["batch_table"] += time.perf_counter() - t
        passes.append({k: v / n_cases for k, v in acc.items()})
    best = min(passes, key=lambda p: sum(p[k] for k in NEW_CASE))
    best["python_in_call"] = best["call"] - best["kernels"]
    best["new_case"] = sum(best[k] for k in NEW_CASE)
    best["rows_python"] = best["peaks"] + best["comfort"] - best["comfort_kernel"] + best["compact_row"]
    best["rows_python"] += best["batch_table"]
    return best


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=120)
    p.add_argument("--rounds", type=int, default=3)
    a = p.parse_args(argv)
    out = breakdown(a.cases, a.rounds)
    print(f"{a.cases} Monte Carlo draws per round, the fastest of {a.rounds}; ms per case")
    for k, v in out.items():
        print(f"{k:16s} {v * 1e3:8.3f}")


if __name__ == "__main__":
    main()
