"""Where one sweep case's time goes, against the flop bound of its step loop, in one run.

    python benchmarks/case_breakdown.py [--cases 240] [--rounds 3] [--json FILE]

Runs the cases of the benchmark's roughness grid (``cases.sweep_grid``: the three-span
crossing, N = 2000, speeds x wave counts x amplitudes) in this process, the way a worker runs
a batch (``sweeps.rows``), and times each phase of every case: the build (parse and validate
the case dict), ``parameters()``, the engine call (split into its step loop, its other
compiled kernels and the Python around them), the peak table, and the rest of the row
(comfort band, US-unit columns, the Arrow table of the batch).  Each phase is the fastest of
``rounds`` passes over all cases (load only ever lengthens a timing), per case, in ms and as a
multiple of the step loop's flop bound, measured by the rate probe of ``flops.py`` around
the passes.

Issue 13 asks for a sweep's wall time per case on two workers of at most 2 x the bound; this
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
    probe = flops.RateProbe()
    rates = [probe.rate()]
    best: dict[str, float] = {}
    info = None
    for _ in range(rounds):
        acc = dict.fromkeys(("build", "parameters", "call", "step_loop", "other_kernels", "peak_table", "row"), 0.0)
        for s in specs:
            t0 = time.perf_counter()
            c = build_case(copy_tree(s["case"]))
            t1 = time.perf_counter()
            c.parameters()
            t2 = time.perf_counter()
            r = c.run()
            t3 = time.perf_counter()
            r.peak_columns("si", {})
            t4 = time.perf_counter()
            acc["build"] += t1 - t0
            acc["parameters"] += t2 - t1
            acc["call"] += t3 - t2
            acc["step_loop"] += r.info["kernel_wall_time_s"]
            acc["other_kernels"] += r.info["kernels_wall_time_s"] - r.info["kernel_wall_time_s"]
            acc["peak_table"] += t4 - t3
            info = r.info
        # the whole worker's batch, the same cases: what is left is the row and the Arrow table
        t = time.perf_counter()
        for b in range(0, len(specs), 128):
            rows.run_batch(specs[b : b + 128], build)
        batch = time.perf_counter() - t
        acc["row"] = batch - acc["build"] - acc["parameters"] - acc["call"] - acc["peak_table"]
        acc["worker_batch"] = batch
        rates.append(probe.rate())
        for k, v in acc.items():
            best[k] = min(best.get(k, float("inf")), v / len(specs))
    best["python_in_call"] = best["call"] - best["step_loop"] - best["other_kernels"]
    ops = info["n_steps"] * flops.continuous_step_flops(info["n_coordinates"], info["n_axles"], info["iterations_mean"])
    bound = ops / max(rates)
    order = ("build", "parameters", "step_loop", "other_kernels", "python_in_call", "peak_table", "row", "worker_batch")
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
