"""The bridge's segment and damage factors and support stiffnesses as sweep axes: paths into
the arrays of tables under [bridge] ([[bridge.segments]], [[bridge.damage]]) and into the
supports' list, in [product], [[zip]] and [random]; each case's beam has the values."""

from __future__ import annotations

import pytest

import sweeps
from bridgevib.case import build_case
from sweeps import GridError

GRID = """
name = "bridge axes"
[base]
engine = "continuous"
[base.bridge]
spans_m = [20, 20]
panels = 8
EI_N_m2 = 2e9
mass_kg_m = 9000
support_stiffness_kN_m = ["inf", 400000, "inf"]
[[base.bridge.segments]]
from_m = 17
to_m = 23
EI_factor = 1.2
[[base.bridge.damage]]
from_m = 27
to_m = 29
EI_factor = 0.8
[base.vehicle]
preset = "typical 2-axle"
speed_m_s = 10
[product]
"bridge.segments.0.EI_factor" = [1.0, 1.5]
[[zip]]
"bridge.damage.0.from_m" = [5, 27]
"bridge.damage.0.to_m" = [7, 29]
[random]
samples = 2
seed = 1
"bridge.support_stiffness_kN_m.1" = {distribution = "uniform", low = 2e5, high = 6e5}
"bridge.damage.0.EI_factor" = {distribution = "uniform", low = 0.7, high = 1.0}
"""


def test_segment_damage_and_support_axes_reach_each_cases_beam(tmp_path):
    g = tmp_path / "grid.toml"
    g.write_text(GRID)
    p = sweeps.plan(g)
    assert len(p) == 8
    seen = set()
    for c in p.cases:
        beam = build_case(c.case).beam
        o = c.overrides
        seg, dmg = beam.segments[0], beam.damage[0]
        assert seg.EI_factor == o["bridge.segments.0.EI_factor"]
        assert (dmg.from_m, dmg.to_m) == (o["bridge.damage.0.from_m"], o["bridge.damage.0.to_m"])
        assert dmg.EI_factor == pytest.approx(o["bridge.damage.0.EI_factor"], rel=1e-12)
        assert 0.7 <= dmg.EI_factor <= 1.0
        assert beam.support_stiffness_N_m[1] == pytest.approx(1e3 * o["bridge.support_stiffness_kN_m.1"], rel=1e-12)
        assert c.parameters["bridge_damage_0_EI_factor"] == pytest.approx(dmg.EI_factor, rel=1e-12)
        seen.add((seg.EI_factor, dmg.from_m))
    assert seen == {(1.0, 5.0), (1.0, 27.0), (1.5, 5.0), (1.5, 27.0)}


def test_a_damage_range_outside_its_keys_range_is_refused(tmp_path):
    g = tmp_path / "grid.toml"
    g.write_text(GRID.replace("low = 0.7, high = 1.0", "low = 0.7, high = 1.2"))
    with pytest.raises(GridError, match="bridge.damage.0.EI_factor"):
        sweeps.plan(g)
