"""The benchmark cases of ``bridgevib bench``, shared by the pytest-benchmark suite.

Every function returns plain numbers (seconds, counts, bytes) measured in this process or
in a child process; ``benchmarks/test_bench.py`` times them and ``bridgevib.bench`` turns
them into the ratios of the report.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROUGH = {"type": "half_sine", "waves_per_span": 4, "amplitude_in": 0.5}
LEVEL = {"type": "level"}

# the crossings of the issue: HS 20-44 at 60 mph; continuous N = 2000, plate N = 400
CONTINUOUS = {"three_span": "three-span 64-80-64", "two_span": "two-span 60-60"}


def continuous_case(bridge: str, rough: bool, n_steps: int = 2000) -> dict:
    return {
        "engine": "continuous",
        "bridge": {"preset": bridge},
        "vehicle": {"preset": "HS20-44", "speed_mph": 60.0},
        "surface": dict(ROUGH if rough else LEVEL),
        "solver": {"n_steps": n_steps},
    }


#: the vehicle's dampers of the damped crossing (tire and suspension, every axle)
DAMPED_VEHICLE = {"tire_damping_kN_s_m": 5.0, "suspension_damping_kN_s_m": 20.0}


#: haunches over the 64-80-64 ft bridge's piers (x = 64 and 144 ft): 1.5 EI over 8 ft each side,
#: their ends inside panels (the panels are 16 and 20 ft long)
HAUNCHES = [
    {"from_ft": 56.0, "to_ft": 72.0, "EI_factor": 1.5, "mass_factor": 1.2},
    {"from_ft": 136.0, "to_ft": 152.0, "EI_factor": 1.5, "mass_factor": 1.2},
]


def damped_nonprismatic_case() -> dict:
    """The three-span rough crossing with the vehicle's dampers and haunched piers, piecewise EI
    (``crossings.damped_nonprismatic``)."""
    d = continuous_case(CONTINUOUS["three_span"], True)
    d["vehicle"].update(DAMPED_VEHICLE)
    d["bridge"]["segments"] = [dict(h) for h in HAUNCHES]
    return d


def plate_case(rough: bool) -> dict:
    return {
        "engine": "plate",
        "bridge": {"preset": "five-girder-60ft", "girder": "36WF230"},
        "vehicle": {"preset": "HS20-44", "wheel_positions_ft": [0.0, 6.0], "speed_mph": 60.0},
        "surface": dict(ROUGH if rough else LEVEL),
        "solver": {"n_steps": 400, "m0": 15, "n0": 8, "n1": 6, "n2": 6},
    }


def run_case(d: dict):
    from bridgevib.case import build_case

    return build_case(d).run()


def prepared_arrays(d: dict) -> dict:
    """The arrays the continuous engine prepares for its step kernel (nodal basis), for the
    plain-NumPy baseline."""
    from bridgevib.case import build_case
    from bridgevib.continuous import prepare_crossing

    c = build_case(d)
    cr = prepare_crossing(c.beam, c.vehicle, c.surface, c.initial, c.solver, c.model, c.steps, basis="nodal")
    return nodal_arrays(cr)


def nodal_arrays(cr) -> dict:
    """The nodal arrays of a :class:`bridgevib.continuous.Crossing` (``basis="nodal"``) under
    the names of the report's equations, for the plain reference implementations."""
    b, c, a, s = cr.bridge, cr.coupling, cr.axles, cr.start
    return dict(
        dt=cr.stepping.dt,
        m=b.m,
        c=b.c,
        K=b.K,
        Bv=a.Bv,
        Pst=a.Pst,
        kt=a.kt,
        ks=a.ks,
        Fp=a.Fp,
        Qf=c.Q,
        Hy=c.H,
        Hpp=c.Hpp,
        dprof=c.dprof,
        rigid_forces=a.rigid,
        y0=s.q,
        v0=s.qd,
        z0=s.z,
        zd0=s.zd,
        ds0=s.ds,
        P0=s.P,
    )


def engine_loop(n: int) -> float:
    """``n`` crossings of the three-span rough case by the engine alone (no sweep
    machinery); returns the wall time."""
    d = continuous_case(CONTINUOUS["three_span"], True)
    t = time.perf_counter()
    for _ in range(n):
        run_case(d)
    return time.perf_counter() - t


# ----------------------------------------------------------------------- coefficient builds
def moment_distribution_build(panels: int) -> int:
    """Build a fresh three-span 64-80-64 ft beam's coefficients with ``panels`` panels per
    span: effective stiffnesses, J, R, K, the panel responses, the modes and the modal
    load basis.  Returns the number of panel points."""
    from bridgevib.continuous.beam import ContinuousBeam, beam_preset

    b = beam_preset("three-span 64-80-64")
    beam = ContinuousBeam(
        b.span_lengths_m, (panels,) * 3, b.EI_N_m2, b.mass_per_length_kg_m, b.damping_ratio, f"bench {panels}"
    )
    _ = beam.coefficients, beam.panel_responses, beam.modal_basis  # computed on first use
    return beam.coefficients.node_x_m.size


def plate_static_build(n_girders: int, n0: int = 8, m0: int = 15) -> None:
    """The plate's static coefficients: the Y-function integrals, K_m for m = 1..m0 and the
    girder influence coefficients, for the 60 ft bridge with ``n_girders`` girders at 8 ft
    and ``n0`` transverse functions."""
    from bridgevib import plate
    from bridgevib.plate import matrices

    # the engine keeps these per bridge in a process: start from nothing, as a new bridge does
    matrices._stiffness_matrix.cache_clear()
    matrices._influence_cached.cache_clear()
    matrices._y_integrals.cache_clear()
    br = plate.five_girder_bridge("36WF230", width_ft=8.0 * (n_girders - 1))
    plate.static_response(br, [(1.0, 0.5, 0.5)], 0.5, m0=m0, n0=n0)


# ----------------------------------------------------------------------- sweeps
def sweep_grid(n_speeds: int, n_waves: int, n_amplitudes: int, folder: Path) -> Path:
    """A roughness grid of the three-span crossing: speeds x waves x amplitudes."""
    speeds = [round(20.0 + 60.0 * i / max(n_speeds - 1, 1), 3) for i in range(n_speeds)]
    amps = [round(0.1 + 0.9 * i / max(n_amplitudes - 1, 1), 4) for i in range(n_amplitudes)]
    g = folder / "bench_sweep.toml"
    g.write_text(
        textwrap.dedent(f"""
        name = "bench-sweep"
        max_cases = 1000000
        [base]
        engine = "continuous"
        bridge = {{preset = "three-span 64-80-64"}}
        vehicle = {{preset = "HS20-44", speed_mph = 60}}
        surface = {{type = "half_sine", waves_per_span = 2, amplitude_in = 0.5}}
        solver = {{n_steps = 2000}}
        [product]
        "vehicle.speed_mph" = {speeds}
        "surface.waves_per_span" = {list(range(n_waves))}
        "surface.amplitude_in" = {amps}
        """)
    )
    return g


def montecarlo_grid(n_cases: int, folder: Path) -> Path:
    """A Monte Carlo study of the three-span crossing: ``n_cases`` draws of a random ISO 8608
    road (classes A-C, a new realisation each, the ISO default of 400 harmonics), speed,
    weight and Table 4.1 suspension and friction, N = 2000; compact rows with the comfort
    metrics (the default with [random]).  The distributions of grids/serviceability.toml."""
    g = folder / "bench_montecarlo.toml"
    u = 'distribution = "uniform"'
    edges = [30, 40, 50, 60, 70, 80, 90]
    probs = [0.10, 0.20, 0.15, 0.20, 0.25, 0.10]
    g.write_text(
        textwrap.dedent(f"""
        name = "bench-montecarlo"
        max_cases = 1000000
        [base]
        engine = "continuous"
        bridge = {{preset = "three-span 64-80-64", damping_ratio = 0.02}}
        surface = {{type = "iso8608", road_class = "B", seed = 0, n_harmonics = 400}}
        solver = {{n_steps = 2000}}
        [base.vehicle]
        preset = "HS20-44"
        speed_mph = 60
        interleaf_friction = [0.075, 0.2, 0.2]
        tire_frequencies_hz = [3.425, 3.425, 3.425]
        series_frequencies_hz = [1.61, 2.065, 2.05]
        [random]
        samples = {n_cases}
        seed = 2027
        method = "random"
        "vehicle.speed_mph" = {{distribution = "normal", mean = 60, std = 5, low = 45, high = 75}}
        "surface.road_class" = {{distribution = "choice", values = ["A", "B", "C"], weights = [0.3, 0.5, 0.2]}}
        "surface.seed" = {{distribution = "integers", low = 0, high = 2147483647}}
        "vehicle.weight_kip" = {{distribution = "empirical", edges = {edges}, probabilities = {probs}}}
        "vehicle.interleaf_friction.0" = {{{u}, low = 0.05, high = 0.10}}
        "vehicle.interleaf_friction.1" = {{{u}, low = 0.12, high = 0.28}}
        "vehicle.interleaf_friction.2" = {{{u}, low = 0.12, high = 0.28}}
        "vehicle.tire_frequencies_hz.0" = {{{u}, low = 3.13, high = 3.72}}
        "vehicle.tire_frequencies_hz.1" = {{{u}, low = 3.13, high = 3.72}}
        "vehicle.tire_frequencies_hz.2" = {{{u}, low = 3.13, high = 3.72}}
        "vehicle.series_frequencies_hz.0" = {{{u}, low = 1.57, high = 1.65}}
        "vehicle.series_frequencies_hz.1" = {{{u}, low = 1.99, high = 2.14}}
        "vehicle.series_frequencies_hz.2" = {{{u}, low = 1.74, high = 2.36}}
        """)
    )
    return g


def toy_grid(n_cases: int, folder: Path) -> Path:
    """A grid of ``n_cases`` toy-engine cases (sweeps.testing): the sweep machinery alone."""
    n_a = 10
    n_w = 100 if n_cases >= 10000 else 10
    n_s = max(1, n_cases // (n_a * n_w))
    g = folder / f"toy_{n_cases}.toml"
    g.write_text(
        textwrap.dedent(f"""
        name = "toy-{n_cases}"
        max_cases = {n_s * n_w * n_a}
        [base]
        engine = "toy"
        bridge = {{span_ft = 60, beams = 5}}
        vehicle = {{speed_mph = 60, weight_kips = 72}}
        surface = {{type = "half_sine", waves_per_span = 2, amplitude_in = 0.5}}
        [product]
        "vehicle.speed_mph" = {{start = 10, stop = {10 + n_s - 1}, step = 1}}
        "surface.waves_per_span" = {{start = 0, stop = {n_w - 1}, step = 1}}
        "surface.amplitude_in" = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
        """)
    )
    return g


MEMORY_PROBE = r"""
import json, os, sys, threading, time
def rss(pid="self"):
    try:
        with open(f"/proc/{pid}/status") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return 0
    return 0
def children(pid):
    out = []
    try:
        for t in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{t}/children") as fh:
                out += [int(c) for c in fh.read().split()]
    except OSError:
        pass
    return out + [g for c in out for g in children(c)]
peak = {"parent": 0, "worker": 0}
def sample():
    me = os.getpid()
    while True:
        peak["parent"] = max(peak["parent"], rss())
        for c in children(me):
            peak["worker"] = max(peak["worker"], rss(c))
        time.sleep(0.05)
import sweeps
start = rss()
threading.Thread(target=sample, daemon=True).start()
t = time.perf_counter()
s = sweeps.run(sys.argv[1], out=sys.argv[2], jobs=int(sys.argv[3]), builder="sweeps.testing:build_case")
wall = time.perf_counter() - t
time.sleep(0.1)
print(json.dumps({"n_cases": s.n_cases, "n_failed": s.n_failed, "wall_s": wall, "start_rss_bytes": start,
                  "peak_parent_rss_bytes": peak["parent"], "peak_worker_rss_bytes": peak["worker"]}))
"""


def sweep_memory(n_cases: int, jobs: int = 2) -> dict:
    """Peak resident memory of a ``sweep run`` of ``n_cases`` toy cases, in a child process
    (the parent's and the largest worker's, sampled every 50 ms)."""
    with tempfile.TemporaryDirectory() as d:
        g = toy_grid(n_cases, Path(d))
        out = subprocess.run(
            [sys.executable, "-c", MEMORY_PROBE, str(g), str(Path(d) / "out"), str(jobs)],
            capture_output=True,
            text=True,
            check=True,
        )
        return json.loads(out.stdout.strip().splitlines()[-1])


def one_case_grid(folder: Path, waves=(4,)) -> Path:
    """The three-span crossing on a rough road, one case per entry of ``waves``."""
    g = folder / f"cases_{len(waves)}.toml"
    g.write_text(
        textwrap.dedent(f"""
        name = "startup-{len(waves)}"
        [base]
        engine = "continuous"
        bridge = {{preset = "three-span 64-80-64"}}
        vehicle = {{preset = "HS20-44", speed_mph = 60}}
        surface = {{type = "half_sine", waves_per_span = 4, amplitude_in = 0.5}}
        [product]
        "surface.waves_per_span" = {list(waves)}
        """)
    )
    return g


def _cache_snapshot(folder: Path) -> dict:
    return {
        str(p.relative_to(folder)): (p.stat().st_mtime_ns, p.stat().st_size) for p in folder.rglob("*") if p.is_file()
    }


def startup(cold: bool) -> dict:
    """Wall time of ``sweep run`` on a one-case grid in a fresh process, with an empty
    Numba cache (cold) or the cache a first run left (warm); and whether a two-worker
    sweep then compiled anything (files written into the cache)."""
    sweep = str(Path(sys.executable).parent / "sweep")
    cmd = [sweep] if Path(sweep).exists() else [sys.executable, "-m", "sweeps"]
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        cache = d / "numba-cache"
        env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
        g1, g8 = one_case_grid(d), one_case_grid(d, range(1, 9))

        def run(jobs, out, g=g1):
            t = time.perf_counter()
            subprocess.run(
                cmd + ["run", str(g), "--out", str(d / out), "--jobs", str(jobs), "--quiet"],
                env=env,
                check=True,
                capture_output=True,
            )
            return time.perf_counter() - t

        first = run(1, "first")
        res = {"cold_s": first}
        if not cold:
            res["warm_s"] = min(run(1, f"warm{i}") for i in range(2))
            before = _cache_snapshot(cache)
            res["two_workers_8_cases_s"] = run(2, "two", g8)
            after = _cache_snapshot(cache)
            res["cache_files"] = len(after)
            res["cache_files_written_by_workers"] = sum(1 for k, v in after.items() if before.get(k) != v)
        return res
