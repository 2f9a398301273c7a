"""The shared result model."""
import numpy as np
import pytest

from bridgevib.results import Result, signed_peak, signed_peaks


def test_signed_peaks_match_the_scalar_definition():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(50, 7))
    v[:, 3] = np.nan
    v[10:, 5] = np.nan
    pk, idx = signed_peaks(v)
    for j in range(7):
        p, i = signed_peak(v[:, j])
        assert (np.isnan(p) and np.isnan(pk[j])) or p == pk[j]
        assert i == idx[j]
    assert np.isnan(pk[3]) and idx[3] == -1


def test_signed_peaks_ties_zeros_infinities_and_no_rows():
    v = np.array([[0.0, 2.0, 1.0, np.nan],
                  [0.0, -2.0, -np.inf, 3.0],
                  [0.0, 1.0, 5.0, np.nan]])
    pk, idx = signed_peaks(v)
    ref = [signed_peak(v[:, j]) for j in range(4)]
    assert pk.tolist() == [r[0] for r in ref] == [0.0, 2.0, -np.inf, 3.0]
    assert idx.tolist() == [r[1] for r in ref] == [0, 0, 1, 1]
    pk, idx = signed_peaks(np.zeros((0, 2)))
    assert np.isnan(pk).all() and idx.tolist() == [-1, -1]


def test_peaks_table_units_and_increments():
    t = np.linspace(0, 1, 5)
    r = Result("continuous", t, t, {
        "acceleration": (("node 1",), np.array([[0.0], [0.3], [-0.5], [0.1], [0.0]])),
        "deflection": (("node 1",), np.array([[0.0], [0.01], [0.02], [0.01], [0.0]])),
        "static_deflection": (("node 1",), np.array([[0.0], [0.01], [0.016], [0.01], [0.0]])),
    })
    p = r.peaks("si").set_index("location").loc["node 1"]
    assert p["acceleration_m_s2"] == -0.5 and p["acceleration_x_over_Lb"] == 0.5
    assert p["deflection_dynamic_increment"] == pytest.approx(0.02 / 0.016 - 1)
    us = r.peaks("us").set_index("location").loc["node 1"]
    assert us["acceleration_in_s2"] == pytest.approx(-0.5 / 0.0254)
    assert us["deflection_in"] == pytest.approx(0.02 / 0.0254)
    h = r.history_frame("us")
    assert set(h.columns) == {"step", "time_s", "x_over_Lb", "location", "acceleration_in_s2", "deflection_in",
                              "static_deflection_in"}


@pytest.mark.parametrize("engine", ["continuous", "plate"])
def test_peak_columns_are_the_peaks_table(engine):
    """The sweeps write peak_columns(); it must hold the numbers of peaks()."""
    import pandas as pd
    from bridgevib.casefile import build_case
    d = ({"engine": "continuous", "bridge": {"preset": "two-span 60-60"}, "vehicle": {"preset": "HS20-44"},
          "surface": {"type": "half_sine", "waves_per_span": 3, "amplitude_in": 0.5}} if engine == "continuous" else
         {"engine": "plate", "bridge": {"preset": "five-girder-60ft", "girder": "36WF230"},
          "vehicle": {"preset": "HS20-44", "wheel_positions_ft": [0.0, 6.0], "speed_mph": 60.0},
          "solver": {"n_steps": 400, "m0": 15, "n0": 8, "n1": 6, "n2": 6}})
    r = build_case(d).run()
    for units in ("si", "us"):
        ref = r.peaks(units).set_index("location")
        locs, cols = r.peak_columns(units)
        got = pd.DataFrame(cols, index=locs)
        assert list(got.index) == list(ref.index) and set(got.columns) == set(ref.columns)
        pd.testing.assert_frame_equal(got[ref.columns], ref, check_names=False, rtol=0, atol=0)
