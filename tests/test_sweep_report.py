"""`sweep report`: the comfort summary and figures of a sweep's results."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import sweeps
from sweeps.report import comfort_summary, varying_inputs, write_sweep_report

GRID = """
name = "tiny_chart"
[base]
engine = "plate"
solver = {n_steps = 200, n1 = 4}
[base.dimensionless]
n_girders = 5
c = 0.8
lambda = 12.5
k = 0.0
gamma = 0.05
rho = 0.5
omega = 0.0
kappa = 1.0
eta = [0.0, 0.15]
alpha = 0.1
nu = 0.1
[product]
"dimensionless.nu" = [0.1, 0.2]
"dimensionless.alpha" = [0.05, 0.1, 0.15]
"""


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    d = tmp_path_factory.mktemp("sw")
    (d / "tiny_chart.toml").write_text(GRID)
    sweeps.run(d / "tiny_chart.toml", out=d / "out", jobs=1, quiet=True)
    return d / "out"


def test_comfort_summary_is_the_worst_location_of_each_case(results):
    df = pd.read_parquet(results / "results.parquet")
    s = comfort_summary(df)
    assert len(s) == 6
    worst = df.groupby("case_id")["acceleration_in_s2"].apply(lambda v: v.abs().max())
    np.testing.assert_allclose(s.set_index("case_id")["acceleration_in_s2"].abs().loc[worst.index], worst)
    assert (s["exceeds_comfort_limit"] == (s["acceleration_in_s2"].abs() > 100)).all()
    assert set(varying_inputs(df)) >= {"dimensionless_nu", "dimensionless_alpha"}


def test_report_writes_the_design_chart_and_the_page(results, tmp_path):
    page = write_sweep_report(results, tmp_path)
    text = page.read_text()
    assert "6 cases computed, 0 failed" in text
    assert (tmp_path / "all_cases_design_chart.png").exists() or any(
        p.name.endswith("design_chart.png") for p in tmp_path.iterdir()
    )
    summ = pd.read_csv(tmp_path / "summary.csv")
    assert len(summ) == 6
    # heavier vehicle, larger acceleration at the same speed parameter (Figure 6.1's ordering)
    df = pd.read_parquet(results / "results.parquet")
    per = (
        df.groupby(["dimensionless_alpha", "dimensionless_nu"])["acceleration_in_s2"]
        .apply(lambda v: v.abs().max())
        .unstack()
    )
    assert (per[0.2] > per[0.1]).all()


def _shared_studies(results, tmp_path):
    """The tiny sweep's cases given to three studies that share them, as a multi-study grid
    writes them: study A the cases at nu = 0.1 (3), study B those at alpha = 0.1 (2), "map" all 6."""
    from bridgevib.io import read_parquet, write_parquet

    df = read_parquet(results / "results.parquet")

    def names(r):
        out = []
        if r["dimensionless_nu"] == 0.1:
            out.append("A")
        if r["dimensionless_alpha"] == 0.1:
            out.append("B")
        return ",".join([*out, "map"])

    df["study"] = df.apply(names, axis=1)
    write_parquet(df, tmp_path / "shared" / "results.parquet")
    return df, tmp_path / "shared"


def test_one_section_per_study_with_all_its_cases(results, tmp_path):
    from sweeps.report import _study_order, study_names

    assert study_names("A,B,map") == ["A", "B", "map"] and study_names("") == [] and study_names(None) == []
    assert _study_order(["B,map", "A,map", "A,B,map", "map"]) == ["A", "B", "map"]  # the order every list agrees with
    df, path = _shared_studies(results, tmp_path)
    page = write_sweep_report(path, tmp_path / "rep").read_text()
    heads = [ln[3:] for ln in page.splitlines() if ln.startswith("## ")]
    assert heads == ["A", "B", "map", "Cases"]  # no heading joins study names
    for st, n in (("A", 3), ("B", 2), ("map", 6)):
        section = page.split(f"\n## {st}\n", 1)[1].split("\n## ", 1)[0]
        assert f" of {n} cases exceed 100 in/s^2 at some location" in section, st
    # study A's figure of its varying input holds all three of its cases, though they are also map's
    # and one is B's
    (fig,) = [f for f in (tmp_path / "rep").glob("A_*.csv") if not f.stem.endswith("_girders")]
    a = pd.read_csv(fig)
    assert set(a["case_id"]) == set(df.loc[df["dimensionless_nu"] == 0.1, "case_id"]) and a["case_id"].nunique() == 3
    assert "| A; B; map |" in page


def test_location_names_the_place_and_the_summary_answers_there(results, tmp_path, capsys):
    from sweeps.cli import main

    df = pd.read_parquet(results / "results.parquet")
    beam3 = df[df["location"] == "beam 3"]
    k = int((beam3["acceleration_in_s2"].abs() > 100).sum())
    worst = beam3["acceleration_in_s2"].abs().max()
    assert main(["report", str(results), "--out", str(tmp_path / "r"), "--location", "Beam 3 at midspan"]) == 0
    out = capsys.readouterr().out
    assert f"at Beam 3 at midspan: {k} of 6 cases exceed 100 in/s^2; worst " in out
    assert f"{beam3.loc[beam3['acceleration_in_s2'].abs().idxmax(), 'acceleration_in_s2']:.2f}" in out
    assert abs(worst) > 0
    # by x/L_b: every girder's output point is at midspan, so the place is all of them (the worst anywhere)
    page = write_sweep_report(results, tmp_path / "x", location=0.5).read_text()
    n_any = int((df.groupby("case_id")["acceleration_in_s2"].apply(lambda v: v.abs().max()) > 100).sum())
    assert f"at x/L_b = 0.5: {n_any} of 6 cases exceed" in page
    assert main(["report", str(results), "--out", str(tmp_path / "bad"), "--location", "span 7 midspan"]) == 2
    assert "location" in capsys.readouterr().err


def test_sweep_run_summary_groups_by_the_bridge(results):
    """Without studies, the summary of `sweep run` names each group by its bridge, not its engine."""
    text = sweeps.run(Path(results).parent / "tiny_chart.toml", out=results, jobs=1, quiet=True, resume=True).report()
    assert "  dimensionless: " in text and "  plate: " not in text
