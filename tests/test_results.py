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
    v = np.array([[0.0, 2.0, 1.0, np.nan], [0.0, -2.0, -np.inf, 3.0], [0.0, 1.0, 5.0, np.nan]])
    pk, idx = signed_peaks(v)
    ref = [signed_peak(v[:, j]) for j in range(4)]
    assert pk.tolist() == [r[0] for r in ref] == [0.0, 2.0, -np.inf, 3.0]
    assert idx.tolist() == [r[1] for r in ref] == [0, 0, 1, 1]
    pk, idx = signed_peaks(np.zeros((0, 2)))
    assert np.isnan(pk).all() and idx.tolist() == [-1, -1]


def test_peaks_table_units_and_increments():
    t = np.linspace(0, 1, 5)
    r = Result(
        "continuous",
        t,
        t,
        {
            "acceleration": (("node 1",), np.array([[0.0], [0.3], [-0.5], [0.1], [0.0]])),
            "deflection": (("node 1",), np.array([[0.0], [0.01], [0.02], [0.01], [0.0]])),
            "static_deflection": (("node 1",), np.array([[0.0], [0.01], [0.016], [0.01], [0.0]])),
        },
    )
    p = r.peaks("si").set_index("location").loc["node 1"]
    assert p["acceleration_m_s2"] == -0.5 and p["acceleration_front_axle_x_over_Lb_at_peak"] == 0.5
    assert p["deflection_dynamic_increment"] == pytest.approx(0.02 / 0.016 - 1)
    us = r.peaks("us").set_index("location").loc["node 1"]
    assert us["acceleration_in_s2"] == pytest.approx(-0.5 / 0.0254)
    assert us["deflection_in"] == pytest.approx(0.02 / 0.0254)
    h = r.history_frame("us")
    assert set(h.columns) == {
        "step",
        "time_s",
        "front_axle_x_over_Lb",
        "location",
        "acceleration_m_s2",
        "acceleration_in_s2",
        "deflection_m",
        "deflection_in",
        "static_deflection_m",
        "static_deflection_in",
        "status",
    }


@pytest.mark.parametrize("engine", ["continuous", "plate"])
def test_peaks_follow_their_definition_for_both_engines(engine):
    """Every peak, its position and every dynamic increment against the scalar definitions,
    location by location (the table the sweeps write and `bridgevib run` prints)."""
    from bridgevib.case import build_case
    from bridgevib.results import STATIC_OF, _factor, column_name

    d = (
        {
            "engine": "continuous",
            "bridge": {"preset": "two-span 60-60"},
            "vehicle": {"preset": "HS20-44"},
            "surface": {"type": "half_sine", "waves_per_span": 3, "amplitude_in": 0.5},
        }
        if engine == "continuous"
        else {
            "engine": "plate",
            "bridge": {"preset": "five-girder-60ft", "girder": "36WF230"},
            "vehicle": {"preset": "HS20-44", "wheel_positions_ft": [0.0, 6.0], "speed_mph": 60.0},
            "solver": {"n_steps": 400, "m0": 15, "n0": 8, "n1": 6, "n2": 6},
        }
    )
    r = build_case(d).run()
    for units in ("si", "us"):
        got = r.peaks(units).set_index("location")
        n_checked = 0
        for q, (labels, values) in r.histories.items():
            for j, loc in enumerate(labels):
                v, i = signed_peak(values[:, j])
                assert got.loc[loc, column_name(q)] == v  # SI, exactly the signed peak
                assert got.loc[loc, column_name(q, units)] == pytest.approx(v * _factor(q, units), rel=1e-15)
                assert got.loc[loc, f"{q}_front_axle_x_over_Lb_at_peak"] == r.x_over_Lb[i]
                n_checked += 1
        for q, qs in STATIC_OF.items():
            if q not in r.histories or qs not in r.histories:
                continue
            for loc in r.histories[q][0]:
                if loc in r.histories[qs][0]:
                    dyn, st = got.loc[loc, column_name(q, units)], got.loc[loc, column_name(qs, units)]
                    inc = got.loc[loc, f"{q}_dynamic_increment"]
                    if st == 0:
                        assert np.isnan(inc)  # no static value: no increment
                    else:
                        assert inc == pytest.approx(abs(dyn) / abs(st) - 1, rel=1e-12)
        assert n_checked > 10 and len(got) == len({l for lab, _ in r.histories.values() for l in lab})


def _located(info: dict) -> Result:
    t = np.linspace(0, 1, 3)
    h = {"acceleration": (("node 1", "node 2"), np.array([[0.0, 1.0], [0.5, -2.0], [0.0, 1.0]]))}
    return Result("continuous", t, t, h, location_info=info)


def test_kept_location_columns_follow_the_location_info_of_each_result():
    # the columns are kept per locations and content: a result of other content (or of equal
    # content typed otherwise, 1 for 1.0) gets its own, and editing the arrays given changes nothing
    info = {"node 1": {"location_x_m": 1.0, "location_span": 1}, "node 2": {"location_x_m": 2.0, "location_span": 1}}
    first = _located(info)
    a = first.peak_columns("si")[1]
    assert a["location_x_m"] == [1.0, 2.0] and a["location_span"] == [1, 1]
    cols = first._location_columns(["node 1", "node 2"])
    cols["location_x_m"][:] = -1.0
    assert first.peak_columns("si")[1]["location_x_m"] == [1.0, 2.0]
    other = {k: dict(v) for k, v in info.items()}
    other["node 2"]["location_x_m"] = 3.0
    assert _located(other).peak_columns("si")[1]["location_x_m"] == [1.0, 3.0]
    typed = {k: dict(v) for k, v in info.items()}
    typed["node 1"]["location_x_m"], typed["node 2"]["location_x_m"] = 1, 2  # ints: counts, not coordinates
    b = _located(typed).peak_columns("si", arrays=True)[1]["location_x_m"]
    assert isinstance(b, list) and [type(x) for x in b] == [int, int]
    first.location_info["node 1"]["location_x_m"] = 5.0  # a result edited after it was made
    assert first.peak_columns("si")[1]["location_x_m"] == [5.0, 2.0]
    assert _located(info).peak_columns("si")[1]["location_x_m"] == [5.0, 2.0]  # info is that dict


def test_location_info_holding_an_array_gets_its_columns_made_every_time():
    info = {"node 1": {"location_x_m": 1.0, "location_shape": np.array([1.0, 2.0])}, "node 2": {"location_x_m": 2.0}}
    a = _located(info).peak_columns("si")[1]
    b = _located({k: dict(v) for k, v in info.items()}).peak_columns("si")[1]
    assert a["location_x_m"] == b["location_x_m"] == [1.0, 2.0]
