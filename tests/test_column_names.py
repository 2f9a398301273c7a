"""One spelling of the frequency columns in both engines' rows; an old dataset reads its old
names under the new ones, with a deprecation warning."""

try:  # the package may not be installed in the venv: fall back to the source tree
    import bridgevib  # noqa: F401
except ModuleNotFoundError:  # pragma: no cover
    import sys as _sys
    from pathlib import Path as _Path

    _sys.path.insert(0, str(_Path(__file__).resolve().parents[1]))

import warnings

import numpy as np
import pytest

import sweeps
from bridgevib.io import read_metadata, write_parquet
from sweeps.storage import RENAMED_COLUMNS

GRID = {
    "name": "both_engines",
    "cases": [
        {
            "engine": "plate",
            "bridge": {"preset": "five-girder-60ft"},
            "vehicle": {"preset": "HS20-44", "speed_mph": 60, "wheel_positions_ft": [0.0, 6.0]},
        },
        {"engine": "continuous", "bridge": {"preset": "two-span 60-60"}, "vehicle": {"preset": "HS20-44"}},
    ],
}


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("both") / "out"
    assert sweeps.run(GRID, out=out).ok
    return out


def test_both_engines_name_the_bridge_frequency_alike(sweep_dir):
    df = sweeps.load(sweep_dir)
    assert set(df["engine"]) == {"plate", "continuous"}
    f = df.groupby("engine")["bridge_fundamental_frequency_hz"].first()
    assert f["plate"] == pytest.approx(4.79, abs=0.006)  # Table 3.4's 60 ft span: f_b of eq. 2-44
    assert 3.0 < f["continuous"] < 6.0
    assert not any(c.endswith("_Hz") for c in df.columns), [c for c in df.columns if c.endswith("_Hz")]
    assert "vehicle_frequency_hz" in df.columns


def test_a_dataset_with_the_old_names_reads_under_the_new_ones(sweep_dir, tmp_path):
    new = sweeps.load(sweep_dir)
    old_dir = tmp_path / "old"
    old = new.rename(columns={n: o for o, n in RENAMED_COLUMNS.items()})
    write_parquet(old, old_dir / "results.parquet", read_metadata(sweep_dir / "results.parquet"))
    renamed = "'bridge_beam_frequency_Hz' \\(now 'bridge_fundamental_frequency_hz'\\)"
    with pytest.warns(DeprecationWarning, match=renamed):
        back = sweeps.load(old_dir)
    assert list(back.columns) == list(new.columns)
    for c in RENAMED_COLUMNS.values():
        np.testing.assert_array_equal(back[c].to_numpy(), new[c].to_numpy())
    assert back.attrs["provenance"] == new.attrs["provenance"]
    # a dataset of both engines written before: the plate rows under the old name, the
    # continuous rows under the name now: read as one column
    mixed = new.copy()
    plate = mixed["engine"] == "plate"
    mixed["bridge_beam_frequency_Hz"] = mixed["bridge_fundamental_frequency_hz"].where(plate)
    mixed["bridge_fundamental_frequency_hz"] = mixed["bridge_fundamental_frequency_hz"].where(~plate)
    write_parquet(mixed, tmp_path / "mixed" / "results.parquet", read_metadata(sweep_dir / "results.parquet"))
    with pytest.warns(DeprecationWarning):
        back = sweeps.load(tmp_path / "mixed")
    assert "bridge_beam_frequency_Hz" not in back.columns
    np.testing.assert_array_equal(
        back["bridge_fundamental_frequency_hz"].to_numpy(), new["bridge_fundamental_frequency_hz"].to_numpy()
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a dataset with the names now: no warning
        sweeps.load(sweep_dir)
