"""Tests of bridgevib.comfort: Table 1.1 bands, limits, criteria, ISO 2631-1 Wk."""

try:  # the package may not be installed in the venv: fall back to the source tree
    import bridgevib  # noqa: F401
except ModuleNotFoundError:  # pragma: no cover
    import sys as _sys
    from pathlib import Path as _Path

    _sys.path.insert(0, str(_Path(__file__).resolve().parents[1]))

import math

import numpy as np
import pytest

from bridgevib import comfort as cf
from bridgevib.errors import InputError
from bridgevib.units import IN

TEST_CURVES = {
    u: [(fr, k * fr**-1.3) for fr in (1.0, 2.0, 4.0, 10.0)]
    for u, k in (("none", 150.0), ("occasional", 75.0), ("frequent", 37.5))
}


# ----------------------------------------------------------------- Table 1.1
def test_table_read_from_package_csv():
    rows = cf.wright_walker_table()
    assert len(rows) == 11
    assert rows[0]["human_response"] == "Imperceptible"
    assert rows[0]["transient_in_s2"] is None and rows[-1]["sustained_in_s2"] is None
    assert [r["transient_in_s2"] for r in rows[1:10]] == [5, 10, 20, 50, 100, 200, 500, 1000, 2000]
    assert [r["sustained_in_s2"] for r in rows[1:10]] == [0.5, 1, 2, 5, 10, 20, 50, 100, 200]
    # row 9's OCR word "rew" is printed "few"
    assert [r["human_response"] for r in rows[7:9]] == ["Intolerable to few", "Intolerable to few"]


def test_every_band_has_a_name_of_its_own_in_both_columns():
    for column in cf.WRIGHT_WALKER_COLUMNS:
        labels = [lab for lab, _, _ in cf.wright_walker_edges(column)]
        assert len(set(labels)) == len(labels)
        assert not any("rew" in lab for lab in labels)
    assert cf.wright_walker_band(150.0, "sustained") == "Intolerable to few (100-200 in/s^2)"


def test_limit_constants():
    assert cf.COMFORT_LIMIT_IN_S2 == 100.0
    assert pytest.approx(2.54, rel=1e-12) == cf.COMFORT_LIMIT_M_S2


@pytest.mark.parametrize(
    "value, band",
    [
        (0.0, "Imperceptible"),
        (4.999, "Imperceptible"),
        (5.0, "Perceptible to few"),  # edge -> higher band
        (9.999, "Perceptible to few"),
        (10.0, "Perceptible to some"),
        (20.0, "Perceptible"),
        (49.99, "Perceptible"),
        (50.0, "Unpleasant to few"),
        (99.99, "Unpleasant to few"),
        (100.0, "Unpleasant to some"),
        (199.9, "Unpleasant to some"),
        (200.0, "Unpleasant"),
        (500.0, "Intolerable to few"),
        (1000.0, "Intolerable to few (1000-2000 in/s^2)"),
        (1999.0, "Intolerable to few (1000-2000 in/s^2)"),
        (2000.0, "Intolerable to some"),
        (1e6, "Intolerable to some"),
    ],
)
def test_transient_bands_and_edges(value, band):
    assert cf.wright_walker_band(value) == band
    assert cf.wright_walker_band(-value) == band  # signed peak: magnitude


@pytest.mark.parametrize(
    "value, band",
    [
        (0.4999, "Imperceptible"),
        (0.5, "Perceptible to few"),
        (1.0, "Perceptible to some"),
        (9.99, "Unpleasant to few"),
        (10.0, "Unpleasant to some"),
        (200.0, "Intolerable to some"),
    ],
)
def test_sustained_bands_and_edges(value, band):
    assert cf.wright_walker_band(value, column="sustained") == band


def test_bands_in_si_units_keep_edges():
    # 5 in/s^2 and 100 in/s^2 converted to m/s^2 stay on their edge
    assert cf.wright_walker_band(5 * IN, units="m_s2") == "Perceptible to few"
    assert cf.wright_walker_band(0.127, units="m_s2") == "Perceptible to few"
    assert cf.wright_walker_band(cf.COMFORT_LIMIT_M_S2, units="m_s2") == "Unpleasant to some"
    assert cf.wright_walker_band(0.126, units="m_s2") == "Imperceptible"
    # 1 g = 386.09 in/s^2
    assert cf.wright_walker_band(1.0, units="g") == "Unpleasant"


def test_vectorised_bands():
    out = cf.wright_walker_bands(np.array([[-4.0, 5.0], [150.0, -2500.0]]))
    assert out.shape == (2, 2)
    assert out.tolist() == [["Imperceptible", "Perceptible to few"], ["Unpleasant to some", "Intolerable to some"]]
    edges = cf.wright_walker_edges("transient", "m_s2")
    assert edges[1] == ("Perceptible to few", pytest.approx(0.127), pytest.approx(0.254))


def test_exceeds_comfort_limit():
    assert cf.exceeds_comfort_limit(cf.COMFORT_LIMIT_M_S2) is False  # equal: not exceeding
    assert cf.exceeds_comfort_limit(2.5401) is True
    assert cf.exceeds_comfort_limit(-2.5401) is True
    assert cf.exceeds_comfort_limit(2.539) is False
    np.testing.assert_array_equal(cf.exceeds_comfort_limit([1.0, 1.28, -1.3], limit_in_s2=50.0), [False, True, True])


@pytest.mark.parametrize(
    "call",
    [
        lambda: cf.exceeds_comfort_limit(1.0, limit_in_s2=-100.0),
        lambda: cf.exceeds_comfort_limit(1.0, limit_in_s2=0.0),
        lambda: cf.wright_walker_band(1.0, column="peak"),
        lambda: cf.wright_walker_band(1.0, units="furlong_s2"),
        lambda: cf.wright_walker_band(float("nan")),
        lambda: cf.wright_walker_band([1.0, 2.0]),
        lambda: cf.get_criterion("comfy"),
        lambda: cf.assess("aramraks_1975", peak_acceleration_m_s2=1.0, limit_in_s2=-1.0),
        lambda: cf.wk_filter(np.ones(10), fs_hz=0.0),
        lambda: cf.wk_filter(np.ones(10), fs_hz=-100.0),
        lambda: cf.wk_filter(np.array([]), fs_hz=500.0),
        lambda: cf.iso2631_evaluate([], fs_hz=500.0),
        lambda: cf.running_rms(np.ones(5), fs_hz=0.0),
        lambda: cf.vdv([], fs_hz=100.0),
        lambda: cf.wk_sos(150.0, band_limit=True),
        lambda: cf.wk_sos(20.0),
        lambda: cf.ohbdc_deflection_limit_mm(0.5, curves=TEST_CURVES),
        lambda: cf.ohbdc_deflection_limit_mm(2.0, "sometimes", curves=TEST_CURVES),
        lambda: cf.ohbdc_deflection_limit_mm(2.0),  # the curves are not shipped
        lambda: cf.ohbdc_deflection_limit_mm(2.0, curves={"none": [(2.0, 10.0), (1.0, 20.0)]}),
        lambda: cf.aashto_deflection_limit(-30.0),
        lambda: cf.en1990_footbridge_limit(0.0),
        lambda: cf.wk_magnitude(-1.0),
    ],
)
def test_bad_input_raises_input_error(call):
    with pytest.raises(InputError):
        call()


def test_error_message_names_argument():
    with pytest.raises(InputError, match=r"The 'limit_in_s2' parameter must be > 0; got -3.0."):
        cf.exceeds_comfort_limit(1.0, limit_in_s2=-3.0)
    with pytest.raises(InputError, match="'column'"):
        cf.wright_walker_bands([1.0], column="median")


# ----------------------------------------------------------------- registry
def test_registry_fields():
    assert cf.DEFAULT_CRITERION in cf.CRITERIA
    for name, c in cf.CRITERIA.items():
        assert c.name == name and c.source and c.applies_to
        assert set(c.applies_to) <= set(cf.USERS)
    assert "footbridge users" in cf.get_criterion("en1990_a2").applies_to
    assert "people in halted vehicles" in cf.get_criterion("aramraks_1975").applies_to


def test_default_assessment():
    a = cf.assess(peak_acceleration_m_s2=-2.6)
    assert a.criterion == "aramraks_1975" and a.passed is False
    assert a.limit == pytest.approx(2.54) and a.label == "Unpleasant to some"
    assert a.details["peak_in_s2"] == pytest.approx(102.362, rel=1e-4)
    b = cf.assess("aramraks_1975", peak_acceleration_m_s2=1.0, column="sustained")
    assert b.passed is True and b.label == "Unpleasant"  # 39.4 in/s^2: sustained [20, 50)


def test_simple_limits():
    assert cf.aashto_deflection_limit(24.0) == pytest.approx(0.03)
    assert cf.aashto_deflection_limit(24.0, pedestrian_use=True) == pytest.approx(0.024)
    a = cf.assess("aashto_lrfd", deflection_m=0.025, span_m=24.0, pedestrian_use=True)
    assert a.passed is False and a.label == "L/1000"
    assert cf.en1990_footbridge_limit(3.0) == (0.7, True)
    assert cf.en1990_footbridge_limit(5.0) == (0.7, False)
    assert cf.assess("en1990_a2", peak_acceleration_m_s2=0.8, frequency_hz=2.0).passed is False
    e = cf.assess("en1990_a2", peak_acceleration_m_s2=0.8, frequency_hz=6.0)
    assert e.passed is True and e.applicable is False
    lim, app = cf.bs5400_limit(4.0)
    assert lim == pytest.approx(1.0) and app
    assert cf.assess("bs5400", peak_acceleration_m_s2=0.99, frequency_hz=4.0).passed is True
    assert cf.assess("bs5400", peak_acceleration_m_s2=1.01, frequency_hz=4.0).passed is False


def test_hivoss_classes_edges():
    assert cf.hivoss_classes([0.0, 0.4999, 0.5, 0.999, 1.0, 2.4999, 2.5, 9.0]).tolist() == [
        "CL1",
        "CL1",
        "CL2",
        "CL2",
        "CL3",
        "CL3",
        "CL4",
        "CL4",
    ]
    assert cf.assess("hivoss", peak_acceleration_m_s2=0.9).passed is True
    assert cf.assess("hivoss", peak_acceleration_m_s2=1.0).passed is False
    assert cf.assess("hivoss", peak_acceleration_m_s2=1.0, required_class="CL3").passed is True


def test_ohbdc_interpolates_user_curves_loglog():
    # TEST_CURVES are test data (power laws), not the standard's curves, which are not shipped
    f = np.array([1.0, 2.0, 3.0, 5.0, 10.0])
    none = cf.ohbdc_deflection_limit_mm(f, "none", TEST_CURVES)
    np.testing.assert_allclose(none, 150.0 * f**-1.3, rtol=1e-12)  # exact for a power law
    (f1, d1), (f2, d2) = TEST_CURVES["none"][1:3]
    fm = math.sqrt(f1 * f2)
    assert cf.ohbdc_deflection_limit_mm(fm, "none", TEST_CURVES) == pytest.approx(math.sqrt(d1 * d2), rel=1e-12)
    a = cf.assess("ohbdc", static_deflection_m=0.040, frequency_hz=2.0, pedestrian_use="frequent", curves=TEST_CURVES)
    assert a.passed is False and a.unit == "mm" and a.limit == pytest.approx(37.5 * 2.0**-1.3)


# ----------------------------------------------------------------- ISO 2631-1 Wk
def test_wk_analogue_matches_iso_table():
    """|Wk| of the analogue formula against ISO 2631-1 Table 3 (x1000), 0.1..400 Hz.

    The table prints 3-4 significant figures; all cells agree within one unit of the
    last printed digit (1.25 Hz and 16 Hz are 0.55 / 0.70 units off; the rest are
    within rounding).
    """
    for f, tab in cf.WK_TABLE:
        unit = 1.0 if tab >= 100 else (0.1 if tab >= 10 else 0.01)
        assert abs(1000 * cf.wk_magnitude(f) - tab) <= unit, f
    # spot values
    assert cf.wk_magnitude(1.0) == pytest.approx(0.482, abs=5e-4)
    assert cf.wk_magnitude(6.3) == pytest.approx(1.054, abs=5e-4)
    assert cf.wk_magnitude(0.5) == pytest.approx(0.418, abs=5e-4)


def _measured_gain(f, fs, seconds):
    n = int(seconds * fs)
    t = np.arange(n) / fs
    y = cf.wk_filter(np.sin(2 * np.pi * f * t), fs)
    sl = slice(n // 2, n)  # steady state
    M = np.column_stack([np.sin(2 * np.pi * f * t[sl]), np.cos(2 * np.pi * f * t[sl])])
    c = np.linalg.lstsq(M, y[sl], rcond=None)[0]
    return math.hypot(*c)


@pytest.mark.parametrize("f", [0.5, 1.0, 2.0, 4.0, 6.3, 12.5, 31.5])
def test_digital_wk_gain_matches_analogue(f):
    g = _measured_gain(f, fs=1000.0, seconds=30.0)
    assert g == pytest.approx(cf.wk_magnitude(f), rel=0.02)


def test_digital_wk_without_band_limit_at_low_fs():
    # fs = 128 Hz (a coarse simulation record): the 100 Hz low-pass is dropped
    assert cf.wk_sos(128.0).shape == (3, 6)
    assert cf.wk_sos(1000.0).shape == (4, 6)
    g = _measured_gain(5.0, fs=128.0, seconds=30.0)
    # analogue without Hl at 5 Hz is Wk / Hl(5 Hz); Hl(5 Hz) = 1 - 3e-6
    assert g == pytest.approx(cf.wk_magnitude(5.0), rel=0.02)


def test_sos_filter_matches_slow_reference():
    rng = np.random.default_rng(3)
    x = rng.standard_normal(300)
    sos = cf.wk_sos(400.0)
    y = x.copy()
    for b0, b1, b2, _, a1, a2 in sos:  # direct form I, obvious
        out = np.zeros_like(y)
        for i in range(y.size):
            out[i] = (
                b0 * y[i]
                + (b1 * y[i - 1] if i >= 1 else 0)
                + (b2 * y[i - 2] if i >= 2 else 0)
                - (a1 * out[i - 1] if i >= 1 else 0)
                - (a2 * out[i - 2] if i >= 2 else 0)
            )
        y = out
    np.testing.assert_allclose(cf.sos_filter(sos, x), y, rtol=1e-10, atol=1e-12)


def test_running_rms_mtvv_vdv_on_sine():
    fs, A, f, T = 200.0, 0.8, 5.0, 10.0
    t = np.arange(int(T * fs)) / fs
    a = A * np.sin(2 * np.pi * f * t)
    r = cf.running_rms(a, fs, tau_s=1.0)
    assert r[-1] == pytest.approx(A / math.sqrt(2), rel=1e-3)
    assert r[int(0.5 * fs) - 1] == pytest.approx(A / math.sqrt(2) * math.sqrt(0.5), rel=1e-2)
    assert cf.mtvv(a, fs) == pytest.approx(A / math.sqrt(2), rel=1e-3)
    # VDV of a sine: (3 A^4 T / 8)^(1/4)
    assert cf.vdv(a, fs) == pytest.approx((3 * A**4 * T / 8) ** 0.25, rel=1e-3)
    # exponential averaging settles to the same mean square
    assert cf.running_rms(a, fs, 1.0, "exponential")[-1] == pytest.approx(A / math.sqrt(2), rel=0.02)


def test_mtvv_of_short_burst():
    fs = 100.0
    a = np.zeros(1000)
    a[500:550] = 1.0  # 0.5 s of 1 m/s^2 within a 1 s window
    assert cf.mtvv(a, fs) == pytest.approx(math.sqrt(0.5), rel=1e-12)
    assert cf.vdv(a, fs) == pytest.approx(0.5**0.25, rel=1e-12)


def test_iso2631_evaluate_and_assess():
    fs, f, A = 500.0, 6.3, 1.0
    t = np.arange(int(20 * fs)) / fs
    ev = cf.iso2631_evaluate(A * np.sin(2 * np.pi * f * t), fs)
    expected = A * cf.wk_magnitude(f) / math.sqrt(2)
    assert ev["a_w_m_s2"] == pytest.approx(expected, rel=0.01)
    # MTVV includes the onset transient of the 0.4 Hz high-pass: slightly above a_w
    assert expected * 0.99 <= ev["mtvv_m_s2"] <= expected * 1.03
    assert ev["basic_method_sufficient"] is True
    assert ev["reactions"] == ("fairly uncomfortable",)
    a = cf.assess("iso2631", acceleration_m_s2=0.3 * np.sin(2 * np.pi * f * t), fs_hz=fs)
    assert a.passed is True and a.label == "not uncomfortable"
    assert cf.iso2631_comfort_reactions(0.55) == ("a little uncomfortable", "fairly uncomfortable")


# ----------------------------------------------------------------- Result helpers
def _result():
    from bridgevib.results import Result

    fs = 400.0
    t = np.arange(int(3 * fs)) / fs
    a = np.column_stack([2.0 * np.sin(2 * np.pi * 4.0 * t), -3.0 * np.sin(np.pi * t / 3.0)])
    return Result(engine="plate", time_s=t, x_over_Lb=t / 3.0, histories={"acceleration": (("beam 1", "beam 2"), a)})


def test_peak_comfort_table():
    df = cf.peak_comfort_table(_result())
    assert df["location"].tolist() == ["beam 1", "beam 2"]
    assert df["acceleration_in_s2"].iloc[1] == pytest.approx(-3.0 / IN, rel=1e-4)
    assert df["band"].tolist() == ["Unpleasant to few", "Unpleasant to some"]  # 78.7, 118.1 in/s^2
    assert df["exceeds_limit"].tolist() == [False, True]
    assert df["front_axle_x_over_Lb_at_peak"].iloc[1] == pytest.approx(0.5, abs=1e-3)
    with pytest.raises(InputError, match="'limit_in_s2'"):
        cf.peak_comfort_table(_result(), limit_in_s2=0)


def test_peak_comfort_table_of_a_failed_crossing_says_not_known():
    from bridgevib.results import Result

    r = _result()
    nan = np.full_like(r.histories["acceleration"][1], np.nan)
    failed = Result(
        engine="plate",
        time_s=r.time_s,
        x_over_Lb=r.time_s / 3.0,
        histories={"acceleration": (("beam 1", "beam 2"), nan)},
        status=1,
        message="did not converge",
    )
    df = cf.peak_comfort_table(failed)
    assert df["acceleration_in_s2"].isna().all()
    assert df["exceeds_limit"].isna().all() and df["band"].isna().all()  # not "False": not known
    # a failed result whose values are finite (up to the failure) gets no verdict either
    half = r.histories["acceleration"][1].copy()
    part = Result(
        engine="plate",
        time_s=r.time_s,
        x_over_Lb=r.time_s / 3.0,
        histories={"acceleration": (("beam 1", "beam 2"), half)},
        status=1,
        message="did not converge",
    )
    assert cf.peak_comfort_table(part)["exceeds_limit"].isna().all()


def test_iso2631_from_result():
    ev = cf.iso2631_from_result(_result(), "beam 1")
    assert ev["band_limited"] is True  # fs = 400 Hz
    assert ev["a_w_m_s2"] == pytest.approx(2.0 * cf.wk_magnitude(4.0) / math.sqrt(2), rel=0.03)
    with pytest.raises(InputError, match="'location'"):
        cf.iso2631_from_result(_result(), "beam 7")


def _comfort_metrics_location_by_location(a, dt, tau=1.0):
    """The slow reference: each location through the public functions, one after another."""
    from bridgevib.comfort import COMFORT_METRICS, mtvv, sos_filter, vdv, wk_sos
    from bridgevib.results import signed_peaks

    fs = 1.0 / dt
    sos = wk_sos(fs)
    cols = a.reshape(a.shape[0], -1)
    out = {k: np.empty(cols.shape[1]) for k in COMFORT_METRICS}
    out["acceleration_m_s2"] = signed_peaks(cols)[0]
    out["acceleration_rms_m_s2"] = np.sqrt(np.mean(cols * cols, axis=0))
    for j in range(cols.shape[1]):
        aw = sos_filter(sos, cols[:, j])
        out["acceleration_wk_rms_m_s2"][j] = np.sqrt(np.mean(aw * aw))
        out["acceleration_mtvv_m_s2"][j] = mtvv(aw, fs, tau)
        out["acceleration_vdv_m_s1_75"][j] = vdv(aw, fs)
    return out


@pytest.mark.parametrize(
    "shape, dt, tau", [((2001, 9), 0.0015, 1.0), ((5000, 3), 0.001, 0.5), ((37, 1), 0.004, 1.0), ((2001,), 0.0015, 2.0)]
)
def test_comfort_metrics_equal_the_functions_location_by_location(shape, dt, tau):
    from bridgevib.comfort import comfort_metrics

    rng = np.random.default_rng(len(shape) + shape[0])
    a = rng.standard_normal(shape) * 0.3 + np.sin(np.arange(shape[0]) * dt * 2 * np.pi * 3.0).reshape(
        -1, *([1] * (len(shape) - 1))
    )
    got = comfort_metrics(a, dt, tau)
    want = _comfort_metrics_location_by_location(a, dt, tau)
    for k, w in want.items():
        g = np.atleast_1d(got[k])
        if k == "acceleration_vdv_m_s1_75":  # a^4 as (a^2)^2 there: to rounding
            np.testing.assert_allclose(g, w, rtol=1e-12, atol=0)
        else:  # the same operations: bit for bit
            np.testing.assert_array_equal(g, w)


@pytest.mark.parametrize("n", [1, 7, 8, 9, 127, 128, 129, 136, 257, 1000, 2001, 4097])
def test_the_compiled_pairwise_sums_are_numpys_bit_for_bit(n):
    """The sums of x^2 and x^4 inside the one-pass comfort kernel follow NumPy's pairwise
    order (blocks of 128 in eight running sums, halves above), so that the Wk r.m.s. and
    VDV of comfort_metrics are np.mean's and np.sum's to the last bit."""
    from bridgevib.comfort import _LANES, _pairwise_lanes

    depth = 4 * (int(np.log2(n)) + 2)
    stack = (np.empty(depth, dtype=np.int64), np.empty(depth, dtype=np.int64), np.empty(depth, dtype=bool))
    for nl in (1, 3):  # one lane (a single location's record), and lanes side by side
        rng = np.random.default_rng(n + nl)
        x = rng.standard_normal((n, nl)) * 10.0 ** rng.uniform(-3, 3, (n, nl))
        vals = np.empty((depth, 2, _LANES))
        _pairwise_lanes(x, n, nl, np.empty(16 * _LANES), *stack, vals)
        for j in range(nl):
            sq = x[:, j] * x[:, j]
            assert vals[0, 0, j] == np.sum(sq) and vals[0, 1, j] == np.sum(sq * sq)


def _kernel_metrics(sos, a, n_avg, fs):
    from bridgevib.comfort import COMFORT_METRICS, _comfort_metrics_kernel

    out = np.empty((len(COMFORT_METRICS), a.shape[1]))
    _comfort_metrics_kernel(sos, np.ascontiguousarray(a), n_avg, fs, out)
    return dict(zip(COMFORT_METRICS, out, strict=True))


@pytest.mark.parametrize("m", [2, 3, 4, 5, 15, 16, 17, 31, 32, 33])
@pytest.mark.parametrize(
    "n, fs, n_avg", [(2001, 1 / 0.0015, 667), (301, 128.0, 128), (7, 400.0, 400), (130, 1000.0, 3)]
)
def test_the_block_kernel_gives_each_location_what_a_call_of_its_own_gives(m, n, fs, n_avg):
    """The compiled pass runs the locations in blocks side by side (vector lanes, a last
    block of a few): every location's numbers are those of a call with that location alone,
    bit for bit, at location counts around the block's and the vectors' widths, with three
    sections (128 Hz) and four, records shorter and longer than the window.  And they are
    the slow functions' (the filter, np.mean of the squares, the running mean square, the
    signed peak; the r.m.s. of several locations from NumPy's mean over the first axis); VDV
    to rounding (a^4 as (a^2)^2)."""
    from bridgevib.results import signed_peaks

    sos = cf.wk_sos(fs)
    assert sos.shape[0] == (3 if fs <= 200 else 4)
    rng = np.random.default_rng(m * 1000 + n)
    a = rng.standard_normal((n, m)) * 10.0 ** rng.uniform(-2, 1, m)
    a[:, m // 2] = np.round(a[:, m // 2], 1)  # ties of the peak
    got = _kernel_metrics(sos, a, n_avg, fs)
    for j in range(m):
        alone = _kernel_metrics(sos, a[:, j : j + 1], n_avg, fs)
        for k in (
            "acceleration_m_s2",
            "acceleration_wk_rms_m_s2",
            "acceleration_mtvv_m_s2",
            "acceleration_vdv_m_s1_75",
        ):
            assert got[k][j] == alone[k][0], (k, j)
        aw = cf.sos_filter(sos, a[:, j])
        assert got["acceleration_wk_rms_m_s2"][j] == np.sqrt(np.mean(aw * aw))
        assert got["acceleration_mtvv_m_s2"][j] == cf.mtvv(aw, fs, n_avg / fs)
        assert got["acceleration_vdv_m_s1_75"][j] == pytest.approx(cf.vdv(aw, fs), rel=1e-14, abs=0)
        assert alone["acceleration_rms_m_s2"][0] == np.sqrt(np.mean(a[:, j] * a[:, j]))  # one location: pairwise
    np.testing.assert_array_equal(got["acceleration_m_s2"], signed_peaks(a)[0])
    np.testing.assert_array_equal(got["acceleration_rms_m_s2"], np.sqrt(np.mean(a * a, axis=0)))
