"""Trucks meeting and platoons through the Python API (sweeps/grids/meeting_and_platoons.toml
runs the same cases as a sweep of ``[[vehicles]]`` cases): two HS 20-44 trucks at 60 mph
meeting on the 64-80-64 ft bridge, the meeting point swept along the bridge through the
difference of their entry times; platoons of 2 and 3 trucks at
headways of 0.5 to 4 s; on a level road and on 4 half-sine waves of 0.5 in per span.

Every crossing takes the time step of one truck at N = 2000 (N grows with the crossing's
duration), so that the peaks compare at one accuracy.  The worst midspan acceleration is the
largest |acceleration| at the midspans of the three spans (nodes 2, 5 and 8) over the whole
crossing; the centre span's (node 5) is given too.

Run: ``python benchmarks/meeting_and_platoons_study.py [--csv out.csv]``.

The same study ships as a grid, ``sweeps/grids/meeting_and_platoons.toml``; ``--sweep DIR``
summarises its dataset (``sweep run grids/meeting_and_platoons.toml --out DIR``) the same way,
from the sweep's rows (the midspans by ``location_label``).
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import pandas as pd

from bridgevib.continuous import (
    SolverSettings,
    Traffic,
    VehicleEntry,
    beam_preset,
    check_crossing,
    platoon,
    simulate_continuous,
    vehicle_preset,
)
from bridgevib.surface import HalfSineProfile, LevelSurface
from bridgevib.units import IN

MIDSPANS = ("node 2", "node 5", "node 8")
SURFACES = {"level": LevelSurface(), "4 half-sines 0.5 in": HalfSineProfile(4, 0.5 * IN)}


def peaks(beam, traffic, surface, dt):
    steps = check_crossing(beam, traffic, SolverSettings(n_steps=10, auto_steps=True))
    n = max(10, math.ceil(steps.duration_s / dt - 1e-9))
    r = simulate_continuous(beam, traffic, surface, solver=SolverSettings(n_steps=n, n_steps_over="crossing"))
    a = {loc: np.abs(r.history("acceleration", loc)).max() / IN for loc in MIDSPANS}
    worst = max(a, key=a.get)
    i = int(np.argmax(np.abs(r.history("acceleration", worst))))
    return {
        "worst_midspan_acceleration_in_s2": a[worst],
        "worst_midspan": worst,
        "centre_midspan_acceleration_in_s2": a["node 5"],
        "time_s_at_peak": float(r.time_s[i]),
        "n_steps": n,
    }


def main(csv: str | None = None) -> pd.DataFrame:
    beam = beam_preset("three-span 64-80-64")
    truck = vehicle_preset("HS20-44")
    v, L = truck.speed_m_s, beam.length_m
    dt = check_crossing(beam, truck).dt_s  # one truck at N = 2000
    rows = []
    for sname, surf in SURFACES.items():
        rows.append(dict(study="one truck", surface=sname, **peaks(beam, truck, surf, dt)))
        # meeting: the front axles meet at x_m = (L + v dt_entry) / 2 when the backward truck
        # enters dt_entry after the forward one (or the forward one -dt_entry after it)
        for xm in np.round(np.arange(0.0, 1.0001, 0.005), 3):
            d = (2.0 * xm - 1.0) * L / v
            fwd, bwd = (0.0, d) if d >= 0 else (-d, 0.0)
            tr = Traffic((VehicleEntry(truck, fwd, "forward"), VehicleEntry(truck, bwd, "backward")))
            rows.append(
                dict(
                    study="meeting",
                    surface=sname,
                    meeting_x_over_Lb=xm,
                    entry_difference_s=d,
                    **peaks(beam, tr, surf, dt),
                )
            )
        for n in (2, 3):
            for h in np.round(np.arange(0.5, 4.0001, 0.05), 2):
                rows.append(
                    dict(
                        study=f"platoon of {n}",
                        surface=sname,
                        headway_s=h,
                        **peaks(beam, platoon(truck, n, h), surf, dt),
                    )
                )
    df = pd.DataFrame(rows)
    one = df[df.study == "one truck"].set_index("surface")
    df["over_one_truck"] = df.worst_midspan_acceleration_in_s2 / df.surface.map(one.worst_midspan_acceleration_in_s2)
    df["centre_over_one_truck"] = df.centre_midspan_acceleration_in_s2 / df.surface.map(
        one.centre_midspan_acceleration_in_s2
    )
    if csv:
        df.to_csv(csv, index=False)
    pd.set_option("display.width", 200)
    for sname in SURFACES:
        o = one.loc[sname]
        print(
            f"\n== {sname}: one truck, worst midspan acceleration {o.worst_midspan_acceleration_in_s2:.2f} in/s^2 "
            f"({o.worst_midspan}), centre span {o.centre_midspan_acceleration_in_s2:.2f} in/s^2"
        )
        for study, key in (
            ("meeting", "meeting_x_over_Lb"),
            ("platoon of 2", "headway_s"),
            ("platoon of 3", "headway_s"),
        ):
            s = df[(df.study == study) & (df.surface == sname)]
            w, lo = s.loc[s.over_one_truck.idxmax()], s.loc[s.over_one_truck.idxmin()]
            wc = s.loc[s.centre_over_one_truck.idxmax()]
            print(
                f"{study:>13}: worst {w.worst_midspan_acceleration_in_s2:.2f} in/s^2 = {w.over_one_truck:.2f} x one "
                f"truck at {key} = {w[key]:g} ({w.worst_midspan}); least {lo.over_one_truck:.2f} x at {key} = "
                f"{lo[key]:g}; centre span worst {wc.centre_over_one_truck:.2f} x at {key} = {wc[key]:g}"
            )
    return df


MIDSPAN_LABELS = ("span 1 midspan", "span 2 midspan", "span 3 midspan")


def summarise_sweep(out_dir: str) -> pd.DataFrame:
    """Per case of the shipped grid's dataset: the worst midspan |acceleration| (in/s^2), over
    one truck's on the same surface, with the meeting point or the headway; prints the worst and
    the least of each study and surface."""
    from bridgevib.io import read_parquet

    df = read_parquet(f"{out_dir}/results.parquet")
    if (df.status != "ok").any():
        raise SystemExit(f"{(df.status != 'ok').sum()} rows of failed cases in {out_dir}")
    mid = df[df.location_label.isin(MIDSPAN_LABELS)].copy()
    mid["abs_in_s2"] = mid.acceleration_in_s2.abs()
    worst = mid.loc[mid.groupby("case_id").abs_in_s2.idxmax()].set_index("case_id")
    L = worst.bridge_length_m
    v = worst.vehicle_1_speed_m_s
    # front axles meet at x_m = L/2 + v (t_backward - t_forward) / 2 (vehicle 1 forward, 2 backward)
    worst["meeting_x_over_Lb"] = np.where(
        worst.study == "meeting",
        0.5 + v * (worst.vehicle_2_entry_time_s - worst.vehicle_1_entry_time_s) / (2 * L),
        np.nan,
    )
    worst["headway_s"] = np.where(worst.study.str.startswith("platoon"), worst.vehicle_2_entry_time_s, np.nan)
    one = worst[worst.study == "one truck"].set_index("surface_type").abs_in_s2
    worst["over_one_truck"] = worst.abs_in_s2 / worst.surface_type.map(one)
    for surface in ("level", "half_sine"):
        print(f"\n== {surface}: one truck, worst midspan acceleration {one[surface]:.2f} in/s^2")
        for study, key in (
            ("meeting", "meeting_x_over_Lb"),
            ("platoon of 2", "headway_s"),
            ("platoon of 3", "headway_s"),
        ):
            s = worst[(worst.study == study) & (worst.surface_type == surface)]
            w, lo = s.loc[s.over_one_truck.idxmax()], s.loc[s.over_one_truck.idxmin()]
            print(
                f"{study:>13}: worst {w.abs_in_s2:.2f} in/s^2 = {w.over_one_truck:.2f} x one truck at {key} = "
                f"{w[key]:.3f} ({w.location_label}); least {lo.over_one_truck:.2f} x at {key} = {lo[key]:.3f}; "
                f"{len(s)} cases"
            )
    return worst


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--csv", help="write every case's peaks to this CSV file")
    p.add_argument("--sweep", help="summarise the dataset of sweeps/grids/meeting_and_platoons.toml in this folder")
    a = p.parse_args()
    if a.sweep:
        summarise_sweep(a.sweep)
    else:
        main(a.csv)
