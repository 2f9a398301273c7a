"""Where one sweep case's time goes, against the flop bound of its step loop, in one run.

    python benchmarks/case_breakdown.py [--cases 240] [--rounds 3] [--json FILE]

Runs the cases of the benchmark's roughness grid (``cases.sweep_grid``: the three-span
crossing, N = 2000, speeds x wave counts x amplitudes) in this process, the way a worker runs
a batch (``sweeps.rows``), and times each phase of every case: the build (parse and validate
the case dict, or only its road when the case before differs in nothing else, as a worker
builds it), ``parameters()``, the engine call (split into its step loop, its other
compiled kernels and the Python around them), the peak table, the rest of the worker's row
(comfort band, US-unit columns, the row's lists: the case run again as the worker runs it,
minus the phases above) and the Arrow table of each batch of 128; and, timed apart,
``prepare_crossing`` of the case again (the part of the Python in the call that makes the step
kernels' arrays, with the memos as the case left them).  The phases come from the fastest of
``rounds`` passes over all cases (load only ever lengthens a timing), per case, in ms and as a
multiple of the step loop's flop bound (the rate probe of ``flops.py``, the highest rate
measured around the passes).  ``worker_case`` is the whole of a case in a worker, but the
part file's write.

Against the goal of a sweep's wall time per case on two workers of at most 2 x the bound, this
shows how much of that each phase takes on its own (on one core).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import cases  # noqa: E402
import flops  # noqa: E402


def _prepare(case) -> None:
    """``prepare_crossing`` of a built continuous case, with the arguments its ``run`` passes."""
    from bridgevib.continuous import prepare_crossing
    from bridgevib.continuous.initial import SMOOTH

    load, initial = (case.traffic, SMOOTH) if case.traffic is not None else (case.vehicle, case.initial)
    prepare_crossing(case.beam, load, case.surface, initial, case.solver, case.model, case.steps)


def breakdown(n_cases: int = 240, rounds: int = 3) -> dict:
    import sweeps
    from bridgevib.case import build_case
    from sweeps import rows
    from sweeps.grid import copy_tree

    n_speeds = 2 if n_cases <= 240 else 10
    n_amps = max(1, n_cases // (n_speeds * 12))
    with tempfile.TemporaryDirectory() as d:
        plan = sweeps.plan(cases.sweep_grid(n_speeds, 12, n_amps, Path(d)))
    specs = [rows.spec_dict(c) for c in plan.cases]
    build = rows.resolve_builder(None)
    rows.run_batch(specs[:3], None)  # load the kernels
    from_before = hasattr(rows, "_build")  # a tree whose workers build a case from the one before
    probe = flops.RateProbe()
    rates = [probe.rate()]
    passes = []
    info = None
    for _ in range(rounds):
        acc = dict.fromkeys(
            (
                "build",
                "parameters",
                "call",
                "step_loop",
                "other_kernels",
                "peak_table",
                "case_row",
                "batch_table",
                "prepare_crossing",
            ),
            0.0,
        )
        blocks = []
        made, worker = [], []  # the last case built, for the builds from it (a worker's, each kept apart)
        for s in specs:
            t0 = time.perf_counter()
            # the build as a worker makes it: from the case before where only the road differs
            c = rows._build(s, build, made) if from_before else build_case(copy_tree(s["case"]))
            t1 = time.perf_counter()
            c.parameters()
            t2 = time.perf_counter()
            r = c.run()
            t3 = time.perf_counter()
            r.peak_columns("si", {})
            t4 = time.perf_counter()
            # the same case, as a worker runs it
            blocks.append(rows._case_rows(s, build, False, *([worker] if from_before else []))[0])
            t5 = time.perf_counter()
            acc["build"] += t1 - t0
            acc["parameters"] += t2 - t1
            acc["call"] += t3 - t2
            acc["step_loop"] += r.info["kernel_wall_time_s"]
            acc["other_kernels"] += r.info["kernels_wall_time_s"] - r.info["kernel_wall_time_s"]
            acc["peak_table"] += t4 - t3
            acc["case_row"] += t5 - t4
            t6 = time.perf_counter()
            _prepare(c)  # the case's crossing arrays again, as its call made them (a part of python_in_call)
            acc["prepare_crossing"] += time.perf_counter() - t6
            info = r.info
        for b in range(0, len(blocks), 128):  # the worker's Arrow table of each batch of 128
            t = time.perf_counter()
            rows._batch_table(blocks[b : b + 128])
            acc["batch_table"] += time.perf_counter() - t
        rates.append(probe.rate())
        passes.append({k: v / len(specs) for k, v in acc.items()})
    # the pass with the fastest whole row (load only ever lengthens a timing), all its phases
    best = dict(min(passes, key=lambda p: p["case_row"] + p["batch_table"]))
    # what the worker's row adds to the case's own work: comfort, US columns, the row's lists
    best["rest_of_row"] = best["case_row"] - best["build"] - best["parameters"] - best["call"] - best["peak_table"]
    best["worker_case"] = best["case_row"] + best["batch_table"]
    best["python_in_call"] = best["call"] - best["step_loop"] - best["other_kernels"]
    ops = info["n_steps"] * flops.continuous_step_flops(info["n_coordinates"], info["n_axles"], info["iterations_mean"])
    bound = ops / max(rates)
    order = (
        "build",
        "parameters",
        "step_loop",
        "other_kernels",
        "python_in_call",
        "prepare_crossing",
        "peak_table",
        "rest_of_row",
        "batch_table",
        "worker_case",
    )
    return {
        "n_cases": len(specs),
        "rounds": rounds,
        "step_bound_s": bound,
        "per_case_s": {k: best[k] for k in order},
        "per_case_over_step_bound": {k: best[k] / bound for k in order},
    }


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=240)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--json", type=Path)
    a = p.parse_args(argv)
    out = breakdown(a.cases, a.rounds)
    print(f"{out['n_cases']} cases, fastest of {out['rounds']} passes; step bound {out['step_bound_s'] * 1e3:.3f} ms")
    print(f"{'phase':16s} {'ms per case':>12s} {'x step bound':>13s}")
    for k, v in out["per_case_s"].items():
        print(f"{k:16s} {v * 1e3:12.3f} {out['per_case_over_step_bound'][k]:13.2f}")
    if a.json:
        a.json.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
