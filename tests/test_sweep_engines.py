"""Sweeps with the real engines (bridgevib.case.build_case) and the shipped grids."""

from __future__ import annotations

import numpy as np
import pytest

import bridgevib.case as casefile
import sweeps
from sweeps import GridError

MIXED = """
name = "mixed"
[base]
vehicle = {preset = "HS20-44", speed_mph = 60}
surface = {type = "half_sine", amplitude_in = 0.5}

[[study]]
name = "plate"
base.engine = "plate"
base.bridge = {preset = "five-girder-60ft", girder = "36WF230"}
base.vehicle = {wheel_positions_ft = [0.0, 6.0]}
base.solver = {n_steps = 400, m0 = 15, n0 = 8, n1 = 6, n2 = 6}
product = {"surface.waves_per_span" = [0, 3]}

[[study]]
name = "two-span"
base = {engine = "continuous", bridge = {preset = "two-span 60-60"}}
product = {"surface.waves_per_span" = [0, 2]}
[[study.cases]]
"solver.max_iterations" = 30
[[study.cases]]
"solver.max_iterations" = 1          # cannot converge: recorded as failed
"solver.tolerance" = 1e-14
"solver.step_solution" = "iteration"
"""


def test_mixed_engines_numbers_are_the_engines_and_failures_recorded(tmp_path):
    g = tmp_path / "mixed.toml"
    g.write_text(MIXED)
    p = sweeps.plan(g)
    assert len(p) == 6 and p.engines == {"plate": 2, "continuous": 4}
    s = sweeps.run(g, out=tmp_path / "out", jobs=2, batch_size=2)
    assert s.n_failed == 2 and not s.ok
    df = sweeps.load(tmp_path / "out")
    failed = df[df["status"] == "failed"]
    assert set(failed["error_type"]) == {"ConvergenceError"} and failed["acceleration_m_s2"].isna().all()
    assert set(failed["solver_max_iterations"]) == {1}
    for c in p.cases:
        rows = df[df["case_id"] == c.case_id].reset_index(drop=True)
        if rows["status"].iloc[0] == "failed":
            continue
        ref = casefile.build_case(c.case).run().peaks("si")
        assert list(rows["location"]) == list(ref["location"])
        for col in (
            "acceleration_m_s2",
            "acceleration_front_axle_x_over_Lb_at_peak",
            "deflection_m",
            "moment_N_m",
            "deflection_dynamic_increment",
        ):
            np.testing.assert_allclose(
                rows[col].to_numpy(float), ref[col].to_numpy(float), rtol=1e-12, equal_nan=True, err_msg=col
            )
    # plate rows: beams and wheels; continuous rows: nodes, supports, axles
    plate = df[(df["engine"] == "plate") & (df["status"] == "ok")]
    assert {"beam 1", "beam 5", "wheel 1"} <= set(plate["location"])
    assert "bridge_span_m" in df and "vehicle_speed_m_s" in df and "surface_waves_per_span" in df
    # the level simple-span case is Table 3.8 case A (report: 100.73 and 118.48 in/s^2 at beams 1, 5)
    lvl = plate[plate["surface_waves_per_span"] == 0].set_index("location")["acceleration_in_s2"]
    assert lvl["beam 1"] == pytest.approx(100.73, rel=0.02)
    assert lvl["beam 5"] == pytest.approx(118.48, rel=0.02)
    ok = df[df["status"] == "ok"]
    exceeds = ok["acceleration_in_s2"].abs() > 100.0
    assert (ok["exceeds_comfort_limit"].fillna(False).astype(bool) == exceeds).all()
    assert ok.loc[ok["acceleration_in_s2"].isna(), "exceeds_comfort_limit"].isna().all()  # axles/wheels


def test_real_engine_rejections_before_computing(tmp_path):
    g = tmp_path / "bad.toml"
    g.write_text(MIXED.replace('"solver.max_iterations" = 30', '"solver.n_stesp" = 30'))
    with pytest.raises(GridError) as e:
        sweeps.plan(g)
    assert str(g) in str(e.value) and "[solver] n_stesp is not a key of [solver]" in str(e.value)
    g.write_text(MIXED.replace("n_steps = 400", "n_steps = 20"))  # violates the stability bound
    with pytest.raises(GridError) as e:
        sweeps.plan(g)
    assert "[solver] n_steps must be >= " in str(e.value) and str(g) in str(e.value)
    g.write_text(MIXED.replace('"two-span 60-60"', '"two-span 61-61"'))
    with pytest.raises(GridError, match=r"\[bridge\] preset must be one of"):
        sweeps.plan(g)


def test_shipped_roughness_grid_plans_and_covers_the_report_tables():
    p = sweeps.plan("roughness")
    assert p.grid_path.name == "roughness.toml"
    assert p.engines["plate"] > 0 and p.engines["continuous"] > 0
    assert 100 < len(p) < 2000
    f = p.frame()
    names = {c.parameters["bridge_name"] for c in p.cases}
    assert len(names) == 3
    # every case of Tables 3.12, 3.13, 4.16, 4.17, 5.10, 5.11 is there
    need = {
        "3.12": ([0, 1, 3, 5, 7, 9, 11, 12, 13, 15, 17, 19], [0.5]),
        "3.13": ([3, 12], [0.0, 0.25, 0.5, 0.75, 1.0]),
        "4.16": ([0, 2, 4, 6, 8, 10, 12, 16], [0.5]),
        "4.17": ([2, 4], [0.0, 0.25, 0.5, 0.75, 1.0]),
        "5.10": ([0, 1, 2, 4, 6, 8, 10], [0.5]),
        "5.11": ([2, 4], [0.0, 0.25, 0.5, 0.75, 1.0]),
    }
    for table, (waves, amps) in need.items():
        sub = f[f["study"].str.contains(table, regex=False)]
        got = {
            (c.case["surface"]["waves_per_span"], c.case["surface"]["amplitude_in"])
            for c in p.cases
            if table in c.study
        }
        assert {(w, a) for w in waves for a in amps} <= got, table
        assert len(sub) == len(got)


def test_every_shipped_grid_validates():
    from sweeps.planning import make_plan

    for g in sweeps.list_grids():
        # a Monte Carlo grid with its first 8 draws per point (`sweep plan` validates all of them)
        assert len(make_plan(g, samples=8)) > 0, g


def test_readme_examples_plan(tmp_path):
    import re
    from pathlib import Path

    text = (Path(sweeps.__file__).parent / "README.md").read_text()
    blocks = re.findall(r"```toml\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 3
    n = 0
    for i, b in enumerate(blocks):
        if 'base = "../' in b:
            continue  # refers to a case file of the user's
        g = tmp_path / f"example{i}.toml"
        g.write_text(b)
        assert len(sweeps.plan(g)) > 0
        n += 1
    assert n >= 2


@pytest.mark.parametrize("table", ["3.9", "3.13", "4.9", "4.15", "5.9"])
def test_shipped_table_grid_gives_the_reproduction_numbers(tmp_path, table):
    """The table grids are the reproduction module's cases: same numbers, same case order."""
    if table.startswith("3."):
        import bridgevib.reproduction.plate as reproduce
    else:
        import bridgevib.reproduction.tables as reproduce
    ref = reproduce.compute_table(table)
    ch, k = table.split(".")
    s = sweeps.run(f"table_{ch}_{int(k):02d}", out=tmp_path / "out", jobs=1)
    assert s.ok
    df = sweeps.load(tmp_path / "out")
    ref_cases = [g for _, g in ref.groupby(["case", "varied_value"], sort=False, dropna=False)]
    cases = [g for _, g in df.groupby("case_index", sort=True)]
    assert len(cases) == len(ref_cases)
    n = 0
    for rg, cg in zip(ref_cases, cases, strict=True):
        got = cg.set_index("location")["acceleration_in_s2"]
        for loc, want in zip(rg["location"], rg["value"].astype(float), strict=True):
            assert got[loc] == pytest.approx(want, rel=1e-5, abs=1e-4), (table, loc)
            n += 1
    assert n == len(ref)


def test_roughness_grid_runs_and_makes_physical_sense(tmp_path, monkeypatch):
    """The main job, end to end from a directory that is not the repository."""
    monkeypatch.chdir(tmp_path)
    s = sweeps.run("grids/roughness.toml", jobs=2)
    assert s.ok and s.n_cases == len(sweeps.plan("roughness"))
    assert s.out_dir == tmp_path / "sweep-results" / "roughness"
    df = sweeps.load(s.out_dir)
    assert df["case_id"].nunique() == s.n_cases
    acc = df[df["acceleration_in_s2"].notna()].copy()
    acc["abs"] = acc["acceleration_in_s2"].abs()
    per = acc.groupby(["bridge_name", "surface_waves_per_span", "surface_amplitude_in"])["abs"].max()
    for bridge in per.index.get_level_values(0).unique():
        p = per[bridge]
        level = p[(0, 0.5)]
        # a zero amplitude is a level deck, whatever the number of waves
        for w in (3, 12):
            assert p[(w, 0.0)] == pytest.approx(level, rel=1e-9), (bridge, w)
        # at 12 waves per span the peak grows with the amplitude
        series = [p[(12, a)] for a in (0.0, 0.25, 0.5, 0.75, 1.0)]
        assert all(b > a for a, b in zip(series, series[1:], strict=False)), (bridge, series)
    # the summary: one worst case per bridge, and the count above 100 in/s^2
    assert len(s.worst) == 3
    per_case = acc.groupby("case_id")["abs"].max()
    assert s.n_exceeding == int((per_case > 100.0).sum())
    assert "exceed the 100 in/s^2 limit" in s.report()
