"""The cyclic garbage collector's time in a worker's batches of sweep cases.

    python benchmarks/gc_in_batches.py [--kind montecarlo|roughness] [--batch 128] [--all-collected]

Plans the benchmark's Monte Carlo study (``cases.montecarlo_grid``, 768 new draws) or its
roughness grid (``cases.sweep_grid``, 780 cases) and runs them as a worker does,
``sweeps.rows.run_batch`` on batches of ``--batch`` cases, each batch's rows pickled as they
are sent to the parent; ``gc.callbacks`` time every collection.  Prints the time per case,
the collections per generation with their total time, and the collector's time per case.
``run_batch`` keeps the objects made before a batch out of the collector's passes
(``gc.freeze``); ``--all-collected`` measures without that (every object in every pass).
"""

from __future__ import annotations

import argparse
import collections
import gc
import pickle
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cases  # noqa: E402


def measure(kind: str = "montecarlo", batch: int = 128, all_collected: bool = False) -> dict:
    """``{"cases", "per_case_s", "collections": {generation: (count, s)}, "gc_per_case_s"}``."""
    import contextlib

    import sweeps
    from sweeps import rows

    if all_collected:
        rows._older_objects_not_collected = contextlib.nullcontext

    with tempfile.TemporaryDirectory() as d:
        grid = cases.montecarlo_grid(771, Path(d)) if kind == "montecarlo" else cases.sweep_grid(10, 6, 13, Path(d))
        specs = [rows.spec_dict(c) for c in sweeps.plan(grid).cases]
    rows.run_batch(specs[:3], None)  # load the kernels
    spans: list = []
    started = [0.0]

    def timer(phase, info):
        if phase == "start":
            started[0] = time.perf_counter()
        else:
            spans.append((info["generation"], time.perf_counter() - started[0]))

    body = specs[3:]
    gc.callbacks.append(timer)
    try:
        t = time.perf_counter()
        for i in range(0, len(body), batch):
            part, _ = rows.run_batch(body[i : i + batch], None)
            pickle.dumps(part)
        total = time.perf_counter() - t
    finally:
        gc.callbacks.remove(timer)
    per_gen = collections.defaultdict(lambda: [0, 0.0])
    for g, s in spans:
        per_gen[g][0] += 1
        per_gen[g][1] += s
    return {
        "cases": len(body),
        "per_case_s": total / len(body),
        "collections": {g: tuple(v) for g, v in sorted(per_gen.items())},
        "gc_per_case_s": sum(s for _, s in spans) / len(body),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kind", choices=("montecarlo", "roughness"), default="montecarlo")
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--all-collected", action="store_true", help="without gc.freeze around each batch")
    a = ap.parse_args(argv)
    out = measure(a.kind, a.batch, a.all_collected)
    gens = ", ".join(f"generation {g}: {n} ({s * 1e3:.1f} ms)" for g, (n, s) in out["collections"].items())
    print(f"{a.kind}: {out['cases']} cases in batches of {a.batch}, {out['per_case_s'] * 1e3:.3f} ms a case")
    print(f"collections: {gens or 'none'}; the collector {out['gc_per_case_s'] * 1e3:.3f} ms a case")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
