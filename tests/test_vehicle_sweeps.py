"""The vehicle's dampers and acceleration as sweep axes: [product], [[zip]] and [random] plan and
validate every case, each case's vehicle carrying the values drawn (in SI)."""

from __future__ import annotations

import pytest

import sweeps
from bridgevib.case import build_case

BASE = """
[base]
engine = "continuous"
bridge = {preset = "two-span 60-60"}
vehicle = {preset = "HS20-44", speed_mph = 50, tire_damping_kN_s_m = [0, 0, 0]}
solver = {auto_steps = true}
"""


def _vehicle(case):
    return build_case(case.case).vehicle


def test_product_and_zip_axes_of_dampers_and_acceleration(tmp_path):
    g = tmp_path / "grid.toml"
    g.write_text(
        BASE
        + """
[product]
"vehicle.tire_damping_kN_s_m.1" = [0, 5]
"vehicle.acceleration_m_s2" = [-1.0, 0.0, 1.5]
[[zip]]
"vehicle.suspension_damping_kip_s_in" = [0, 0.1]
"vehicle.interleaf_friction" = [0.15, 0.0]
"""
    )
    p = sweeps.plan(g)
    assert len(p) == 12
    v = _vehicle(p.cases[7])  # tire 5 on axle 2, a = -1, the second zip entry
    assert v.tire_damping_N_s_m == (0.0, 5e3, 0.0)
    assert v.acceleration_m_s2 == -1.0
    assert v.suspension_damping_N_s_m == pytest.approx((0.1 * 4448.2216152605 / 0.0254,) * 3, rel=1e-15)
    assert v.interleaf_friction == (0.0,) * 3
    assert p.cases[7].parameters["vehicle_acceleration_m_s2"] == -1.0


def test_random_axes_of_dampers_and_acceleration(tmp_path):
    g = tmp_path / "grid.toml"
    g.write_text(
        BASE
        + """
[random]
samples = 5
seed = 3
"vehicle.suspension_damping_kN_s_m" = {distribution = "uniform", low = 0, high = 20}
"vehicle.acceleration_m_s2" = {distribution = "uniform", low = -1, high = 1}
"vehicle.tire_damping_kN_s_m.0" = {distribution = "uniform", low = 0, high = 5}
"""
    )
    p = sweeps.plan(g)
    assert len(p) == 5
    seen = set()
    for c in p.cases:
        v = _vehicle(c)
        s = c.overrides["vehicle.suspension_damping_kN_s_m"]
        assert 0 <= s <= 20 and v.suspension_damping_N_s_m == pytest.approx((1e3 * s,) * 3, rel=1e-15)
        assert v.acceleration_m_s2 == c.overrides["vehicle.acceleration_m_s2"]
        assert v.tire_damping_N_s_m[0] == pytest.approx(1e3 * c.overrides["vehicle.tire_damping_kN_s_m.0"], rel=1e-15)
        seen.add(v.acceleration_m_s2)
    assert len(seen) == 5
