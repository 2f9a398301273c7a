"""The benchmark suite (pytest-benchmark).  Run it with ``bridgevib bench [--quick]``, which
reads the JSON that pytest-benchmark writes and reports the ratios (bridgevib/bench.py).

Each benchmark times one thing with ``benchmark.pedantic`` (the minimum over the rounds is
what the report uses) and stores what the ratios need in ``benchmark.extra_info``.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import cases  # noqa: E402
import flops  # noqa: E402


# ----------------------------------------------------------------------- calibration
def test_calibration(benchmark):
    out = {}
    benchmark.pedantic(lambda: out.update(flops.calibrate()), rounds=3, iterations=1)
    benchmark.extra_info.update(out)


# ----------------------------------------------------------------------- crossings
#: engine calls per round, between two rate probes
CALLS_PER_ROUND = 5
#: pause between two rounds: the rounds spread over a second or more, since the machine's slow
#: spells (other work on the host) last longer than a round
ROUND_PAUSE_S = 0.1


def _timed_rounds(d: dict, flops_of):
    """A round of the crossing benchmarks: a short calibration probe, ``CALLS_PER_ROUND``
    calls of the case, a second probe.  Returns the list the rounds fill and the round.

    On a shared machine a timing is only ever made longer by the machine (another process
    preempting it, a busy sibling core), never shorter.  So the robust figures of the check
    are the *fastest* step kernel of all rounds and the *highest* rate of all probes, both
    taken over the same few seconds: ``step_kernel_over_bound = min(kernel) x max(rate) /
    operations`` (:func:`_crossing_figures`)."""
    probe = flops.RateProbe()
    cases.run_case(d)  # compile or load the kernels
    rounds: list = []

    def one():
        time.sleep(ROUND_PAUSE_S)
        rates = [probe.rate()]
        infos = []
        for _ in range(CALLS_PER_ROUND):
            t = time.perf_counter()
            info = dict(cases.run_case(d).info)
            info["call_s"] = time.perf_counter() - t
            infos.append(info)
        rates.append(probe.rate())
        rounds.append((rates, infos))

    return rounds, one


def _crossing_figures(rounds: list, flops_of) -> dict:
    """The figures of a crossing benchmark from its rounds (see :func:`_timed_rounds`)."""
    infos = [i for _, inf in rounds for i in inf]
    rates = [r for rs, _ in rounds for r in rs]
    info = infos[-1]
    step = min(i["kernel_wall_time_s"] for i in infos)
    F = flops_of(info)
    # the earlier statistic, for comparison: the median over rounds of (the round's first
    # kernel time x the rate just before) / operations; load moves it by up to 2x
    per_round = [inf[0]["kernel_wall_time_s"] * rs[0] / F for rs, inf in rounds]
    return dict(
        call_s=min(i["call_s"] for i in infos),
        step_kernel_s=step,
        best_rate_flops_per_s=max(rates),
        step_kernel_over_bound_robust=step * max(rates) / F,
        step_kernel_over_bound_interleaved=float(np.median(per_round)),
        step_kernel_repeats=int(info.get("step_kernel_repeats", 1)),
        n_steps=info["n_steps"],
        step_flops=F,
        kernel_calls=len(infos),
    )


def _continuous_step_flops(info) -> float:
    """The continuous step loop's operations in one crossing (``info`` of its Result)."""
    return info["n_steps"] * flops.continuous_step_flops(
        info["n_coordinates"], info["n_axles"], info["iterations_mean"]
    )


#: the continuous crossings: each bridge on a level and a rough road, and the three-span rough
#: crossing asking for the accelerations alone (``[output] quantities = ["acceleration"]``:
#: what a comfort study needs, without the statics of every instant; not in the quick suite)
CONTINUOUS_CROSSINGS = [
    pytest.param(bridge, rough, False, id=f"{bridge}-{'rough' if rough else 'level'}")
    for rough in (False, True)
    for bridge in cases.CONTINUOUS
] + [
    pytest.param("three_span", True, True, id="three_span-rough-acceleration_only"),
    pytest.param("damped_nonprismatic", True, False, id="damped_nonprismatic"),
]


@pytest.mark.parametrize("bridge, rough, acceleration_only", CONTINUOUS_CROSSINGS)
def test_continuous_crossing(benchmark, rounds, quick, bridge, rough, acceleration_only):
    if (acceleration_only or bridge == "damped_nonprismatic") and quick:
        pytest.skip("quick: not run")
    if bridge == "damped_nonprismatic":
        d = cases.damped_nonprismatic_case()
    else:
        d = cases.continuous_case(cases.CONTINUOUS[bridge], rough)
    if acceleration_only:
        d["output"] = {"quantities": ["acceleration"]}

    done, one = _timed_rounds(d, _continuous_step_flops)
    benchmark.pedantic(one, rounds=rounds, iterations=1, warmup_rounds=1)
    info = done[-1][1][-1]
    n, na, S = info["n_coordinates"], info["n_axles"], info["n_steps"]
    benchmark.extra_info.update(
        _crossing_figures(done, _continuous_step_flops),
        kernels_s=min(i["kernels_wall_time_s"] for _, inf in done for i in inf),
        n_coordinates=n,
        n_axles=na,
        trials_per_step=info["iterations_mean"],
        matrices_flops=(S + 1) * flops.continuous_matrices_flops(n, na),
    )


def traffic_of(n_trucks: int):
    """One, two or three HS 20-44 trucks at 60 mph on the three-span bridge: one forward; a
    second meeting it from the other end; a third following the first at a 1 s headway."""
    from bridgevib.continuous import Traffic, VehicleEntry, vehicle_preset

    truck = vehicle_preset("HS20-44")
    entries = (VehicleEntry(truck), VehicleEntry(truck, 0.0, "backward"), VehicleEntry(truck, 1.0))
    return Traffic(entries[:n_trucks])


def test_continuous_traffic(benchmark, quick):
    """The cost per step of the step kernel with one, two and three HS 20-44 trucks (3, 6 and
    9 axles) on the three-span bridge, rough road, N = 2000: the three crossings interleaved
    in every round, the fastest of each over the rounds (load only ever lengthens a timing),
    and their ratios to one truck, beside the ratios of the operations the step performs
    (benchmarks/flops.py).  Not in the quick suite: it checks no baseline."""
    if quick:
        pytest.skip("quick: not run")
    from bridgevib.continuous import beam_preset, simulate_continuous
    from bridgevib.continuous.solver import SolverSettings
    from bridgevib.surface import HalfSineProfile
    from bridgevib.units import IN

    beam = beam_preset("three-span 64-80-64")
    surface = HalfSineProfile(4, 0.5 * IN)
    solver = SolverSettings(n_steps=2000)
    traffics = {k: traffic_of(k) for k in (1, 2, 3)}
    best = {k: {"step": float("inf"), "kernels": float("inf"), "call": float("inf")} for k in traffics}
    infos = {}
    for tr in traffics.values():
        simulate_continuous(beam, tr, surface, solver=solver)  # compile or load the kernels

    def one():
        time.sleep(ROUND_PAUSE_S)
        for k, tr in traffics.items():
            for _ in range(3):
                t = time.perf_counter()
                r = simulate_continuous(beam, tr, surface, solver=solver)
                call = time.perf_counter() - t
                b = best[k]
                b["step"] = min(b["step"], r.info["kernel_wall_time_s"])
                b["kernels"] = min(b["kernels"], r.info["kernels_wall_time_s"])
                b["call"] = min(b["call"], call)
                infos[k] = r.info

    benchmark.pedantic(one, rounds=10, iterations=1, warmup_rounds=1)
    out = {}
    for k, b in best.items():
        info = infos[k]
        S = info["n_steps"]
        ops = flops.continuous_step_flops(info["n_coordinates"], info["n_axles"], info["iterations_mean"])
        out[f"trucks_{k}"] = dict(
            n_axles=info["n_axles"],
            n_steps=S,
            trials_per_step=info["iterations_mean"],
            step_kernel_per_step_s=b["step"] / S,
            kernels_per_step_s=b["kernels"] / S,
            call_per_step_s=b["call"] / S,
            step_operations=ops,
        )
    one_truck = out["trucks_1"]
    for k in (2, 3):
        o = out[f"trucks_{k}"]
        o["step_kernel_per_step_over_one_truck"] = o["step_kernel_per_step_s"] / one_truck["step_kernel_per_step_s"]
        o["kernels_per_step_over_one_truck"] = o["kernels_per_step_s"] / one_truck["kernels_per_step_s"]
        o["call_per_step_over_one_truck"] = o["call_per_step_s"] / one_truck["call_per_step_s"]
        o["operations_over_one_truck"] = o["step_operations"] / one_truck["step_operations"]
        o["axles_over_one_truck"] = o["n_axles"] / one_truck["n_axles"]
    benchmark.extra_info.update(out)


@pytest.mark.parametrize("rough", [False, True], ids=["level", "rough"])
def test_plate_crossing(benchmark, rounds, rough):
    d = cases.plate_case(rough)

    def step_flops(info):
        if info.get("step_solution") == "direct":
            return info["n_steps"] * flops.plate_direct_step_flops(info["n_coordinates"], 2)
        return info["n_steps"] * flops.plate_step_flops(info["n_coordinates"], 2, info["iterations_mean"])

    done, one = _timed_rounds(d, step_flops)
    benchmark.pedantic(one, rounds=rounds, iterations=1, warmup_rounds=1)
    info = done[-1][1][-1]
    benchmark.extra_info.update(
        _crossing_figures(done, step_flops),
        n_bridge_coordinates=info["n_coordinates"],
        n_wheels=2,
        iterations_per_step=info["iterations_mean"],
    )


@pytest.mark.parametrize("rough", [False, True], ids=["level", "rough"])
def test_numpy_baseline(benchmark, quick, rough):
    """The plain-NumPy crossing of benchmarks/numpy_baseline.py, three-span bridge; each
    round is followed by five runs of the engine.  The ratio of the check is the fastest
    baseline over the fastest step kernel (load only ever lengthens a timing)."""
    if quick and not rough:
        pytest.skip("quick: the rough crossing only")
    import numpy_baseline

    d = cases.continuous_case(cases.CONTINUOUS["three_span"], rough)
    arrays = cases.prepared_arrays(d)
    cases.run_case(d)
    ratios, calls = [], []
    best = {"base": float("inf"), "step": float("inf"), "call": float("inf")}

    def one():
        t = time.perf_counter()
        numpy_baseline.crossing(arrays)
        base = time.perf_counter() - t
        step, call = float("inf"), float("inf")
        for _ in range(5):
            t = time.perf_counter()
            r = cases.run_case(d)
            call = min(call, time.perf_counter() - t)
            step = min(step, r.info["kernel_wall_time_s"])
        ratios.append(base / step)
        calls.append(base / call)
        best.update(base=min(best["base"], base), step=min(best["step"], step), call=min(best["call"], call))

    benchmark.pedantic(one, rounds=3, iterations=1)
    benchmark.extra_info.update(
        baseline_over_step_kernel=best["base"] / best["step"],
        baseline_over_call=best["base"] / best["call"],
        baseline_over_step_kernel_neighbouring_median=float(np.median(ratios)),
        baseline_over_call_neighbouring_median=float(np.median(calls)),
    )


def test_opensees_moving_force(benchmark, quick):
    """A moving-force time history of the three-span bridge in OpenSeesPy (optional), and
    the same with our engine."""
    import opensees_crossing as oc

    if quick or not oc.available():
        pytest.skip("openseespy is not importable" if not quick else "quick: not run")
    from bridgevib import beam_preset, simulate_continuous
    from bridgevib.continuous import MovingForces
    from bridgevib.continuous.solver import SolverSettings

    beam = beam_preset("three-span 64-80-64")
    loads = MovingForces((35.6e3, 142.3e3, 142.3e3), (0.0, 4.267, 13.411), 26.82)
    ours = []
    simulate_continuous(beam, loads, solver=SolverSettings(n_steps=2000))
    for _ in range(10):
        r = simulate_continuous(beam, loads, solver=SolverSettings(n_steps=2000))
        ours.append((r.info["kernel_wall_time_s"], r.info["kernels_wall_time_s"]))
    walls = []

    def run():
        res = oc.run(
            beam.span_lengths_m,
            beam.panels_per_span,
            beam.EI_N_m2,
            beam.mass_per_length_kg_m,
            beam.damping_ratio,
            loads.forces_N,
            loads.offsets_m,
            loads.speed_m_s,
            2000,
        )
        walls.append(res["wall_time_s"])

    benchmark.pedantic(run, rounds=3, iterations=1)
    benchmark.extra_info.update(
        opensees_analysis_s=min(walls),
        ours_step_kernel_s=min(o[0] for o in ours),
        ours_kernels_s=min(o[1] for o in ours),
    )


# ----------------------------------------------------------------------- coefficient builds
@pytest.mark.parametrize("panels", [4, 8, 16, 32, 64])
def test_moment_distribution_build(benchmark, quick, panels):
    if quick and panels not in (4, 16):
        pytest.skip("quick: 4 and 16 panels per span")
    cases.moment_distribution_build(panels)
    nodes = []
    benchmark.pedantic(
        lambda: nodes.append(cases.moment_distribution_build(panels)), rounds=3 if quick else 10, iterations=1
    )
    benchmark.extra_info.update(panels_per_span=panels, panel_points=nodes[-1])


@pytest.mark.parametrize("n_girders,n0", [(3, 8), (5, 8), (7, 8), (9, 8), (11, 8), (13, 8), (5, 4), (5, 16), (5, 32)])
def test_plate_static_build(benchmark, quick, n_girders, n0):
    if quick and (n_girders, n0) not in ((3, 8), (9, 8)):
        pytest.skip("quick: 3 and 9 girders")
    cases.plate_static_build(n_girders, n0)
    benchmark.pedantic(
        lambda: cases.plate_static_build(n_girders, n0), rounds=3 if quick else 10, iterations=1, warmup_rounds=1
    )
    benchmark.extra_info.update(n_girders=n_girders, n0=n0, m0=15)


# ----------------------------------------------------------------------- sweeps
def test_sweep_throughput(benchmark, quick):
    """A roughness sweep of the three-span crossing on 1 and on 2 workers, interleaved with
    the engine alone (no sweep machinery) in 1 and 2 processes on as many crossings: the
    machine's own ceiling of the sweep's speedup, measured minutes, not hours, apart.

    Order per round: engine 1 process, sweep 1 worker, engine 2 processes, sweep 2 workers;
    three rounds, the fastest of each (load only ever lengthens a timing)."""
    from joblib import Parallel, delayed

    import sweeps

    shape = (4, 6, 10) if quick else (10, 12, 20)  # 240 or 2400 cases
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        grid = cases.sweep_grid(*shape, d)
        t = time.perf_counter()
        plan = sweeps.plan(grid)
        plan_s = time.perf_counter() - t
        n = len(plan)
        # warm: kernels loaded in this process, and a pool of 2 workers that has loaded them
        (d / "warm").mkdir()
        small = cases.sweep_grid(2, 2, 1, d / "warm")
        sweeps.run(small, out=d / "warm" / "o1", jobs=1)
        sweeps.run(small, out=d / "warm" / "o2", jobs=2)
        cases.engine_loop(3)
        Parallel(n_jobs=2)(delayed(cases.engine_loop)(3) for _ in range(2))
        res = {k: float("inf") for k in ("engine_1", "sweep_1", "engine_2", "sweep_2")}

        def sweep(jobs):
            t = time.perf_counter()
            s = sweeps.run_plan(plan, out=d / f"out{jobs}", jobs=jobs, overwrite=True)
            res[f"sweep_{jobs}"] = min(res[f"sweep_{jobs}"], time.perf_counter() - t)
            assert s.ok

        def engine(jobs):
            t = time.perf_counter()
            if jobs == 1:
                cases.engine_loop(n)
            else:
                Parallel(n_jobs=2)(delayed(cases.engine_loop)(n // 2) for _ in range(2))
            res[f"engine_{jobs}"] = min(res[f"engine_{jobs}"], time.perf_counter() - t)

        benchmark.pedantic(lambda: (engine(1), sweep(1), engine(2), sweep(2)), rounds=3, iterations=1)
        import pandas as pd

        df = pd.read_parquet(d / "out1" / "results.parquet", columns=["case_id", "wall_time_s", "kernel_time_s"])
        per_case = df.drop_duplicates("case_id")
        benchmark.extra_info.update(
            n_cases=n,
            plan_s=plan_s,
            one_worker_s=res["sweep_1"],
            two_workers_s=res["sweep_2"],
            engine_one_process_s=res["engine_1"],
            engine_two_processes_s=res["engine_2"],
            case_wall_s=float(per_case["wall_time_s"].sum()),
            kernel_s=float(per_case["kernel_time_s"].sum()),
        )


#: draws of the Monte Carlo benchmark sweep (quick and full suites alike)
MONTECARLO_CASES = 1200


# ----------------------------------------------------------------------- road and comfort
#: interleaved calls of the road-and-comfort benchmark (quick suite: a third of them)
ROAD_AND_COMFORT_CALLS = 30


def test_road_and_comfort(benchmark, quick):
    """A Monte Carlo case's road and comfort metrics against its kernels
    (``road_and_comfort.measure``: the three-span crossing on an ISO 8608 class B road of 400
    harmonics; the road under its 3 axles x 2001 steps and ``comfort_metrics`` of its
    acceleration histories, each the fastest of interleaved calls with the engine's)."""
    import road_and_comfort

    out = {}
    calls = ROAD_AND_COMFORT_CALLS // 3 if quick else ROAD_AND_COMFORT_CALLS
    benchmark.pedantic(lambda: out.update(road_and_comfort.measure(calls)[0]), rounds=1, iterations=1)
    benchmark.extra_info.update(out)


#: crossings of the engine alone per process, timed in 2 processes around each Monte Carlo round
MONTECARLO_ENGINE_CROSSINGS = 200


def test_montecarlo_sweep(benchmark, quick):
    """A Monte Carlo sweep of the three-span crossing on 2 workers (``cases.montecarlo_grid``:
    random ISO 8608 roads at 400 harmonics, speed, weight, Table 4.1 suspension and friction;
    compact rows with the comfort metrics), the fastest of its rounds (load only ever
    lengthens a timing), against

    * the flop bound of the three-span rough crossing's step loop at the best rate of probes
      taken around the rounds (the bound of ``crossings.three_span_rough.step_bound_s``,
      measured here so that this benchmark alone gives the whole ratio: the goal);
    * the engine alone (no sweep machinery) on that crossing in 2 processes, timed before and
      after each round, the fastest: what the machine gives two processes now (the check's
      ratio, which load moves much less than the sweep's seconds)."""
    from joblib import Parallel, delayed

    import sweeps

    probe = flops.RateProbe()
    info = cases.run_case(cases.continuous_case(cases.CONTINUOUS["three_span"], True)).info
    F = _continuous_step_flops(info)
    k = MONTECARLO_ENGINE_CROSSINGS
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        plan = sweeps.plan(cases.montecarlo_grid(MONTECARLO_CASES, d))
        n = len(plan)
        (d / "warm").mkdir()
        sweeps.run(cases.montecarlo_grid(8, d / "warm"), out=d / "warm" / "o", jobs=2)
        Parallel(n_jobs=2)(delayed(cases.engine_loop)(3) for _ in range(2))
        rates = [probe.rate()]
        walls, engine = [], []

        def engine_two():
            t = time.perf_counter()
            Parallel(n_jobs=2)(delayed(cases.engine_loop)(k) for _ in range(2))
            engine.append(time.perf_counter() - t)

        def run():
            engine_two()
            t = time.perf_counter()
            s = sweeps.run_plan(plan, out=d / "out", jobs=2, overwrite=True)
            walls.append(time.perf_counter() - t)
            assert s.ok
            rates.append(probe.rate())
            engine_two()

        benchmark.pedantic(run, rounds=1 if quick else 2, iterations=1)
        import pandas as pd

        df = pd.read_parquet(d / "out" / "results.parquet", columns=["case_id", "wall_time_s", "kernel_time_s"])
        per_case = df.drop_duplicates("case_id")
        bound = F / max(rates)
        per_crossing = min(engine) / (2 * k)
        benchmark.extra_info.update(
            n_cases=n,
            two_workers_s=min(walls),
            step_bound_s=bound,
            wall_per_case_over_step_bound=min(walls) / n / bound,
            engine_two_processes_per_crossing_s=per_crossing,
            wall_per_case_over_engine=min(walls) / n / per_crossing,
            case_wall_s=float(per_case["wall_time_s"].sum()),
            kernel_s=float(per_case["kernel_time_s"].sum()),
        )


@pytest.mark.parametrize("n_cases", [10_000, 100_000, 1_000_000])
def test_sweep_memory(benchmark, quick, n_cases):
    """Peak resident memory of a sweep of toy-engine cases (the sweep machinery alone)."""
    if quick:
        pytest.skip("quick: not run")
    out = {}
    benchmark.pedantic(lambda: out.update(cases.sweep_memory(n_cases)), rounds=1, iterations=1)
    benchmark.extra_info.update(out)


def test_startup(benchmark, quick):
    """``sweep run`` of a one-case grid in a fresh process: empty Numba cache, then warm."""
    if quick:
        pytest.skip("quick: not run")
    out = {}
    benchmark.pedantic(lambda: out.update(cases.startup(cold=False)), rounds=1, iterations=1)
    benchmark.extra_info.update(out)
