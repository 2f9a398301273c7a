"""`sweep report`: the comfort summary and figures of a sweep's results."""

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
