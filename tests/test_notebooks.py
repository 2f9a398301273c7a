"""The notebooks run top to bottom (on the small sweep they ship with)."""

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NB_DIR = Path(__file__).resolve().parent.parent / "notebooks"
#: What each notebook must print (its analysis ran to the end).
EXPECTED = {
    "roughness_analysis.ipynb": ["cases exceed 100 in/s^2", "curves;"],
    "drive_by.ipynb": ["bridge frequency in the truck's spectrum", "spectral against modal shifts"],
    "serviceability.ipynb": [
        "P(peak > 100 in/s^2) per bridge",
        "the by-hand probabilities agree with sweep assess",
        "P(peak > 100 in/s^2) per location; NaN where the bridge has no such location",
    ],
}


@pytest.mark.parametrize("name", sorted(p.name for p in NB_DIR.glob("*.ipynb")))
def test_notebook_runs(name, tmp_path, monkeypatch):
    nb = nbformat.read(NB_DIR / name, as_version=4)
    monkeypatch.setenv("BRIDGEVIB_NOTEBOOK_DIR", str(NB_DIR))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.delenv("BRIDGEVIB_SWEEP_RESULTS", raising=False)
    # results go to a temporary copy location: run from tmp_path
    monkeypatch.chdir(tmp_path)
    client = nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    outputs = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    for text in EXPECTED[name]:
        assert text in outputs
    if name == "serviceability.ipynb":  # the per-location table: not applicable is NaN, not 0
        (cell,) = [c for c in nb.cells if c.cell_type == "code" and "per_loc = " in c.source]
        table = "".join(o.get("data", {}).get("text/plain", "") for o in cell.outputs)
        rows = {ln.split("  ")[0]: ln for ln in table.splitlines()}
        assert "NaN" in rows["60-60 ft 33WF118"] and "NaN" in rows["5-girder 60 ft 36WF230"], table
        assert " 0.0 " not in table and " 0.000" not in table, table


def test_the_readme_says_how_to_run_them_with_the_test_extras():
    import tomllib

    root = NB_DIR.parent
    extras = tomllib.loads((root / "pyproject.toml").read_text())["project"]["optional-dependencies"]["test"]
    names = {e.split(">")[0].split("=")[0].split("[")[0] for e in extras}
    assert {"nbclient", "jupyter_core", "ipykernel"} <= names  # what `jupyter execute` needs
    assert (
        "cd notebooks && jupyter execute roughness_analysis.ipynb serviceability.ipynb"
        in (root / "README.md").read_text()
    )
