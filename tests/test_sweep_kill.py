"""A real ``sweep run`` subprocess killed with SIGKILL mid-run, then ``--resume``."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

import sweeps
from bridgevib.io import read_table

TOY = "sweeps.testing:build_case"

GRID = """
[base]
engine = "toy"
bridge = {span_ft = 60, beams = 2}
control = {delay_s = 0.04}
[product]
"vehicle.speed_mph" = {start = 10, stop = 100, step = 10}
"surface.amplitude_in" = [0.0, 0.5, 1.0]
[[cases]]
"control.fail" = "none"
[[cases]]
"control.fail" = "raise"
"""


@pytest.mark.skipif(not hasattr(os, "killpg"), reason="needs POSIX process groups")
def _sigint_as_at_a_terminal() -> None:
    """In the sweep's process before it starts: SIGINT at its default disposition, as for a
    command run at a terminal (a shell script's background job, which may run this suite,
    starts its commands with SIGINT ignored, and a sweep started so inherits that)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_sigkill_mid_run_then_resume_loses_nothing_and_repeats_nothing(tmp_path):
    g = tmp_path / "slow.toml"
    g.write_text(GRID)
    out = tmp_path / "out"
    n_cases = 60
    cmd = [
        sys.executable,
        "-m",
        "sweeps",
        "run",
        str(g),
        "--out",
        str(out),
        "--jobs",
        "2",
        "--batch-size",
        "2",
        "--builder",
        TOY,
        "--quiet",
    ]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True, preexec_fn=_sigint_as_at_a_terminal
    )
    parts = out / "parts"
    deadline = time.monotonic() + 90
    try:
        while time.monotonic() < deadline:
            if len(list(parts.glob("part-*.arrow"))) >= 4 or proc.poll() is not None:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the sweep ended before it could be killed: " + proc.stderr.read().decode()
        os.killpg(proc.pid, signal.SIGKILL)  # the runner and its loky workers, at once
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    assert not (out / "results.parquet").exists()
    assert (out / ".sweep.lock").exists()  # left by the killed sweep; --resume takes it over
    done_files = sorted(parts.glob("part-*.arrow"))
    assert len(done_files) >= 4
    seen = []
    for f in done_files:  # every file left is whole and verified
        t = read_table(f)
        seen += t.column("case_id").to_pylist()
    n_done = len(set(seen))
    assert 0 < n_done < n_cases

    r = subprocess.run(cmd[:-1] + ["--resume", "--quiet"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1, r.stderr  # the grid has failing cases on purpose
    assert f"{n_cases} cases ({n_cases - n_done} run now, {n_done} from earlier parts)" in r.stdout
    assert "30 failed" in r.stdout
    assert not list(parts.glob(".tmp-*"))
    assert not (out / ".sweep.lock").exists()

    got = sweeps.load(out)
    assert got["case_id"].nunique() == n_cases
    per_case = got.groupby("case_id").size()
    ok_ids = set(got.loc[got["status"] == "ok", "case_id"])
    assert all(per_case[c] == (2 if c in ok_ids else 1) for c in per_case.index)  # nothing twice
    assert len(ok_ids) == 30

    # the same numbers as an uninterrupted run
    ref = sweeps.run(g, out=tmp_path / "ref", jobs=2, batch_size=7, builder=TOY)
    assert ref.n_failed == 30
    a = got.drop(columns=["wall_time_s", "kernel_time_s"])
    b = sweeps.load(tmp_path / "ref").drop(columns=["wall_time_s", "kernel_time_s"])
    pd.testing.assert_frame_equal(a, b)
    assert list(a["case_id"].drop_duplicates()) == sweeps.plan(g, builder=TOY).case_ids
