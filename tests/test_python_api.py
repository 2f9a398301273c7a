"""The Python API from a notebook, without writing a file: a case and a grid as dicts, and the
shipped examples by name."""

try:  # the package may not be installed in the venv: fall back to the source tree
    import bridgevib  # noqa: F401
except ModuleNotFoundError:  # pragma: no cover
    import sys as _sys
    from pathlib import Path as _Path

    _sys.path.insert(0, str(_Path(__file__).resolve().parents[1]))

import contextlib
import io
import re
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import sweeps
from bridgevib.case import build_case, load_case
from bridgevib.errors import InputError
from bridgevib.examples import resolve_case_file

ROOT = Path(__file__).resolve().parents[1]

GRID_TOML = """
name = "speeds"
[base]
bridge = {preset = "two-span 60-60"}
vehicle = {preset = "HS20-44", speed_mph = 50}
surface = {type = "half_sine", amplitude_in = 0.5}
[product]
"vehicle.speed_mph" = [30, 50]
"surface.waves_per_span" = [0, 4]
"""


def test_load_case_finds_a_shipped_example_by_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = resolve_case_file("three_span_rough")
    assert load_case("three_span_rough") == tomllib.loads(path.read_text())
    assert load_case("three_span_rough.toml") == load_case(path)
    (tmp_path / "three_span_rough").write_text('engine = "continuous"\nname = "mine"\n')
    assert load_case("three_span_rough")["name"] == "mine"  # a file where you are comes first
    with pytest.raises(InputError, match=r"name of a shipped example \(three_span_rough, two_trucks_meeting\)"):
        load_case("three_span_smooth")


def test_sweep_of_a_grid_dict_is_the_sweep_of_its_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    grid = tomllib.loads(GRID_TOML)
    s_dict = sweeps.run(grid, out=tmp_path / "from_dict")
    assert s_dict.ok and sorted(p.name for p in tmp_path.iterdir()) == ["from_dict"]  # nothing else written
    (tmp_path / "files").mkdir()
    f = tmp_path / "files" / "speeds.toml"
    f.write_text(GRID_TOML)
    s_file = sweeps.run(f, out=tmp_path / "from_file")
    a = sweeps.load(s_dict.out_dir).sort_values(["case_id", "location"]).reset_index(drop=True)
    b = sweeps.load(s_file.out_dir).sort_values(["case_id", "location"]).reset_index(drop=True)
    assert len(a) == len(b) == 4 * 12 and a["case_id"].equals(b["case_id"])
    for c in ("acceleration_in_s2", "deflection_in", "vehicle_speed_mph"):
        np.testing.assert_array_equal(a[c].to_numpy(), b[c].to_numpy())
    assert sweeps.plan(grid).stem == "speeds"
    assert grid == tomllib.loads(GRID_TOML)  # the caller's dict is left as it was


def test_a_bad_grid_dict_is_one_clear_error(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    grid = tomllib.loads(GRID_TOML)
    grid["product"]["vehicle.sped_mph"] = grid["product"].pop("vehicle.speed_mph")
    with pytest.raises(sweeps.GridError, match="sped_mph"):
        sweeps.run(grid, out=tmp_path / "bad")
    assert not (tmp_path / "bad" / "results.parquet").exists()


def test_the_readme_notebook_example_runs_as_printed(tmp_path, monkeypatch):
    text = (ROOT / "README.md").read_text()
    m = re.search(r"From a notebook, without writing a file.*?```python\n(.*?)```\n\n```text\n(.*?)```", text, re.S)
    assert m, "the README's notebook example"
    code, printed = m.group(1), m.group(2)
    assert len(code.strip().splitlines()) <= 7
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    assert out.getvalue() == printed
    assert build_case(load_case("two_trucks_meeting")).steps.n_steps > 2000
    assert isinstance(pd.read_parquet(tmp_path / "speeds" / "results.parquet"), pd.DataFrame)
