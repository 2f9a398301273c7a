"""The benchmark's Monte Carlo sweep run alone, round after round, with what its time is made of.

    python benchmarks/montecarlo_sweep.py [--cases 1200] [--rounds 3] [--jobs 2]

Plans ``cases.montecarlo_grid`` (the three-span crossing, a new ISO 8608 road of 400 harmonics,
speed, weight, suspension and friction each draw; compact rows with the comfort metrics), warms
the workers on a small sweep, then runs it ``--rounds`` times (``sweeps.run_plan``, overwriting)
and prints, each round, the wall time per case, the cases' own ``wall_time_s`` summed over the
workers (the time in the cases), the wall time outside them (the part files, the consolidation,
the parent's work and the end's imbalance) and the compiled kernels' share.  The same sweep as
``bridgevib bench``'s ``test_montecarlo_sweep``, without the engine and the rate probes around it.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cases  # noqa: E402


def main(argv=None) -> None:
    import pandas as pd

    import sweeps

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=1200)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--jobs", type=int, default=2)
    a = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        plan = sweeps.plan(cases.montecarlo_grid(a.cases, d))
        (d / "warm").mkdir()
        sweeps.run(cases.montecarlo_grid(8, d / "warm"), out=d / "warm" / "o", jobs=a.jobs)
        n = len(plan)
        for r in range(a.rounds):
            t = time.perf_counter()
            s = sweeps.run_plan(plan, out=d / "out", jobs=a.jobs, overwrite=True)
            wall = time.perf_counter() - t
            assert s.ok
            df = pd.read_parquet(d / "out" / "results.parquet", columns=["wall_time_s", "kernel_time_s"])
            own = float(df["wall_time_s"].sum()) / a.jobs
            print(
                f"round {r + 1}: {wall:.2f} s, {wall / n * 1e3:.2f} ms a case on {a.jobs} workers; in the cases "
                f"{own / n * 1e3:.2f} ms, outside them {(wall - own) / n * 1e3:.2f} ms; kernels "
                f"{float(df['kernel_time_s'].sum()) / n * 1e3:.2f} ms a case in a worker"
            )


if __name__ == "__main__":
    main()
