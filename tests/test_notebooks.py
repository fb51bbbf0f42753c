"""Every notebook in notebooks/ executes top to bottom without error and draws its figures;
the executed copy goes to docs/notebooks/ (ignored by git), where the documentation site
takes it (docs/hooks.py), so the test run builds the site without executing them twice."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
EXECUTED = ROOT / "docs" / "notebooks"


def test_there_are_notebooks():
    assert NOTEBOOKS, "notebooks/ is empty"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_executes(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    )
    client.execute()
    errors = [
        o
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if o.output_type == "error"
    ]
    assert not errors
    images = [
        o
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if "image/png" in o.get("data", {})
    ]
    assert len(images) >= 2, "the notebook's figures did not render"
    EXECUTED.mkdir(exist_ok=True)
    part = EXECUTED / (path.name + f".{tmp_path.name}.part")
    nbformat.write(nb, part)
    part.replace(EXECUTED / path.name)  # whole or not at all
