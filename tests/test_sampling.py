"""sweeps.sampling: the [random] table, its distributions, its draws.

Each sampler against its definition (Kolmogorov-Smirnov for the continuous distributions,
chi-square for the discrete ones, the stratification of LHS and Sobol' blocks), the
determinism and extension of the draws, common random numbers, adaptive rounds, and the
refusal of bad input before anything is drawn.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from bridgevib.errors import Interval
from sweeps import GridError
from sweeps.sampling import (
    METHODS,
    draw,
    next_total,
    parse_random,
    sample,
    uniforms,
)

N = 4096  # four blocks of the default size


def _spec(axes: dict, method="random", seed=7, samples=N, ranges=None, **settings):
    return parse_random({"samples": samples, "seed": seed, "method": method, **settings, **axes}, ranges)


# --------------------------------------------------------------------------- continuous: KS
def _lognorm(mean, std):
    s2 = math.log1p((std / mean) ** 2)
    return math.sqrt(s2), math.log(mean) - s2 / 2


CONTINUOUS = [
    ({"distribution": "uniform", "low": 2.0, "high": 5.0}, stats.uniform(2.0, 3.0)),
    ({"distribution": "normal", "mean": 60.0, "std": 5.0}, stats.norm(60.0, 5.0)),
    (
        {"distribution": "normal", "mean": 60.0, "std": 5.0, "low": 50.0, "high": 75.0},
        stats.truncnorm(-2.0, 3.0, loc=60.0, scale=5.0),
    ),
    (  # a truncation in the upper tail (the reflected branch)
        {"distribution": "normal", "mean": 0.0, "std": 1.0, "low": 3.0},
        stats.truncnorm(3.0, np.inf),
    ),
    (
        {"distribution": "lognormal", "mean": 55.0, "std": 15.0},
        stats.lognorm(_lognorm(55, 15)[0], scale=math.exp(_lognorm(55, 15)[1])),
    ),
    (
        {"distribution": "lognormal", "mean": 55.0, "std": 15.0, "low": 30.0, "high": 90.0},
        stats.truncate(stats.Normal(mu=_lognorm(55, 15)[1], sigma=_lognorm(55, 15)[0]), np.log(30), np.log(90))
        if hasattr(stats, "truncate")
        else None,
    ),
    (
        {"distribution": "empirical", "edges": [0.0, 10.0, 20.0, 40.0], "probabilities": [0.2, 0.5, 0.3]},
        None,  # piecewise-linear CDF, below
    ),
]


def _hist_cdf(x):
    return np.interp(x, [0.0, 10.0, 20.0, 40.0], [0.0, 0.2, 0.7, 1.0])


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("k", range(len(CONTINUOUS)))
def test_continuous_samplers_pass_kolmogorov_smirnov(method, k):
    spec_d, ref = CONTINUOUS[k]
    x = draw(_spec({"x": spec_d}, method), 0, N)["x"]
    assert x.dtype == float and x.shape == (N,)
    if spec_d["distribution"] == "empirical":
        cdf = _hist_cdf
    elif spec_d["distribution"] == "lognormal" and "low" in spec_d:
        if ref is None:  # pragma: no cover - old scipy
            pytest.skip("scipy.stats.truncate not available")
        x = np.log(x)
        cdf = ref.cdf
    else:
        cdf = ref.cdf
    assert stats.kstest(x, cdf).pvalue > 0.01
    # the test has power: the same sample is rejected against a shifted distribution
    shift = 0.1 * (np.max(x) - np.min(x))
    assert stats.kstest(x + shift, cdf).pvalue < 1e-6
    if "low" in spec_d:
        lo = math.log(spec_d["low"]) if spec_d["distribution"] == "lognormal" else spec_d["low"]
        assert x.min() >= lo
    if "high" in spec_d:
        hi = math.log(spec_d["high"]) if spec_d["distribution"] == "lognormal" else spec_d["high"]
        assert x.max() <= hi


def test_lognormal_has_the_variables_mean_and_std():
    x = draw(_spec({"w": {"distribution": "lognormal", "mean": 55.0, "std": 15.0}}, "sobol"), 0, 2**16)["w"]
    assert x.mean() == pytest.approx(55.0, rel=2e-3)
    assert x.std() == pytest.approx(15.0, rel=1e-2)
    assert x.min() > 0


PPF_CASES = [  # (Normal or LogNormal keys, scipy's frozen distribution): both branches of each
    (("normal", 0.0, 1.0, 3.0, None), stats.truncnorm(3.0, np.inf)),  # upper tail: the reflected branch
    (("normal", 0.0, 1.0, 1.5, 4.0), stats.truncnorm(1.5, 4.0)),
    (("normal", 60.0, 5.0, 45.0, 75.0), stats.truncnorm(-3.0, 3.0, loc=60.0, scale=5.0)),
    (("normal", 0.0, 1.0, None, -2.0), stats.truncnorm(-np.inf, -2.0)),  # lower tail
    (("normal", 10.0, 2.0, None, None), stats.norm(10.0, 2.0)),
]


def _truncated_lognormal(mean, std, low, high):
    sigma, mu = _lognorm(mean, std)
    a = -np.inf if low is None else (math.log(low) - mu) / sigma
    b = np.inf if high is None else (math.log(high) - mu) / sigma
    return stats.truncnorm(a, b, loc=mu, scale=sigma), mu, sigma


@pytest.mark.parametrize("k", range(len(PPF_CASES) + 2))
def test_ppf_is_increasing_and_equals_scipys_on_both_branches(k):
    from sweeps.sampling import LogNormal, Normal

    u = np.linspace(0.001, 0.999, 999)
    if k < len(PPF_CASES):
        (_, mean, std, low, high), ref = PPF_CASES[k]
        x = Normal("x", mean=mean, std=std, low=low, high=high).ppf(u)
        expected = ref.ppf(u)
    else:  # lognormal, truncated above the median of ln(x) (reflected) and below it
        low, high = (120.0, None) if k == len(PPF_CASES) else (None, 40.0)
        ln_ref, _, _ = _truncated_lognormal(55.0, 15.0, low, high)
        x = LogNormal("x", mean=55.0, std=15.0, low=low, high=high).ppf(u)
        expected = np.exp(ln_ref.ppf(u))
    assert np.all(np.diff(x) > 0), "the inverse CDF must increase with u"
    # the draws keep 12 significant digits (_round_sig), so agreement is to ~1e-11
    np.testing.assert_allclose(x, expected, rtol=1e-9)


# --------------------------------------------------------------------------- discrete: chi-square
DISCRETE = [
    (
        {"distribution": "choice", "values": ["A", "B", "C"], "weights": [0.3, 0.5, 0.2]},
        ["A", "B", "C"],
        [0.3, 0.5, 0.2],
    ),
    ({"distribution": "choice", "values": [1, 2, 5, 9]}, [1, 2, 5, 9], [0.25] * 4),
    ({"distribution": "choice", "values": ["x", "y"], "weights": [3, 1]}, ["x", "y"], [0.75, 0.25]),
    (
        {"distribution": "empirical", "values": [20.0, 40.0, 72.0], "probabilities": [0.25, 0.45, 0.3]},
        [20.0, 40.0, 72.0],
        [0.25, 0.45, 0.3],
    ),
    ({"distribution": "integers", "low": 3, "high": 9}, list(range(3, 10)), [1 / 7] * 7),
]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("k", range(len(DISCRETE)))
def test_discrete_samplers_pass_chi_square(method, k):
    spec_d, values, probs = DISCRETE[k]
    x = draw(_spec({"x": spec_d}, method), 0, N)["x"]
    counts = np.array([np.sum(x == v) for v in values])
    assert counts.sum() == N  # nothing outside the values
    expected = N * np.asarray(probs)
    assert stats.chisquare(counts, expected).pvalue > 0.01
    # power: a visibly different distribution is rejected
    wrong = np.roll(expected, 1)
    if not np.allclose(wrong, expected):
        assert stats.chisquare(counts, wrong).pvalue < 1e-6


def test_empirical_csv_histogram_and_values(tmp_path):
    (tmp_path / "w.csv").write_text(
        "# truck gross weights, a made-up histogram for the test\nlow,high,count\n10,30,20\n30,50,50\n50,80,30\n"
    )
    (tmp_path / "v.csv").write_text("value,probability\n1,0.2\n2,0.3\n3,0.5\n")
    t = {
        "samples": N,
        "seed": 3,
        "vehicle.weight_kips": {"distribution": "empirical", "file": "w.csv"},
        "vehicle.n": {"distribution": "empirical", "file": "v.csv"},
    }
    s = parse_random(t, file=tmp_path / "grid.toml")
    d = draw(s, 0, N)
    w = d["vehicle.weight_kips"]
    cdf = lambda x: np.interp(x, [10, 30, 50, 80], [0, 0.2, 0.7, 1.0])
    assert stats.kstest(w, cdf).pvalue > 0.01
    counts = [np.sum(d["vehicle.n"] == v) for v in (1, 2, 3)]
    assert stats.chisquare(counts, N * np.array([0.2, 0.3, 0.5])).pvalue > 0.01
    assert d["vehicle.n"].dtype == np.int64
    assert s.axis("vehicle.weight_kips").describe()["file_sha256"]


# --------------------------------------------------------------------------- stratification
def test_lhs_blocks_are_latin_hypercubes():
    s = _spec({f"x{i}": {"distribution": "uniform", "low": 0.0, "high": 1.0} for i in range(3)}, "lhs", block_size=256)
    u = uniforms(s, 0, 1024)
    for b in range(4):
        blk = u[256 * b : 256 * (b + 1)]
        for j in range(3):
            assert sorted(np.floor(blk[:, j] * 256).astype(int)) == list(range(256))
    # plain random draws are not stratified (the check can fail)
    r = uniforms(_spec({"x": {"distribution": "uniform", "low": 0.0, "high": 1.0}}), 0, 256)
    assert len(set(np.floor(r[:, 0] * 256).astype(int))) < 256


def test_sobol_blocks_are_balanced_nets():
    s = _spec(
        {f"x{i}": {"distribution": "uniform", "low": 0.0, "high": 1.0} for i in range(4)}, "sobol", block_size=512
    )
    u = uniforms(s, 0, 1024)
    m = 9
    for b in range(2):
        blk = u[512 * b : 512 * (b + 1)]
        for j in range(4):  # every 1-D stratum of width 2^-m holds one point
            assert sorted(np.floor(blk[:, j] * 2**m).astype(int)) == list(range(2**m))
        for p in range(m + 1):  # every elementary box of the first two dimensions holds one point
            cells = np.floor(blk[:, 0] * 2**p).astype(int) * 2 ** (m - p) + np.floor(blk[:, 1] * 2 ** (m - p)).astype(
                int
            )
            assert np.bincount(cells, minlength=2**m).tolist() == [1] * 2**m
    # two blocks are independent randomisations, not the same points
    assert not np.allclose(np.sort(u[:512, 0]), np.sort(u[512:, 0]))


def test_sobol_block_size_must_be_a_power_of_two():
    with pytest.raises(GridError, match="power of two"):
        _spec({"x": {"distribution": "uniform", "low": 0, "high": 1}}, "sobol", block_size=1000)


# --------------------------------------------------------------------------- determinism
AXES = {
    "vehicle.speed_mph": {"distribution": "normal", "mean": 60, "std": 5, "low": 40, "high": 75},
    "vehicle": {"weight_kip": {"distribution": "lognormal", "mean": 55, "std": 15}},  # TOML nested form
    "surface.road_class": {"distribution": "choice", "values": ["A", "B", "C"], "weights": [0.3, 0.5, 0.2]},
    "surface.seed": {"distribution": "integers", "low": 0, "high": 2147483647},
}


def _same(a, b):
    return all(np.array_equal(a[k], b[k]) for k in a) and a.keys() == b.keys()


@pytest.mark.parametrize("method", METHODS)
def test_same_seed_same_draws_other_seed_other_draws(method):
    a = draw(_spec(AXES, method, seed=11), 0, 1500)
    b = draw(_spec(AXES, method, seed=11), 0, 1500)
    c = draw(_spec(AXES, method, seed=12), 0, 1500)
    assert _same(a, b)
    for k in ("vehicle.speed_mph", "vehicle.weight_kip", "surface.seed"):
        assert not np.any(a[k] == c[k])
    assert np.mean(a["surface.road_class"] == c["surface.road_class"]) < 0.6


@pytest.mark.parametrize("method", METHODS)
def test_a_longer_run_extends_a_shorter_one(method):
    short = draw(_spec(AXES, method, samples=100), 0, 100)
    long = _spec(AXES, method, samples=5000)
    whole = draw(long, 0, 3000)
    pieces = [draw(long, a, b) for a, b in ((0, 100), (100, 1023), (1023, 1025), (1025, 3000))]
    for k in whole:
        assert np.array_equal(whole[k][:100], short[k])
        assert np.array_equal(np.concatenate([p[k] for p in pieces]), whole[k])
        assert whole[k][2999] == draw(long, 2999, 3000)[k][0]
    assert sample(long, 1500) == {k: v[1500].item() if hasattr(v[1500], "item") else v[1500] for k, v in whole.items()}


def test_far_samples_are_drawn_alone():
    s = _spec(AXES, "sobol")
    d = draw(s, 10**8 - 2, 10**8 + 1)  # needs only the two blocks around it
    assert all(v.shape == (3,) for v in d.values())
    assert np.array_equal(draw(s, 10**8, 10**8 + 1)["surface.seed"], d["surface.seed"][2:])
    assert uniforms(s, 5, 5).shape == (0, 4)


def test_common_random_numbers():
    crn = _spec(AXES, "lhs", common_random_numbers=True)
    a, b = draw(crn, 0, 300, point="bridge A"), draw(crn, 0, 300, point="bridge B")
    assert _same(a, b)
    assert _same(a, draw(crn, 0, 300))  # the same as a grid without other axes
    own = _spec(AXES, "lhs")
    a, b = draw(own, 0, 300, point="bridge A"), draw(own, 0, 300, point="bridge B")
    assert not np.any(a["vehicle.speed_mph"] == b["vehicle.speed_mph"])
    assert _same(a, draw(own, 0, 300, point="bridge A"))


def test_random_method_axes_have_their_own_streams():
    one = draw(_spec({"a": {"distribution": "uniform", "low": 0, "high": 1}}), 0, 500)
    two = draw(
        _spec(
            {
                "b": {"distribution": "normal", "mean": 0, "std": 1},
                "a": {"distribution": "uniform", "low": 0, "high": 1},
            }
        ),
        0,
        500,
    )
    assert np.array_equal(one["a"], two["a"])


def test_values_are_rounded_to_12_significant_digits_and_python_ready():
    s = _spec(AXES, "random")
    v = sample(s, 17)
    assert isinstance(v["vehicle.speed_mph"], float) and isinstance(v["surface.seed"], int)
    assert isinstance(v["surface.road_class"], str)
    x = v["vehicle.speed_mph"]
    assert float(f"{x:.12g}") == x
    assert 40 <= x <= 75


def test_describe_is_json_ready():
    import json

    d = _spec(AXES, "sobol").describe()
    assert json.loads(json.dumps(d))["axes"]["surface.road_class"]["weights"] == [0.3, 0.5, 0.2]
    assert d["method"] == "sobol" and "scipy" in d


# --------------------------------------------------------------------------- adaptive rounds
def test_next_total_extends_until_the_target():
    s = _spec(
        {"x": {"distribution": "uniform", "low": 0, "high": 1}}, samples=100, target_ci_halfwidth=0.05, max_samples=5000
    )
    step = next_total(s, 100, [(50, 100), (3, 100)])
    assert step.next_total == 400  # p = 0.5 needs ~385 (+5 %), at most 4x per round
    assert step.worst_halfwidth > 0.05
    assert next_total(s, 400, [(200, 400), (10, 400)]).next_total is None  # 0.049 <= 0.05
    capped = next_total(s, 4000, [(2000, 4000), (0, 4000)])
    assert capped.next_total is None or capped.next_total <= 5000
    assert next_total(s, 5000, [(2, 10)]).next_total is None  # max_samples reached
    lhs = _spec(
        {"x": {"distribution": "uniform", "low": 0, "high": 1}},
        "lhs",
        samples=1024,
        target_ci_halfwidth=0.01,
        max_samples=10**5,
    )
    t = next_total(lhs, 1024, [(512, 1024)]).next_total
    assert t % 1024 == 0 and 1024 < t <= 4096


def test_next_total_needs_an_adaptive_spec():
    from bridgevib.errors import InputError

    with pytest.raises(InputError, match="target_ci_halfwidth"):
        next_total(_spec(AXES), 10, [(1, 10)])


# --------------------------------------------------------------------------- bad input
SPEED = Interval(0.0, math.inf, lo_open=True)
RANGES = {
    "vehicle.speed_mph": SPEED,
    "surface.road_class": {"A", "B", "C", "D", "E"},
    "surface.seed": Interval(0, 2**31 - 1, integer=True),
}


def _base(**axes):
    return {"samples": 10, "seed": 1, **axes}


BAD = [
    (
        _base(**{"vehicle.speed_mph": {"distribution": "normal", "mean": 60, "std": 5}}),
        "vehicle.speed_mph",
        "truncate it, e.g. with low = 40",
    ),
    (_base(**{"vehicle.speed_mph": {"distribution": "normal", "mean": 60, "std": 0}}), "'std'", "> 0; got 0"),
    (
        _base(**{"vehicle.speed_mph": {"distribution": "normal", "mean": 60, "std": 5, "low": 70, "high": 50}}),
        "'high'",
        "> low",
    ),
    (
        _base(**{"vehicle.speed_mph": {"distribution": "normal", "mean": 60, "std": 1, "low": 80, "high": 90}}),
        "'low'",
        "probability",
    ),
    (_base(**{"vehicle.speed_mph": {"distribution": "gauss", "mean": 60}}), "'distribution'", "one of 'uniform'"),
    (
        _base(**{"vehicle.speed_mph": {"distribution": "uniform", "low": 0, "high": 50}}),
        "vehicle.speed_mph",
        "within (0, inf)",
    ),
    (_base(**{"vehicle.speed_mph": {"distribution": "uniform", "low": 40}}), "'high'", "given"),
    (
        _base(**{"vehicle.speed_mph": {"distribution": "uniform", "low": 40, "high": 50, "std": 1}}),
        "'std'",
        "parameter of 'uniform'",
    ),
    (_base(**{"vehicle.speed_mph": {"distribution": "lognormal", "mean": -3, "std": 1}}), "'mean'", "> 0"),
    (_base(**{"x": {"distribution": "choice", "values": [1, 2, 3], "weights": [1, 2]}}), "'weights'", "one per value"),
    (_base(**{"x": {"distribution": "choice", "values": [1, 2], "weights": [1, -2]}}), "'weights'", "non-negative"),
    (_base(**{"x": {"distribution": "choice", "values": [1, 2], "weights": [0, 0]}}), "'weights'", "not all zero"),
    (_base(**{"x": {"distribution": "choice", "values": []}}), "'values'", "non-empty"),
    (_base(**{"x": {"distribution": "choice", "values": [1, 1]}}), "'values'", "distinct"),
    (_base(**{"x": {"distribution": "integers", "low": 5, "high": 5}}), "'high'", "> low"),
    (_base(**{"x": {"distribution": "integers", "low": 0.5, "high": 5}}), "'low'", "an integer"),
    (
        _base(**{"x": {"distribution": "empirical", "values": [1, 2], "probabilities": [0.5, 0.6]}}),
        "'probabilities'",
        "summing to 1",
    ),
    (
        _base(**{"x": {"distribution": "empirical", "values": [1, 2], "probabilities": [0.5]}}),
        "'probabilities'",
        "one per value",
    ),
    (
        _base(**{"x": {"distribution": "empirical", "edges": [1, 2, 2], "probabilities": [0.5, 0.5]}}),
        "'edges'",
        "increasing",
    ),
    (_base(**{"x": {"distribution": "empirical", "values": [1, 2]}}), "'probabilities'", "given"),
    (_base(**{"x": {"distribution": "empirical", "file": "none.csv"}}), "'file'", "existing CSV"),
    (_base(**{"x": {"distrbution": "uniform", "low": 0, "high": 1}}), "'distrbution'", "a key of a distribution table"),
    (_base(**{"x": 3}), "'x'", "a random axis"),
    (_base(**{"surface.road_class": {"distribution": "choice", "values": ["A", "F"]}}), "surface.road_class", "['F']"),
    (
        _base(**{"surface.road_class": {"distribution": "uniform", "low": 0, "high": 1}}),
        "surface.road_class",
        "'choice'",
    ),
    (_base(**{"surface.seed": {"distribution": "uniform", "low": 0, "high": 10}}), "surface.seed", "integer-valued"),
    (_base(**{"surface.seed": {"distribution": "integers", "low": -1, "high": 10}}), "surface.seed", "within"),
    (_base(**{"vehicle.speed_mph": {"distribution": "choice", "values": [50, -5]}}), "vehicle.speed_mph", "[-5]"),
    ({"seed": 1, "x": {"distribution": "uniform", "low": 0, "high": 1}}, "'samples'", "given"),
    ({"samples": 0, "seed": 1}, "'samples'", ">= 1"),
    ({"samples": 5, "x": {"distribution": "uniform", "low": 0, "high": 1}}, "'seed'", "given"),
    ({"samples": 5, "seed": -1}, "'seed'", ">= 0"),
    (_base(method="mc", x={"distribution": "uniform", "low": 0, "high": 1}), "'method'", "'sobol'"),
    (_base(block_size=64, x={"distribution": "uniform", "low": 0, "high": 1}), "'block_size'", "method = 'random'"),
    (_base(target_ci_halfwidth=0.01, x={"distribution": "uniform", "low": 0, "high": 1}), "'max_samples'", "given"),
    (_base(max_samples=100, x={"distribution": "uniform", "low": 0, "high": 1}), "'max_samples'", "absent"),
    (
        _base(target_ci_halfwidth=0.01, max_samples=5, x={"distribution": "uniform", "low": 0, "high": 1}),
        "'max_samples'",
        ">= samples",
    ),
    (
        _base(target_ci_halfwidth=0.7, max_samples=50, x={"distribution": "uniform", "low": 0, "high": 1}),
        "'target_ci_halfwidth'",
        "(0, 0.5)",
    ),
    (
        _base(common_random_numbers="yes", x={"distribution": "uniform", "low": 0, "high": 1}),
        "'common_random_numbers'",
        "true or false",
    ),
    (_base(), "'random'", "at least one random axis"),
]


@pytest.mark.parametrize("k", range(len(BAD)))
def test_bad_input_is_refused_naming_key_value_and_what_is_allowed(k, tmp_path):
    table, key, allowed = BAD[k]
    with pytest.raises(GridError) as e:
        parse_random(table, RANGES, file=tmp_path / "bad.toml")
    msg = str(e.value)
    assert "bad.toml" in msg and key in msg and allowed in msg, msg


def test_unknown_path_is_refused_when_the_inputs_are_known():
    t = _base(**{"vehicle.sped_mph": {"distribution": "uniform", "low": 40, "high": 50}})
    parse_random(t, RANGES)  # unknown paths are not checked by default
    with pytest.raises(GridError, match="names an input"):
        parse_random(t, RANGES, require_known=True)


def test_range_ends():
    r = Interval(0.0, 1.0, lo_open=True)
    assert r.covers(0.0, 1.0, lo_closed=False) and not r.covers(0.0, 1.0)
    assert not r.covers(0.5, 1.5) and Interval().covers(-math.inf, math.inf, False, False)
    # one wording for every range: the schema's, the sampler's and check_range's
    assert (r.allowed, r.notation, SPEED.allowed, SPEED.notation) == ("in (0, 1]", "(0, 1]", "> 0", "(0, inf)")
    assert RANGES["surface.seed"].notation == "integers in [0, 2147483647]" and Interval().allowed == "a finite number"
    assert r.contains(1.0) and not r.contains(0.0) and not r.contains(math.nan)
    lognormal_speed = {"vehicle.speed_mph": {"distribution": "lognormal", "mean": 60, "std": 5}}
    parse_random(_base(**lognormal_speed), RANGES)  # (0, inf): never 0
    with pytest.raises(GridError):
        parse_random(_base(**lognormal_speed), {"vehicle.speed_mph": (1.0, None)})
