"""A refactor changes no number: compare this tree's outputs with a reference commit's, bit for bit.

Make the reference once, from a worktree of the reference commit with its own venv, on the
same machine (results differ across CPUs at round-off: see docs/performance.md):

    git worktree add /tmp/ref-tree <commit> && cd /tmp/ref-tree && python3 -m venv .venv && . .venv/bin/activate
    pip install -e . && mkdir -p REF && bridgevib reproduce all --format csv > REF/reproduce_all.csv
    bridgevib reproduce all --report REF/report && (cd sweeps && sweep run grids/roughness.toml --out REF/roughness)

then, in this tree's venv:  BRIDGEVIB_REF=REF python benchmarks/verify_numbers_unchanged.py [--no-sweep]

It compares ``bridgevib reproduce all --format csv`` and the report's summary.csv byte for byte, and
the roughness sweep's case ids, locations and every common column bit for bit (the peak-position
columns under their current names, ``<q>_front_axle_x_over_Lb_at_peak``), and prints
ALL IDENTICAL or the columns that differ, with how many rows and by how much.
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import pandas as pd

ROOT = os.environ.get("BRIDGEVIB_ROOT", os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REF = os.environ.get("BRIDGEVIB_REF", "/work/ref")


def _run(cmd: list[str], cwd: str) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)


def _how_far(new: pd.Series, ref: pd.Series) -> str:
    """How a differing column differs, row by row: the rows that differ, and for numbers the
    largest difference relative to the column's largest magnitude (an order-of-operations
    change must keep it near 1e-12 or below)."""
    a = pd.to_numeric(new, errors="coerce").to_numpy(dtype=float)
    b = pd.to_numeric(ref, errors="coerce").to_numpy(dtype=float)
    rows = int((new.astype(str).to_numpy() != ref.astype(str).to_numpy()).sum())
    both = np.isfinite(a) & np.isfinite(b)
    scale = np.abs(b[both]).max() if both.any() else 0.0
    if not both.any() or scale == 0.0 or np.any(np.isfinite(a) != np.isfinite(b)):
        return f"({rows} of {len(ref)} rows; not all numbers on both sides)"
    far = np.abs(a[both] - b[both]).max() / scale
    return f"({rows} of {len(ref)} rows; largest difference {far:.2e} of the largest value)"


def reproduction_identical() -> bool:
    out = _run(["bridgevib", "reproduce", "all", "--format", "csv", "--quiet"], ROOT)
    if out.returncode != 0:
        sys.exit(f"reproduce failed: {out.stderr[-2000:]}")
    new = pd.read_csv(io.StringIO(out.stdout))
    ref = pd.read_csv(os.path.join(REF, "reproduce_all.csv"))
    # columns added after the reference's (value_unit, the unit of value) are listed, not compared;
    # every reference column is compared under its name (none renamed), as text
    added = [c for c in new.columns if c not in ref.columns]
    if added:
        print("reproduce all CSV: columns added since the reference (not compared):", added)
        new = new[[c for c in new.columns if c not in added]]
    same = new.shape == ref.shape and new.astype(str).equals(ref.astype(str))
    print("reproduce all CSV identical:", same, new.shape, ref.shape)
    for c in ref.columns if not same else ():
        if c in new and not new[c].astype(str).equals(ref[c].astype(str)):
            print("  differs:", c, _how_far(new[c], ref[c]) if new.shape == ref.shape else "")
    d = tempfile.mkdtemp()
    _run(["bridgevib", "reproduce", "all", "--report", d, "--quiet"], ROOT)
    with open(os.path.join(d, "summary.csv")) as a, open(os.path.join(REF, "report", "summary.csv")) as b:
        summary = a.read() == b.read()
    shutil.rmtree(d)
    print("summary.csv identical to the reference's:", summary)
    return same and summary


def sweep_identical() -> bool:
    sd = tempfile.mkdtemp()
    r = _run(["sweep", "run", "grids/roughness.toml", "--out", sd, "--quiet"], os.path.join(ROOT, "sweeps"))
    if r.returncode != 0:
        sys.exit(f"sweep failed: {r.stdout[-1500:]} {r.stderr[-1500:]}")
    n = pd.read_parquet(os.path.join(sd, "results.parquet"))
    o = pd.read_parquet(os.path.join(REF, "roughness", "results.parquet"))
    shutil.rmtree(sd)
    renamed = {
        c: c.replace("_x_over_Lb", "_front_axle_x_over_Lb_at_peak")
        for c in o.columns
        if c.endswith("_x_over_Lb") and c not in n.columns
    }
    # columns renamed since (sweeps.storage.RENAMED_COLUMNS): compared under their names now
    from sweeps.storage import RENAMED_COLUMNS

    for c in [c for c in o.columns if c in RENAMED_COLUMNS and c not in n.columns]:
        now = RENAMED_COLUMNS[c]  # the old name's rows fill the new column (one engine each)
        o[now] = o[now].where(o[now].notna(), o[c]) if now in o.columns else o[c]
        o = o.drop(columns=c)
    o = o.rename(columns=renamed)
    key = ["case_id", "location"]
    n = n.sort_values(key).reset_index(drop=True)
    o = o.sort_values(key).reset_index(drop=True)
    ids = n["case_id"].equals(o["case_id"]) and n["location"].astype(str).equals(o["location"].astype(str))
    print("sweep case ids and locations identical:", ids, len(n), len(o))
    common = [c for c in o.columns if c in n.columns and c not in ("wall_time_s", "kernel_time_s")]
    bad = []
    for c in common:
        x, y = n[c], o[c]
        if x.dtype.kind == "f" and y.dtype.kind == "f":
            eq = np.array_equal(x.to_numpy(), y.to_numpy(), equal_nan=True)
        else:
            eq = x.astype(str).equals(y.astype(str))
        if not eq:
            bad.append(c)
            print(f"  differs: {c} {_how_far(x, y)}")
    print(f"sweep common columns: {len(common)}, differing: {bad}")
    print("reference columns no longer written:", [c for c in o.columns if c not in n.columns])
    return ids and not bad


def main() -> int:
    ok = reproduction_identical()
    if "--no-sweep" not in sys.argv:
        ok = sweep_identical() and ok
    print("ALL IDENTICAL" if ok else "DIFFERENCES")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
