"""A case made from the one before it on another road (each case built once, its other
tables not checked again) is the case build_case makes: the same parameters, the same
numbers, the same errors; and a sweep's batch gives the same table either way."""

from __future__ import annotations

import copy

import pytest

from bridgevib.case import build_case, load_case, rebuild_case
from bridgevib.examples import resolve_case_file
from bridgevib.schema import CaseError

ROUGH = load_case(resolve_case_file("three_span_rough"))
MEETING = load_case(resolve_case_file("two_trucks_meeting"))


def _with(d: dict, **tables) -> dict:
    d = copy.deepcopy(d)
    for name, t in tables.items():
        d[name] = t
    return d


def _short(d: dict) -> dict:
    """The case on a short run (N = 300) for the tests that run it."""
    d = copy.deepcopy(d)
    d["solver"]["n_steps"] = 300
    return d


ROADS = [
    {"type": "half_sine", "waves_per_span": 7, "amplitude_in": 0.25},
    {"type": "half_sine", "waves_per_span": 7, "amplitude_in": 1},  # an int where the first has a float
    {"type": "half_sine", "waves_per_span": 2, "amplitude_m": 0.004},
    {"type": "level"},
    {"type": "half_sine", "amplitude_in": 0.5, "waves_per_span": 4},  # the first's keys in another order
]


@pytest.mark.parametrize("base", [ROUGH, MEETING], ids=["one vehicle", "two vehicles"])
@pytest.mark.parametrize("road", ROADS)
def test_a_case_on_another_road_is_the_case_build_makes(base, road):
    first = build_case(base)
    d = _with(base, surface=road)
    made = rebuild_case(first, base, d)
    built = build_case(d)
    assert made is not None
    assert made == built  # every input (the kept parts of parameters() are not compared)
    p, q = made.parameters(), built.parameters()
    assert p == q and list(p) == list(q)  # the same columns in the same order
    assert {type(v) for v in p.values()} == {type(v) for v in q.values()}
    assert made.parameters() is not made.parameters()  # a dict of its own at every call


def test_a_case_on_another_road_runs_to_the_same_numbers_bit_for_bit():
    base = _short(ROUGH)
    d = _with(base, surface=ROADS[0])
    made, built = rebuild_case(build_case(base), base, d), build_case(d)
    a, b = made.run().peaks("si"), built.run().peaks("si")
    assert a.equals(b)
    assert not a.equals(build_case(base).run().peaks("si"))  # the road does change the numbers


@pytest.mark.parametrize(
    "change",
    [
        {"vehicle": {"preset": "HS20-44", "speed_mph": 45.0, "interleaf_friction": [0.15, 0.15, 0.15]}},
        {"vehicle": {"preset": "HS20-44", "speed_mph": 60, "interleaf_friction": [0.15, 0.15, 0.15]}},  # 60, not 60.0
        {"bridge": {"preset": "three-span 64-80-64", "damping_ratio": 0.03}},
        {"name": "another name"},
    ],
)
def test_a_case_that_differs_in_more_than_its_road_is_built(change):
    first = build_case(ROUGH)
    d = _with(ROUGH, surface=ROADS[0], **change)
    assert rebuild_case(first, ROUGH, d) is None


def test_a_case_without_a_surface_table_is_built():
    base = copy.deepcopy(ROUGH)
    del base["surface"]
    assert rebuild_case(build_case(base), base, _with(base, surface=ROADS[0])) is None  # other keys
    assert rebuild_case(build_case(ROUGH), ROUGH, _with(ROUGH, surface={})) is None  # an empty table


@pytest.mark.parametrize(
    "road",
    [
        {"type": "half_sine", "waves_per_span": -3, "amplitude_in": 0.5},
        {"type": "half_sine", "waves_per_span": 4, "amplitude_inch": 0.5},
        {"type": "bumpy"},
        {"type": "half_sine", "waves_per_span": 4, "amplitude_in": 0.5, "approach_ft": 100.0},  # needs C = 0
    ],
)
def test_a_bad_road_gives_the_error_build_gives(road):
    base = copy.deepcopy(ROUGH)
    base["initial"]["C"] = [0.5]  # an initial oscillation: no approach with it
    d = _with(base, surface=road)
    with pytest.raises(CaseError) as built:
        build_case(d)
    with pytest.raises(CaseError) as made:
        rebuild_case(build_case(base), base, d)
    assert str(made.value) == str(built.value)
    assert made.value.parameter == built.value.parameter


def test_a_sweep_batch_gives_the_same_table_with_and_without_the_rebuild():
    from sweeps import rows

    base = _short(ROUGH)
    dicts = [_with(base, surface=r) for r in ROADS] + [_with(base, vehicle=dict(base["vehicle"], speed_mph=45.0))]
    dicts.insert(2, _with(base, surface={"type": "half_sine", "waves_per_span": 0, "amplitude_in": 0.5}))  # fails
    specs = [
        {"index": i, "case_id": f"c{i}", "study": "s", "engine": "continuous", "case": d, "values": {}}
        for i, d in enumerate(dicts)
    ]
    calls = []

    def plain(d):  # build_case without its rebuild
        calls.append(1)
        return build_case(d)

    made, _ = rows.run_batch(specs, None)
    built, _ = rows.run_batch(specs, plain)
    assert len(calls) == len(specs)
    drop = ["wall_time_s", "kernel_time_s"]
    a, b = made.drop_columns(drop).to_pandas(), built.drop_columns(drop).to_pandas()
    assert a.equals(b)
    assert made.schema == built.schema
    assert list(a["status"]).count("failed") == 1


def test_tables_compared_strictly_values_typed_alike_and_arrays_never_the_same():
    from bridgevib.case import _same

    assert _same({"a": [1.0, 2.0], "b": "x"}, {"a": [1.0, 2.0], "b": "x"})
    assert not _same({"a": 1}, {"a": 1.0}) and not _same({"a": True}, {"a": 1})
    assert not _same({"a": 1, "b": 2}, {"b": 2, "a": 1})  # another key order
    assert not _same(float("nan"), float("nan"))
    import numpy as np

    x = np.arange(3.0)
    assert not _same({"p": x}, {"p": x.copy()})  # built again, not compared element by element
