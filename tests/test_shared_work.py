"""Work shared between cases changes no number: the continuous engine's memos of
the axle coefficients, the static response and the modal step matrices, and the sweep's id index and bitmaps."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bridgevib.continuous import simulate, simulate_continuous
from bridgevib.continuous.beam import beam_preset, shared_beam
from bridgevib.continuous.solver import SolverSettings
from bridgevib.continuous.vehicle import vehicle_preset
from bridgevib.surface import HalfSineProfile
from bridgevib.units import IN, MPH
from sweeps.storage import CaseIndex

QUANTITIES = ("acceleration", "deflection", "static_deflection", "moment", "static_moment", "reaction")


def _clear():
    for m in (
        simulate._CROSSING_ARRAYS,
        simulate._AXLE_COEFFICIENTS,
        simulate._STATIC_RESPONSE,
        simulate._MODAL_STEP_MATRICES,
        simulate._PROFILE_SHAPES,
        simulate._LOCATION_INFO,
        simulate._SECTION_GEOMETRY,
        simulate._STATIC_SECTIONS,
        simulate._STEP_POSITIONS,
    ):
        m.clear()


def _run(speed_mph, waves, amp_in):
    beam = shared_beam(beam_preset("three-span 64-80-64"))
    veh = dataclasses.replace(vehicle_preset("HS20-44"), speed_m_s=speed_mph * MPH)
    return simulate_continuous(beam, veh, HalfSineProfile(waves, amp_in * IN), solver=SolverSettings(n_steps=400))


def _arrays(r):
    return {q: np.column_stack([r.history(q, k) for k in r.locations(q)]) for q in QUANTITIES}


def test_shared_coefficients_and_statics_give_the_same_numbers_bit_for_bit():
    # every case shares the first's axle positions (one vehicle, N steps over its crossing:
    # the positions at each step do not depend on the speed); the second and third share its
    # crossing arrays too (same speed and N): with the memos they reuse its coefficients and
    # static response; computed afresh they must agree
    cases = [(60, 4, 0.5), (60, 7, 0.25), (60, 4, 0.5), (45, 4, 0.5)]
    _clear()
    shared = [_arrays(_run(*c)) for c in cases]
    assert len(simulate._AXLE_COEFFICIENTS._values) == 1  # two speeds: one set of positions
    assert len(simulate._CROSSING_ARRAYS._values) == 2  # and two sets of crossing arrays
    assert len(simulate._MODAL_STEP_MATRICES._values) == 2  # and two time steps
    for c, got in zip(cases, shared, strict=True):
        _clear()
        fresh = _arrays(_run(*c))
        for q in QUANTITIES:
            assert np.array_equal(got[q], fresh[q]), (c, q)
    # a case's different road changes its numbers (the memo is not keyed too coarsely)
    assert not np.array_equal(shared[0]["acceleration"], shared[1]["acceleration"])


def test_a_results_static_arrays_are_its_own():
    _clear()
    r1 = _run(60, 4, 0.5)
    qs = ("static_deflection", "static_reaction", "static_moment")
    before = {q: r1.histories[q][1].copy() for q in qs}
    for q in qs:
        r1.histories[q][1][:] = -1.0  # the user edits the first result's arrays
    r2 = _run(60, 4, 0.5)  # shares the first's static response
    for q in qs:
        assert np.array_equal(r2.histories[q][1], before[q]), q


def test_cases_that_differ_in_the_road_share_the_crossing_arrays_but_not_the_time_axis(monkeypatch):
    # the time axis, the axle positions and the vehicle's and bridge's arrays depend on the
    # speed, not on the road: the second case takes the first's (no axle-coefficient kernel),
    # and each Result's time axis is its own
    _clear()
    calls = []
    kernel = simulate._md.crossing_axle_coefficients
    monkeypatch.setattr(simulate._md, "crossing_axle_coefficients", lambda *a: calls.append(1) or kernel(*a))
    r1 = _run(60, 4, 0.5)
    (entry,) = simulate._CROSSING_ARRAYS._values.values()
    simulate._AXLE_COEFFICIENTS.clear()  # the crossing's own entry is what keeps the second case from the kernel
    r2 = _run(60, 7, 0.25)
    assert len(simulate._CROSSING_ARRAYS._values) == 1 and len(calls) == 1
    assert np.array_equal(r1.time_s, r2.time_s) and r1.time_s is not r2.time_s
    assert r1.time_s is not entry[1].time_s and r2.time_s is not entry[1].time_s
    t_before = entry[1].time_s.copy()
    r1.time_s[:] = -1.0  # the user edits the first result's time axis
    assert np.array_equal(entry[1].time_s, t_before)
    assert np.array_equal(_run(60, 4, 0.5).time_s, t_before)
    # another speed, damping or vehicle is another entry (the memo is not keyed too coarsely)
    _run(45, 4, 0.5)
    assert len(simulate._CROSSING_ARRAYS._values) == 2 and len(calls) == 2


class _Plan:
    def __init__(self, ids):
        self.cases = [type("C", (), {"case_id": i})() for i in ids]

    def __len__(self):
        return len(self.cases)


def test_case_index_looks_ids_up_and_refuses_foreign_ones():
    ids = ["00000000000000ff", "a0b1c2d3e4f50617", "0000000000000001", "ffffffffffffffff"]
    idx = CaseIndex(_Plan(ids))
    q = ids[::-1] + ["0000000000000002", "00000000000000FF", "ff", "not-an-id-at-all", ""]
    assert idx.lookup(q).tolist() == [3, 2, 1, 0, -1, -1, -1, -1, -1]
    assert [idx.id_of(i) for i in range(4)] == ids
    assert CaseIndex(_Plan([])).lookup(["00000000000000ff"]).tolist() == [-1]


@pytest.mark.parametrize("jobs", [1, 2])
def test_toy_sweep_consolidates_every_case_once_in_order(tmp_path, jobs):
    import sweeps

    g = tmp_path / "g.toml"
    g.write_text(
        'name = "t"\n[base]\nengine = "toy"\nbridge = {span_ft = 60, beams = 5}\n'
        "vehicle = {speed_mph = 60, weight_kips = 72}\n"
        'surface = {type = "half_sine", waves_per_span = 2, amplitude_in = 0.5}\n'
        '[product]\n"vehicle.speed_mph" = [30, 40, 50, 60, 70]\n"surface.waves_per_span" = [0, 1, 2, 3, 4, 5, 6]\n'
    )
    s = sweeps.run(g, out=tmp_path / "o", jobs=jobs, batch_size=4, builder="sweeps.testing:build_case")
    df = sweeps.load(tmp_path / "o")
    first = df.drop_duplicates("case_id")
    assert s.n_cases == 35 and len(first) == 35
    assert first["case_index"].tolist() == list(range(35))
    assert s.n_rated == 35


def test_a_table_is_parsed_once_per_content_and_place_and_errors_every_time():
    from bridgevib.schema import CaseError, Where
    from bridgevib.surface import SURFACE_TABLE as SURFACE

    at = Where("a.toml", "surface")
    raw = {"type": "measured", "stations_ft": [0.0, 100.0, 300.0], "elevations_in": [0.0, 0.5, 0.0]}
    v1 = SURFACE.parse_once(raw, at)
    raw["elevations_in"][1] = 9.0  # the caller edits its table afterwards
    assert v1.si("elevations")[1] == pytest.approx(0.5 * 0.0254)  # the kept one has its own lists
    assert SURFACE.parse_once(raw, at).si("elevations")[1] == pytest.approx(9.0 * 0.0254)
    same = {"type": "measured", "stations_ft": [0.0, 100.0, 300.0], "elevations_in": [0.0, 0.5, 0.0]}
    assert SURFACE.parse_once(same, at) is v1
    assert SURFACE.parse_once(same, Where("b.toml", "surface")) is not v1  # errors name their own file
    h1 = SURFACE.parse_once({"type": "half_sine", "waves_per_span": 2, "amplitude_in": 1}, at)
    h2 = SURFACE.parse_once({"type": "half_sine", "waves_per_span": 2, "amplitude_in": 1.0}, at)
    assert h1 is not h2 and h1.typed("amplitude") == 1 and isinstance(h2.typed("amplitude"), float)
    odd = {"type": "half_sine", "waves_per_span": 2, "amplitude_in": np.float32(0.5)}  # not JSON: parse() as it is
    with pytest.raises(CaseError, match="amplitude_in must be a number"):
        SURFACE.parse_once(odd, at)
    for _ in range(2):
        with pytest.raises(CaseError, match="waves_per_span"):
            SURFACE.parse_once({"type": "half_sine", "waves_per_span": -1, "amplitude_in": 0.5}, at)


def test_case_index_reads_repeated_ids_once_each_and_keeps_their_rows():
    ids = ["00000000000000ff", "a0b1c2d3e4f50617"]
    idx = CaseIndex(_Plan(ids))
    rows = [ids[1]] * 3 + [ids[0]] * 2 + [None, "nope", ids[1]]
    assert idx.lookup(rows).tolist() == [1, 1, 1, 0, 0, -1, -1, 1]
    assert idx.lookup([]).tolist() == []
    # an Arrow column of them, in chunks, with a null: the same
    import pyarrow as pa

    col = pa.chunked_array([rows[:4], rows[4:]], type=pa.string())
    assert idx.lookup_column(col).tolist() == [1, 1, 1, 0, 0, -1, -1, 1]
    assert idx.lookup_column(pa.array([], type=pa.string())).tolist() == []
    assert idx.lookup_column(pa.array([1, 2])).tolist() == [-1, -1]  # not ids


def test_a_plans_ids_are_hashed_once_and_a_read_case_keeps_its_own(tmp_path, monkeypatch):
    import sweeps
    from sweeps import planning

    g = tmp_path / "g.toml"
    g.write_text(
        'name = "t"\n[base]\nengine = "toy"\nbridge = {span_ft = 60, beams = 5}\n'
        "vehicle = {speed_mph = 60, weight_kips = 72}\n"
        'surface = {type = "half_sine", waves_per_span = 2, amplitude_in = 0.5}\n'
        '[product]\n"vehicle.speed_mph" = [30, 40, 50]\n"surface.waves_per_span" = [0, 1, 2, 3]\n'
    )
    plan = sweeps.plan(g, builder="sweeps.testing:build_case")
    expected = [planning.case_id(plan.cases.__getitem__(i).case_dict()) for i in range(len(plan))]
    calls = []
    real = planning.case_id
    monkeypatch.setattr(planning, "case_id", lambda d: calls.append(1) or real(d))
    first = CaseIndex(plan)
    n_first = len(calls)
    again = CaseIndex(plan)
    assert [first.id_of(i) for i in range(len(plan))] == expected
    assert n_first <= len(plan) and len(calls) == n_first  # the second index hashes nothing
    assert np.array_equal(first.ids, again.ids)
    kept = plan.cases[5]
    kept.case["vehicle"]["speed_mph"] = 99  # read and edited before its id was asked for
    assert CaseIndex(plan).id_of(5) == real(kept.case) != expected[5]


@pytest.mark.parametrize("waves", [0, 1, 4, 7])
@pytest.mark.parametrize("amplitude_in", [0.5, -0.3, 0.0, -0.0])
def test_the_kept_half_sine_shape_gives_the_profile_bit_for_bit(waves, amplitude_in):
    # against the profile's own kernel, signs of zero included, at the span edges and off the bridge
    spans = (19.5072, 24.384, 19.5072)
    x = np.linspace(-20.0, 90.0, 6003).reshape(2001, 3) + np.random.default_rng(1).normal(0.0, 1e-3, (2001, 3))
    x[5, 1], x[7, 2], x[9, 0] = 0.0, spans[0], sum(spans)
    surface = HalfSineProfile(waves, amplitude_in * IN).bind(spans)
    for _ in range(2):  # computed, then kept
        got = simulate._profile_under_axles(surface, x, x.tobytes())
        assert got.tobytes() == surface.elevation(x).tobytes()


def test_the_validity_stream_of_an_array_without_nulls_is_the_one_is_valid_gives():
    # a column's digest hashes its validity as one byte per entry: the shortcut for arrays
    # without nulls must give those bytes, so that files written before it still verify
    import pyarrow as pa

    from bridgevib import io

    arrays = [
        pa.array([1.0, 2.5, float("nan")]),
        pa.array([1, None, 3]),
        pa.array(["a", "bc", None, ""]),
        pa.array([True, False]),
        pa.array([], type=pa.float64()),
        pa.nulls(3),
        pa.chunked_array([[1.0, 2.0], [3.0]]).chunk(1),
        pa.array([1.0, 2.0, 3.0, 4.0]).slice(1, 2),
    ]
    for a in arrays:
        got = next(iter(io._array_parts(a)))
        assert got[0] == 0
        want = np.ascontiguousarray(a.is_valid().to_numpy(zero_copy_only=False), dtype=np.uint8)
        assert bytes(memoryview(got[1])) == want.tobytes(), a


def test_a_memo_bounded_in_bytes_drops_its_oldest_but_always_keeps_the_newest():
    from bridgevib._memo import Memo, arrays_nbytes

    m = Memo(max_kept=8, max_bytes=3000, size_of=lambda v: arrays_nbytes(v))
    for k in range(4):  # 1600 bytes each: two do not fit
        m.get(k, lambda: np.zeros(200))
    assert list(m._values) == [3] and m.nbytes == 1600
    m.get("big", lambda: np.zeros(1000))  # 8000 bytes, over the bound alone: kept (the newest)
    assert list(m._values) == ["big"] and m.nbytes == 8000
    assert arrays_nbytes((np.zeros(3), (np.zeros(2), "x")), 1.0) == 40


def test_the_engine_memos_within_a_tight_byte_bound_give_the_same_numbers(monkeypatch):
    # every entry over the bound: each case recomputes what it would have shared, bit for bit
    cases = [(60, 4, 0.5), (60, 7, 0.25), (45, 4, 0.5), (60, 4, 0.5)]
    _clear()
    shared = [_arrays(_run(*c)) for c in cases]
    memos = (simulate._AXLE_COEFFICIENTS, simulate._STATIC_RESPONSE, simulate._MODAL_STEP_MATRICES)
    for m in memos:
        monkeypatch.setattr(m, "max_bytes", 1)
    _clear()
    tight = [_arrays(_run(*c)) for c in cases]
    assert all(len(m._values) == 1 for m in memos)
    for a, b in zip(shared, tight, strict=True):
        for q in QUANTITIES:
            assert np.array_equal(a[q], b[q]), q


def _run_sections(speed_mph, waves, amp_in, weight_factor=1.0):
    from bridgevib.results import OutputRequest

    beam = shared_beam(beam_preset("three-span 64-80-64"))
    truck = vehicle_preset("HS20-44")
    veh = dataclasses.replace(truck, speed_m_s=speed_mph * MPH, weight_N=truck.weight_N * weight_factor)
    return simulate_continuous(
        beam,
        veh,
        HalfSineProfile(waves, amp_in * IN),
        solver=SolverSettings(n_steps=400),
        output=OutputRequest((0.1, 0.3077, 0.5)),
    )


def test_shared_section_geometry_and_static_sections_give_the_same_numbers_bit_for_bit():
    # the section geometry is shared by cases of one set of axle positions (one vehicle at
    # any speed, N steps over its crossing), the static deflections and moments there by
    # cases of one static response too (a heavier truck of the same geometry: the same
    # positions, other static loads)
    cases = [(60, 4, 0.5, 1.0), (60, 7, 0.25, 1.0), (60, 4, 0.5, 1.25), (45, 4, 0.5, 1.0)]
    sec = [f"section x/L_b={x:g}" for x in (0.1, 0.3077, 0.5)]
    _clear()
    shared = [_run_sections(*c) for c in cases]
    assert len(simulate._SECTION_GEOMETRY._values) == 1  # two speeds: one set of positions
    assert len(simulate._STATIC_SECTIONS._values) == 2  # and two weights
    for c, got in zip(cases, shared, strict=True):
        _clear()
        fresh = _run_sections(*c)
        for q, (labels, values) in fresh.histories.items():
            assert got.histories[q][0] == labels
            assert values.tobytes() == got.histories[q][1].tobytes(), (c, q)
    # the memo is not keyed too coarsely: the heavier truck's static moment at a section differs
    a = shared[0].history("static_moment", sec[2])
    b = shared[2].history("static_moment", sec[2])
    assert np.abs(a).max() > 0 and not np.array_equal(a, b)


def test_a_failed_crossing_has_no_values_after_the_failure():
    # every history, the vehicle's displacement included, is NaN from the step that failed
    beam = shared_beam(beam_preset("three-span 64-80-64"))
    veh = vehicle_preset("HS20-44")
    r = simulate_continuous(
        beam,
        veh,
        HalfSineProfile(4, 0.5 * IN),
        solver=SolverSettings(n_steps=400, max_iterations=2, step_solution="iteration"),
        raise_on_failure=False,
    )
    assert not r.success
    frame = r.history_frame(partial=True)
    first_nan = {q: int(np.flatnonzero(np.isnan(v).any(axis=1))[0]) for q, (_, v) in r.histories.items()}
    assert len(set(first_nan.values())) == 1, first_nan
    last = first_nan["acceleration"]
    for q, (_, v) in r.histories.items():
        assert np.isnan(v[last:]).all(), q
        assert np.isfinite(v[:last]).all(), q
    assert frame.loc[frame["step"] >= last, "vehicle_displacement_m"].isna().all()


def test_every_history_is_in_c_order():
    # the peak kernel reads each history as it is (a Fortran-order one would be copied first)
    r = _run(60, 4, 0.5)
    for q, (_, v) in r.histories.items():
        assert v.flags["C_CONTIGUOUS"] and v.dtype == np.float64, q
