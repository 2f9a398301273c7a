"""``bridgevib bench``: run the benchmark suite (``benchmarks/``, pytest-benchmark) and
report its figures as ratios measured in the same run.

The suite is a developer tool of a source checkout: it lives next to the package
(``<repo>/benchmarks``), not inside it.  The keys of ``--json`` are documented in
docs/performance.md; the regression check compares the ratios of :data:`CHECKED` with
``benchmarks/baseline.json``.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .errors import BridgevibError

SUITE = Path(__file__).resolve().parents[1] / "benchmarks"
#: the baseline the check reads: benchmarks/baseline.json, or the file BRIDGEVIB_BENCH_BASELINE
#: names (a baseline measured in the same run, as the regression check's demonstration makes)
BASELINE = Path(os.environ.get("BRIDGEVIB_BENCH_BASELINE") or SUITE / "baseline.json")

#: ratio -> (which way is better, allowed factor against benchmarks/baseline.json before it
#: is a regression).  Each ratio compares two timings made seconds apart in the same run.
#: The factors leave room for a correct build on a loaded machine (measured: up to 1.6x the
#: baseline in one measurement) and catch a step kernel that does twice its work (2x, and
#: never less: load only lengthens the kernel's timing); docs/performance.md.
CHECKED = {
    "continuous_step_kernel_over_bound": ("lower", 1.7),
    "plate_step_kernel_over_bound": ("lower", 1.7),
    "numpy_baseline_over_step_kernel": ("higher", 1.6),
    # the Monte Carlo sweep's wall time per case on 2 workers over the engine alone's per
    # crossing in 2 processes, timed around it (load slows both); a road or comfort metrics
    # back at NumPy's speed make a case 10-40x slower
    "montecarlo_wall_per_case_over_engine": ("lower", 2.5),
}
#: ratio -> the least allowed value, whatever the baseline: the sweep's 2-worker speedup over
#: the engine's own 2-process speedup (at most 2) measured in the same run, interleaved with
#: it.  Correct builds read 0.5-1.4 in one measurement (load moves the four timings
#: separately); a sweep that does not run its workers in parallel reads 1 / 2.
CHECKED_FLOOR = {
    "sweep_speedup_over_machine": 0.5,
}
#: the benchmarks (pytest -k) that measure each checked ratio: what a re-measurement reruns
MEASURED_BY = {
    "continuous_step_kernel_over_bound": "test_continuous_crossing and three_span and rough",
    "plate_step_kernel_over_bound": "test_plate_crossing and rough",
    "numpy_baseline_over_step_kernel": "test_numpy_baseline and rough",
    "sweep_speedup_over_machine": "test_sweep_throughput",
    "montecarlo_wall_per_case_over_engine": "test_montecarlo_sweep",
}
#: measurements of a failing ratio before the check fails (the first included), and the pause
#: before each new measurement (the machine's slow spells pass)
ATTEMPTS = 3
REMEASURE_PAUSE_S = 5.0


class BenchError(BridgevibError, RuntimeError):
    """The benchmark suite could not run."""


def _suite() -> Path:
    if not (SUITE / "test_bench.py").exists():
        raise BenchError(
            f"the benchmark suite is not at {SUITE}: 'bridgevib bench' runs the suite of a "
            "source checkout (pip install -e .)"
        )
    import importlib.util

    if importlib.util.find_spec("pytest_benchmark") is None:
        raise BenchError("the benchmark suite needs pytest-benchmark: pip install -e '.[test]'")
    return SUITE


def run_suite(quick: bool = False, select: str | None = None) -> dict:
    """Run the suite (or the benchmarks that ``select``, a pytest ``-k`` expression, names)
    in a child process; return pytest-benchmark's JSON."""
    suite = _suite()
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "bench.json"
        cmd = [
            sys.executable,
            "-m",
            "pytest",
            str(suite / "test_bench.py"),
            "-q",
            "-p",
            "no:cacheprovider",
            "--benchmark-only",
            f"--benchmark-json={out}",
            "--benchmark-disable-gc",
            "-o",
            "addopts=",
            "--rootdir",
            str(suite),
        ]
        if quick:
            cmd.append("--bench-quick")
        if select:
            cmd += ["-k", select]
        proc = subprocess.run(
            cmd, capture_output=True, text=True, cwd=suite, env=dict(os.environ, PYTHONWARNINGS="ignore")
        )
        if proc.returncode != 0 or not out.exists():
            raise BenchError("the benchmark suite failed:\n" + proc.stdout[-3000:] + proc.stderr[-2000:])
        return json.loads(out.read_text())


def _by_name(raw: dict) -> dict:
    return {b["name"]: b for b in raw["benchmarks"]}


def _call_over_step(crossing: dict) -> float:
    """A crossing benchmark's whole call over its step loop (``call_s / step_kernel_s``)."""
    return crossing["call_s"] / crossing["step_kernel_s"]


def figures(raw: dict) -> dict:
    """The report's figures from pytest-benchmark's JSON (keys in docs/performance.md)."""
    b = _by_name(raw)
    cal = b["test_calibration"]["extra_info"] if "test_calibration" in b else {}
    fig: dict = {
        "machine": {
            "cpu": raw["machine_info"].get("cpu", {}).get("brand_raw", "?"),
            "cores": raw["machine_info"].get("cpu", {}).get("count"),
            "python": raw["machine_info"].get("python_version"),
        }
    }
    if cal:
        fig["calibration_dependent_gflops"] = cal["dependent_flops_per_s"] / 1e9
        fig["calibration_independent_gflops"] = cal["independent_flops_per_s"] / 1e9
    from ._kernels import REPEAT_ENV

    if os.environ.get(REPEAT_ENV, "1") != "1":
        fig["step_kernel_repeats"] = int(os.environ[REPEAT_ENV])
    crossings = {}
    for name, x in b.items():
        if name.startswith("test_continuous_crossing[") or name.startswith("test_plate_crossing["):
            e = x["extra_info"]
            key = name.split("[", 1)[1].rstrip("]").replace("-", "_")
            key = ("plate_" + key) if name.startswith("test_plate") else key
            # the bound at the best dependent rate of the probes around this crossing's rounds
            rate = e.get("best_rate_flops_per_s", cal.get("dependent_flops_per_s"))
            c = {
                "call_s": e.get("call_s", x["stats"]["min"]),
                "step_kernel_s": e["step_kernel_s"],
                "step_flops": e["step_flops"],
                "step_bound_s": e["step_flops"] / rate,
                "step_kernel_over_bound": e.get(
                    "step_kernel_over_bound_robust", e["step_kernel_s"] / (e["step_flops"] / rate)
                ),
                "n_steps": e["n_steps"],
            }
            if "step_kernel_over_bound_interleaved" in e:
                c["step_kernel_over_bound_interleaved_median"] = e["step_kernel_over_bound_interleaved"]
            if cal:
                c["step_kernel_over_independent_bound"] = e["step_kernel_s"] / (
                    e["step_flops"] / cal["independent_flops_per_s"]
                )
            if "kernels_s" in e:
                c["kernels_s"] = e["kernels_s"]
            crossings[key] = c
    fig["crossings"] = crossings
    cont = crossings.get("three_span_rough")
    plate = crossings.get("plate_rough")
    if cont:
        fig["continuous_step_kernel_over_bound"] = cont["step_kernel_over_bound"]
    acc = crossings.get("three_span_rough_acceleration_only")
    if acc:  # the whole call of a comfort study (accelerations alone) over its step loop
        fig["call_over_step_kernel_acceleration_only"] = _call_over_step(acc)
    damped = crossings.get("damped_nonprismatic")
    if damped and cont:  # the damped crossing per step over the report's model's
        fig["damped_nonprismatic_over_three_span_rough_call"] = (damped["call_s"] / damped["n_steps"]) / (
            cont["call_s"] / cont["n_steps"]
        )
    if plate:
        fig["plate_step_kernel_over_bound"] = plate["step_kernel_over_bound"]
    nbx = {n.split("[")[1].rstrip("]"): x for n, x in b.items() if n.startswith("test_numpy_baseline[")}
    fig["numpy_baseline_s"] = {k: x["stats"]["min"] for k, x in nbx.items()}
    if "rough" in nbx:
        fig["numpy_baseline_over_step_kernel"] = nbx["rough"]["extra_info"]["baseline_over_step_kernel"]
        fig["numpy_baseline_over_call"] = nbx["rough"]["extra_info"]["baseline_over_call"]
    rc = b.get("test_road_and_comfort")
    if rc and rc["extra_info"]:
        fig["road_and_comfort"] = dict(rc["extra_info"])
    os_ = b.get("test_opensees_moving_force")
    if os_ and os_["extra_info"]:
        e = os_["extra_info"]
        fig["opensees"] = dict(
            e,
            opensees_over_step_kernel=e["opensees_analysis_s"] / e["ours_step_kernel_s"],
            opensees_over_kernels=e["opensees_analysis_s"] / e["ours_kernels_s"],
        )
    md = sorted(
        (x["extra_info"]["panel_points"], x["stats"]["min"])
        for n, x in b.items()
        if n.startswith("test_moment_distribution_build[")
    )
    fig["moment_distribution_build"] = [{"panel_points": p, "s": t} for p, t in md]
    if len(md) >= 2:
        fig["moment_distribution_growth_exponent"] = math.log(md[-1][1] / md[0][1]) / math.log(md[-1][0] / md[0][0])
    ps = sorted(
        (x["extra_info"]["n_girders"], x["extra_info"].get("n0", 8), x["stats"]["min"])
        for n, x in b.items()
        if n.startswith("test_plate_static_build[")
    )
    fig["plate_static_build"] = [{"n_girders": g, "n0": n0, "s": t} for g, n0, t in ps]
    by_g = [(g, t) for g, n0, t in ps if n0 == 8]
    by_n0 = sorted((n0, t) for g, n0, t in ps if g == 5)
    if len(by_g) >= 2:
        fig["plate_static_growth_exponent"] = math.log(by_g[-1][1] / by_g[0][1]) / math.log(by_g[-1][0] / by_g[0][0])
    if len(by_n0) >= 2:
        fig["plate_static_n0_growth_exponent"] = math.log(by_n0[-1][1] / by_n0[0][1]) / math.log(
            by_n0[-1][0] / by_n0[0][0]
        )
    sw = b.get("test_sweep_throughput")
    if sw:
        e = sw["extra_info"]
        n = e["n_cases"]
        outside = e["one_worker_s"] / n - e["kernel_s"] / n
        fig["sweep"] = {
            "n_cases": n,
            "one_worker_s": e["one_worker_s"],
            "two_workers_s": e["two_workers_s"],
            "cases_per_s_one_worker": n / e["one_worker_s"],
            "cases_per_s_two_workers": n / e["two_workers_s"],
            "parallel_efficiency": e["one_worker_s"] / (2 * e["two_workers_s"]),
            "plan_per_case_s": e["plan_s"] / n,
            "kernel_per_case_s": e["kernel_s"] / n,
            "outside_kernels_per_case_s": outside,
            "outside_over_kernel": outside / (e["kernel_s"] / n),
        }
        fig["sweep_speedup_two_workers"] = e["one_worker_s"] / e["two_workers_s"]
        if "engine_two_processes_s" in e:
            fig["sweep"]["engine_one_process_s"] = e["engine_one_process_s"]
            fig["sweep"]["engine_two_processes_s"] = e["engine_two_processes_s"]
            fig["machine_speedup_two_processes"] = e["engine_one_process_s"] / e["engine_two_processes_s"]
            # two processes cannot gain more than 2: a reading above it is the machine's drift
            fig["sweep_speedup_over_machine"] = fig["sweep_speedup_two_workers"] / min(
                fig["machine_speedup_two_processes"], 2.0
            )
    mc = b.get("test_montecarlo_sweep")
    if mc and mc["extra_info"]:
        e = mc["extra_info"]
        fig["montecarlo"] = {
            "n_cases": e["n_cases"],
            "two_workers_s": e["two_workers_s"],
            "step_bound_s": e["step_bound_s"],
            "wall_per_case_s": e["two_workers_s"] / e["n_cases"],
            "case_wall_per_case_s": e["case_wall_s"] / e["n_cases"],
            "kernel_per_case_s": e["kernel_s"] / e["n_cases"],
        }
        fig["montecarlo_wall_per_case_over_step_bound"] = e["wall_per_case_over_step_bound"]
        if "wall_per_case_over_engine" in e:
            fig["montecarlo"]["engine_two_processes_per_crossing_s"] = e["engine_two_processes_per_crossing_s"]
            fig["montecarlo_wall_per_case_over_engine"] = e["wall_per_case_over_engine"]
    mem = {
        x["extra_info"]["n_cases"]: x["extra_info"]
        for n, x in b.items()
        if n.startswith("test_sweep_memory[") and x["extra_info"]
    }
    if mem:
        fig["sweep_memory"] = {
            str(k): {
                "peak_parent_MB": v["peak_parent_rss_bytes"] / 2**20,
                "peak_worker_MB": v["peak_worker_rss_bytes"] / 2**20,
                "start_MB": v["start_rss_bytes"] / 2**20,
                "wall_s": v["wall_s"],
            }
            for k, v in sorted(mem.items())
        }
        if len(mem) >= 2:
            (n0, a), (n1, c) = sorted(mem.items())[0], sorted(mem.items())[-1]
            fig["sweep_memory_bytes_per_case"] = (c["peak_parent_rss_bytes"] - a["peak_parent_rss_bytes"]) / (n1 - n0)
    st = b.get("test_startup")
    if st and st["extra_info"]:
        fig["startup"] = dict(st["extra_info"])
    fig["goals"] = goals(fig)
    return fig


#: the throughput goals: (figure, limit, "max" or "min"), each a ratio of one run but the cold
#: start (seconds: a regression figure, not a target)
GOALS = {
    "sweep_wall_per_case_over_step_bound": (2.0, "max"),
    "montecarlo_wall_per_case_over_step_bound": (3.0, "max"),
    "call_over_step_kernel": (1.5, "max"),
    "road_over_step_kernel": (0.2, "max"),
    "comfort_over_kernels": (0.3, "max"),
    "cold_start_s": (15.0, "max"),
    "sweep_memory_1e6_peak_parent_MB": (500.0, "max"),
    "sweep_speedup_over_machine": (0.9, "min"),
}


def goals(fig: dict) -> dict:
    """The goals from the stable keys of one run: each ``{value, limit, met}``, for those whose
    benchmarks ran.  The wall time per case is the 2-worker sweep's
    (``sweep.two_workers_s / sweep.n_cases``) over ``crossings.three_span_rough.step_bound_s``,
    and the Monte Carlo sweep's (``montecarlo.two_workers_s / montecarlo.n_cases``) over the
    same bound measured around its own rounds (``montecarlo.step_bound_s``); the whole call is
    ``call_s / step_kernel_s`` of ``three_span_rough``."""
    vals = {}
    c = fig.get("crossings", {}).get("three_span_rough")
    if "sweep" in fig and c:
        vals["sweep_wall_per_case_over_step_bound"] = (
            fig["sweep"]["two_workers_s"] / fig["sweep"]["n_cases"] / (c["step_bound_s"])
        )
    if c:
        vals["call_over_step_kernel"] = _call_over_step(c)
    for k in ("road_over_step_kernel", "comfort_over_kernels"):
        if k in fig.get("road_and_comfort", {}):
            vals[k] = fig["road_and_comfort"][k]
    if "montecarlo_wall_per_case_over_step_bound" in fig:
        vals["montecarlo_wall_per_case_over_step_bound"] = fig["montecarlo_wall_per_case_over_step_bound"]
    if "startup" in fig:
        vals["cold_start_s"] = fig["startup"]["cold_s"]
    if "1000000" in fig.get("sweep_memory", {}):
        vals["sweep_memory_1e6_peak_parent_MB"] = fig["sweep_memory"]["1000000"]["peak_parent_MB"]
    if "sweep_speedup_over_machine" in fig:
        vals["sweep_speedup_over_machine"] = fig["sweep_speedup_over_machine"]
    out = {}
    for k, v in vals.items():
        limit, how = GOALS[k]
        out[k] = {"value": v, "limit": limit, "met": bool(v <= limit if how == "max" else v >= limit)}
    return out


def check(fig: dict, baseline: dict) -> dict[str, str]:
    """The checked ratios that regressed: ``{ratio: message}`` (:data:`CHECKED` against the
    baseline and its factor, :data:`CHECKED_FLOOR` against its floor)."""
    bad = {}
    for k, (better, factor) in CHECKED.items():
        if k not in fig or k not in baseline:
            continue
        v, ref = fig[k], baseline[k]
        if (better == "lower" and v > ref * factor) or (better == "higher" and v < ref / factor):
            bad[k] = f"{k} = {v:.3g} (baseline {ref:.3g}, {better} is better, allowed factor {factor:g})"
    for k, floor in CHECKED_FLOOR.items():
        if k in fig and fig[k] < floor:
            bad[k] = f"{k} = {fig[k]:.3g} (at least {floor:g} allowed)"
    return bad


def check_with_remeasurement(fig: dict, baseline: dict, quick: bool, log=None, measure=None) -> list[str]:
    """:func:`check`, and every ratio that fails measured again (only its benchmark), up to
    :data:`ATTEMPTS` measurements in all: a ratio fails the check only if every measurement
    fails.  Load can make one measurement of a correct build look slow; a real regression
    is slow every time.  ``measure(select)`` returns the figures of the benchmarks that
    ``select`` names (default: :func:`run_suite`)."""

    def default_measure(select):
        time.sleep(REMEASURE_PAUSE_S)
        return figures(run_suite(quick, select))

    measure = measure or default_measure
    log = log or (lambda msg: print(msg, file=sys.stderr))
    bad = check(fig, baseline)
    attempt = 1
    while bad and attempt < ATTEMPTS:
        log(f"measurement {attempt} of {ATTEMPTS}: " + "; ".join(bad.values()) + "; measuring again")
        attempt += 1
        again = measure(" or ".join(f"({MEASURED_BY[k]})" for k in bad))
        still = check(again, baseline)
        # a ratio passes once one measurement passes (one that did not come back stays failed)
        bad = {k: still.get(k, bad[k]) for k in bad if k in still or k not in again}
    return list(bad.values())


def _limits(fig: dict, baseline: dict) -> list[str]:
    """Each checked ratio as measured, with the limit it is held to."""
    out = []
    for k, (better, factor) in CHECKED.items():
        if k in fig and k in baseline:
            lim = baseline[k] * factor if better == "lower" else baseline[k] / factor
            out.append(f"{k} {fig[k]:.3g} ({'at most' if better == 'lower' else 'at least'} {lim:.3g})")
    for k, floor in CHECKED_FLOOR.items():
        if k in fig:
            out.append(f"{k} {fig[k]:.3g} (at least {floor:g})")
    return out


def table(fig: dict) -> str:
    """The figures as a printable table."""
    L = [f"machine: {fig['machine']['cpu']}, {fig['machine']['cores']} cores, Python {fig['machine']['python']}"]
    if "calibration_dependent_gflops" in fig:
        L.append(
            f"calibration: {fig['calibration_dependent_gflops']:.2f} Gflop/s dependent multiply-add, "
            f"{fig['calibration_independent_gflops']:.2f} Gflop/s independent"
        )
    if "step_kernel_repeats" in fig:
        L.append(f"BENCHMARK SWITCH ON: every step kernel runs {fig['step_kernel_repeats']} times per crossing")
    L += ["", f"{'crossing':<36}{'call ms':>9}{'kernels ms':>11}{'step ms':>9}{'bound ms':>9}{'step/bound':>11}"]
    for k, c in fig["crossings"].items():
        L.append(
            f"{k:<36}{c['call_s'] * 1e3:>9.2f}{c.get('kernels_s', float('nan')) * 1e3:>11.2f}"
            f"{c['step_kernel_s'] * 1e3:>9.3f}{c['step_bound_s'] * 1e3:>9.3f}{c['step_kernel_over_bound']:>11.2f}"
        )
    if "call_over_step_kernel_acceleration_only" in fig and "three_span_rough" in fig["crossings"]:
        c = fig["crossings"]["three_span_rough"]
        L.append(
            f"whole call over step loop, three-span rough: {_call_over_step(c):.2f} (every "
            f"quantity), {fig['call_over_step_kernel_acceleration_only']:.2f} (accelerations alone)"
        )
    if "road_and_comfort" in fig:
        r = fig["road_and_comfort"]
        L.append(
            f"ISO 8608 road of {r['n_harmonics']} harmonics under {r['positions'][1]} axles x "
            f"{r['positions'][0]} steps: {r['road_s'] * 1e3:.3f} ms = {r['road_over_step_kernel']:.2f}x the "
            f"step loop; comfort metrics of {r['comfort_samples'][1]} locations: {r['comfort_s'] * 1e3:.3f} ms = "
            f"{r['comfort_over_kernels']:.2f}x all kernels"
        )
    if "numpy_baseline_over_step_kernel" in fig:
        L += [
            "",
            f"NumPy baseline (three-span, rough): {fig['numpy_baseline_s']['rough'] * 1e3:.0f} ms = "
            f"{fig['numpy_baseline_over_step_kernel']:.0f}x the step kernel, "
            f"{fig['numpy_baseline_over_call']:.0f}x the whole call",
        ]
    if "opensees" in fig:
        o = fig["opensees"]
        L.append(
            f"OpenSeesPy moving forces: {o['opensees_analysis_s'] * 1e3:.0f} ms = "
            f"{o['opensees_over_step_kernel']:.0f}x our step kernel, {o['opensees_over_kernels']:.0f}x our kernels"
        )
    if fig.get("moment_distribution_build"):
        L += ["", "coefficient builds:"]
        L.append(
            "  moment distribution (panel points: ms) "
            + ", ".join(f"{r['panel_points']}: {r['s'] * 1e3:.2f}" for r in fig["moment_distribution_build"])
            + f"; cost ~ N^{fig.get('moment_distribution_growth_exponent', float('nan')):.2f}"
        )
        L.append(
            "  plate static, n0 = 8 (girders: ms) "
            + ", ".join(f"{r['n_girders']}: {r['s'] * 1e3:.2f}" for r in fig["plate_static_build"] if r["n0"] == 8)
            + f"; cost ~ g^{fig.get('plate_static_growth_exponent', float('nan')):.2f}"
        )
        if "plate_static_n0_growth_exponent" in fig:
            L.append(
                "  plate static, 5 girders (n0: ms) "
                + ", ".join(f"{r['n0']}: {r['s'] * 1e3:.2f}" for r in fig["plate_static_build"] if r["n_girders"] == 5)
                + f"; cost ~ n0^{fig['plate_static_n0_growth_exponent']:.2f}"
            )
    if "sweep" in fig:
        s = fig["sweep"]
        L += [
            "",
            f"sweep of {s['n_cases']} cases: 1 worker {s['one_worker_s']:.2f} s, 2 workers "
            f"{s['two_workers_s']:.2f} s: speedup {fig['sweep_speedup_two_workers']:.2f}, "
            f"efficiency {s['parallel_efficiency']:.2f}",
            f"  the engine alone in 2 processes (no sweep), interleaved: speedup "
            f"{fig.get('machine_speedup_two_processes', float('nan')):.2f}; the sweep's speedup over it "
            f"{fig.get('sweep_speedup_over_machine', float('nan')):.2f}",
            f"  per case: kernels {s['kernel_per_case_s'] * 1e3:.2f} ms, outside the kernels "
            f"{s['outside_kernels_per_case_s'] * 1e3:.2f} ms (planning {s['plan_per_case_s'] * 1e3:.2f} ms "
            f"before the run)",
        ]
    if "montecarlo" in fig:
        m = fig["montecarlo"]
        L.append(
            f"Monte Carlo sweep of {m['n_cases']} draws (ISO 8608 roads, 400 harmonics), 2 workers: "
            f"{m['two_workers_s']:.2f} s, {m['wall_per_case_s'] * 1e3:.2f} ms per case = "
            f"{fig['montecarlo_wall_per_case_over_step_bound']:.2f}x the step bound; per case in a worker "
            f"{m['case_wall_per_case_s'] * 1e3:.2f} ms, its kernels {m['kernel_per_case_s'] * 1e3:.2f} ms"
        )
    if "sweep_memory" in fig:
        for n, m in fig["sweep_memory"].items():
            L.append(
                f"  {int(n):,} toy cases: peak {m['peak_parent_MB']:.0f} MB (parent), "
                f"{m['peak_worker_MB']:.0f} MB (a worker), {m['wall_s']:.0f} s"
            )
    if fig.get("goals"):
        L += ["", "goals (one run):"]
        for k, g in fig["goals"].items():
            rel = "<=" if GOALS[k][1] == "max" else ">="
            L.append(f"  {k}: {g['value']:.3g} ({rel} {g['limit']:g}: {'met' if g['met'] else 'NOT met'})")
    if "startup" in fig:
        s = fig["startup"]
        L.append(
            f"  one-case sweep run: cold {s['cold_s']:.1f} s, warm {s['warm_s']:.1f} s; two workers wrote "
            f"{s['cache_files_written_by_workers']} of {s['cache_files']} cache files"
        )
    return "\n".join(L)


def _stale(fig: dict, baseline: dict) -> list[str]:
    """The checked ratios of a timing over a bound (lower is better) that read better than
    their baseline by more than the square root of their factor: against such a baseline a
    build twice as slow can pass the check.  (Load only makes these read worse; a ratio where
    higher is better, the NumPy loop over the kernel, can read better under load.)"""
    out = []
    for k, (better, factor) in CHECKED.items():
        if better == "lower" and k in fig and k in baseline and baseline[k] / fig[k] > math.sqrt(factor):
            out.append(f"{k} {fig[k]:.3g} against its baseline {baseline[k]:.3g}")
    return out


def main(
    quick: bool = False,
    as_json: bool = False,
    do_check: bool = False,
    save: bool = False,
    only: list[str] | None = None,
) -> int:
    select = None
    if only:
        for k in only:
            if k not in MEASURED_BY:
                raise BenchError(f"--only {k}: not a checked ratio (one of {', '.join(MEASURED_BY)})")
        select = " or ".join(f"({MEASURED_BY[k]})" for k in dict.fromkeys(only))
    fig = figures(run_suite(quick, select))
    if only:  # the ratios asked for, and no other
        for k in set(CHECKED) | set(CHECKED_FLOOR):
            if k not in only:
                fig.pop(k, None)
    print(json.dumps(fig, indent=1) if as_json else table(fig))
    if save:
        if only:
            raise BenchError("--save-baseline takes every checked ratio: run it without --only")
        BASELINE.write_text(json.dumps({k: round(fig[k], 4) for k in CHECKED if k in fig}, indent=2) + "\n")
        print(f"baseline written: {BASELINE}", file=sys.stderr)
    if do_check:
        if not BASELINE.exists():
            raise BenchError(f"no baseline at {BASELINE}; make one with 'bridgevib bench --save-baseline'")
        baseline = json.loads(BASELINE.read_text())
        print("checked: " + "; ".join(_limits(fig, baseline)), file=sys.stderr)
        stale = _stale(fig, baseline)
        if stale:
            print(
                "baseline stale (this build is much faster; a 2x slower one could pass): "
                + "; ".join(stale)
                + "; refresh it with 'bridgevib bench --quick --save-baseline'",
                file=sys.stderr,
            )
        bad = check_with_remeasurement(fig, baseline, quick)
        if bad:
            print("regression: " + "; ".join(bad), file=sys.stderr)
            return 1
        print("no ratio regressed beyond its factor", file=sys.stderr)
    return 0
