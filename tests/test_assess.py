"""sweeps.assess, ``sweep assess`` and bridgevib.comfort.comfort_metrics.

* the intervals: Wilson and Clopper-Pearson against closed forms and exact coverage; with
  the toy engine and a known p, the 95 % intervals cover p in 95 +- 2 % of 1000 repetitions;
* the Monte Carlo answer against an independent computation: a uniform random speed on a
  level road (toy engine), P(peak > 100 in/s^2) against the fraction of a dense deterministic
  speed sweep; the sensitivity finds the input that drives the peak;
* the counts of a small hand-made dataset, both dataset forms giving the same answer, the
  command line;
* the per-case comfort metrics against ISO 2631-1's definitions.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from scipy import signal, stats

from bridgevib.comfort import COMFORT_LIMIT_M_S2, WK_PARAMETERS, WK_TABLE, comfort_metrics
from bridgevib.errors import InputError
from sweeps.assess import (
    ANYWHERE,
    assess_sweep,
    binomial_interval,
    compact_column,
    compact_from_full,
    exceedance_counts,
    load_cases,
    quantile_interval,
    select_criteria,
    write_assessment,
)
from sweeps.grid import case_id
from sweeps.rows import run_batch
from sweeps.sampling import draw, next_total, parse_random
from sweeps.testing import build_case

MAIN = "aramraks_1975_100_in_s2"


# --------------------------------------------------------------------------- intervals
def test_wilson_and_clopper_pearson_closed_forms():
    z2 = stats.norm.ppf(0.975) ** 2
    assert binomial_interval(0, 10) == pytest.approx((0.0, z2 / (10 + z2)))
    lo, hi = binomial_interval(5, 10)
    half = math.sqrt(z2) * math.sqrt(0.025 + z2 / 400) / (1 + z2 / 10)
    assert (lo, hi) == pytest.approx((0.5 - half, 0.5 + half))
    assert binomial_interval(10, 10)[1] == 1.0
    lo, hi = binomial_interval(0, 10, method="clopper-pearson")
    assert hi == pytest.approx(1 - 0.025**0.1)
    lo, hi = binomial_interval(np.array([1, 3]), np.array([20, 20]))
    assert lo.shape == (2,) and np.all(lo < [0.05, 0.15]) and np.all(hi > [0.05, 0.15])
    for bad in ((-1, 5), (6, 5), (0, 0), (2.5, 5)):
        with pytest.raises(InputError):
            binomial_interval(*bad)


@pytest.mark.parametrize("n", [50, 200, 1000])
def test_exact_coverage(n):
    """Exact coverage over p in [0.02, 0.98]: Wilson's oscillates about 95 % (mean within 0.5 %,
    never below 92 %); Clopper-Pearson's never falls below 95 % and is on average higher."""
    k = np.arange(n + 1)
    ps = np.linspace(0.02, 0.98, 97)
    cov = {}
    for method in ("wilson", "clopper-pearson"):
        lo, hi = binomial_interval(k, np.full(n + 1, n), method=method)
        cov[method] = np.array([stats.binom.pmf(k, n, p)[(lo <= p) & (p <= hi)].sum() for p in ps])
    assert abs(cov["wilson"].mean() - 0.95) < 0.005 and cov["wilson"].min() > 0.92
    assert cov["clopper-pearson"].min() >= 0.95 - 1e-9
    assert cov["clopper-pearson"].mean() > cov["wilson"].mean()


def _toy(speed_mph: float, n_steps: int = 200):
    d = {"engine": "toy", "vehicle": {"speed_mph": speed_mph}, "control": {"n_steps": n_steps}}
    res = build_case(d).run()
    return float(np.max(np.abs(res.histories["acceleration"][1])))


def test_interval_coverage_with_the_toy_engine_and_a_known_p():
    speeds = [40, 50, 60, 70, 75, 80, 85, 90]
    weights = [0.1, 0.2, 0.2, 0.15, 0.1, 0.1, 0.1, 0.05]
    peak = {s: _toy(s) for s in speeds}
    p_true = sum(w for s, w in zip(speeds, weights, strict=True) if peak[s] > COMFORT_LIMIT_M_S2)
    assert 0.1 < p_true < 0.5  # the threshold falls between the speeds
    reps, n = 1000, 100
    spec = parse_random(
        {"samples": n, "seed": 5, "vehicle.speed_mph": {"distribution": "choice", "values": speeds, "weights": weights}}
    )
    v = draw(spec, 0, reps * n)["vehicle.speed_mph"].reshape(reps, n)
    exceed = np.vectorize(lambda s: peak[s] > COMFORT_LIMIT_M_S2)(v)
    k = exceed.sum(axis=1)
    lo, hi = binomial_interval(k, np.full(reps, n))
    cover = float(np.mean((lo <= p_true) & (p_true <= hi)))
    assert 0.93 <= cover <= 0.97, cover
    # the quantile intervals too: the 90 % quantile of a uniform speed on [30, 90] is 84
    spec = parse_random({"samples": n, "seed": 6, "v": {"distribution": "uniform", "low": 30.0, "high": 90.0}})
    u = draw(spec, 0, reps * n)["v"].reshape(reps, n)
    ok = [(lo <= 84.0 <= hi) for _, lo, hi in (quantile_interval(r, 0.9) for r in u)]
    assert 0.94 <= np.mean(ok) <= 0.99


def test_quantile_interval_ends():
    est, lo, hi = quantile_interval(np.arange(1.0, 101.0), 0.5)
    assert est == pytest.approx(50.5) and lo < est < hi
    est, lo, hi = quantile_interval(np.arange(1.0, 21.0), 0.99)
    assert math.isnan(hi) and lo <= est
    assert all(math.isnan(x) for x in quantile_interval([], 0.5))


# --------------------------------------------------------------------------- Monte Carlo vs dense sweep
@pytest.fixture(scope="module")
def mc():
    """A Monte Carlo run of the toy engine: uniform speed 30-90 mph, uniform weight, level road."""
    n = 400
    spec = parse_random(
        {
            "samples": n,
            "seed": 2027,
            "method": "random",
            "vehicle.speed_mph": {"distribution": "uniform", "low": 30.0, "high": 90.0},
            "vehicle.weight_kips": {"distribution": "uniform", "low": 40.0, "high": 80.0},
        }
    )
    d = draw(spec, 0, n)
    specs = []
    for i in range(n):
        vals = {p: d[p][i].item() for p in spec.paths}
        case = {
            "engine": "toy",
            "vehicle": {"speed_mph": vals["vehicle.speed_mph"], "weight_kips": vals["vehicle.weight_kips"]},
        }
        specs.append({"index": i, "case_id": case_id(case), "study": "", "engine": "toy", "case": case, "values": vals})
    table, _ = run_batch(specs, "sweeps.testing:build_case")
    df = table.to_pandas()
    df["sample"] = df["case_index"]
    df.attrs["provenance"] = {"random": spec.describe()}
    return df


def test_monte_carlo_agrees_with_a_dense_deterministic_sweep(mc):
    a = assess_sweep(mc, criteria=["100"])
    r = a.probabilities.query("location == @ANYWHERE").iloc[0]
    assert r["criterion"] == MAIN and r["n"] == 400
    speeds = np.linspace(30.0, 90.0, 3001)
    dense = float(np.mean([_toy(s) > COMFORT_LIMIT_M_S2 for s in speeds]))
    assert 0.05 < dense < 0.5
    assert r["ci_low"] <= dense <= r["ci_high"], (r["p"], r["ci_low"], r["ci_high"], dense)
    assert abs(r["p"] - dense) < 3 * math.sqrt(dense * (1 - dense) / r["n"])


def test_sensitivity_finds_the_input_that_drives_the_peak(mc):
    a = assess_sweep(mc)
    assert sorted(a.inputs) == ["vehicle_speed_mph", "vehicle_weight_kips"]  # from the metadata
    rho = a.correlations.set_index("input")["spearman_rho"]
    assert rho["vehicle_speed_mph"] > 0.9
    assert abs(rho["vehicle_weight_kips"]) < 0.15  # the toy's acceleration ignores the weight
    q = a.quartiles.query("input == 'vehicle_speed_mph' and criterion == @MAIN")
    assert len(q) == 4 and q["n"].sum() == 400
    assert q["p"].iloc[0] == 0.0 and q["p"].iloc[-1] > 0.4  # slow quartile: never; fast: often
    # without metadata the varying inputs are found, one column per input
    df = mc.copy()
    df.attrs = {}
    assert sorted(assess_sweep(df, criteria=["100"]).inputs) == ["vehicle_speed_mph", "vehicle_weight_kips"]


def test_both_dataset_forms_give_the_same_answer(mc, tmp_path):
    full = assess_sweep(mc)
    comp = compact_from_full(mc)
    assert len(comp) == 400 and compact_column("acceleration_m_s2", "beam 3") in comp
    assert "location" not in comp and "acceleration_time_s_at_peak" not in comp
    comp.to_parquet(tmp_path / "compact.parquet")
    other = assess_sweep(tmp_path / "compact.parquet")
    cols = ["group", "location", "criterion", "n", "exceedances", "p", "ci_low", "ci_high"]
    pd.testing.assert_frame_equal(full.probabilities[cols], other.probabilities[cols])
    pd.testing.assert_frame_equal(full.quantiles, other.quantiles)
    assert load_cases(tmp_path / "compact.parquet").form == "compact"


def test_convergence_ends_at_the_estimate_and_drives_adaptive_rounds(mc):
    a = assess_sweep(mc, criteria=["100"])
    c = a.convergence.query("criterion == @MAIN")
    assert c["n"].iloc[-1] == 400 and c["n"].is_monotonic_increasing
    r = a.probabilities.query("location == @ANYWHERE").iloc[0]
    assert c["p"].iloc[-1] == r["p"]
    counts = exceedance_counts(mc, criteria=["100"])
    assert len(counts) == 4 and all(n == 400 for _, n in counts)  # 3 beams and anywhere
    spec = parse_random(
        {
            "samples": 400,
            "seed": 1,
            "target_ci_halfwidth": 0.02,
            "max_samples": 10000,
            "x": {"distribution": "uniform", "low": 0, "high": 1},
        }
    )
    step = next_total(spec, 400, counts)
    assert step.next_total == 1600 and step.worst_halfwidth > 0.02


# --------------------------------------------------------------------------- counts on a hand-made dataset
def _hand():
    """Two bridges, two cases each plus a failed one, two locations (and an axle without
    acceleration)."""
    rows = []
    acc = {  # (bridge, case) -> (loc 1, loc 2) m/s^2
        ("A", 0): (-1.0, 2.6),
        ("A", 1): (COMFORT_LIMIT_M_S2, 0.5),  # exactly on the limit: does not exceed
        ("B", 2): (3.0, -3.5),
        ("B", 3): (0.69, 0.71),
    }
    for (b, i), (a1, a2) in acc.items():
        for loc, a, d in (("node 1", a1, 0.02), ("node 2", a2, 0.03), ("axle 1", math.nan, math.nan)):
            rows.append(
                {
                    "case_index": i,
                    "case_id": f"c{i}",
                    "bridge_name": b,
                    "bridge_spans_m": "20.0,24.0",
                    "location": loc,
                    "acceleration_m_s2": a,
                    "deflection_m": d,
                    "status": "ok",
                }
            )
    rows.append(
        {
            "case_index": 4,
            "case_id": "c4",
            "bridge_name": "B",
            "bridge_spans_m": "20.0,24.0",
            "location": None,
            "acceleration_m_s2": math.nan,
            "deflection_m": math.nan,
            "status": "failed",
        }
    )
    return pd.DataFrame(rows)


def test_counts_of_a_hand_made_dataset():
    a = assess_sweep(_hand())
    p = a.probabilities.set_index(["group", "location", "criterion"])
    r = p.loc[("A", ANYWHERE, MAIN)]
    assert (r["n"], r["exceedances"], r["n_failed"]) == (2, 1, 0)
    r = p.loc[("A", "node 1", MAIN)]
    assert (r["n"], r["exceedances"]) == (2, 0)  # 2.54 is not above 2.54
    r = p.loc[("B", ANYWHERE, MAIN)]
    assert (r["n"], r["exceedances"], r["n_failed"]) == (2, 1, 1)  # the failed case is not counted
    assert p.loc[("B", "node 2", "en1990_a2_0.7_m_s2"), "exceedances"] == 2
    assert p.loc[("B", "node 1", "en1990_a2_0.7_m_s2"), "exceedances"] == 1
    assert ("A", "axle 1", MAIN) not in p.index  # no acceleration there
    # Table 1.1 bands: each location's probabilities sum to 1; 2.54 m/s^2 = 100 in/s^2 is 'Unpleasant to some'
    ww = a.probabilities.query("family == 'wright_walker_transient'")
    assert np.allclose(ww.groupby(["group", "location"])["p_in_band"].sum(), 1.0)
    assert p.loc[("A", "node 1", "wright_walker_transient: Unpleasant to some"), "in_band"] == 1
    # AASHTO: L = the shortest span, 20 m: L/800 = 0.025 m, L/1000 = 0.02 m
    assert p.loc[("A", "node 2", "aashto_lrfd_L_800"), "exceedances"] == 2
    assert p.loc[("A", "node 1", "aashto_lrfd_L_800"), "exceedances"] == 0
    assert p.loc[("A", "node 1", "aashto_lrfd_L_1000"), "exceedances"] == 0  # 0.02 is not above 0.02
    assert "shortest span" in p.loc[("A", "node 1", "aashto_lrfd_L_800"), "note"]
    # no ISO 2631 metrics in this dataset: no ISO records; asked for, refused
    assert not a.probabilities["criterion"].str.startswith("iso2631").any()
    with pytest.raises(InputError, match="acceleration_mtvv_m_s2"):
        assess_sweep(_hand(), criteria=["iso2631_mtvv_0.315_m_s2"])
    # quantiles of the magnitudes, anywhere = the worst location
    q = a.quantiles.query("group == 'B' and location == @ANYWHERE and metric == 'acceleration_m_s2' and q == 0.5")
    assert q["value"].iloc[0] == pytest.approx((3.5 + 0.71) / 2) and q["n"].iloc[0] == 2


def test_grouping_and_criterion_selection():
    one = assess_sweep(_hand(), by=[], criteria=["100"])
    assert (
        set(one.probabilities["group"]) == {"all"}
        and one.probabilities.query("location == @ANYWHERE")["n"].iloc[0] == 4
    )
    assert [c.name for c in select_criteria(["100"])] == [MAIN]
    assert len(select_criteria(["wright_walker_transient"])) == 10
    with pytest.raises(InputError, match="criterion"):
        select_criteria(["nonsense"])
    with pytest.raises(InputError, match="'by'"):
        assess_sweep(_hand(), by=["bridge"])
    with pytest.raises(InputError, match="RESULTS"):
        assess_sweep(pd.DataFrame({"case_id": ["a"], "x": [1.0]}))


def test_iso_criteria_appear_where_the_metrics_were_computed():
    df = _hand()
    df["acceleration_mtvv_m_s2"] = np.where(df["acceleration_m_s2"].abs() > 1.0, 0.4, 0.1)
    df.loc[df["acceleration_m_s2"].isna(), "acceleration_mtvv_m_s2"] = np.nan
    df["acceleration_wk_rms_m_s2"] = df["acceleration_mtvv_m_s2"] / 2
    p = assess_sweep(df).probabilities.set_index(["group", "location", "criterion"])
    assert p.loc[("A", ANYWHERE, "iso2631_mtvv_0.315_m_s2"), "exceedances"] == 2
    assert p.loc[("B", ANYWHERE, "iso2631_mtvv_0.315_m_s2"), "exceedances"] == 1
    assert p.loc[("B", "node 1", "iso2631_mtvv_0.315_m_s2"), "n"] == 2
    assert p.loc[("B", ANYWHERE, "iso2631_annex_c: not uncomfortable"), "in_band"] == 2


# --------------------------------------------------------------------------- command line and page
def test_sweep_assess_command_line(mc, tmp_path, capsys):
    from sweeps.cli import main

    path = tmp_path / "results.parquet"
    mc.to_parquet(path)
    assert main(["assess", str(path), "--json", "--criterion", "100", "en1990"]) == 0
    recs = json.loads(capsys.readouterr().out)
    assert {r["criterion"] for r in recs} == {MAIN, "en1990_a2_0.7_m_s2"}
    for r in recs:
        assert {"group", "location", "criterion", "n", "exceedances", "p", "ci_low", "ci_high"} <= set(r)
        assert r["ci_low"] <= r["p"] <= r["ci_high"]
    assert main(["assess", str(path), "--out", str(tmp_path / "page")]) == 0
    out = capsys.readouterr().out
    assert MAIN in out and "anywhere" in out
    page = (tmp_path / "page" / "index.md").read_text()
    assert "Anywhere on the bridge" in page and "vehicle_speed_mph" in page
    for stem in ("peaks_all", "convergence_all", "sensitivity_all"):
        assert (tmp_path / "page" / f"{stem}.png").stat().st_size > 1000
    assert main(["assess", str(path), "--by", "nope"]) == 2
    assert "'by'" in capsys.readouterr().err
    assert main(["assess", str(tmp_path / "missing")]) == 2


def test_write_assessment_of_a_results_path(tmp_path):
    _hand().to_parquet(tmp_path / "r.parquet")
    page = write_assessment(tmp_path / "r.parquet", tmp_path / "out", figures=False)
    assert page.exists() and (tmp_path / "out" / "probabilities.csv").exists()


# --------------------------------------------------------------------------- per-case comfort metrics
def _wk_analog():
    """Wk as one analogue transfer function, from ISO 2631-1 Annex A (independent of comfort.py)."""
    p = WK_PARAMETERS
    w = {k: 2 * math.pi * p[k] for k in ("f1", "f2", "f3", "f4", "f5", "f6")}
    num, den = np.array([1.0]), np.array([1.0])
    factors = [
        ([1, 0, 0], [1, w["f1"] / p["Q1"], w["f1"] ** 2]),  # high-pass
        ([w["f2"] ** 2], [1, w["f2"] / p["Q2"], w["f2"] ** 2]),  # low-pass
        ([1 / w["f3"], 1], [1 / w["f4"] ** 2, 1 / (p["Q4"] * w["f4"]), 1]),  # a-v transition
        (
            [
                (w["f5"] / w["f6"]) ** 2 / w["f5"] ** 2,
                (w["f5"] / w["f6"]) ** 2 / (p["Q5"] * w["f5"]),
                (w["f5"] / w["f6"]) ** 2,
            ],
            [1 / w["f6"] ** 2, 1 / (p["Q6"] * w["f6"]), 1],
        ),  # upward step
    ]
    for b, a in factors:
        num, den = np.polymul(num, b), np.polymul(den, a)
    return num, den


def test_comfort_metrics_of_steady_sines_match_table_3():
    fs = 1000.0
    t = np.arange(0, 30.0, 1 / fs)
    table = dict(WK_TABLE)
    for f in (4.0, 6.3, 12.5):
        wk = table[f] / 1000
        m = comfort_metrics(2.0 * np.sin(2 * np.pi * f * t), 1 / fs)
        aw = 2.0 * wk / math.sqrt(2)
        assert m["acceleration_m_s2"] == pytest.approx(2.0, rel=1e-3) or m["acceleration_m_s2"] == pytest.approx(
            -2.0, rel=1e-3
        )
        assert m["acceleration_rms_m_s2"] == pytest.approx(2.0 / math.sqrt(2), rel=1e-6)
        assert m["acceleration_wk_rms_m_s2"] == pytest.approx(aw, rel=5e-3)
        assert m["acceleration_vdv_m_s1_75"] == pytest.approx((3 / 8 * (2.0 * wk) ** 4 * 30.0) ** 0.25, rel=5e-3)
        assert m["acceleration_mtvv_m_s2"] == pytest.approx(aw, rel=0.02)  # start transient aside


def test_comfort_metrics_against_the_definitions_on_a_crossing_like_history():
    fs = 2000.0
    t = np.arange(0, 1.6, 1 / fs)
    rng = np.random.default_rng(0)
    a = (
        np.sin(2 * np.pi * 3.1 * t) * np.sin(np.pi * t / 1.6)
        + 0.3 * np.sin(2 * np.pi * 9.0 * t + 1.0)
        + 0.05 * rng.standard_normal(t.size)
    )
    two = np.column_stack([a, -0.5 * a[::-1]])
    m = comfort_metrics(two, 1 / fs)
    num, den = _wk_analog()
    for j in range(2):
        x = two[:, j]
        _, aw, _ = signal.lsim((num, den), x, t)  # the analogue filter, simulated exactly
        T = x.size / fs
        n1 = int(round(1.0 * fs))
        run = np.array([math.sqrt(np.sum(aw[max(0, i - n1 + 1) : i + 1] ** 2) / fs / 1.0) for i in range(0, x.size, 7)])
        assert m["acceleration_wk_rms_m_s2"][j] == pytest.approx(math.sqrt(np.sum(aw**2) / fs / T), rel=0.01)
        assert m["acceleration_mtvv_m_s2"][j] == pytest.approx(run.max(), rel=0.01)
        assert m["acceleration_vdv_m_s1_75"][j] == pytest.approx((np.sum(aw**4) / fs) ** 0.25, rel=0.01)
        assert m["acceleration_rms_m_s2"][j] == pytest.approx(math.sqrt(np.mean(x**2)))
        i = int(np.argmax(np.abs(x)))
        assert m["acceleration_m_s2"][j] == x[i]
        one = comfort_metrics(x, 1 / fs)
        assert all(one[k] == pytest.approx(m[k][j], rel=1e-12) for k in one)


def test_comfort_metrics_refuse_bad_input():
    with pytest.raises(InputError, match="dt_s"):
        comfort_metrics(np.zeros(10), 0.0)
    with pytest.raises(InputError, match="fs_hz"):
        comfort_metrics(np.zeros(10), 0.1)  # 10 Hz: too coarse for Wk
    with pytest.raises(InputError, match="finite"):
        comfort_metrics(np.array([0.0, np.nan, 1.0]), 0.001)
    with pytest.raises(InputError, match="shape"):
        comfort_metrics(np.zeros((2, 2, 2)), 0.001)


# --------------------------------------------------------------------------- bands as distributions
def test_bands_are_a_distribution_with_both_readings():
    df = _hand()
    df["acceleration_wk_rms_m_s2"] = df["acceleration_m_s2"].abs() / 4  # 0.25 .. 0.875 m/s^2
    a = assess_sweep(df)
    pr = a.probabilities
    ww = pr.query("family == 'wright_walker_transient'")
    lim = pr.query("criterion == @MAIN").set_index(["group", "location"])
    for (g, loc), e in ww.groupby(["group", "location"]):
        n = int(lim.loc[(g, loc), "n"])
        assert e["in_band"].sum() == n and e["at_or_above"].iloc[0] == n
        # at_or_above is the tail of the distribution: in_band summed from this band up
        np.testing.assert_array_equal(e["at_or_above"].to_numpy(), e["in_band"].to_numpy()[::-1].cumsum()[::-1])
        np.testing.assert_allclose(e["p_at_or_above"], e["at_or_above"].to_numpy(dtype=float) / n)
        assert e["exceedances"].isna().all() and e["p"].isna().all()  # no "exceed" column for a band
    # 'Unpleasant to some' begins at 100 in/s^2: at or above it differs from the limit only by a value ON it
    up = ww.set_index(["group", "location"]).query("criterion == 'wright_walker_transient: Unpleasant to some'")
    assert up.loc[("A", "node 1"), "at_or_above"] == 1 and lim.loc[("A", "node 1"), "exceedances"] == 0  # 2.54
    assert up.loc[("B", ANYWHERE), "at_or_above"] == lim.loc[("B", ANYWHERE), "exceedances"] == 1
    # limits keep exceedances and p, and have no band columns
    assert lim["in_band"].isna().all() and (lim["exceedances"] >= 0).all()
    # ISO 2631 Annex C overlaps: a_w = 0.875/4... case B/3 node 2: 0.71 / 4 = 0.1775; B/2 node 2: 0.875 -> in
    # 'fairly uncomfortable' (0.5-1) and 'uncomfortable' (0.8-1.6) both
    iso = pr.query("family == 'iso2631_annex_c' and group == 'B' and location == 'node 2'").set_index("criterion")
    assert iso.loc["iso2631_annex_c: fairly uncomfortable", "in_band"] == 1
    assert iso.loc["iso2631_annex_c: uncomfortable", "in_band"] == 1
    assert iso["in_band"].sum() == 3 > iso["n"].iloc[0] == 2  # overlapping ranges add up to more than n
    assert list(iso["at_or_above"]) == [2, 1, 1, 1, 0, 0]


def test_terminal_and_page_print_the_bands_by_name_and_explain_the_overlap(tmp_path):
    from sweeps.assess import OVERLAP_NOTE, terminal_summary

    df = _hand()
    df["acceleration_wk_rms_m_s2"] = df["acceleration_m_s2"].abs() / 4
    a = assess_sweep(df)
    text = terminal_summary(a)
    assert "in_band" in text and "p_at_or_above" in text and "exceedances" in text
    assert "0.5-0.63, 0.8-1, 1.25-1.6, 2-2.5 m/s^2" in OVERLAP_NOTE and OVERLAP_NOTE in text
    page = write_assessment(a, tmp_path, figures=False).read_text()
    assert "| band | n | in_band | p_in_band |" in page and OVERLAP_NOTE in page


# --------------------------------------------------------------------------- where the locations are
def test_locations_carry_their_labels_and_coordinates(tmp_path, capsys):
    from sweeps.cli import main

    df = _hand()
    where = {"node 1": ("span 1 midspan", 10.0), "node 2": ("span 2 midspan", 32.0), "axle 1": ("axle 1", math.nan)}
    df["location_label"] = df["location"].map(lambda v: where.get(v, (None,))[0])
    df["location_x_m"] = df["location"].map(lambda v: where.get(v, (None, math.nan))[1])
    for dataset in (df, compact_from_full(df)):  # both forms carry them
        p = assess_sweep(dataset).probabilities.set_index(["group", "location", "criterion"])
        r = p.loc[("A", "node 2", MAIN)]
        assert r["location_label"] == "span 2 midspan" and r["location_x_m"] == 32.0
        assert r["location_x_ft"] == pytest.approx(32.0 / 0.3048, rel=1e-12)
        assert p.loc[("A", ANYWHERE, MAIN), "location_label"].startswith("anywhere on the bridge")
    path = tmp_path / "r.parquet"
    df.to_parquet(path)
    assert main(["assess", str(path), "--json", "--criterion", "100"]) == 0
    recs = json.loads(capsys.readouterr().out)
    assert {(r["location"], r["location_label"]) for r in recs} >= {("node 2", "span 2 midspan")}
    assert main(["assess", str(path), "--criterion", "100", "--out", str(tmp_path / "page")]) == 0
    out = capsys.readouterr().out
    assert "most often at node 2 (span 2 midspan, x = 105 ft)" in out  # 32 m = 104.99 ft
    page = (tmp_path / "page" / "index.md").read_text()
    assert "| node 2 | span 2 midspan | 105 |" in page


def test_compact_rows_without_labels_get_them_from_the_bridge():
    """The shipped serviceability rows (compact, no label columns): the labels and x come from
    each bridge's columns; on the 64-80-64 ft bridge node 5 is the middle of the 80 ft span,
    64 + 40 = 104 ft from the left end; on the plate bridge beam 1 is the left edge girder."""
    from pathlib import Path

    t = load_cases(Path(__file__).parents[1] / "notebooks" / "serviceability_small.parquet")
    assert t.form == "compact" and "location_label" in t.where
    three = np.flatnonzero(t.cases["bridge_name"] == "64-80-64 ft 36WF170")[0]
    j = t.locations.index("node 5")
    assert t.where["location_label"][three, j] == "span 2 midspan"
    assert t.where["location_x_ft"][three, j] == pytest.approx(104.0, rel=1e-9)
    assert t.where["location_span"][three, j] == 2
    plate = np.flatnonzero(t.cases["bridge_name"] == "5-girder 60 ft 36WF230")[0]
    assert t.where["location_label"][plate, t.locations.index("beam 1")] == "beam 1 (left edge girder) at midspan"
    assert t.where["location_x_ft"][plate, t.locations.index("beam 1")] == pytest.approx(30.0, rel=1e-9)


# --------------------------------------------------------------------------- one format
def test_terminal_and_page_print_probabilities_alike(tmp_path):
    from sweeps.assess import format_p, terminal_summary

    a = assess_sweep(_hand(), criteria=["100"])
    r = a.probabilities.query("group == 'A' and location == @ANYWHERE").iloc[0]
    ci = f"[{format_p(r['ci_low'])}, {format_p(r['ci_high'])}]"
    assert format_p(0.7021) == "0.7021" and format_p(0.738) == "0.7380" and format_p(math.nan) == ""
    assert ci in terminal_summary(a)
    page = write_assessment(a, tmp_path, figures=False).read_text()
    assert ci in page
    # a quantile and its interval: one format too (4 significant figures, a physical value)
    from sweeps.assess import format_value

    q = a.quantiles.query("group == 'B' and location == @ANYWHERE and metric == 'deflection_m' and q == 0.5").iloc[0]
    assert format_value(0.015534) == "0.01553" and format_value(math.nan) == ""
    assert f"| {format_value(q['value'])} m | [{format_value(q['ci_low'])}, {format_value(q['ci_high'])}] |" in page


# --------------------------------------------------------------------------- the library's intervals
def test_intervals_equal_scipys():
    """binomial_interval equals scipy.stats.binomtest(k, n).proportion_ci (Wilson, exact) and
    quantile_interval equals scipy.stats.quantile_test(...).confidence_interval() and an order
    statistic computed here from binomial(n, q), to 1e-11."""
    worst = 0.0
    for n in (1, 2, 3, 7, 20, 99, 400):
        k = np.unique(np.linspace(0, n, 12).astype(int))
        for mine, theirs in (("wilson", "wilson"), ("clopper-pearson", "exact")):
            lo, hi = binomial_interval(k, np.full(k.size, n), method=mine)
            for i, kk in enumerate(k):
                ci = stats.binomtest(int(kk), n).proportion_ci(0.95, method=theirs)
                worst = max(worst, abs(lo[i] - ci.low), abs(hi[i] - ci.high))
    assert worst < 1e-11
    rng = np.random.default_rng(3)
    for n in (1, 2, 5, 19, 20, 60, 333):
        x = rng.lognormal(size=n)
        xs = np.sort(x)
        for q in (0.05, 0.5, 0.9, 0.95, 0.99):
            est, lo, hi = quantile_interval(x, q)
            r = int(stats.binom.ppf(0.025, n, q))  # X_(r): P(B <= r - 1) < 0.025
            s = int(stats.binom.ppf(0.975, n, q)) + 1
            want_lo = xs[r - 1] if r >= 1 else math.nan
            want_hi = xs[s - 1] if s <= n else math.nan
            np.testing.assert_allclose([est, lo, hi], [np.quantile(x, q), want_lo, want_hi], rtol=1e-11)


# --------------------------------------------------------------------------- one registry, one rule
def test_one_registry_of_criteria_and_one_exceedance_rule():
    import sweeps.assess as sa
    from bridgevib import comfort as cf
    from sweeps.rows import _comfort

    assert sa.CRITERIA is cf.SWEEP_CHECKS
    owners = {c.name: k for k, crit in cf.CRITERIA.items() for c in crit.sweep_checks}
    assert set(owners) == {c.name for c in sa.CRITERIA}
    by = {c.name: c for c in sa.CRITERIA}
    assert owners[MAIN] == cf.DEFAULT_CRITERION and by[MAIN].threshold == cf.COMFORT_LIMIT_M_S2
    assert by["iso2631_mtvv_0.315_m_s2"].threshold == cf.ISO2631_NOT_UNCOMFORTABLE_M_S2
    assert by["en1990_a2_0.7_m_s2"].threshold == cf.EN1990_VERTICAL_LIMIT_M_S2
    assert [by[f"aashto_lrfd_L_{d:g}"].span_divisor for d in (800, 1000)] == list(cf.AASHTO_SPAN_DIVISORS.values())
    assert cf.aashto_deflection_limit(20.0, True) == 20.0 / cf.AASHTO_SPAN_DIVISORS[True]
    # the rule: within a relative 1e-12 of the limit is not above it, in every place that rates a peak
    on, above = cf.COMFORT_LIMIT_M_S2 * (1 + 1e-13), cf.COMFORT_LIMIT_M_S2 * (1 + 1e-11)
    assert list(cf.exceeds_limit([on, -above, math.nan], cf.COMFORT_LIMIT_M_S2)) == [False, True, False]
    assert list(cf.exceeds_comfort_limit(np.array([on, above]))) == [False, True]
    assert _comfort(np.array([on, above]))[1] == [False, True]
    hand = _hand()
    hand.loc[hand["acceleration_m_s2"] == cf.COMFORT_LIMIT_M_S2, "acceleration_m_s2"] = on
    p = assess_sweep(hand, criteria=["100"]).probabilities.set_index(["group", "location"])
    assert p.loc[("A", "node 1"), "exceedances"] == 0


# --------------------------------------------------------------------------- sensitivity: Sobol' indices
def test_first_order_index_against_the_ishigami_function():
    """Ishigami, a = 7, b = 0.1, inputs uniform on [-pi, pi]: S1 = 0.3139, S2 = 0.4424, S3 = 0
    (Saltelli et al. 2008, 4.3; the closed forms written here)."""
    from sweeps.sensitivity import first_order_index

    a, b = 7.0, 0.1
    v = a**2 / 8 + b * math.pi**4 / 5 + b**2 * math.pi**8 / 18 + 0.5
    exact = [0.5 * (1 + b * math.pi**4 / 5) ** 2 / v, a**2 / 8 / v, 0.0]
    assert exact[0] == pytest.approx(0.3139, abs=1e-4) and exact[1] == pytest.approx(0.4424, abs=1e-4)
    rng = np.random.default_rng(11)
    x = rng.uniform(-math.pi, math.pi, (20000, 3))
    y = np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])
    for i in range(3):
        r = first_order_index(x[:, i], y, n_boot=100)
        assert not r["categorical"] and r["n_bins"] == 32
        assert r["S1"] == pytest.approx(exact[i], abs=0.015), (i, r)
        assert r["S1_ci_low"] - 0.01 <= exact[i] <= r["S1_ci_high"] + 0.01
    # an input the output does not depend on: S1 about 0; a constant output: NaN
    assert abs(first_order_index(rng.uniform(size=2000), rng.normal(size=2000))["S1"]) < 0.02
    assert math.isnan(first_order_index(np.arange(10.0), np.ones(10))["S1"])


def test_first_order_index_of_a_linear_model_with_a_categorical_input():
    """y = x + g(c), x ~ U(0, 1) (variance 1/12), c uniform over three labels with g = 0, 0.5, 1
    (variance 1/6): S_x = 1/3, S_c = 2/3."""
    from sweeps.sensitivity import first_order_index

    rng = np.random.default_rng(5)
    n = 6000
    x = rng.uniform(size=n)
    c = rng.choice(np.array(["smooth", "average", "rough"]), n)
    y = x + pd.Series(c).map({"smooth": 0.0, "average": 0.5, "rough": 1.0}).to_numpy()
    rx, rc = first_order_index(x, y), first_order_index(c, y)
    assert rc["categorical"] and rc["n_bins"] == 3 and not rx["categorical"]
    assert rx["S1"] == pytest.approx(1 / 3, abs=0.02) and rc["S1"] == pytest.approx(2 / 3, abs=0.02)
    assert rc["S1_ci_low"] < 2 / 3 < rc["S1_ci_high"]
    assert first_order_index(c, y, seed=1)["S1"] == rc["S1"]  # the estimate does not depend on the seed


def test_sensitivity_ranks_every_input_categorical_included_and_leaves_seeds_out(mc, tmp_path):
    df = mc.copy()
    df.attrs = {}
    rng = np.random.default_rng(0)
    per_case = df.drop_duplicates("case_id")[["case_id"]].copy()
    per_case["road_class"] = rng.choice(["A", "B", "C"], len(per_case))
    per_case["surface_seed"] = rng.integers(0, 2**31, len(per_case))
    df = df.merge(per_case, on="case_id")
    a = assess_sweep(df, criteria=["100"])
    pk = a.sensitivity.query("output == 'worst peak |acceleration|'").set_index("input")
    assert set(pk.index) == {"vehicle_speed_mph", "vehicle_weight_kips", "road_class"}
    assert pk.loc["vehicle_speed_mph", "rank"] == 1 and pk.loc["vehicle_speed_mph", "S1"] > 0.8
    assert pk.loc["road_class", "categorical"] and abs(pk.loc["road_class", "S1"]) < 0.05  # drawn apart
    assert abs(pk.loc["vehicle_weight_kips", "S1"]) < 0.05  # the toy's acceleration ignores the weight
    ind = a.sensitivity[a.sensitivity["output"] == f"P({MAIN})"].set_index("input")
    assert ind.loc["vehicle_speed_mph", "S1"] > 0.3
    assert any("surface_seed" in nt and "Left out" in nt for nt in a.notes)
    named = assess_sweep(df, criteria=["100"], inputs=["surface_seed", "vehicle_speed_mph"])
    assert set(named.sensitivity["input"]) == {"surface_seed", "vehicle_speed_mph"}
    assert not any("Left out" in nt for nt in named.notes)
    # the figure: the ranking and one small multiple per ranked input
    from bridgevib import plotting
    from sweeps.assess import _fig_sensitivity

    plt = plotting.pyplot()
    fig = _fig_sensitivity(plt, a, "all")
    visible = [ax for ax in fig.get_axes() if ax.get_visible()]
    assert len(visible) == 1 + 3
    top = max(visible[0].get_yticklabels(), key=lambda t: t.get_position()[1])
    assert top.get_text() == "vehicle_speed_mph"  # rank 1 on top
    plt.close(fig)
    page = write_assessment(a, tmp_path).read_text()
    assert "| 1 | vehicle_speed_mph |" in page and "road_class (categorical)" in page


def test_deflection_limits_use_the_span_each_location_is_in():
    """Spans 20 and 24 m; node 2 in span 2: L/800 = 0.03 m, its 0.03 m deflection is on the limit,
    not above it (with the shortest span, 0.025 m, it was above); node 1 in span 1: 0.025 m."""
    df = _hand()
    df["location_span"] = df["location"].map({"node 1": 1, "node 2": 2})
    p = assess_sweep(df, criteria=["aashto"]).probabilities.set_index(["group", "location", "criterion"])
    assert p.loc[("A", "node 2", "aashto_lrfd_L_800"), "exceedances"] == 0
    assert p.loc[("A", "node 1", "aashto_lrfd_L_800"), "exceedances"] == 0  # 0.02 < 0.025
    assert p.loc[("A", "node 2", "aashto_lrfd_L_1000"), "exceedances"] == 2  # 0.03 > 0.024
    assert "the span each location is in" in p.loc[("A", "node 2", "aashto_lrfd_L_800"), "note"]
