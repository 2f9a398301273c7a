"""The reproduction tables name their unit and show a disagreement of sign."""

try:  # the package may not be installed in the venv: fall back to the source tree
    import bridgevib  # noqa: F401
except ModuleNotFoundError:  # pragma: no cover
    import sys as _sys
    from pathlib import Path as _Path

    _sys.path.insert(0, str(_Path(__file__).resolve().parents[1]))

import numpy as np
import pandas as pd
import pytest

from bridgevib.errors import InputError
from bridgevib.reproduction import tables as rp


def _as_published(table: str, flip: int | None = None) -> pd.DataFrame:
    """A table's rows with the published numbers as the computed ones (row ``flip`` negated)."""
    ref = rp.reference_table(table)
    computed = ref[rp.OUT_COLUMNS[:-2]].copy()
    computed["value"] = pd.to_numeric(ref["value"], errors="coerce")
    computed["x_over_Lb"] = pd.to_numeric(ref["x_over_Lb"], errors="coerce")
    if flip is not None:
        computed.loc[flip, "value"] = -computed.loc[flip, "value"] * 1.042
    return computed


def test_value_unit_of_every_table():
    assert rp.value_unit("4.9") == "in/s^2" and rp.value_unit("3.8") == "in/s^2"
    assert rp.value_unit("3.1") == rp.value_unit("3.3") == "dimensionless"
    assert rp.value_unit("4.3") == rp.value_unit("3.4") == ""  # their columns name their units
    with pytest.raises(InputError, match="'table'"):
        rp.value_unit("9.9")


def test_signed_deviation_and_sign_agrees_see_a_flipped_sign():
    computed = _as_published("4.9", flip=7)  # node 8: -1.042 times the published -13.26
    out = rp.with_published("4.9", computed)
    pub = pd.to_numeric(rp.reference_table("4.9")["value"]).to_numpy()
    assert pub[7] == pytest.approx(-13.26)
    # by magnitude the flip is invisible: 0.042
    assert out["deviation"].iloc[7] == pytest.approx(0.042, abs=1e-12)
    # signed: computed/published - 1 = -1.042 - 1
    assert out["signed_deviation"].iloc[7] == pytest.approx(-2.042, abs=1e-12)
    assert not out["sign_agrees"].iloc[7]
    others = out.drop(index=7)
    assert others["sign_agrees"].all()
    np.testing.assert_allclose(others["signed_deviation"], 0.0, atol=1e-15)
    v, p = computed["value"].to_numpy(), pub
    np.testing.assert_allclose(out["signed_deviation"], v / p - 1.0, rtol=1e-15)


def test_text_table_names_the_unit_and_marks_the_sign():
    text = rp.format_table("4.9", _as_published("4.9", flip=7))
    head = text.splitlines()[1]
    assert "computed (in/s^2)" in head and "published (in/s^2)" in head and "computed/published - 1" in head
    node8 = [ln for ln in text.splitlines() if "= 20" in ln and "node 8" in ln]
    assert len(node8) == 1 and node8[0].rstrip().endswith("DIFFER") and "-2.042" in node8[0]
    assert "signs agree 97%" in text  # 35 of 36
    # columns line up: each header starts where its left-aligned values start
    lines = text.splitlines()[1:-1]
    assert lines[0].index("location") == lines[1].index("node 1")
    text31 = rp.format_table("3.1", _as_published("3.1"))
    assert "computed (dimensionless)" in text31


def test_withheld_table_has_no_comparison_columns():
    ref = rp.reference_table("4.16")
    computed = ref[rp.OUT_COLUMNS[:-2]].copy()
    computed["value"] = 1.0
    computed["x_over_Lb"] = 0.5
    text = rp.format_table("4.16", computed)
    assert "computed (in/s^2)" in text and "signs" not in text
    out = rp.with_published("4.16", computed)
    assert out["signed_deviation"].isna().all() and out["sign_agrees"].isna().all()
