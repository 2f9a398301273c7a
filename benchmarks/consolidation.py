"""How long a sweep's serial end takes: the consolidation of its part files into results.parquet.

    PYTHONPATH=<tree> python benchmarks/consolidation.py [--runs 2] [--jobs 2] [--early-reads alternate]

Runs the 2400-case benchmark sweep (``cases.sweep_grid(10, 12, 20)``, the one of
``test_sweep_throughput``) ``--runs`` times after a warm-up, and times, in each run, the whole
sweep, ``sweeps.storage.consolidate`` (the part files into the dataset, after the last batch)
and, where the tree has them (``sweeps.storage.VerifiedParts``), the parent's reads of each part
while the workers ran (``add``, when a core waits for the parent: fewer workers than cores;
their time overlaps the workers').  Prints one line per run,
in seconds.  Speed is compared, never asserted: alternate two trees to compare them.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import cases  # noqa: E402


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=2)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument(
        "--early-reads",
        choices=("auto", "on", "off", "alternate"),
        default="auto",
        help="read the parts while the workers run: as the tree decides (auto), always, never, or "
        "on and off in turn, run by run (to compare the two in one process)",
    )
    a = p.parse_args(argv)

    import sweeps
    from sweeps import execution, storage

    spent = {"consolidate": 0.0, "reads": 0.0, "n_reads": 0, "in_consolidation": False}
    consolidate = execution.consolidate

    def timed(*args, **kw):
        t = time.perf_counter()
        spent["in_consolidation"] = True
        try:
            return consolidate(*args, **kw)
        finally:
            spent["in_consolidation"] = False
            spent["consolidate"] += time.perf_counter() - t

    execution.consolidate = timed
    kept = getattr(storage, "VerifiedParts", None)
    if kept is not None:
        add = kept.add

        def timed_add(self, path):  # the early reads (the consolidation's own are in its time)
            t = time.perf_counter()
            n = len(self)
            add(self, path)
            if not spent["in_consolidation"] and len(self) > n:
                spent["reads"] += time.perf_counter() - t
                spent["n_reads"] += 1

        kept.add = timed_add
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        plan = sweeps.plan(cases.sweep_grid(10, 12, 20, d))
        (d / "warm").mkdir()
        sweeps.run(cases.sweep_grid(2, 2, 1, d / "warm"), out=d / "warm" / "o", jobs=a.jobs)
        for r in range(a.runs):
            mode = a.early_reads if a.early_reads != "alternate" else ("on", "off")[r % 2]
            if mode != "auto" and hasattr(execution, "_spare_core"):
                execution._spare_core = lambda *args, on=(mode == "on"): on
            spent.update(consolidate=0.0, reads=0.0, n_reads=0)
            t = time.perf_counter()
            sweeps.run_plan(plan, out=d / "o", jobs=a.jobs, overwrite=True)
            wall = time.perf_counter() - t
            line = f"early reads {mode}: sweep {wall:.2f} s, consolidation {spent['consolidate']:.2f} s"
            if kept is not None:
                line += f", parts read while the workers ran: {spent['n_reads']} in {spent['reads']:.2f} s"
            print(line, flush=True)


if __name__ == "__main__":
    main()
