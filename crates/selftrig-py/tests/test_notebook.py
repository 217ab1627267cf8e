"""The quick-start notebook runs from top to bottom (so it never rots)."""

import os

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")


def test_quickstart_notebook_runs(root):
    path = root / "examples" / "python" / "quickstart.ipynb"
    nb = nbformat.read(path, as_version=4)
    os.environ.setdefault("MPLBACKEND", "Agg")
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(root)}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    # The Table 1 cell shows the summary with the cost ratio column.
    cell = next(c for c in nb.cells if c.cell_type == "code" and "J / J_continuous" in c.source)
    table = cell["outputs"][0]["data"]["text/plain"]
    assert "J / J_continuous" in table and "robust self-triggered" in table
