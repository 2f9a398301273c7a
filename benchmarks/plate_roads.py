"""The plate's step loop on a level road, the report's half-sine waves and an ISO 8608 road,
in both step solutions: what the road costs the step kernel.

    python benchmarks/plate_roads.py

The 60 ft five-girder simple span of the benchmark suite (``cases.plate_case``: 36WF230,
two wheels 6 ft apart, 60 mph, N = 400, n1 = 6, m0 = 15, n0 = 8); the fastest step loop
(``info["kernel_wall_time_s"]``) of 10 calls each, and the iterations per step.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cases  # noqa: E402

ROADS = {
    "level": cases.LEVEL,
    "4 half-sine waves, 0.5 in": cases.ROUGH,
    "4 half-sine waves, 1 in": {"type": "half_sine", "waves_per_span": 4, "amplitude_in": 1.0},
    "ISO 8608 class B, 400 harmonics": {"type": "iso8608", "road_class": "B", "seed": 1},
}


def main() -> int:
    from bridgevib.case import build_case

    print(f"{'road':<34}{'solution':<11}{'step loop ms':>13}{'iterations/step':>17}")
    for solution in ("direct", "iteration"):
        for name, road in ROADS.items():
            d = cases.plate_case(False)
            d["surface"] = dict(road)
            d["solver"]["step_solution"] = solution
            c = build_case(d)
            c.run()
            runs = [c.run() for _ in range(10)]
            best = min(r.info["kernel_wall_time_s"] for r in runs)
            print(f"{name:<34}{solution:<11}{best * 1e3:>13.3f}{runs[-1].info['iterations_mean']:>17.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
