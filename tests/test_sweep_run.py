"""Runner: schema, metadata, failure isolation, equality across jobs / batches, resume, CLI."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import sweeps
from bridgevib.io import read_metadata, read_table
from bridgevib.units import IN
from sweeps import SweepError
from sweeps.testing import build_case

TOY = "sweeps.testing:build_case"

GRID = """
name = "toy sweep"
[base]
engine = "toy"
bridge = {span_ft = 60, beams = 3}
[product]
"vehicle.speed_mph" = {start = 20, stop = 80, step = 20}
"surface.amplitude_in" = [0.0, 0.5, 1.0]
"""


def grid(tmp_path: Path, text: str = GRID, name: str = "toy.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


VALUE_COLS = [
    "acceleration_m_s2",
    "acceleration_front_axle_x_over_Lb_at_peak",
    "deflection_m",
    "static_deflection_m",
    "deflection_dynamic_increment",
    "acceleration_in_s2",
]


def _parts_frame(out: Path) -> pd.DataFrame:
    """Every part file of ``out``, each read verified, one after another."""
    return pd.concat([read_table(f).to_pandas() for f in sweeps.storage.part_files(out / "parts")], ignore_index=True)


def numbers(df: pd.DataFrame) -> pd.DataFrame:
    """Everything but the timing column."""
    return df.drop(columns=["wall_time_s", "kernel_time_s"]).reset_index(drop=True)


def test_schema_values_and_metadata_round_trip(tmp_path):
    g = grid(tmp_path)
    s = sweeps.run(g, out=tmp_path / "out", jobs=1, builder=TOY)
    assert s.ok and s.n_cases == 12 and s.n_failed == 0 and s.n_run == 12
    df = sweeps.load(tmp_path / "out")
    assert len(df) == 12 * 3  # one row per case and location
    cols = list(df.columns)
    assert cols[:4] == ["case_index", "case_id", "study", "engine"]
    for c in [
        "bridge_span_ft",
        "vehicle_speed_mph",
        "surface_amplitude_in",
        "location",
        *VALUE_COLS,
        "comfort_band",
        "exceeds_comfort_limit",
        "status",
        "error_type",
        "error",
        "wall_time_s",
        "kernel_time_s",
    ]:
        assert c in cols, c
    assert cols.index("vehicle_speed_mph") < cols.index("location") < cols.index("acceleration_m_s2")
    assert cols[-5:] == ["status", "error_type", "error", "wall_time_s", "kernel_time_s"]
    assert df["case_index"].is_monotonic_increasing
    assert list(df["location"][:3]) == ["beam 1", "beam 2", "beam 3"]
    assert df["exceeds_comfort_limit"].dtype == "boolean"
    assert (df["status"] == "ok").all() and df["error"].isna().all()
    # the numbers are the engine's: compare one case with a direct run
    p = sweeps.plan(g, builder=TOY)
    c = p.cases[7]
    ref = build_case(c.case).run().peaks("si")
    got = df[df["case_id"] == c.case_id].reset_index(drop=True)
    np.testing.assert_allclose(got["acceleration_m_s2"], ref["acceleration_m_s2"], rtol=1e-12)
    np.testing.assert_allclose(got["deflection_dynamic_increment"], ref["deflection_dynamic_increment"], rtol=1e-12)
    np.testing.assert_allclose(got["acceleration_in_s2"], ref["acceleration_m_s2"] / IN, rtol=1e-12)
    assert got["vehicle_speed_mph"].iloc[0] == c.parameters["vehicle_speed_mph"]
    exceeds = (got["acceleration_in_s2"].abs() > 100.0).tolist()
    assert got["exceeds_comfort_limit"].tolist() == exceeds
    from bridgevib.comfort import wright_walker_band

    assert got["comfort_band"].tolist() == [wright_walker_band(a) for a in got["acceleration_in_s2"]]
    # provenance in the Parquet metadata
    meta = read_metadata(tmp_path / "out" / "results.parquet")
    import hashlib

    import bridgevib

    assert meta["grid_sha256"] == hashlib.sha256(g.read_bytes()).hexdigest()
    assert meta["grid_path"] == str(g.resolve())
    assert meta["bridgevib_version"] == bridgevib.__version__
    assert meta["n_cases"] == 12 and meta["state"] == "complete"
    assert meta["solver_parameters"]["solver_n_steps"] == [200]
    assert "created_utc" in meta and meta["comfort_limit_in_s2"] == 100.0
    assert df.attrs["provenance"]["plan_sha256"] == p.plan_sha256
    manifest = json.loads((tmp_path / "out" / "sweep.json").read_text())
    # the manifest names the plan by its structure, not by listing its cases (a plan of 10^6 cases)
    assert manifest["plan_sha256"] == p.plan_sha256 and manifest["n_cases"] == 12 and manifest["state"] == "complete"
    # the parts, each read verified, hold every case once
    parts = _parts_frame(tmp_path / "out")
    assert sorted(parts["case_id"].unique()) == sorted(p.case_ids)


def test_failures_are_recorded_not_raised(tmp_path):
    g = grid(
        tmp_path,
        GRID
        + """
[[cases]]
"control.fail" = "none"
[[cases]]
"control.fail" = "raise"
[[cases]]
"control.fail" = "converge"
""",
    )
    s = sweeps.run(g, out=tmp_path / "out", jobs=2, batch_size=5, builder=TOY)
    assert not s.ok and s.n_cases == 36 and s.n_failed == 24
    df = sweeps.load(tmp_path / "out")
    failed = df[df["status"] == "failed"]
    assert failed["case_id"].nunique() == 24 and len(failed) == 24  # one row per failed case
    assert set(failed["error_type"]) == {"RuntimeError", "ConvergenceError"}
    assert failed.loc[failed["error_type"] == "RuntimeError", "error"].str.contains("told to fail").all()
    for c in VALUE_COLS:
        assert failed[c].isna().all(), c  # never reported as a number
    assert failed["location"].isna().all() and failed["comfort_band"].isna().all()
    assert failed["exceeds_comfort_limit"].isna().all()
    assert failed["vehicle_speed_mph"].notna().all()  # inputs are still there
    ok = df[df["status"] == "ok"]
    assert ok["case_id"].nunique() == 12 and np.isfinite(ok["acceleration_m_s2"]).all()
    assert len(s.failures) == 24 and "failed" in s.report().lower()


def test_same_numbers_whatever_jobs_batching(tmp_path):
    g = grid(tmp_path)
    ref = numbers(sweeps.load(sweeps.run(g, out=tmp_path / "a", jobs=1, builder=TOY).out_dir))
    for jobs, bs in [(2, 1), (2, 5), (2, 12)]:
        out = tmp_path / f"j{jobs}b{bs}"
        s = sweeps.run(g, out=out, jobs=jobs, batch_size=bs, builder=TOY)
        assert s.batch_size == bs and s.jobs == jobs
        got = numbers(sweeps.load(out))
        pd.testing.assert_frame_equal(got, ref)
        assert len(list((out / "parts").glob("part-*.arrow"))) == 1 + math.ceil(11 / bs)  # warm-up part


def test_an_automatic_batch_sizes_last_tasks_shrink_on_several_jobs(tmp_path):
    from sweeps.execution import _batch_size, _batches

    # 1200 cases in tasks of 75 on 2 workers: 75 until fewer than 300 are left, then
    # the cases left over 4 (at least 19, a quarter of 75): the last task 13 cases, not 75
    sizes, left = [], 1200
    while left:
        sizes.append(min(_batch_size(left, 75, 2), left))
        left -= sizes[-1]
    assert sizes == [75] * 13 + [57, 42, 32, 24, 19, 19, 19, 13]
    assert all(_batch_size(n, 75, 1) == 75 for n in (1, 74, 1200))  # one job: the size alone
    # the batches of a plan: consecutive runs of those sizes, every case once, in order
    plan = sweeps.plan(grid(tmp_path), builder=TOY)
    idx = np.arange(len(plan))
    got = [[c.index for c in b] for b in _batches(plan, idx, 4, 2)]
    assert len(plan) == 12 and [len(b) for b in got] == [3, 3, 2, 1, 1, 1, 1] and sum(got, []) == idx.tolist()
    gap = np.delete(idx, 3)  # a gap ends a batch
    assert [[c.index for c in b] for b in _batches(plan, gap, 4, 1)] == [[0, 1, 2], [4, 5, 6, 7], [8, 9, 10, 11]]
    # a sweep of automatic size gives the same numbers as one job
    ref = numbers(sweeps.load(sweeps.run(grid(tmp_path), out=tmp_path / "a", jobs=1, builder=TOY).out_dir))
    got = numbers(sweeps.load(sweeps.run(grid(tmp_path), out=tmp_path / "b", jobs=2, builder=TOY).out_dir))
    pd.testing.assert_frame_equal(got, ref)


def test_refuses_to_mix_runs_and_resumes_only_missing(tmp_path):
    g = grid(tmp_path)
    out = tmp_path / "out"
    full = numbers(sweeps.load(sweeps.run(g, out=out, jobs=1, batch_size=3, builder=TOY).out_dir))
    with pytest.raises(SweepError, match="--resume"):
        sweeps.run(g, out=out, jobs=1, builder=TOY)
    # simulate a run stopped after two batches: delete the other parts and the final file
    parts = sorted((out / "parts").glob("part-*.arrow"))
    for f in parts[2:]:
        f.unlink()
    (out / "results.parquet").unlink()
    (out / "parts" / ".tmp-abc.arrow").write_bytes(b"\xff\xff\xff\xff half a file")  # a killed write
    partial = sweeps.load(out)  # partial results load
    assert partial["case_id"].nunique() == 6
    s = sweeps.run(g, out=out, jobs=2, batch_size=2, resume=True, builder=TOY)
    assert s.n_resumed == 6 and s.n_run == 6
    assert not list((out / "parts").glob(".tmp-*"))
    got = numbers(sweeps.load(out))
    pd.testing.assert_frame_equal(got, full)
    assert got.groupby("case_id").size().eq(3).all()
    # resuming a finished sweep runs nothing and gives the same dataset
    s2 = sweeps.run(g, out=out, resume=True, builder=TOY)
    assert s2.n_run == 0 and s2.n_resumed == 12
    pd.testing.assert_frame_equal(numbers(sweeps.load(out)), full)
    # --overwrite starts again
    s3 = sweeps.run(g, out=out, jobs=1, overwrite=True, builder=TOY)
    assert s3.n_run == 12


def test_resume_reads_the_parquet_parts_of_an_older_version(tmp_path):
    """A folder whose parts an older version wrote as part-*.parquet (Parquet, with page checksums
    and column digests) is finished by --resume without running a case again: the same dataset."""
    from bridgevib.io import write_parquet

    g = grid(tmp_path)
    out = tmp_path / "out"
    full = numbers(sweeps.load(sweeps.run(g, out=out, jobs=1, batch_size=4, builder=TOY).out_dir))
    for f in sweeps.storage.part_files(out / "parts"):
        meta = read_metadata(f)
        meta.pop("checksums")
        write_parquet(read_table(f), f.with_suffix(".parquet"), meta)
        f.unlink()
    (out / "results.parquet").unlink()
    assert sweeps.load(out)["case_id"].nunique() == 12  # the partial dataset, from the old parts
    s = sweeps.run(g, out=out, jobs=1, resume=True, builder=TOY)
    assert s.n_run == 0 and s.n_resumed == 12
    pd.testing.assert_frame_equal(numbers(sweeps.load(out)), full)


def test_resume_after_the_grid_grew_runs_only_new_cases(tmp_path):
    g = grid(tmp_path)
    out = tmp_path / "out"
    sweeps.run(g, out=out, jobs=1, builder=TOY)
    g.write_text(GRID.replace("stop = 80", "stop = 100"))
    s = sweeps.run(g, out=out, jobs=1, resume=True, builder=TOY)
    assert s.n_cases == 15 and s.n_run == 3 and s.n_resumed == 12
    df = sweeps.load(out)
    assert df["case_id"].nunique() == 15 and list(df["case_index"].unique()) == list(range(15))


def test_histories_dataset_keyed_by_case_id(tmp_path):
    g = grid(tmp_path)
    s = sweeps.run(g, out=tmp_path / "out", jobs=2, batch_size=4, histories=True, builder=TOY)
    h = sweeps.load(tmp_path / "out", histories=True)
    assert s.histories_path == tmp_path / "out" / "histories.parquet"
    assert h["case_id"].nunique() == 12
    assert len(h) == 12 * 3 * 201
    p = sweeps.plan(g, builder=TOY)
    c = p.cases[5]
    ref = build_case(c.case).run().history_frame("si")
    got = h[h["case_id"] == c.case_id].drop(columns="case_id").reset_index(drop=True)
    pd.testing.assert_frame_equal(got, ref, check_dtype=False)
    # histories agree with the peaks dataset
    df = sweeps.load(tmp_path / "out")
    peak = df.loc[(df["case_id"] == c.case_id) & (df["location"] == "beam 2"), "acceleration_m_s2"].item()
    hist = got.loc[got["location"] == "beam 2", "acceleration_m_s2"]
    assert peak == pytest.approx(hist.loc[hist.abs().idxmax()], rel=1e-12)


def test_resume_with_histories_reruns_cases_whose_histories_are_missing(tmp_path):
    g = grid(tmp_path)
    out = tmp_path / "out"
    sweeps.run(g, out=out, jobs=1, batch_size=4, builder=TOY)  # no histories
    s = sweeps.run(g, out=out, jobs=1, resume=True, histories=True, builder=TOY)
    assert s.n_run == 12  # all rerun for their histories
    h = sweeps.load(out, histories=True)
    assert h["case_id"].nunique() == 12
    df = sweeps.load(out)
    assert df.groupby("case_id").size().eq(3).all()  # still each case once
    parts = _parts_frame(out)
    assert len(parts) == 36 and parts.groupby("case_id").size().eq(3).all()


def test_comfort_summary_counts_and_worst(tmp_path):
    g = grid(tmp_path)
    s = sweeps.run(g, out=tmp_path / "out", jobs=1, builder=TOY)
    df = sweeps.load(tmp_path / "out")
    per_case = df.groupby("case_id")["acceleration_in_s2"].apply(lambda a: a.abs().max())
    assert s.n_rated == 12
    assert s.n_exceeding == int((per_case > 100).sum())
    assert 0 < s.n_exceeding < 12  # the toy grid straddles the limit
    (w,) = s.worst
    assert w["acceleration_in_s2"] == pytest.approx(
        df["acceleration_in_s2"].abs().max()
        * np.sign(df.loc[df["acceleration_in_s2"].abs().idxmax(), "acceleration_in_s2"])
    )
    assert "exceed the 100 in/s^2 limit" in s.report()


def run_cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "sweeps", *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=120
    )


def test_cli_exit_codes_and_output(tmp_path):
    g = grid(tmp_path, GRID + '[[cases]]\n"control.fail" = "none"\n[[cases]]\n"control.fail" = "raise"\n')
    r = run_cli("run", g, "--out", tmp_path / "out", "--jobs", "1", "--builder", TOY, "--quiet")
    assert r.returncode == 1, r.stderr
    assert "12 failed" in r.stdout and "RuntimeError" in r.stdout
    assert str(tmp_path / "out" / "results.parquet") in r.stdout
    good = grid(tmp_path, GRID, "good.toml")
    r = run_cli("run", good, "--builder", TOY, "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "sweep-results" / "good" / "results.parquet").exists()  # the default out dir
    r = run_cli("plan", good, "--builder", TOY)
    assert r.returncode == 0 and "12 cases" in r.stdout and "estimated run time" in r.stdout
    bad = grid(tmp_path, GRID.replace("surface.amplitude_in", "surface.amplitude_inch"), "bad.toml")
    r = run_cli("run", bad, "--builder", TOY, "--out", tmp_path / "bad")
    assert r.returncode == 2
    assert str(bad) in r.stderr and "'amplitude_inch'" in r.stderr
    assert not (tmp_path / "bad").exists()  # nothing computed, nothing written
    r = run_cli("list")
    assert r.returncode == 0 and "roughness" in r.stdout and "table_4_10" in r.stdout
    r = run_cli("report", tmp_path / "sweep-results" / "good")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "sweep-results" / "good" / "report" / "index.md").exists()


def test_console_script_resolves_shipped_grid_from_anywhere(tmp_path):
    exe = Path(sys.executable).parent / "sweep"
    if not exe.exists():
        pytest.skip("the package is not installed (no 'sweep' console script)")
    r = subprocess.run(
        [str(exe), "plan", "grids/roughness.toml", "--no-time", "--preview", "2"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert "roughness" in r.stdout and "cases" in r.stdout


def test_progress_bar_only_on_a_tty():
    import io

    from sweeps.progress import Progress

    class TTY(io.StringIO):
        def isatty(self):
            return True

    s = TTY()
    p = Progress(10, label="g", stream=s)
    p.update(4)
    p.update(6, failed=1)
    p.close()
    text = s.getvalue()
    assert "10/10 cases" in text and "case/s" in text and "ETA" in text and "failed 1" in text
    q = io.StringIO()
    p = Progress(10, stream=q)
    p.update(10)
    p.close()
    assert q.getvalue() == ""
    s2 = TTY()
    p = Progress(10, stream=s2, enabled=False)  # --quiet
    p.update(10)
    p.close()
    assert s2.getvalue() == ""


def test_a_case_that_kills_its_worker_is_recorded_and_the_rest_run(tmp_path):
    g = grid(
        tmp_path,
        """
[base]
engine = "toy"
bridge = {span_ft = 60, beams = 2}
[product]
"vehicle.speed_mph" = {start = 10, stop = 100, step = 10}
"vehicle.weight_kips" = [40, 50, 60]
""",
    )
    plan = sweeps.plan(g, builder=TOY)
    assert len(plan) == 30
    crash_ix = 14  # this case makes the interpreter that runs it exit at once (as on a segfault)
    plan.cases[crash_ix].case["control"] = {"fail": "crash"}
    s = sweeps.run_plan(plan, out=tmp_path / "out", jobs=2, batch_size=4, builder=TOY)
    assert s.n_failed == 1
    (f,) = s.failures
    assert f["case_index"] == crash_ix and f["error_type"] == "WorkerCrashed"
    df = sweeps.load(tmp_path / "out")
    assert df["case_id"].nunique() == 30
    assert (df.loc[df["case_index"] != crash_ix, "status"] == "ok").all()
    assert df.loc[df["case_index"] == crash_ix, "acceleration_m_s2"].isna().all()
    ref = sweeps.load(sweeps.run(g, out=tmp_path / "ref", jobs=1, builder=TOY).out_dir)
    keep = df["case_index"] != crash_ix
    # the crashed case is not built again for its row, so its input columns that are not axes
    # are null, which makes an integer column read as float: compare the values
    pd.testing.assert_frame_equal(numbers(df[keep]), numbers(ref[ref["case_index"] != crash_ix]), check_dtype=False)
    crashed = df[df["case_index"] == crash_ix].iloc[0]
    assert crashed["vehicle_speed_mph"] == 50 and crashed["vehicle_weight_kips"] == 60  # its axis values


def test_a_sweep_where_every_case_fails_still_writes_its_dataset(tmp_path):
    g = grid(tmp_path, GRID.replace("[product]", '[set]\n"control.fail" = "raise"\n[product]'))
    s = sweeps.run(g, out=tmp_path / "out", jobs=2, batch_size=3, builder=TOY)
    assert s.n_failed == 12 == s.n_cases and s.n_rated == 0
    df = sweeps.load(tmp_path / "out")
    assert len(df) == 12 and (df["status"] == "failed").all()
    assert df["location"].isna().all() and df["acceleration_m_s2"].isna().all()
    assert list(df["case_index"]) == list(range(12))


def test_output_folder_lock(tmp_path):

    g = grid(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    lock = out / ".sweep.lock"
    # held by a live process on this host (a child that holds the folder's lock as a sweep
    # does, and sleeps): refused, nothing written
    import platform
    import subprocess
    import sys

    hold = f"from pathlib import Path; from sweeps.storage import OutLock; OutLock(Path({str(out)!r})).__enter__()"
    holder = subprocess.Popen(
        [sys.executable, "-c", hold + "; print('held', flush=True); import time; time.sleep(120)"],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(SweepError, match="held by a running sweep"):
            sweeps.run(g, out=out, jobs=1, builder=TOY)
        assert not (out / "parts").exists()
    finally:
        holder.kill()
        holder.wait()
    # left by a killed sweep (no such process): taken over, and released at the end
    lock.write_text(json.dumps({"pid": 2**22 + 12345, "host": platform.node()}))
    s = sweeps.run(g, out=out, jobs=1, builder=TOY)
    assert s.ok and not lock.exists()


def _toy_grid(tmp_path: Path, n: int, delay_s: float) -> Path:
    g = tmp_path / f"toy_{n}_{delay_s:g}.toml"
    g.write_text(f"""
name = "auto-jobs"
[base]
engine = "toy"
bridge = {{span_ft = 60, beams = 2}}
control = {{delay_s = {delay_s}}}
[product]
"vehicle.speed_mph" = {list(range(20, 20 + n))}
""")
    return g


@pytest.mark.skipif((__import__("os").cpu_count() or 1) < 2, reason="needs two cores to choose between")
def test_without_jobs_a_short_sweep_stays_in_process_and_a_long_one_goes_parallel(tmp_path):
    from sweeps.execution import AUTO_IN_PROCESS_S

    quick = sweeps.run(_toy_grid(tmp_path, 12, 0.0), out=tmp_path / "a", builder="sweeps.testing:build_case")
    assert quick.ok and quick.backend == "in-process" and quick.jobs == 1
    # 10 cases of 0.5 s: the 8 left after the two timed ones would take 4 s > 3 s in one process
    assert AUTO_IN_PROCESS_S < 8 * 0.5
    slow = sweeps.run(_toy_grid(tmp_path, 10, 0.5), out=tmp_path / "b", builder="sweeps.testing:build_case")
    assert slow.ok and slow.backend == "loky" and slow.jobs >= 2
    # an explicit --jobs is obeyed whatever the sweep's length
    forced = sweeps.run(_toy_grid(tmp_path, 12, 0.0), out=tmp_path / "c", jobs=2, builder="sweeps.testing:build_case")
    assert forced.backend == "loky" and forced.jobs == 2
    a, c = sweeps.load(tmp_path / "a"), sweeps.load(tmp_path / "c")
    pd.testing.assert_frame_equal(
        a.drop(columns=["wall_time_s", "kernel_time_s"]), c.drop(columns=["wall_time_s", "kernel_time_s"])
    )


def test_the_automatic_batch_size_loads_the_workers_evenly():
    from sweeps.execution import _auto_batch

    def dealt(n, b, jobs):  # the cases each worker gets when the tasks are dealt in turn
        loads = [0] * jobs
        for k, start in enumerate(range(0, n, b)):
            loads[k % jobs] += min(b, n - start)
        return max(loads) - min(loads)

    # the benchmark's 2400 cases on 2 workers: 20 tasks of 120 (18 of 128 and one of 96 before)
    assert _auto_batch(2400, 2) == 120 and dealt(2400, 120, 2) == 0 and dealt(2400, 128, 2) == 96
    assert _auto_batch(356, 2) == 22 and dealt(356, 22, 2) == 4 and dealt(356, 23, 2) == 12  # the roughness grid
    assert _auto_batch(96, 1) == 12 and _auto_batch(0, 2) == 1 and _auto_batch(1, 2) == 1
    for jobs in (1, 2, 3, 4):
        for n in range(1, 6000, 11):
            first = max(1, min(128, math.ceil(n / (jobs * 8))))  # about n / (8 jobs), at most 128
            b = _auto_batch(n, jobs)
            assert max(1, first // 2) <= b <= first, (n, jobs, b)
            assert dealt(n, b, jobs) <= dealt(n, first, jobs), (n, jobs, b)
