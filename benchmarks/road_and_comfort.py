"""What the random road and the comfort metrics cost a Monte Carlo case, against its kernels.

    python benchmarks/road_and_comfort.py [--calls 15]

The three-span crossing (64-80-64 ft, HS 20-44 at 60 mph, N = 2000) on an ISO 8608 class B
road of 400 harmonics.  Interleaved ``--calls`` times: the engine call (its step loop,
``info["kernel_wall_time_s"]``, and all its kernels, ``info["kernels_wall_time_s"]``), the
road under the axles (``ISO8608Profile.elevation`` at the crossing's axle positions, as the
engine calls it), the road of a new draw (a profile of a seed not seen before, bound to the
bridge and evaluated there, as a Monte Carlo case's engine call does it: its phases, the sums
at the abutments and the road under the axles) and ``comfort_metrics`` of the case's
acceleration histories (its output locations x 2001 samples, as a sweep worker computes
them).  The engine needs the profile alone under the axles (no slope or curvature: the
continuous engine's axles ride on the elevation; no approach in this case).  Prints the
fastest of each (load only ever lengthens a timing) and the ratios of the goals: road / step
loop (at most 0.2; of the road kept and of a new draw) and comfort metrics / all kernels (at
most 0.3); and, once, the road as the sum of cosines in NumPy (an outer product of positions
by harmonics, then cos), for comparison.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cases  # noqa: E402


def _numpy_road(sf, x):
    n, amp, phase = sf._components()
    arg = 2.0 * np.pi * np.multiply.outer(x, n) + phase
    raw = (amp * np.cos(arg)).sum(axis=-1)
    r0, r1 = sf._abutments()
    return np.where((x >= 0) & (x <= sf.length_m), raw - (r0 + (r1 - r0) * x / sf.length_m), 0.0)


def measure(calls: int = 15) -> dict:
    """The fastest of ``calls`` interleaved timings (s) of the case's whole call, step loop,
    all kernels, the road under its axles and its comfort metrics, with the goals' ratios
    ``road_over_step_kernel`` and ``comfort_over_kernels`` and the shapes measured; and the
    bound profile with the axle positions it was evaluated at."""
    from bridgevib.case import build_case
    from bridgevib.comfort import comfort_metrics
    from bridgevib.continuous import prepare_crossing
    from bridgevib.surface import ISO8608Profile

    d = cases.continuous_case(cases.CONTINUOUS["three_span"], True)
    d["surface"] = {"type": "iso8608", "road_class": "B", "seed": 3, "n_harmonics": 400}
    c = build_case(d)
    r = c.run()
    sf = c.surface.bind(c.beam.span_lengths_m)
    x = prepare_crossing(c.beam, c.vehicle, c.surface, c.initial, c.solver, c.model, c.steps).axle_x_m
    labels, acc = r.histories["acceleration"]
    dt = float(r.info["dt_s"]) if "dt_s" in r.info else float(r.time_s[1] - r.time_s[0])
    comfort_metrics(acc, dt)
    sf.elevation(x)
    best = dict.fromkeys(("call", "step", "kernels", "road", "road_draw", "comfort"), float("inf"))
    draws = iter(range(10**6, 2 * 10**6))
    for _ in range(calls):
        t = time.perf_counter()
        r = c.run()
        best["call"] = min(best["call"], time.perf_counter() - t)
        best["step"] = min(best["step"], r.info["kernel_wall_time_s"])
        best["kernels"] = min(best["kernels"], r.info["kernels_wall_time_s"])
        t = time.perf_counter()
        sf.elevation(x)
        best["road"] = min(best["road"], time.perf_counter() - t)
        draw = ISO8608Profile("B", seed=next(draws), n_harmonics=sf.n_harmonics)
        t = time.perf_counter()
        draw.bind(c.beam.span_lengths_m).elevation(x)
        best["road_draw"] = min(best["road_draw"], time.perf_counter() - t)
        t = time.perf_counter()
        comfort_metrics(acc, dt)
        best["comfort"] = min(best["comfort"], time.perf_counter() - t)
    out = {f"{k}_s": v for k, v in best.items()}
    out.update(
        road_over_step_kernel=best["road"] / best["step"],
        road_of_a_new_draw_over_step_kernel=best["road_draw"] / best["step"],
        comfort_over_kernels=best["comfort"] / best["kernels"],
        positions=list(x.shape),
        n_harmonics=sf.n_harmonics,
        comfort_samples=list(acc.shape),
        calls=calls,
    )
    return out, (sf, x)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=15)
    a = ap.parse_args()
    out, (sf, x) = measure(a.calls)
    t = time.perf_counter()
    slow = _numpy_road(sf, x)
    numpy_road = time.perf_counter() - t
    diff = float(np.max(np.abs(slow - sf.elevation(x))) / np.max(np.abs(slow)))
    print(
        f"positions {out['positions'][0]} x {out['positions'][1]} axles, {out['n_harmonics']} harmonics; "
        f"comfort: {tuple(out['comfort_samples'])}"
    )
    for k in ("call", "step", "kernels", "road", "road_draw", "comfort"):
        print(f"{k:<10} {out[k + '_s'] * 1e3:8.3f} ms")
    print(f"road / step loop          {out['road_over_step_kernel']:.2f}  (goal <= 0.2)")
    print(f"road of a new draw / step {out['road_of_a_new_draw_over_step_kernel']:.2f}")
    print(f"comfort / all kernels     {out['comfort_over_kernels']:.2f}  (goal <= 0.3)")
    print(
        f"road in NumPy             {numpy_road * 1e3:8.1f} ms = {numpy_road / out['road_s']:.0f}x; "
        f"max difference {diff:.1e} of the largest value"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
