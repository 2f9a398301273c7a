"""Monte Carlo sweeps ([random] in grids): draws as cases, determinism, resume, adaptive rounds,
compact rows with worker-side comfort metrics, bad random input, the shipped study."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import scipy.signal  # noqa: F401 - imported once here, not in every forked case runner
import scipy.stats  # noqa: F401

import sweeps
from bridgevib.comfort import comfort_metrics
from sweeps.assess import compact_from_full, load_cases
from sweeps.planning import make_plan
from sweeps.sampling import draw

TOY = "sweeps.testing:build_case"

GRID = """
name = "toy-mc"
[base]
engine = "toy"
bridge = {{span_ft = 60.0, beams = 3}}
[product]
"bridge.span_ft" = [60.0, 80.0]
[random]
samples = {samples}
seed = {seed}
method = "{method}"
{extra}
"vehicle.speed_mph" = {{distribution = "uniform", low = 40, high = 80}}
"surface.amplitude_in" = {{distribution = "normal", mean = 0.5, std = 0.3, low = 0.0, high = 1.0}}
"surface.waves_per_span" = {{distribution = "choice", values = [0, 2], weights = [0.5, 0.5]}}
"""


def _grid(tmp_path, name="g.toml", samples=12, seed=7, method="random", extra=""):
    p = tmp_path / name
    p.write_text(GRID.format(samples=samples, seed=seed, method=method, extra=extra))
    return p


def _results(out) -> pd.DataFrame:
    df = sweeps.load(out)
    return df.drop(columns=["wall_time_s", "kernel_time_s"]).reset_index(drop=True)


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    """One Monte Carlo toy sweep, run in this process in batches of 4 (shared by the tests)."""
    tmp = tmp_path_factory.mktemp("mc")
    g = _grid(tmp, samples=15)
    s = sweeps.run(g, out=tmp / "j1", builder=TOY, jobs=1, batch_size=4)
    return tmp, g, s


def test_each_draw_is_a_case_with_its_sample_and_drawn_values(toy_run):
    tmp, g, s = toy_run
    plan = make_plan(g, builder=TOY)
    assert len(plan) == 2 * 15 and plan.rows == "compact" and plan.n_validated == 30
    assert [c.sample for c in plan.cases[:4]] == [0, 0, 1, 1]  # the sample slowest
    # the values are the sampler's draws (common random numbers off: each point its own)
    st = plan.cases[0]._study
    for c in plan.cases:
        want = {k: v.tolist()[0] for k, v in draw(plan.random, c.sample, c.sample + 1, st.point_key(c.index)).items()}
        assert {k: c.overrides[k] for k in want} == want
    # two draws of the same case stay two cases (the sample index is part of the id)
    assert len(set(plan.case_ids)) == len(plan)
    df = sweeps.load(tmp / "j1")
    assert len(df) == 30 and list(df["sample"]) == [c.sample for c in plan.cases]
    assert list(df["case_id"]) == plan.case_ids
    assert np.array_equal(df["vehicle_speed_mph"], [c.overrides["vehicle.speed_mph"] for c in plan.cases])
    assert df.attrs["provenance"]["random"]["seed"] == 7
    assert s.ok


def test_same_seed_same_ids_and_results_across_jobs_different_seed_different_draws(toy_run, tmp_path):
    tmp, g, _ = toy_run
    sweeps.run(g, out=tmp_path / "j2", builder=TOY, jobs=2, batch_size=5)
    pd.testing.assert_frame_equal(_results(tmp / "j1"), _results(tmp_path / "j2"))
    g2 = _grid(tmp_path, "g2.toml", samples=15, seed=8)
    p1, p2 = make_plan(g, builder=TOY), make_plan(g2, builder=TOY)
    s1 = [c.overrides["vehicle.speed_mph"] for c in p1.cases]
    s2 = [c.overrides["vehicle.speed_mph"] for c in p2.cases]
    assert not set(s1) & set(s2)
    assert not set(p1.case_ids) & set(p2.case_ids)


def test_common_random_numbers_reuse_the_draws_at_every_point(tmp_path):
    g = _grid(tmp_path, extra="common_random_numbers = true")
    plan = make_plan(g, builder=TOY)
    by_point = {}
    for c in plan.cases:
        by_point.setdefault(c.overrides["bridge.span_ft"], []).append(c.overrides["vehicle.speed_mph"])
    assert by_point[60.0] == by_point[80.0]
    plan_ind = make_plan(_grid(tmp_path, "ind.toml"), builder=TOY)
    ind = {}
    for c in plan_ind.cases:
        ind.setdefault(c.overrides["bridge.span_ft"], []).append(c.overrides["vehicle.speed_mph"])
    assert not set(ind[60.0]) & set(ind[80.0])


def test_killed_and_resumed_equals_uninterrupted(toy_run, tmp_path):
    import shutil

    tmp, g, _ = toy_run
    # a run killed mid-way leaves whole part files only (each written atomically): keep the first half
    cut = tmp_path / "cut"
    shutil.copytree(tmp / "j1", cut)
    parts = sorted((cut / "parts").glob("part-*.arrow"))
    assert len(parts) >= 4
    for f in parts[len(parts) // 2 :]:
        f.unlink()
    (cut / "results.parquet").unlink()
    s = sweeps.run(g, out=cut, builder=TOY, jobs=1, batch_size=4, resume=True)
    assert 0 < s.n_run < 30 and s.n_resumed == 30 - s.n_run
    pd.testing.assert_frame_equal(_results(tmp / "j1"), _results(cut))


def test_adaptive_run_extends_and_never_redraws(tmp_path):
    extra = "target_ci_halfwidth = 0.15\nmax_samples = 200"
    g = _grid(tmp_path, samples=10, extra=extra)
    s = sweeps.run(g, out=tmp_path / "ad", builder=TOY, jobs=1)
    assert len(s.rounds) >= 2, s.rounds
    totals = [r["samples"] for r in s.rounds]
    assert totals == sorted(totals) and totals[0] == 10
    last = s.rounds[-1]
    assert last["next_samples"] is None
    assert last["worst_halfwidth"] <= 0.15 or last["samples"] == 200
    ad = _results(tmp_path / "ad")
    assert len(ad) == 2 * totals[-1] and s.n_run == len(ad)
    # every exceedance probability's interval within the target (what stopped the rounds)
    from sweeps.assess import exceedance_counts
    from sweeps.sampling import next_total

    plan = make_plan(g, builder=TOY, samples=totals[-1])
    assert next_total(plan.random, totals[-1], exceedance_counts(tmp_path / "ad")).next_total is None
    # killed in a later round and resumed: the rounds replay from the parts, nothing is redrawn
    import shutil

    cut = tmp_path / "cut"
    shutil.copytree(tmp_path / "ad", cut)
    parts = sorted((cut / "parts").glob("part-*.arrow"), key=lambda f: int(f.name.split("-")[1]))
    for f in parts[-2:]:
        f.unlink()
    (cut / "results.parquet").unlink()
    s3 = sweeps.run(g, out=cut, builder=TOY, jobs=1, resume=True)
    assert 0 < s3.n_run < len(ad) and [r["samples"] for r in s3.rounds] == totals
    pd.testing.assert_frame_equal(_results(cut), ad)
    # the first round's cases are those of a fixed run of 10 draws: same ids, same values
    fixed = _grid(tmp_path, "fixed.toml", samples=10, extra=extra.replace("0.15", "0.49"))
    sweeps.run(fixed, out=tmp_path / "fx", builder=TOY, jobs=1)
    fx = _results(tmp_path / "fx")
    head = ad[ad["sample"] < 10].reset_index(drop=True)
    assert list(head["case_id"]) == list(fx["case_id"])
    pd.testing.assert_frame_equal(head.drop(columns="case_index"), fx.drop(columns="case_index"))
    # a longer run resumed over a shorter one runs only the new draws
    longer = _grid(tmp_path, "fixed.toml", samples=16)
    s2 = sweeps.run(longer, out=tmp_path / "fx", builder=TOY, jobs=1, resume=True)
    assert s2.n_resumed == 20 and s2.n_run == 12


def test_compact_rows_are_the_full_rows_compacted_and_metrics_come_from_the_histories(toy_run, tmp_path):
    tmp, g, _ = toy_run
    full = tmp_path / "full.toml"
    full.write_text('rows = "full"\n' + g.read_text())
    sweeps.run(full, out=tmp_path / "f", builder=TOY, jobs=1, histories=True)
    c, f = sweeps.load(tmp / "j1"), sweeps.load(tmp_path / "f")
    assert "location" not in c and len(c) == 30 and len(f) == 30 * 3
    fc = compact_from_full(f)
    cols = [x for x in c.columns if "@" in x]
    assert len(cols) == 6 * 3 and all(x in fc for x in cols)
    np.testing.assert_array_equal(c[cols].to_numpy(float), fc[cols].to_numpy(float))
    # the worst location's peak, in in/s^2
    acc = c[[x for x in cols if x.startswith("acceleration_m_s2@")]].to_numpy(float)
    j = np.abs(acc).argmax(axis=1)
    np.testing.assert_allclose(c["acceleration_in_s2"], acc[np.arange(len(c)), j] / 0.0254, rtol=1e-12)
    assert list(c["acceleration_location"]) == [f"beam {i + 1}" for i in j]
    # the worker's comfort metrics equal comfort_metrics of the written histories
    h = sweeps.load(tmp_path / "f", histories=True)
    one = h[(h.case_id == c.case_id[2]) & (h.location == "beam 2")].sort_values("step")
    m = comfort_metrics(one.acceleration_m_s2.to_numpy(), float(np.diff(one.time_s.to_numpy()).mean()))
    row = c.iloc[2]
    metrics = ("rms_m_s2", "wk_rms_m_s2", "mtvv_m_s2", "vdv_m_s1_75")
    for k in metrics:
        assert row[f"acceleration_{k}@beam 2"] == pytest.approx(float(m[f"acceleration_{k}"]), rel=1e-9)
        assert row[f"acceleration_{k}@beam 2"] > 0
    # the worker's compact form is the one sweep assess defines, and assess reads it as it is
    from sweeps.assess import COMPACT_METRICS, compact_column
    from sweeps.rows import COMPACT_METRICS as ROW_METRICS

    assert ROW_METRICS == COMPACT_METRICS and compact_column("deflection_m", "beam 1") in c
    t = load_cases(tmp / "j1")
    assert t.form == "compact" and t.locations == ("beam 1", "beam 2", "beam 3")


BAD = """
[base]
engine = "continuous"
bridge = {{preset = "two-span 60-60"}}
vehicle = {{preset = "HS20-44", speed_mph = 60}}
[random]
samples = 4
seed = 1
{axis}
"""


@pytest.mark.parametrize(
    "axis, key, words",
    [
        ('"vehicle.speed_mph" = {distribution = "normal", mean = 60, std = 5}', "vehicle.speed_mph", ["truncate"]),
        (
            '"vehicle.sped_mph" = {distribution = "uniform", low = 40, high = 60}',
            "vehicle.sped_mph",
            ["speed_<unit>", "did you mean 'vehicle.speed_mph'?"],
        ),
        ('"initial.C" = {distribution = "uniform", low = -0.1, high = 0.3}', "initial.C", ["[0, inf)"]),
        ('"vehicle.interleaf_friction" = {distribution = "unknown"}', "distribution", ["uniform"]),
        ('"surface.road_class" = {distribution = "choice", values = ["A", "Z"]}', "surface.road_class", ["'Z'"]),
    ],
)
def test_bad_random_input_is_refused_before_computing(tmp_path, axis, key, words, monkeypatch):
    import bridgevib.case

    def no_build(*a, **k):  # nothing may be built, let alone run
        raise AssertionError("a case was built")

    monkeypatch.setattr(bridgevib.case, "validate_case", no_build)
    body = BAD.format(axis=axis)
    if "road_class" in axis:
        body = body.replace("speed_mph = 60}", 'speed_mph = 60}\nsurface = {type = "iso8608"}')
    g = tmp_path / "bad.toml"
    g.write_text(body)
    with pytest.raises(sweeps.GridError) as e:
        make_plan(g)
    msg = str(e.value)
    assert str(g) in msg and (key in msg or key == e.value.parameter), msg
    for w in words:
        assert w in msg, msg
    if key == "vehicle.sped_mph":  # the path is what is wrong, not the distribution
        assert "got {" not in msg and "'distribution'" not in msg, msg


def test_a_random_axis_and_a_product_axis_may_not_set_one_input(tmp_path):
    g = tmp_path / "clash.toml"
    g.write_text(
        GRID.format(samples=2, seed=1, method="random", extra="").replace(
            '"bridge.span_ft" = [60.0, 80.0]', '"vehicle.speed_mph" = [50, 60]'
        )
    )
    with pytest.raises(sweeps.GridError, match="vehicle.speed_mph"):
        make_plan(g, builder=TOY)


def test_the_shipped_serviceability_grid_plans_and_validates():
    plan = make_plan("serviceability", samples=3)
    assert len(plan) == 9 and plan.engines == {"plate": 3, "continuous": 6} and plan.n_validated == 9
    assert plan.rows == "compact" and plan.random.common_random_numbers
    assert plan.description.startswith("Monte Carlo serviceability")  # not the last validated case
    # the grid's own sample count gives each bridge's probability a 95 % half-width <= 0.02
    from sweeps.assess import binomial_interval
    from sweeps.grid import load_grid

    _, data, _ = load_grid("serviceability")
    n = data["random"]["samples"]
    lo, hi = binomial_interval(n // 2, n)
    assert (hi - lo) / 2 <= 0.02
    # common random numbers: the bridges see the same speeds and roads, draw by draw
    speeds = {}
    for c in plan.cases:
        speeds.setdefault(c.study, []).append((c.sample, c.overrides["vehicle.speed_mph"], c.overrides["surface.seed"]))
    assert len({tuple(v) for v in speeds.values()}) == 1
    # every distribution in the grid is explained in a comment (its source or ASSUMPTION)
    text = sweeps.grid.resolve_grid("serviceability").read_text()
    assert text.count("ASSUMPTION") >= 5 and "Table 4.1" in text and math.isfinite(n)


CONTINUOUS_MC = """
name = "continuous-mc"
{rows}
[base]
engine = "continuous"
bridge = {{preset = "two-span 60-60"}}
vehicle = {{preset = "HS20-44", speed_mph = 60}}
surface = {{type = "iso8608", road_class = "B", seed = 0, n_harmonics = 50}}
solver = {{n_steps = 400}}
{output}
[random]
samples = 4
seed = 3
"vehicle.speed_mph" = {{distribution = "uniform", low = 40, high = 70}}
"surface.seed" = {{distribution = "integers", low = 0, high = 1000}}
"""


def test_a_compact_row_reports_the_locations_of_its_metrics_with_the_full_rows_values(tmp_path):
    """The continuous engine's compact rows ask for the accelerations and deflections alone
    (``build_case.reporting_only``): columns at the nodes only, the full rows' values there."""
    runs = {}
    for rows in ("compact", "full"):
        g = tmp_path / f"{rows}.toml"
        g.write_text(CONTINUOUS_MC.format(rows=f'rows = "{rows}"', output=""))
        sweeps.run(g, out=tmp_path / rows, jobs=1)
        runs[rows] = sweeps.load(tmp_path / rows)
    c, fc = runs["compact"], compact_from_full(runs["full"])
    cols = [x for x in c.columns if "@" in x]
    nodes = {x for x in runs["full"]["location"] if x.startswith("node ")}
    assert len(nodes) >= 5 and {x.split("@")[1] for x in cols} == nodes
    # the full rows' supports and axles have none of the compact metrics
    from sweeps.rows import COMPACT_METRICS

    dropped = [x for x in fc.columns if x.split("@")[0] in COMPACT_METRICS and x not in c]
    assert dropped and any("support" in x for x in dropped) and any("axle" in x for x in dropped)
    assert fc[dropped].isna().all().all()
    order = np.argsort(c["case_id"].to_numpy()), np.argsort(fc["case_id"].to_numpy())
    np.testing.assert_array_equal(c[cols].to_numpy(float)[order[0]], fc[cols].to_numpy(float)[order[1]])
    f = runs["full"].dropna(subset=["acceleration_m_s2"])
    worst = f.loc[f["acceleration_m_s2"].abs().groupby(f["case_id"]).idxmax()].set_index("case_id")
    row = c.set_index("case_id").loc[worst.index]
    assert list(row["acceleration_location"]) == list(worst["location"])
    np.testing.assert_array_equal(row["acceleration_in_s2"], worst["acceleration_in_s2"])
    # a case that names its quantities keeps its choice
    g = tmp_path / "named.toml"
    g.write_text(
        CONTINUOUS_MC.format(rows='rows = "compact"', output='output = {quantities = ["acceleration", "moment"]}')
    )
    sweeps.run(g, out=tmp_path / "named", jobs=1)
    named = sweeps.load(tmp_path / "named")
    at = {x.split("@")[1] for x in named.columns if "@" in x}
    assert "support 2" in at and not any(x.startswith("deflection_m@") for x in named.columns)
