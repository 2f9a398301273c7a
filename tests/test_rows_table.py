"""A batch's Arrow table (``sweeps.rows._batch_table``) is built column by column from the
cases' repeated values and float arrays: it must be the table Arrow makes from the plain
concatenated lists (the obvious construction), byte for byte, whatever the batch holds."""

from __future__ import annotations

import io
import math

import numpy as np
import pyarrow as pa
import pyarrow.ipc as ipc
import pytest

from sweeps import rows
from sweeps.planning import make_plan

GRID = """
name = "rows"
[base]
engine = "continuous"
bridge = {preset = "two-span 60-60"}
vehicle = {preset = "HS20-44", speed_mph = 60}
solver = {n_steps = 400}
[[study]]
name = "rough"
base = {surface = {type = "half_sine", waves_per_span = 4, amplitude_in = 0.5}}
[study.product]
"vehicle.speed_mph" = [40, 60]
"solver.max_iterations" = [1, 30]
"solver.step_solution" = ["iteration"]
[[study]]
name = "sections"
base = {output = {sections_x_over_Lb = [0.25, 0.5], units = "si"}}
[study.product]
"vehicle.speed_mph" = [50]
[[study]]
name = "accelerations"
base = {output = {quantities = ["acceleration"]}}
[study.product]
"vehicle.speed_mph" = [55]
[[study]]
name = "plate"
[study.base]
engine = "plate"
bridge = {preset = "five-girder-60ft", girder = "36WF230"}
vehicle = {preset = "HS20-44", wheel_positions_ft = [0.0, 6.0], speed_mph = 60}
solver = {n_steps = 200, m0 = 9, n0 = 6, n1 = 4, n2 = 4}
[study.product]
"vehicle.speed_mph" = [45]
"""


def _ipc(t: pa.Table) -> bytes:
    s = io.BytesIO()
    with ipc.new_file(s, t.schema) as w:
        w.write_table(t)
    return s.getvalue()


@pytest.fixture(scope="module")
def blocks(tmp_path_factory):
    g = tmp_path_factory.mktemp("rows") / "g.toml"
    g.write_text(GRID)
    build = rows.resolve_builder(None)
    return [rows._case_rows(rows.spec_dict(c), build, False)[0] for c in make_plan(g).cases]


def test_the_batch_table_is_the_table_of_the_concatenated_lists(blocks):
    kinds = {type(v) for b in blocks for v in b.values()}
    assert {rows._Repeat, np.ndarray, list} <= kinds  # every kind of part is exercised
    failed = [b for b in blocks if b["status"] == ["failed"]]
    assert len(failed) == 2  # one iteration per step cannot converge: rows of lists, NaN
    for batch in (blocks, blocks[:1], blocks[2:], failed, blocks[::-1]):
        got = rows._batch_table(batch)
        ref = pa.Table.from_pydict(rows._batch_columns(batch))
        assert got.schema.equals(ref.schema, check_metadata=True)
        assert _ipc(got) == _ipc(ref)
    # a column that some cases lack is null there (plate rows have no reaction)
    t = rows._batch_table(blocks)
    plate = np.array(t.column("study").to_pylist()) == "plate"
    assert plate.any() and t.column("reaction_N").to_pandas()[plate].isna().all()
    assert not math.isnan(t.column("reaction_N").to_pandas()[~plate].dropna().iloc[0])


def test_a_column_arrow_cannot_type_fails_as_the_lists_do():
    # text in one case and a number in another: neither the lists nor pandas can type it, and
    # the batch table says so with the same error as the list route
    def block(cid, x, n):
        return {
            "case_id": rows._Repeat(cid, n),
            "x": rows._Repeat(x, n),
            "exceeds_comfort_limit": [None] * n,
            "status": rows._Repeat("ok", n),
        }

    batch = [block("a", 1.5, 2), block("b", "text", 1)]
    listed = [{k: rows._as_list(v, len(b["case_id"])) for k, v in b.items()} for b in batch]
    with pytest.raises(pa.ArrowInvalid) as ref:
        rows._batch_table(listed)  # every part a list: the list route, then pandas
    with pytest.raises(pa.ArrowInvalid) as got:
        rows._batch_table(batch)
    assert str(got.value) == str(ref.value)


def _recording_builder(seen: list):
    """A builder that records the collector's frozen count while the batch runs, then fails
    (the failure is the case's row)."""

    def build(d):
        import gc

        seen.append(gc.get_freeze_count())
        raise ValueError("not built")

    return build


def _failing_specs(n: int) -> list[dict]:
    return [
        {"index": i, "case_id": f"c{i}", "study": "", "engine": "continuous", "case": {}, "values": {}}
        for i in range(n)
    ]


def test_a_batch_leaves_the_older_objects_out_of_the_collector_and_gives_them_back():
    import gc

    assert gc.get_freeze_count() == 0
    seen: list = []
    peaks, _ = rows.run_batch(_failing_specs(3), _recording_builder(seen))
    assert len(seen) == 3 and all(n > 0 for n in seen)  # frozen within the batch
    assert gc.get_freeze_count() == 0  # and given back
    assert peaks.column("status").to_pylist() == ["failed"] * 3
    assert peaks.column("error").to_pylist() == ["not built"] * 3


def test_a_batch_leaves_a_callers_frozen_objects_and_a_disabled_collector_alone():
    import gc

    gc.freeze()
    try:
        n = gc.get_freeze_count()
        seen: list = []
        rows.run_batch(_failing_specs(2), _recording_builder(seen))
        # not frozen again within the batch, and not given back after it (a frozen object
        # freed meanwhile, such as a cache's evicted entry, leaves the count, not the rest)
        assert seen == [n, n] and n - 16 < gc.get_freeze_count() <= n
    finally:
        gc.unfreeze()
    gc.disable()
    try:
        seen = []
        rows.run_batch(_failing_specs(1), _recording_builder(seen))
        assert seen == [0] and not gc.isenabled()
    finally:
        gc.enable()
