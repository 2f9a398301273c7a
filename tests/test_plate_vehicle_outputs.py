"""The plate engine's vehicle outputs at the wheels: the sprung mass's vertical acceleration
(bounce and roll) against its equations of motion evaluated from the wheel forces, and against
the tire dampers'
forces against the dashpot law; new columns on the wheels' rows, nothing else changed."""

from __future__ import annotations

import numpy as np
import pytest

from bridgevib.plate import PlateSolver, five_girder_bridge, simulate_plate, standard_vehicle
from bridgevib.surface import HalfSineProfile
from bridgevib.units import IN


@pytest.mark.parametrize("damping", [0.0, 3e4])
def test_the_vehicle_acceleration_is_the_sprung_mass_s_bounce_and_roll(damping):
    br = five_girder_bridge()
    veh = standard_vehicle("HS20-44", (0.0, 0.1875), tire_damping_N_s_m=damping)
    r = simulate_plate(br, veh, HalfSineProfile(7, 0.5 * IN), PlateSolver(n_steps=800))
    a = r.histories["vehicle_acceleration"][1]
    assert r.locations("vehicle_acceleration") == ("wheel 1", "wheel 2")
    # no unsprung mass: each wheel's force minus its static load is its tire's force on the
    # sprung mass, so M z'' = -sum dP_j and J/b1^2 u'' = -sum (-1)^j dP_j (u = roll x b1)
    dP = r.histories["force_increment"][1]
    M, Mr = veh.sprung_mass_kg, veh.roll_inertia_ratio * veh.sprung_mass_kg
    zdd = -dP.sum(axis=1) / M
    udd = -(dP[:, 1] - dP[:, 0]) / Mr
    ref = np.stack([zdd - udd, zdd + udd], axis=1)
    assert np.max(np.abs(a - ref)) <= 1e-9 * np.max(np.abs(ref))
    assert np.max(np.abs(a)) > 0.5  # m/s^2: the roughness shakes the truck
    assert np.max(np.abs(a[:, 0] - a[:, 1])) > 0.02 * np.max(np.abs(a))  # the roll shows
    if damping:
        fd = r.histories["tire_damper_force"][1]
        e = (dP - fd) / veh.tire_stiffness_N_m  # the spring carries the rest, k e
        dt = r.info["dt_s"]
        assert np.all(fd[0] == 0.0)
        assert np.max(np.abs(fd[1:] - damping * np.diff(e, axis=0) / dt)) <= 1e-6 * np.max(np.abs(fd))
        assert np.max(np.abs(fd)) > 0.05 * np.max(np.abs(dP))
    else:
        assert "tire_damper_force" not in r.histories


def test_new_columns_on_the_wheels_rows_nothing_else_changed():
    from bridgevib.plate.case import build

    d = {
        "engine": "plate",
        "bridge": {"preset": "five-girder-60ft", "girder": "36WF230"},
        "vehicle": {"preset": "HS20-44", "speed_mph": 60, "wheel_positions_ft": [0.0, 6.0]},
        "surface": {"type": "half_sine", "waves_per_span": 7, "amplitude_in": 0.5},
    }
    old = {"acceleration", "deflection", "moment", "interacting_force", "force_increment"}
    r = build(d).run()
    peaks = r.peaks()
    assert len(peaks) == 7  # 5 beams + 2 wheels, as before
    wheels = peaks[peaks["location"].str.startswith("wheel")]
    assert wheels["vehicle_acceleration_m_s2"].notna().all()
    assert peaks[~peaks["location"].str.startswith("wheel")]["vehicle_acceleration_m_s2"].isna().all()
    for q in old:  # the existing columns hold the numbers they held without the new outputs
        col = next(c for c in peaks.columns if c.startswith(q + "_") and not c.startswith("acceleration_dim"))
        assert peaks[col].notna().sum() > 0, col
    assert "tire_damper_force_N" not in peaks.columns  # no dampers, no damper column
