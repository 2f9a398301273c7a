"""``[output] quantities``: a case reports only the quantities asked for, with the same numbers
bit for bit as a case that reports every one, and the continuous engine skips the statics of
every instant when no quantity asked for needs them (only what the requested outputs need is
computed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sweeps
from bridgevib.case import build_case
from bridgevib.continuous import QUANTITIES as CONTINUOUS_QUANTITIES
from bridgevib.continuous import simulate
from bridgevib.errors import InputError
from bridgevib.plate import QUANTITIES as PLATE_QUANTITIES
from bridgevib.results import OutputRequest

CONTINUOUS = {
    "engine": "continuous",
    "bridge": {"preset": "three-span 64-80-64"},
    "vehicle": {"preset": "HS20-44", "speed_mph": 60.0},
    "surface": {"type": "half_sine", "waves_per_span": 4, "amplitude_in": 0.5},
    "solver": {"n_steps": 400},
    "output": {"sections_x_over_Lb": [0.5]},
}
PLATE = {
    "engine": "plate",
    "bridge": {"preset": "five-girder-60ft", "girder": "36WF230"},
    "vehicle": {"preset": "HS20-44", "wheel_positions_ft": [0.0, 6.0], "speed_mph": 60.0},
    "surface": {"type": "half_sine", "waves_per_span": 4, "amplitude_in": 0.5},
    "solver": {"n_steps": 200, "m0": 9, "n0": 6, "n1": 4, "n2": 4},
}


def _with(d: dict, **output) -> dict:
    return {**d, "output": {**d.get("output", {}), **output}}


def _same_as_full(full, part):
    """Every history of ``part`` is ``full``'s, bit for bit, at the same locations; and so is
    every peak column of every location it reports."""
    for q, (labels, values) in part.histories.items():
        labels0, values0 = full.histories[q]
        assert labels == labels0, q
        assert np.array_equal(values, values0), q
    locs0, cols0 = full.peak_columns("si")
    locs, cols = part.peak_columns("si")
    row = {loc: i for i, loc in enumerate(locs0)}
    for c, vals in cols.items():
        for loc, v in zip(locs, vals, strict=True):
            v0 = cols0[c][row[loc]]
            assert v == v0 or (isinstance(v, float) and math.isnan(v) and math.isnan(v0)), (c, loc)


@pytest.fixture(scope="module")
def continuous_full():
    return build_case(CONTINUOUS).run()


@pytest.mark.parametrize(
    "quantities, statics",
    [
        (["acceleration"], False),
        (["acceleration", "interacting_force", "vehicle_displacement"], False),
        (["deflection"], True),  # at the section: the moments of its panel
        (["moment", "acceleration"], True),
        (["static_reaction"], True),
    ],
)
def test_continuous_quantities_are_the_full_cases_and_statics_run_only_when_needed(
    continuous_full, monkeypatch, quantities, statics
):
    calls = []
    kernel = simulate._cs.crossing_statics

    def counted(*a):
        calls.append(1)
        return kernel(*a)

    monkeypatch.setattr(simulate._cs, "crossing_statics", counted)
    simulate._STATIC_RESPONSE.clear()
    r = build_case(_with(CONTINUOUS, quantities=quantities)).run()
    assert list(r.histories) == [q for q in CONTINUOUS_QUANTITIES if q in quantities]
    _same_as_full(continuous_full, r)
    assert bool(calls) is statics
    if "acceleration" in quantities:  # the section is reported with the nodes
        assert r.locations("acceleration")[-1] == "section x/L_b=0.5"


def test_nodal_deflections_alone_need_no_statics(monkeypatch):
    monkeypatch.setattr(simulate._cs, "crossing_statics", lambda *a: pytest.fail("statics ran"))
    d = {k: v for k, v in CONTINUOUS.items() if k != "output"}
    r = build_case(_with(d, quantities=["deflection", "acceleration"])).run()
    assert set(r.histories) == {"acceleration", "deflection"}
    assert "section x/L_b=0.5" not in r.locations("deflection")


def test_a_failed_crossing_reports_its_quantities_as_nan():
    d = _with(CONTINUOUS, quantities=["acceleration"])
    d["solver"] = {"n_steps": 400, "max_iterations": 1, "step_solution": "iteration"}
    r = build_case(d).run(raise_on_failure=False)
    assert not r.success
    assert list(r.histories) == ["acceleration"]
    _, cols = r.peak_columns("si")
    assert all(math.isnan(v) for v in cols["acceleration_m_s2"])


def test_plate_quantities_are_the_full_cases():
    full = build_case(PLATE).run()
    r = build_case(_with(PLATE, quantities=["moment", "acceleration"])).run()
    assert list(r.histories) == ["acceleration", "moment"]
    _same_as_full(full, r)


@pytest.mark.parametrize(
    "d, quantities, says",
    [
        (CONTINUOUS, "acceleration", "quantities must be a list, each one of 'acceleration'"),
        (CONTINUOUS, ["accel"], "quantities[0] must be one of 'acceleration'"),
        (CONTINUOUS, ["acceleration", "acceleration"], "quantities must be a list without repeats"),
        (CONTINUOUS, ["force_increment"], "quantities[0] must be one of"),  # a plate quantity
        (PLATE, ["reaction"], "quantities[0] must be one of"),  # a continuous one
    ],
)
def test_bad_quantities_are_refused_with_the_key_as_typed(d, quantities, says):
    with pytest.raises(InputError) as e:
        build_case(_with(d, quantities=quantities))
    assert says in str(e.value)
    assert "[output]" in str(e.value)


def test_the_api_checks_quantities_before_computing():
    from bridgevib.plate import five_girder_bridge, simulate_plate, standard_vehicle

    with pytest.raises(InputError, match="'quantities' parameter must be one of"):
        simulate.simulate_continuous(None, None, output=OutputRequest(quantities=("accel",)))
    with pytest.raises(InputError, match="acceleration_dimensionless needs the bridge given"):
        simulate_plate(
            five_girder_bridge(),
            standard_vehicle("HS20-44", (0.5, 0.7)),
            output=OutputRequest(quantities=("acceleration_dimensionless",)),
        )
    assert "acceleration_dimensionless" in PLATE_QUANTITIES


GRID = """
name = "quantities"
[base]
engine = "continuous"
bridge = {preset = "three-span 64-80-64"}
vehicle = {preset = "HS20-44", speed_mph = 60}
surface = {type = "half_sine", waves_per_span = 4, amplitude_in = 0.5}
solver = {n_steps = 400}
output = {sections_x_over_Lb = [0.5]QUANTITIES}
[product]
"vehicle.speed_mph" = [45, 60]
"""


def test_a_sweep_of_accelerations_has_the_full_sweeps_numbers(tmp_path):
    frames = {}
    for name, q in (("full", ""), ("acc", ', quantities = ["acceleration"]')):
        g = tmp_path / f"{name}.toml"
        g.write_text(GRID.replace("QUANTITIES", q))
        assert sweeps.run(g, out=tmp_path / name, jobs=1).ok
        frames[name] = sweeps.load(tmp_path / name)
    full, acc = frames["full"], frames["acc"]
    assert "moment_N_m" in full and "moment_N_m" not in acc
    assert set(acc["location"]) == {f"node {i}" for i in range(1, 10)} | {"section x/L_b=0.5"}
    merged = acc.merge(full, on=["vehicle_speed_mph", "location"], suffixes=("", "_full"))
    assert len(merged) == len(acc) == 20
    for c in ("acceleration_m_s2", "acceleration_in_s2", "acceleration_time_s_at_peak", "exceeds_comfort_limit"):
        assert (merged[c] == merged[f"{c}_full"]).all(), c
    assert (acc["output_quantities"] == "acceleration").all()
