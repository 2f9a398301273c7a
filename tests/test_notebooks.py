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
    "serviceability.ipynb": ["P(peak > 100 in/s^2) per bridge", "the by-hand probabilities agree with sweep assess"],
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
