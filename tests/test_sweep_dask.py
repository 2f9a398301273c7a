"""The Dask path: joblib's Dask backend on a distributed.LocalCluster started here."""

from __future__ import annotations

import pandas as pd
import pytest

import sweeps

distributed = pytest.importorskip("distributed")

TOY = "sweeps.testing:build_case"

GRID = """
[base]
engine = "toy"
bridge = {span_ft = 60, beams = 3}
[product]
"vehicle.speed_mph" = {start = 20, stop = 80, step = 20}
"surface.amplitude_in" = [0.0, 0.5, 1.0]
[[cases]]
"control.fail" = "none"
[[cases]]
"control.fail" = "converge"
"""


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0") as c:
        yield c


def test_dask_backend_gives_the_loky_numbers(tmp_path, cluster):
    g = tmp_path / "toy.toml"
    g.write_text(GRID)
    ref = sweeps.run(g, out=tmp_path / "loky", jobs=2, batch_size=3, builder=TOY)
    s = sweeps.run(
        g, out=tmp_path / "dask", backend="dask", scheduler=cluster.scheduler_address, batch_size=2, builder=TOY
    )
    assert s.backend == "dask" and s.n_cases == 24 and s.n_failed == 12 == ref.n_failed
    a = sweeps.load(tmp_path / "dask").drop(columns=["wall_time_s", "kernel_time_s"])
    b = sweeps.load(tmp_path / "loky").drop(columns=["wall_time_s", "kernel_time_s"])
    pd.testing.assert_frame_equal(a, b)
    assert (a.loc[a["status"] == "failed", "error_type"] == "ConvergenceError").all()
    assert sweeps.load(tmp_path / "dask").attrs["provenance"]["backend"] == "dask"
    # the batches really went through the cluster's scheduler
    assert any("run_batch" in k for k in cluster.scheduler.task_prefixes)


MONTE_CARLO = """
[base]
engine = "toy"
bridge = {span_ft = 60.0, beams = 3}
[product]
"bridge.span_ft" = [60.0, 80.0]
[random]
samples = 12
seed = 2027
method = "sobol"
"vehicle.speed_mph" = {distribution = "uniform", low = 40, high = 80}
"surface.amplitude_in" = {distribution = "normal", mean = 0.5, std = 0.3, low = 0.0, high = 1.0}
"""


def test_a_monte_carlo_sweep_on_dask_equals_the_local_runs(tmp_path, cluster):
    """Issue 14's determinism: the same seed gives the same case ids and numbers with --jobs 1
    and on Dask (--jobs 2: tests/test_montecarlo.py)."""
    g = tmp_path / "mc.toml"
    g.write_text(MONTE_CARLO)
    runs = {
        "one": sweeps.run(g, out=tmp_path / "one", jobs=1, builder=TOY),
        "dask": sweeps.run(
            g, out=tmp_path / "dask", backend="dask", scheduler=cluster.scheduler_address, batch_size=4, builder=TOY
        ),
    }
    assert all(s.ok and s.n_cases == 24 for s in runs.values())
    frames = {k: sweeps.load(tmp_path / k).drop(columns=["wall_time_s", "kernel_time_s"]) for k in runs}
    assert frames["one"]["case_id"].is_unique and frames["one"]["sample"].nunique() == 12
    pd.testing.assert_frame_equal(frames["dask"], frames["one"])


def test_dask_backend_with_the_real_continuous_engine(tmp_path, cluster):
    g = tmp_path / "cont.toml"
    g.write_text("""
[base]
engine = "continuous"
bridge = {preset = "two-span 60-60"}
vehicle = {preset = "HS20-44"}
surface = {type = "half_sine", amplitude_in = 0.5}
[product]
"surface.waves_per_span" = [0, 2, 4]
""")
    ref = sweeps.run(g, out=tmp_path / "seq", jobs=1)
    s = sweeps.run(g, out=tmp_path / "dask", backend="dask", scheduler=cluster.scheduler_address, batch_size=1)
    assert s.ok and ref.ok
    a = sweeps.load(tmp_path / "dask").drop(columns=["wall_time_s", "kernel_time_s"])
    b = sweeps.load(tmp_path / "seq").drop(columns=["wall_time_s", "kernel_time_s"])
    pd.testing.assert_frame_equal(a, b)
    assert a["acceleration_m_s2"].abs().max() > 0.1


def test_cli_on_an_existing_process_cluster(tmp_path):
    """`sweep run --backend dask --scheduler ADDRESS` from another process, worker processes."""
    import subprocess
    import sys

    g = tmp_path / "toy.toml"
    g.write_text(GRID)
    ref = sweeps.run(g, out=tmp_path / "ref", jobs=1, builder=TOY)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cl:
        r = subprocess.run(
            [
                sys.executable,
                "-m",
                "sweeps",
                "run",
                str(g),
                "--out",
                str(tmp_path / "d"),
                "--backend",
                "dask",
                "--scheduler",
                cl.scheduler_address,
                "--batch-size",
                "3",
                "--builder",
                TOY,
                "--quiet",
            ],
            capture_output=True,
            text=True,
            timeout=120,
        )
    assert r.returncode == 1, r.stderr  # the grid's converge cases fail on purpose
    assert "12 failed" in r.stdout and "(dask, batches of 3)" in r.stdout
    a = sweeps.load(tmp_path / "d").drop(columns=["wall_time_s", "kernel_time_s"])
    b = sweeps.load(tmp_path / "ref").drop(columns=["wall_time_s", "kernel_time_s"])
    pd.testing.assert_frame_equal(a, b)
    assert ref.n_failed == 12
