"""Demonstration that the regression check passes a correct build and fails one whose step
kernels do twice their work, with one core of the machine kept busy.

    python benchmarks/demonstrate_check.py [--runs 3] [--all] [--no-busy] [--calibrate] [--attempts 1]

Starts a process that keeps one core busy (a Python busy loop), then runs the check
``--runs`` times as it is and ``--runs`` times with the benchmark switch
``BRIDGEVIB_BENCH_REPEAT_STEP_KERNEL=2`` (every step kernel does its work twice).  By default
the check is of the two ratios the switch moves most and that need no sweep,
``bridgevib bench --quick --check --only continuous_step_kernel_over_bound --only
numpy_baseline_over_step_kernel`` (seconds a run); ``--all`` checks the whole quick suite.
Prints each run's exit status and the lines the check wrote; exits 0 when every plain run
passed and every switched run failed.  tests/test_benchmarks.py runs it once.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

#: the ratios the demonstration checks by default
RATIOS = ("continuous_step_kernel_over_bound", "numpy_baseline_over_step_kernel")


def command(all_ratios: bool = False, ratios=RATIOS) -> list[str]:
    cmd = [sys.executable, "-m", "bridgevib.cli", "bench", "--quick", "--check"]
    if not all_ratios:
        for r in ratios:
            cmd += ["--only", r]
    return cmd


def calibrated_baseline(ratios=RATIOS, out=print, rounds: int = 3) -> str:
    """A baseline of ``ratios`` measured now, on this machine as loaded now, by the plain build
    (``bridgevib bench --quick --json --only ...``), written to a temporary file; its path.

    Each ratio is the best of ``rounds`` measurements (the lowest of a timing over a bound, the
    highest of one the other way): load only ever lengthens a timing, so one measurement taken
    in a slow spell would make a baseline under which a build twice as slow passes."""
    from bridgevib.bench import CHECKED

    env = dict(os.environ, BRIDGEVIB_BENCH_REPEAT_STEP_KERNEL="1")
    env.pop("BRIDGEVIB_BENCH_BASELINE", None)
    cmd = [sys.executable, "-m", "bridgevib.cli", "bench", "--quick", "--json"]
    for r in ratios:
        cmd += ["--only", r]
    seen: dict[str, list[float]] = {r: [] for r in ratios}
    for _ in range(rounds):
        p = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
        fig = json.loads(p.stdout)
        for r in ratios:
            seen[r].append(fig[r])
    base = {r: (max(v) if CHECKED[r][0] == "higher" else min(v)) for r, v in seen.items()}
    fd, path = tempfile.mkstemp(suffix=".json", prefix="baseline-")
    with os.fdopen(fd, "w") as f:
        json.dump(base, f)
    out(
        "calibrated baseline: "
        + ", ".join(f"{k} {v:.3g} (of {', '.join(f'{x:.3g}' for x in seen[k])})" for k, v in base.items())
    )
    return path


def _run_check(switch: str, base: str | None, all_ratios: bool, ratios) -> tuple:
    """The check run once with the benchmark switch at ``switch`` (against the baseline file
    ``base``, when given): (the finished process, its wall time in s)."""
    env = dict(os.environ, BRIDGEVIB_BENCH_REPEAT_STEP_KERNEL=switch)
    if base is not None:
        env["BRIDGEVIB_BENCH_BASELINE"] = base
    t = time.perf_counter()
    p = subprocess.run(command(all_ratios, ratios), capture_output=True, text=True, env=env)
    return p, time.perf_counter() - t


def demonstrate(
    runs: int = 3,
    busy_core: bool = True,
    all_ratios: bool = False,
    out=print,
    ratios=RATIOS,
    calibrate: bool = False,
    attempts: int = 1,
) -> bool:
    """:func:`demonstrate_once` up to ``attempts`` times, until one attempt shows every plain run
    passing and every switched run failing against the same baseline; True when one did.

    Beside a busy loop, this project's shared host has read the step loop at about 1.0 or about
    1.85 times its bound from one minute to the next (0.97-1.03 and 1.78-1.92; the host's
    placement of the two virtual cores, it seems), and a build twice as slow at about 1.9 or
    3.7: a switch between the two inside an attempt (between its calibration and its runs) can
    make the plain build read like the switched one.  A check that cannot tell the two builds
    apart fails every attempt."""
    for k in range(attempts):
        if k:
            out(f"attempt {k + 1} of {attempts}")
        if demonstrate_once(runs, busy_core, all_ratios, out, ratios, calibrate):
            return True
    return False


def demonstrate_once(
    runs: int = 3, busy_core: bool = True, all_ratios: bool = False, out=print, ratios=RATIOS, calibrate: bool = False
) -> bool:
    """Run the check (of ``ratios``, or of the whole quick suite) ``runs`` times plain and
    ``runs`` times switched; True when each plain run exited 0 and each switched run 1.

    ``calibrate``: check against a baseline of ``ratios`` measured first, in the same conditions
    (:func:`calibrated_baseline`), not benchmarks/baseline.json: what the demonstration then
    shows is that the check's statistic tells a build whose step kernels do twice their work
    from the same build as it is, on the machine as it is loaded.  When the first plain run
    finds the baseline stale (the plain build reads much better than it: the calibration fell
    in a slow spell, such as the first seconds beside a newly started busy loop), the baseline is
    measured again, up to three times in all, before the switched runs."""
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if busy_core else None
    ok = True
    base = None
    first = None  # the first plain run, made with the calibration
    try:
        if calibrate:
            for attempt in range(3):
                if base is not None:
                    os.unlink(base)
                base = calibrated_baseline(ratios, out)
                first = _run_check("1", base, all_ratios, ratios)
                if "baseline stale" not in first[0].stderr or attempt == 2:
                    break
                out("    the plain build reads much better than that baseline: measuring it again")
        for switch in ("1", "2"):
            for i in range(runs):
                if switch == "1" and i == 0 and first is not None:
                    p, wall = first
                else:
                    p, wall = _run_check(switch, base, all_ratios, ratios)
                expect = 0 if switch == "1" else 1
                ok &= p.returncode == expect
                out(
                    f"switch {switch} run {i + 1}: exit {p.returncode} "
                    f"({'as expected' if p.returncode == expect else 'NOT as expected'}), {wall:.0f} s"
                )
                for line in p.stderr.splitlines():
                    if line.startswith(("checked", "regression", "measurement", "no ratio", "baseline stale")):
                        out("    " + line)
                if p.returncode not in (0, 1):
                    out(p.stderr[-2000:])
    finally:
        if busy is not None:
            busy.kill()
            busy.wait()
        if base is not None:
            os.unlink(base)
    return ok


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--all", action="store_true", help="check the whole quick suite, not the two ratios")
    ap.add_argument("--no-busy", action="store_true", help="do not keep a core busy")
    ap.add_argument(
        "--calibrate", action="store_true", help="against a baseline measured first, not benchmarks/baseline.json"
    )
    ap.add_argument("--attempts", type=int, default=1, help="attempts, until one shows both outcomes")
    a = ap.parse_args()
    ok = demonstrate(
        a.runs, not a.no_busy, a.all, out=lambda s: print(s, flush=True), calibrate=a.calibrate, attempts=a.attempts
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
