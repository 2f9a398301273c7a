"""Time two source trees of bridgevib against each other on the benchmark's sweep cases.

    git worktree add /tmp/base <commit>
    python benchmarks/ab_commits.py /tmp/base .  [--rounds 3] [--what batch,sweep,concurrent,section_call]

Each measurement runs in a fresh process with ``PYTHONPATH`` set to the tree (the current
environment's packages otherwise), alternating the two trees ``--rounds`` times, so that the
machine's slow spells fall on both:

* ``batch``: ``sweeps.rows.run_batch`` on the 240 cases of ``cases.sweep_grid(2, 12, 10)`` in one
  process, the fastest of 5 passes, ms per case (what a worker does but write its part file);
* ``sweep``: the 2400-case sweep of ``test_sweep_throughput`` (``cases.sweep_grid(10, 12, 20)``)
  on 1 and 2 workers after warming them, the fastest of 3 runs each, s;
* ``concurrent``: ``batch`` with both trees at once, one per core, for 60 s; the fastest pass;
* ``section_call``: the whole call (``build_case(d).run()``) of the three-span rough crossing,
  N = 2000, with an output section at x/L_b = 0.5, the fastest of 15 runs of 20 calls, ms.

Print the figures side by side.  Speed is compared, never asserted: these machines are shared.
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

BATCH = r"""
import json, sys, tempfile, time
from pathlib import Path
sys.path.insert(0, sys.argv[1])
import cases
from sweeps import planning, rows
plan = planning.make_plan(cases.sweep_grid(2, 12, 10, Path(tempfile.mkdtemp())))
specs = [rows.spec_dict(c) for c in plan.cases]
rows.run_batch(specs[:5], None)
until = time.time() + float(sys.argv[2])
best, passes = float("inf"), 0
while passes < 5 or time.time() < until:
    t = time.perf_counter(); rows.run_batch(specs, None); best = min(best, time.perf_counter() - t); passes += 1
    if passes >= 5 and float(sys.argv[2]) == 0:
        break
import bridgevib
print(json.dumps({"ms_per_case": best / len(specs) * 1e3, "passes": passes, "tree": bridgevib.__file__}))
"""

SWEEP = r"""
import json, sys, tempfile, time
from pathlib import Path
sys.path.insert(0, sys.argv[1])
import cases, sweeps
d = Path(tempfile.mkdtemp())
plan = sweeps.plan(cases.sweep_grid(10, 12, 20, d))
(d / "warm").mkdir()
small = cases.sweep_grid(2, 2, 1, d / "warm")
sweeps.run(small, out=d / "warm" / "o1", jobs=1)
sweeps.run(small, out=d / "warm" / "o2", jobs=2)
best = {1: float("inf"), 2: float("inf")}
for _ in range(3):
    for j in (1, 2):
        t = time.perf_counter()
        sweeps.run_plan(plan, out=d / f"o{j}", jobs=j, overwrite=True)
        best[j] = min(best[j], time.perf_counter() - t)
print(json.dumps({"one_worker_s": best[1], "two_workers_s": best[2]}))
"""

CALL = r"""
import json, sys, time
sys.path.insert(0, sys.argv[1])
import cases
from bridgevib.case import build_case
d = cases.continuous_case(cases.CONTINUOUS["three_span"], True)
d["output"] = {"sections_x_over_Lb": [0.5]}
for _ in range(20):
    build_case(d).run()
best = float("inf")
for _ in range(15):
    t = time.perf_counter()
    for _ in range(20):
        build_case(d).run()
    best = min(best, (time.perf_counter() - t) / 20)
print(json.dumps({"ms": best * 1e3}))
"""


def _env(tree: Path) -> dict:
    return dict(os.environ, PYTHONPATH=str(tree))


#: the children run in a folder of their own: ``python -c`` puts the working directory first on
#: sys.path, so that a child started in a checkout would import that checkout, not its tree
_CWD = tempfile.mkdtemp(prefix="ab-commits-")


def _run(tree: Path, code: str, *args: str) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", code, str(HERE), *args],
        env=_env(tree),
        capture_output=True,
        text=True,
        check=True,
        cwd=_CWD,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("base", type=Path)
    p.add_argument("new", type=Path)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--what", default="batch,sweep,concurrent")
    a = p.parse_args(argv)
    trees = {"base": a.base.resolve(), "new": a.new.resolve()}
    what = a.what.split(",")
    res: dict = {k: {} for k in trees}
    for r in range(a.rounds):
        for name, tree in trees.items():
            if "batch" in what:
                b = _run(tree, BATCH, "0")
                if not b["tree"].startswith(str(tree)):  # the tree is the one named, not this checkout
                    raise SystemExit(f"{name}: bridgevib was imported from {b['tree']}, not from {tree}")
                res[name].setdefault("batch_ms_per_case", []).append(b["ms_per_case"])
            if "section_call" in what:
                res[name].setdefault("section_call_ms", []).append(_run(tree, CALL)["ms"])
            if "sweep" in what and r < 2:
                s = _run(tree, SWEEP)
                res[name].setdefault("sweep_one_worker_s", []).append(s["one_worker_s"])
                res[name].setdefault("sweep_two_workers_s", []).append(s["two_workers_s"])
    if "concurrent" in what:
        procs = {
            n: subprocess.Popen(
                [sys.executable, "-c", BATCH, str(HERE), "60"],
                env=_env(t),
                stdout=subprocess.PIPE,
                text=True,
                cwd=_CWD,
            )
            for n, t in trees.items()
        }
        for n, pr in procs.items():
            out, _ = pr.communicate()
            res[n]["concurrent_batch_ms_per_case"] = [json.loads(out.strip().splitlines()[-1])["ms_per_case"]]
    for name in trees:
        print(f"{name} ({trees[name]}):")
        for k, v in res[name].items():
            print(f"  {k}: " + ", ".join(f"{x:.3f}" for x in v))
    print(json.dumps(res))


if __name__ == "__main__":
    main()
