"""The benchmark suite's pieces (benchmarks/), and the quick regression check of CI.

Speed itself is measured in benchmarks/, never asserted here; what is asserted is that
the baseline computes the same crossing, that the operation counts and the figures are
computed as documented, and that no ratio regressed beyond its factor against the
committed baseline (``bridgevib bench --quick --check``, ratios, not seconds).
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))

import cases  # noqa: E402
import flops  # noqa: E402
import numpy_baseline  # noqa: E402

from bridgevib import bench  # noqa: E402
from bridgevib.case import build_case  # noqa: E402


@pytest.mark.parametrize(
    "bridge,rough,mu", [("three_span", True, 0.15), ("two_span", False, 0.0), ("three_span", True, float("inf"))]
)
def test_numpy_baseline_is_the_same_crossing(bridge, rough, mu):
    """An independent implementation (nodal coordinates, one coupled solve per step) of
    the engine's equations: it must give the engine's histories, else its ratio is void."""
    d = cases.continuous_case(cases.CONTINUOUS[bridge], rough)
    d["vehicle"]["interleaf_friction"] = [mu] * 3
    c = build_case(d)
    arrays = cases.prepared_arrays(d)
    ref = c.run()
    got = numpy_baseline.crossing(arrays)
    a = np.column_stack([ref.history("acceleration", k) for k in c.beam.node_labels])
    P = np.column_stack([ref.history("interacting_force", f"axle {i + 1}") for i in range(3)])
    assert np.max(np.abs(got["a"] - a)) < 1e-8 * np.max(np.abs(a))
    assert np.max(np.abs(got["P"] - P)) < 1e-8 * np.max(np.abs(P))


def test_small_solve_count_by_hand():
    # na = 1: one divide; na = 2: factor 1 divide + 2 (row update), forward 2, back 2 + 2 divides;
    # na = 3: factor 2 x (1 + 4) + (1 + 2) = 13, forward 6, back 6 + 3 = 9
    assert flops._small_solve_flops(1) == 1
    assert flops._small_solve_flops(2) == 9
    assert flops._small_solve_flops(3) == 28


def test_step_counts_grow_as_the_loops_do():
    base = flops.continuous_step_flops(9, 3, 1.0)
    # one more trial adds exactly the per-trial work; one more mode adds 10 + 4 na + 2 na + 4
    per_trial = flops.continuous_step_flops(9, 3, 2.0) - base
    assert per_trial == 2 * 3 + 9 + 9 + flops._small_solve_flops(3) + 3 * (6 + 12)
    assert flops.continuous_step_flops(10, 3, 1.0) - base == 10 + 4 * 3 + 2 * 3 + 4
    assert flops.continuous_step_flops(9, 3, 1.0, rigid=True) < base
    assert flops.plate_step_flops(6, 2, 2.0) > flops.plate_step_flops(6, 2, 1.0)
    # the plate's direct step, one girder coordinate and one wheel (nq = 3), by hand: the
    # wheel's Kt/Ct/f 12 + 6 + 16 + 13, mass 5, step matrix 8*3 + 8*9, LU 13, solve 15,
    # new state 14*3 + 2 + 24 + 5
    assert flops.plate_direct_step_flops(1, 1) == 47 + 5 + 96 + 13 + 15 + 73


def test_calibration_rates_are_plausible():
    r = flops.calibrate(seconds=0.05, repeat=2)
    # between 0.1 and 100 Gflop/s on anything that runs this suite; independent chains faster
    assert 1e8 < r["dependent_flops_per_s"] < 1e11
    assert r["independent_flops_per_s"] > r["dependent_flops_per_s"]


def _fake_run():
    mi = {"cpu": {"brand_raw": "test cpu", "count": 2}, "python_version": "3.x"}

    def bm(name, t, **e):
        return {"name": name, "stats": {"min": t}, "extra_info": e}

    return {
        "machine_info": mi,
        "benchmarks": [
            bm("test_calibration", 1.0, dependent_flops_per_s=2e9, independent_flops_per_s=6e9),
            bm(
                "test_continuous_crossing[three_span-rough]",
                3e-3,
                step_kernel_s=5e-4,
                kernels_s=2e-3,
                step_flops=5e5,
                n_steps=2000,
                step_kernel_over_bound_interleaved=2.5,
                step_kernel_over_bound_robust=2.0,
                best_rate_flops_per_s=2.5e9,
            ),
            bm("test_plate_crossing[rough]", 5e-3, step_kernel_s=1e-3, step_flops=1e6, n_steps=400),
            bm("test_numpy_baseline[rough]", 0.2, baseline_over_step_kernel=400.0, baseline_over_call=66.0),
            bm(
                "test_road_and_comfort",
                1.0,
                road_s=2e-4,
                comfort_s=2e-4,
                road_over_step_kernel=0.25,
                comfort_over_kernels=0.1,
                positions=[2001, 3],
                n_harmonics=400,
                comfort_samples=[2001, 9],
            ),
            bm("test_moment_distribution_build[4]", 1e-3, panels_per_span=4, panel_points=13),
            bm("test_moment_distribution_build[16]", 4e-3, panels_per_span=16, panel_points=49),
            bm(
                "test_sweep_throughput",
                1.0,
                n_cases=100,
                plan_s=0.1,
                one_worker_s=1.0,
                two_workers_s=0.5,
                case_wall_s=0.9,
                kernel_s=0.4,
                engine_one_process_s=0.5,
                engine_two_processes_s=0.2,
            ),
        ],
    }


def test_figures_are_the_documented_ratios():
    f = bench.figures(_fake_run())
    assert f["calibration_dependent_gflops"] == pytest.approx(2.0)
    assert f["continuous_step_kernel_over_bound"] == pytest.approx(2.0)  # the robust value
    assert f["crossings"]["three_span_rough"]["step_kernel_over_bound_interleaved_median"] == 2.5
    assert f["plate_step_kernel_over_bound"] == pytest.approx(1e-3 / (1e6 / 2e9))  # from the minima
    # the bound at the best rate of the crossing's own probes; the calibration's without them
    assert f["crossings"]["three_span_rough"]["step_bound_s"] == pytest.approx(5e5 / 2.5e9)
    assert f["crossings"]["plate_rough"]["step_bound_s"] == pytest.approx(1e6 / 2e9)
    assert f["numpy_baseline_over_step_kernel"] == 400.0
    assert f["moment_distribution_growth_exponent"] == pytest.approx(np.log(4) / np.log(49 / 13))
    s = f["sweep"]
    assert f["sweep_speedup_two_workers"] == pytest.approx(2.0) and s["parallel_efficiency"] == pytest.approx(1.0)
    # the machine's ceiling read 2.5 (its speed drifted): held to 2 in the ratio
    assert f["machine_speedup_two_processes"] == pytest.approx(2.5)
    assert f["sweep_speedup_over_machine"] == pytest.approx(1.0)
    assert s["kernel_per_case_s"] == pytest.approx(4e-3) and s["outside_kernels_per_case_s"] == pytest.approx(6e-3)
    assert "sweep of 100 cases" in bench.table(f)
    # the road and the comfort metrics: one goal not met, one met
    g = f["goals"]
    assert g["road_over_step_kernel"] == {"value": 0.25, "limit": 0.2, "met": False}
    assert g["comfort_over_kernels"] == {"value": 0.1, "limit": 0.3, "met": True}
    assert "road of 400 harmonics under 3 axles x 2001 steps" in bench.table(f)


def test_check_flags_only_regressions_beyond_the_factor():
    base = {"continuous_step_kernel_over_bound": 2.0, "numpy_baseline_over_step_kernel": 300.0}
    ok = {
        "continuous_step_kernel_over_bound": 3.3,
        "numpy_baseline_over_step_kernel": 190.0,
        "sweep_speedup_over_machine": 0.55,
    }
    assert bench.check(ok, base) == {}
    bad = {
        "continuous_step_kernel_over_bound": 3.5,
        "numpy_baseline_over_step_kernel": 180.0,
        "sweep_speedup_over_machine": 0.45,
    }
    msgs = bench.check(bad, base)
    assert set(msgs) == set(bad) and all(k in m for k, m in msgs.items())


def test_a_failing_ratio_is_measured_again_and_fails_only_if_every_measurement_fails():
    base = {"continuous_step_kernel_over_bound": 2.0, "plate_step_kernel_over_bound": 1.0}
    slow = {"continuous_step_kernel_over_bound": 4.0, "plate_step_kernel_over_bound": 1.1}
    asked = []

    def measure_with(values):
        it = iter(values)

        def measure(select):
            asked.append(select)
            return {"continuous_step_kernel_over_bound": next(it)}

        return measure

    # noisy once, then fine: passes; only the failing ratio's benchmark is rerun
    assert bench.check_with_remeasurement(slow, base, True, log=lambda m: None, measure=measure_with([2.2])) == []
    assert asked == ["(" + bench.MEASURED_BY["continuous_step_kernel_over_bound"] + ")"]
    # slow every time: fails after ATTEMPTS measurements
    asked.clear()
    bad = bench.check_with_remeasurement(slow, base, True, log=lambda m: None, measure=measure_with([3.9, 4.1, 9.9]))
    assert len(bad) == 1 and "continuous_step_kernel_over_bound = 4.1" in bad[0]
    assert len(asked) == bench.ATTEMPTS - 1


def test_committed_baseline_holds_every_checked_ratio():
    base = json.loads((BENCH / "baseline.json").read_text())
    assert set(base) == set(bench.CHECKED)
    assert all(v > 0 for v in base.values())


def test_benchmark_switch_repeats_the_step_kernel_and_changes_no_number(tmp_path):
    """BRIDGEVIB_BENCH_REPEAT_STEP_KERNEL = 2 (the benchmark suite's regression switch): both
    engines run their step kernel twice and give bit-identical results; a bad value is
    refused naming the variable."""
    script = tmp_path / "run.py"
    script.write_text(
        "import sys, numpy as np\n"
        f"sys.path.insert(0, {str(BENCH)!r})\n"
        "import cases\n"
        "out = {}\n"
        "for name, d in [('c', cases.continuous_case(cases.CONTINUOUS['two_span'], True, 400)),"
        " ('p', cases.plate_case(True))]:\n"
        "    r = cases.run_case(d)\n"
        "    out[name + '_repeats'] = np.array(r.info.get('step_kernel_repeats', 1))\n"
        "    for q, (lab, v) in r.histories.items():\n"
        "        out[name + q] = v\n"
        "np.savez(sys.argv[1], **out)\n"
    )
    import os

    env = dict(os.environ)
    env.pop("BRIDGEVIB_BENCH_REPEAT_STEP_KERNEL", None)
    for k, val in (("1", None), ("2", "2")):
        e = dict(env, **({"BRIDGEVIB_BENCH_REPEAT_STEP_KERNEL": val} if val else {}))
        subprocess.run([sys.executable, str(script), str(tmp_path / f"r{k}.npz")], env=e, check=True)
    a, b = np.load(tmp_path / "r1.npz"), np.load(tmp_path / "r2.npz")
    assert int(a["c_repeats"]) == int(a["p_repeats"]) == 1
    assert int(b["c_repeats"]) == int(b["p_repeats"]) == 2
    for k in a.files:
        if not k.endswith("_repeats"):
            assert np.array_equal(a[k], b[k], equal_nan=True), k
    p = subprocess.run(
        [sys.executable, "-c", "import bridgevib.continuous"],  # an engine's first import reads it
        capture_output=True,
        text=True,
        env=dict(env, BRIDGEVIB_BENCH_REPEAT_STEP_KERNEL="twice"),
    )
    assert p.returncode != 0 and "BRIDGEVIB_BENCH_REPEAT_STEP_KERNEL" in p.stderr and "'twice'" in p.stderr


def test_the_check_fails_a_build_twice_as_slow_and_passes_a_correct_one_with_a_core_busy():
    """The regression check's power, on every landing: with one core kept busy, the check of
    the continuous step loop (``benchmarks/demonstrate_check.py``; the ratio the switch moves
    whatever the load), against a baseline the plain build measured first in the same
    conditions, passes the build as it is and fails it under the benchmark switch (every step
    kernel twice), in one of up to three attempts (each a calibration and both runs: the host's
    slow and fast spells can fall between them).  (Against benchmarks/baseline.json the same
    check must pass a correct build on a loaded machine, where the ratio reads up to twice its
    quiet value: that baseline cannot also fail a 2x build on a quiet one.)"""
    import demonstrate_check

    lines = []
    ok = demonstrate_check.demonstrate(
        runs=1,
        busy_core=True,
        out=lines.append,
        ratios=("continuous_step_kernel_over_bound",),
        calibrate=True,
        attempts=3,
    )
    assert ok, "\n".join(lines)
    last = lines[max((i for i, line in enumerate(lines) if line.startswith("attempt ")), default=0) :]
    assert sum("as expected" in line and "NOT" not in line for line in last) == 2


def test_only_runs_the_benchmarks_of_one_ratio_and_names_a_wrong_one():
    with pytest.raises(bench.BenchError, match="--only speed: not a checked ratio"):
        bench.main(only=["speed"])


def test_a_baseline_much_slower_than_the_build_is_reported_stale():
    base = {"continuous_step_kernel_over_bound": 1.46, "numpy_baseline_over_step_kernel": 296.0}
    fig = {"continuous_step_kernel_over_bound": 0.97, "numpy_baseline_over_step_kernel": 572.0}
    stale = bench._stale(fig, base)  # the NumPy ratio (higher is better) can read high under load
    assert len(stale) == 1 and "0.97 against its baseline 1.46" in stale[0]
    assert bench._stale({"continuous_step_kernel_over_bound": 1.3}, base) == []


def test_quick_benchmarks_do_not_regress():
    """CI's regression check: the quick suite (about 20 s) against benchmarks/baseline.json.
    The check itself measures a failing ratio again (up to three measurements) before it
    fails: load can slow one measurement of a correct build, a regression is slow every time."""
    cmd = [sys.executable, "-m", "bridgevib.cli", "bench", "--quick", "--check"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    assert "step/bound" in p.stdout
