"""Chapter III tables against the plate engine (published numbers from the shipped CSVs)."""

import numpy as np
import pandas as pd
import pytest

from bridgevib.plate import five_girder_bridge
from bridgevib.reproduction.plate import COLUMNS, PUBLISHED_NOTES, TABLES, compute_table, read_reference
from bridgevib.sections import section
from bridgevib.units import KIP

# Cells that oracles.md lists as misprints; asserted against the independent model's values there.
DOUBTFUL = {
    ("3.2", "4", "center beam", 0.2): -0.317395,  # as Table 3.1 prints for the same case
    ("3.2", "6", "center beam", 0.2): -0.3104,
    ("3.2", "6", "edge beam", 0.8): -0.2123,
    ("3.2", "6", "center beam", 0.8): -0.3840,
    ("3.2", "6", "edge beam", 1.0): 0.0531,
    ("3.2", "6", "center beam", 1.0): 0.2167,
    ("3.3", "2", "left edge beam", 0.8): 0.1105,
}


@pytest.mark.parametrize("tid", ["3.1", "3.2", "3.3"])
def test_dimensionless_tables_every_cell(tid):
    ref = read_reference(tid)
    comp = compute_table(tid)
    assert list(comp.columns) == COLUMNS and len(comp) == len(ref)
    n_checked = 0
    for (_, r), v in zip(ref.iterrows(), comp["value"], strict=True):
        key = (tid, str(r.varied_value), r.location, round(float(r.x_over_Lb), 2))
        if key in DOUBTFUL:
            assert v == pytest.approx(DOUBTFUL[key], abs=1.5e-4), key
        else:
            # the printed six decimals, to 6e-5 (worst cell: Table 3.1 edge beam x/L=1, 4.4e-5)
            assert abs(v - float(r.value)) <= 6e-5, (key, v, r.value)
            assert abs(v / float(r.value) - 1) <= 5e-4, (key, v, r.value)
        n_checked += 1
    assert n_checked == len(ref)


def test_table_3_1_converges_with_N():
    c = compute_table("3.1")
    for loc in ("edge beam", "beam 2", "center beam"):
        for x in (0.2, 0.5, 0.8, 1.0):
            s = c[(c.location == loc) & (np.isclose(c.x_over_Lb, x))].sort_values(
                "varied_value", key=lambda s: s.astype(int)
            )
            d = np.abs(np.diff(s.value.to_numpy()))
            assert d[-1] <= d[0] + 1e-7  # the N steps converge


def test_table_3_2_n1_2_is_uniform():
    c = compute_table("3.2")
    for x in (0.2, 0.5, 0.8, 1.0):
        v = c[(c.varied_value == "2") & np.isclose(c.x_over_Lb, x)].value.to_numpy()
        assert np.ptp(v) < 1e-12 * max(1.0, abs(v).max())


def test_table_3_4_weights_and_frequencies_within_2_percent():
    ref = read_reference("3.4")
    comp = compute_table("3.4")
    assert (
        list(comp.columns) == ["table", "case", "span_ft", "beam_section", "weight_kips", "freq_cps", "period_sec"]
        and (comp.table == "3.4").all()
    )
    np.testing.assert_allclose(comp.weight_kips, ref.weight_kips, rtol=2e-3)
    np.testing.assert_allclose(comp.freq_cps, ref.freq_cps, rtol=2e-2)
    np.testing.assert_allclose(comp.freq_cps, ref.freq_cps, rtol=4e-3)  # in fact to 0.4 %
    np.testing.assert_allclose(comp.period_sec, ref.period_sec, atol=0.0051)


def test_table_3_7_frequencies_and_weights_fix_the_concrete_modulus():
    ref = read_reference("3.7").drop_duplicates("beam_section")
    for _, r in ref.iterrows():
        br = five_girder_bridge(r.beam_section)
        assert section(r.beam_section).I_in4 == r.I_in4
        assert br.weight_N / KIP == pytest.approx(r.bridge_weight_kips, abs=0.05)
        assert abs(br.beam_frequency_Hz - r.freq_cps) <= 0.0051  # the printed digits


def test_table_3_8_case_A_within_2_percent_same_position():
    ref = read_reference("3.8")
    ref = ref[ref.varied_value == "A"]
    comp = compute_table("3.8")
    comp = comp[comp.varied_value == "A"]
    np.testing.assert_allclose(comp.value.to_numpy(), ref.value.astype(float).to_numpy(), rtol=0.02)
    np.testing.assert_allclose(comp.x_over_Lb.to_numpy(), ref.x_over_Lb.astype(float).to_numpy(), atol=0.0126)


@pytest.mark.parametrize("tid", ["3.5", "3.6", "3.7", "3.8", "3.9", "3.11"])
def test_peak_tables_median_deviation(tid):
    ref = read_reference(tid)
    comp = compute_table(tid)
    assert list(comp.columns) == COLUMNS and len(comp) == len(ref)
    assert (
        comp[["table", "case", "varied", "varied_value", "location"]].astype(str).to_numpy()
        == ref[["table", "case", "varied", "varied_value", "location"]].astype(str).to_numpy()
    ).all()
    pub = pd.to_numeric(ref.value, errors="coerce").to_numpy()
    ok = np.isfinite(pub)
    e = np.abs(np.abs(comp.value.to_numpy()[ok]) / np.abs(pub[ok]) - 1)
    assert np.median(e) < 0.02, (tid, np.median(e))
    assert e.max() < 0.20, (tid, e.max())


@pytest.mark.parametrize("tid", ["3.10", "3.12", "3.13"])
def test_withheld_tables_computed(tid):
    ref = read_reference(tid)
    comp = compute_table(tid)
    assert list(comp.columns) == COLUMNS and len(comp) == len(ref)
    assert (comp.table == tid).all() and (comp.varied_value == ref.varied_value).all()
    assert np.all(np.isfinite(comp.value)) and np.all((comp.x_over_Lb >= 0) & (comp.x_over_Lb <= 1))
    if tid == "3.13":
        # zero amplitude is the level surface: Table 3.8 case A for both cases
        lvl = comp[comp.varied_value.astype(float) == 0.0]
        a = compute_table("3.8")
        a = a[a.varied_value == "A"].value.to_numpy()
        for case in lvl.case.unique():
            np.testing.assert_allclose(lvl[lvl.case == case].value.to_numpy(), a, rtol=1e-12)
        # twelve waves: resonance grows with the amplitude (about linearly at large amplitude)
        b = comp[comp.case.str.startswith("B") & (comp.location == "beam 1")].value.abs().to_numpy()
        assert np.all(np.diff(b) > 0) and b[-1] > 4 * b[0]
    if tid == "3.12":
        b1 = comp[comp.location == "beam 1"].set_index("varied_value").value.abs()
        assert b1["12"] > 3 * b1["0"]  # the report: peak near twelve waves, ~5x level
    if tid == "3.10":
        e = comp[comp.case.str.startswith("E") & (comp.varied_value == "15000")].set_index("location").value
        assert e["beam 1"] == pytest.approx(e["beam 5"], rel=1e-9)  # centred load: symmetric
        assert e["beam 2"] == pytest.approx(e["beam 4"], rel=1e-9)


def test_published_notes_cover_tables():
    assert set(PUBLISHED_NOTES) <= set(TABLES)
    assert all(isinstance(v, str) and len(v) > 20 for v in PUBLISHED_NOTES.values())
