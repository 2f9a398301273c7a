"""A batch of compact rows (one row per case) is made column by column for all its cases at
once (``sweeps.rows._compact_table``): it must be the table of the cases' rows made one by one
(``sweeps.rows._compact_block``, from the full peak columns), byte for byte, whatever the batch
holds: failed cases, cases of other locations, cases without comfort metrics.  The pieces it is
made of are checked against their obvious constructions: the peaks of a few quantities against
the peak table's columns, the record's step against ``np.median``, the comfort columns against
the metrics of each location's history."""

from __future__ import annotations

import math

import numpy as np
import pyarrow as pa
import pytest
from test_rows_table import GRID, _ipc

from bridgevib.comfort import comfort_metrics
from bridgevib.results import Result
from sweeps import rows
from sweeps.planning import make_plan


@pytest.fixture(scope="module")
def specs(tmp_path_factory):
    """The rows tests' grid (several studies, engines and location sets, one asking for the
    accelerations alone) as compact rows, every other case with the comfort metrics."""
    g = tmp_path_factory.mktemp("compact") / "g.toml"
    g.write_text(GRID)
    out = []
    for i, c in enumerate(make_plan(g).cases):
        s = rows.spec_dict(c)
        s["rows"] = "compact"
        if i % 2 == 0:
            s["metrics"] = True
        out.append(s)
    return out


@pytest.fixture(scope="module")
def blocks(specs):
    build = rows.resolve_builder(None)
    return [rows._case_rows(s, build, False)[0] for s in specs]


def _one_by_one(spec: dict) -> dict:
    """The compact row of a case made the plain way: the case run with the builder's two
    quantities, its full peak columns, its comfort columns, :func:`rows._compact_block`."""
    build = rows.resolve_builder(None)
    case = build(spec["case"])
    head = rows._head(spec, case.parameters())
    res = build.reporting_only(case, rows.COMPACT_QUANTITIES).run(raise_on_failure=True)
    locations, cols = res.peak_columns("si")
    if spec.get("metrics"):
        cols.update({k: v.tolist() for k, v in rows._comfort_columns(res, locations).items()})
    return rows._compact_block(head, locations, cols)


def test_a_compact_row_holds_the_values_of_the_row_made_one_by_one(specs, blocks):
    made = 0
    for s, b in zip(specs, blocks, strict=True):
        if type(b) is not rows._CompactRow:
            continue
        got = b.block()
        ref = _one_by_one(s)
        times = {"status", "error_type", "error", "wall_time_s", "kernel_time_s"}
        assert [k for k in got if k not in times] == list(ref)
        for k, v in ref.items():
            w = got[k]
            assert len(w) == 1 and type(w[0]) is type(v[0]), k
            assert w[0] == v[0] or (isinstance(v[0], float) and math.isnan(v[0]) and math.isnan(w[0])), k
        made += 1
    assert made == 5  # of 7: two cases cannot converge in one iteration a step


def test_the_batch_table_of_compact_rows_is_the_table_of_their_blocks(blocks):
    kinds = {type(b) for b in blocks}
    assert kinds == {rows._CompactRow, dict}  # compact rows and failed cases' rows
    failed = [b for b in blocks if type(b) is dict]
    assert len(failed) == 2 and all(b["status"] == ["failed"] for b in failed)
    metrics = {b.metrics for b in blocks if type(b) is rows._CompactRow}
    assert len(metrics) == 3  # with the comfort metrics, without, and the accelerations alone
    locations = {b.locations for b in blocks if type(b) is rows._CompactRow}
    assert len(locations) == 3  # the nodes, the nodes and sections, the plate's girders
    for batch in (blocks, blocks[::-1], blocks[1:], blocks[:1], failed + blocks[-1:], blocks[-1:] + failed):
        got = rows._batch_table(batch)
        listed = [b.block() if type(b) is rows._CompactRow else b for b in batch]
        ref = pa.Table.from_pydict(rows._batch_columns(listed))
        assert got.schema.equals(ref.schema, check_metadata=True)
        assert _ipc(got) == _ipc(ref)
        assert _ipc(rows._batch_table(listed)) == _ipc(ref)  # the blocks' way, as before
    # a column that a case lacks is null there: the plate's rows have no node, the
    # accelerations' case no deflection
    t = rows._batch_table(blocks)
    study = np.array(t.column("study").to_pylist())
    lacks = (study == "plate") | (study == "accelerations")
    node = t.column("deflection_m@node 1").to_pandas()
    assert (
        (study == "plate").any()
        and (study == "accelerations").any()
        and node[lacks].isna().all()
        and node[~lacks & (t.column("status").to_numpy(False) == "ok")].notna().all()
    )


def test_a_compact_row_whose_inputs_share_a_column_name_takes_the_blocks_way(blocks):
    b = next(b for b in blocks if type(b) is rows._CompactRow)
    clash = rows._CompactRow(
        {**b.head, "acceleration_location": "an input"}, b.locations, b.metrics, b.values, 0.5, 0.25
    )
    assert rows._compact_table([clash, b]) is None
    got = rows._batch_table([clash, b])
    ref = pa.Table.from_pydict(rows._batch_columns([clash.block(), b.block()]))
    assert _ipc(got) == _ipc(ref)
    # the block's update wins over the input, in the input's place
    assert got.column("acceleration_location").to_pylist()[0] == b.block()["acceleration_location"][0]


def test_ties_and_missing_accelerations_pick_the_worst_location_as_the_row_made_one_by_one():
    head = {"case_index": 0, "case_id": "a", "study": "", "engine": "x"}
    locs = ("l1", "l2", "l3", "l4")
    cases = [
        [1.0, -3.0, 3.0, 2.0],  # a tie of magnitudes: the first
        [math.nan, math.inf, -0.0, 0.0],  # not finite skipped; -0 and 0 tie: the first, -0
        [math.nan, math.nan, -math.inf, math.nan],  # none finite: no location
        [-5.0, 0.0, 1e-300, 5.0],
    ]
    made = [
        rows._compact_row(dict(head, case_index=i), list(locs), {"acceleration_m_s2": np.array(a)}, 0.0, 0.0)
        for i, a in enumerate(cases)
    ]
    t = rows._batch_table(made)
    ref = pa.Table.from_pydict(rows._batch_columns([m.block() for m in made]))
    assert _ipc(t) == _ipc(ref)
    assert t.column("acceleration_location").to_pylist() == ["l2", "l3", None, "l1"]
    got = t.column("acceleration_in_s2").to_pylist()
    assert got[0] == -3.0 / 0.0254 and math.copysign(1.0, got[1]) == -1.0 and math.isnan(got[2])


def test_peak_rows_are_the_peak_columns_of_their_quantities():
    t = np.linspace(0.0, 1.0, 7)
    rng = np.random.default_rng(3)
    a = rng.normal(size=(7, 3))
    a[2, 1] = np.nan
    d = rng.normal(size=(7, 2))
    d[:, 0] = np.nan  # a column without a value
    hist = {
        "acceleration": (("n1", "n2", "n3"), a),
        "deflection": (("s1", "n3"), d),  # a location of its own, and one out of order
        "moment": (("n1",), rng.normal(size=(7, 1))),
    }
    for status in (0, 1):  # a failed crossing has no peak
        r = Result("x", t, t / 2, hist, status=status)
        locations, cols = r.peak_columns("si", arrays=True)
        timings: dict = {}
        locs, peaks = r.peak_rows(("acceleration", "deflection", "shear"), timings)
        assert locs == locations == ["n1", "n2", "n3", "s1"]
        assert list(peaks) == ["acceleration_m_s2", "deflection_m"]
        for k, v in peaks.items():
            assert v.dtype == np.float64 and v.tobytes() == np.asarray(cols[k], dtype=float).tobytes()
        assert timings["kernel_s"] > 0
        if status == 0:
            assert peaks["deflection_m"][2] == d[np.nanargmax(np.abs(d[:, 1])), 1]
            assert math.isnan(peaks["deflection_m"][0]) and math.isnan(peaks["deflection_m"][3])


@pytest.mark.parametrize("n", [2, 3, 4, 7, 2000, 2001])
def test_the_record_step_is_the_median_of_the_steps_bit_for_bit(n):
    rng = np.random.default_rng(n)
    for _ in range(50):
        t = np.cumsum(rng.uniform(0.5, 1.5, n) * 10.0 ** rng.uniform(-4, 1))
        assert rows._median_step(t).hex() == float(np.median(np.diff(t))).hex()
    t[n // 2] = np.nan
    assert math.isnan(rows._median_step(t))


def test_comfort_columns_are_the_metrics_of_each_locations_history():
    rng = np.random.default_rng(5)
    n = 600
    t = np.arange(n) * 0.002
    acc = rng.normal(size=(n, 3))
    hist = {
        "acceleration": (("n2", "n1", "n3"), acc),
        "deflection": (("n1", "n2", "n3", "s1"), rng.normal(size=(n, 4))),
    }
    r = Result("x", t, t, hist)
    locations = ["n1", "n2", "n3", "s1"]
    got = rows._comfort_columns(r, locations)
    ref = comfort_metrics(acc, float(np.median(np.diff(t))))  # in the order of the labels
    assert list(got) == [m for m in rows.COMPACT_METRICS if m not in ("acceleration_m_s2", "deflection_m")]
    for k, v in got.items():
        assert v.dtype == np.float64 and v.shape == (4,) and math.isnan(v[3])
        for j, loc in enumerate(("n2", "n1", "n3")):  # each history's metric, at its location
            assert v[locations.index(loc)] == ref[k][j]
    slow = Result("x", t[::25], t[::25], {"acceleration": (("n1",), acc[::25, :1])})  # 20 Hz: no Wk weighting
    assert all(np.isnan(v).all() for v in rows._comfort_columns(slow, ["n1"]).values())
