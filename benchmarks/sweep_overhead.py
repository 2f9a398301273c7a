"""A sweep's time outside its cases, two source trees against each other, alternated.

    python benchmarks/sweep_overhead.py TREE_A TREE_B [--rounds 3] [--what rough,montecarlo] [--jobs 2]

Each measurement runs in a fresh process with ``PYTHONPATH`` set to the tree (the current
environment's packages otherwise), the trees alternated ``--rounds`` times so that the
machine's slow spells fall on both.  A process runs a small sweep to start and warm its
workers, then the benchmark's sweep twice (``sweeps.run_plan(..., overwrite=True)``) and
reports the faster run:

* ``rough``: the 2400-case roughness sweep of ``test_sweep_throughput``
  (``cases.sweep_grid(10, 12, 20)``);
* ``montecarlo``: the 1200-case Monte Carlo sweep (``cases.montecarlo_grid(1200)``, compact rows).

Printed per run: the wall time per case (ms), the consolidation (``consolidate``, s; and the
fastest of 5 more consolidations of the same parts, alone, "again"), the
cases' own time (the sum of their ``wall_time_s`` over the number of workers, s) and the rest
of the wall time, spent outside the cases (s).  After the last round the two trees' last
``results.parquet`` of each sweep are compared: the same columns in the same order, dtypes,
values (but the timing columns ``wall_time_s`` and ``kernel_time_s``) and provenance keys.
Speed is compared, never asserted: these machines are shared.

    python benchmarks/sweep_overhead.py --parts

times instead, in this process, one batch's part file written (``sweeps.storage.write_batch``
to a temporary name, fsync, rename) and read back verified (``bridgevib.io.read_table``) as
this tree writes it (Arrow, ``.arrow``) and as a Parquet file with its column digests
(``.parquet``, :func:`bridgevib.io.write_parquet`): a batch of 120 cases of each sweep, the
fastest of 20 of each, ms.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent

RUN = r"""
import json, sys, time
from pathlib import Path
sys.path.insert(0, sys.argv[1])
import cases
import pandas as pd
import sweeps
from sweeps import execution
what, jobs, keep = sys.argv[2], int(sys.argv[3]), Path(sys.argv[4])
spent = []
consolidate = execution.consolidate
def timed(*a, **kw):
    t = time.perf_counter()
    try:
        return consolidate(*a, **kw)
    finally:
        spent.append(time.perf_counter() - t)
execution.consolidate = timed
import tempfile
d = Path(tempfile.mkdtemp(dir=keep))
(d / "warm").mkdir()
if what == "rough":
    grid, warm = cases.sweep_grid(10, 12, 20, d), cases.sweep_grid(2, 2, 1, d / "warm")
else:
    grid, warm = cases.montecarlo_grid(1200, d), cases.montecarlo_grid(8, d / "warm")
plan = sweeps.plan(grid)
sweeps.run(warm, out=d / "warm" / "o", jobs=jobs)
best = None
for _ in range(2):
    t = time.perf_counter()
    sweeps.run_plan(plan, out=d / "out", jobs=jobs, overwrite=True)
    wall = time.perf_counter() - t
    df = pd.read_parquet(d / "out" / "results.parquet", columns=["case_id", "wall_time_s"]).drop_duplicates("case_id")
    r = {"n": len(plan), "wall_s": wall, "consolidate_s": spent[-1], "cases_s": float(df.wall_time_s.sum()) / jobs}
    if best is None or wall < best["wall_s"]:
        best = r
(d / "out" / "results.parquet").replace(keep / "results.parquet")
from sweeps import storage
meta = storage.provenance(plan, {"state": "complete"})
again = []
for _ in range(5):  # the same parts consolidated again: the fastest
    t = time.perf_counter()
    storage.consolidate(plan, d / "out", meta, False)
    again.append(time.perf_counter() - t)
best["consolidate_again_s"] = min(again)
best["sweeps"] = sweeps.__file__
print(json.dumps(best))
"""

TIMING = ["wall_time_s", "kernel_time_s"]


def measure(tree: Path, what: str, jobs: int, keep: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    keep.mkdir(parents=True, exist_ok=True)
    r = subprocess.run(
        [sys.executable, "-c", RUN, str(HERE), what, str(jobs), str(keep)],
        env=env,
        capture_output=True,
        text=True,
        cwd=tree,  # "" on the path is the tree too
    )
    if r.returncode != 0:
        raise SystemExit(f"{tree}: the {what} sweep failed:\n{r.stderr}")
    got = json.loads(r.stdout.strip().splitlines()[-1])
    if not Path(got["sweeps"]).is_relative_to(tree):
        raise SystemExit(f"{tree}: the sweep ran the sweeps package of {got['sweeps']}, not this tree's")
    return got


def same_dataset(a: Path, b: Path) -> str:
    """What differs between two results files (but their timing columns); "" when nothing."""
    import pandas as pd
    import pyarrow.parquet as pq

    sa, sb = pq.read_schema(a), pq.read_schema(b)
    if sa.names != sb.names:
        return "column names or order"
    if [str(t) for t in sa.types] != [str(t) for t in sb.types]:
        return "column types"
    ma, mb = json.loads(sa.metadata[b"bridgevib"]), json.loads(sb.metadata[b"bridgevib"])
    if sorted(ma) != sorted(mb):
        return f"provenance keys: {sorted(set(ma) ^ set(mb))}"
    if sorted(sa.metadata) != sorted(sb.metadata):
        return "metadata keys"
    da, db = pd.read_parquet(a), pd.read_parquet(b)
    if not da.dtypes.equals(db.dtypes):
        return "dtypes"
    cols = [c for c in da.columns if c not in TIMING]
    return "" if da[cols].equals(db[cols]) else "values"


def _fastest_ms(f, n: int = 20) -> float:
    import time

    ts = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return min(ts) * 1e3


def parts() -> None:
    sys.path.insert(0, str(HERE))
    import cases

    import sweeps
    from bridgevib.io import read_table, write_parquet
    from sweeps import rows, storage

    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        for what, grid in (
            ("rough", cases.sweep_grid(10, 12, 20, d)),
            ("montecarlo", cases.montecarlo_grid(1200, d)),
        ):
            plan = sweeps.plan(grid)
            peaks, _ = rows.run_batch([rows.spec_dict(plan.cases[i]) for i in range(120)], plan.builder)
            meta = storage.provenance(plan)
            arrow, parquet = d / f"part-000000-0{storage.PART_SUFFIX}", d / "part-000000-0.parquet"
            line = []
            for path, write in (
                (arrow, lambda: storage.write_batch(peaks, None, arrow.name, d, None, meta)),  # noqa: B023
                (parquet, lambda: write_parquet(peaks, parquet, meta)),  # noqa: B023
            ):
                w = _fastest_ms(write)
                r = _fastest_ms(lambda: read_table(path))  # noqa: B023
                line.append(f"{path.suffix}: write {w:.2f} ms, read {r:.2f} ms, {path.stat().st_size / 1e3:.0f} kB")
            print(
                f"{what}, a batch of 120 cases ({peaks.num_rows} rows, {peaks.num_columns} columns): "
                + "; ".join(line),
                flush=True,
            )


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("trees", nargs="*", type=Path)
    p.add_argument("--parts", action="store_true", help="time one batch's part file, Arrow against Parquet")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--what", default="rough,montecarlo")
    p.add_argument("--jobs", type=int, default=2)
    a = p.parse_args(argv)
    if a.parts:
        parts()
        return
    if len(a.trees) != 2:
        p.error("two source trees to compare (or --parts)")
    trees = [t.resolve() for t in a.trees]
    with tempfile.TemporaryDirectory() as d:
        for what in a.what.split(","):
            for k in range(a.rounds):
                for i, tree in enumerate(trees):
                    r = measure(tree, what, a.jobs, Path(d) / f"{what}-{i}")
                    outside = r["wall_s"] - r["cases_s"]
                    print(
                        f"{what} round {k} tree {i} ({tree}): {r['wall_s'] / r['n'] * 1e3:.3f} ms a case; "
                        f"wall {r['wall_s']:.2f} s, consolidation {r['consolidate_s']:.2f} s "
                        f"(again: {r['consolidate_again_s']:.2f} s), "
                        f"cases {r['cases_s']:.2f} s a worker, outside the cases {outside:.2f} s",
                        flush=True,
                    )
            diff = same_dataset(Path(d) / f"{what}-0" / "results.parquet", Path(d) / f"{what}-1" / "results.parquet")
            print(f"{what}: results.parquet of the two trees " + (f"DIFFER in {diff}" if diff else "the same"))


if __name__ == "__main__":
    main()
