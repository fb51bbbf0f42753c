"""Every notebook in notebooks/ executes top to bottom without error and draws its figures;
the executed copy goes to docs/notebooks/ (ignored by git), where the documentation site
takes it (docs/hooks.py), so the test run builds the site without executing them twice.

The notebooks a pytest worker runs share one kernel (a kernel's start and its imports of
JAX and inspro cost ~3 s each time), its namespace and matplotlib's settings reset before
each notebook: a notebook that used a name another one defined fails as it would alone."""

from pathlib import Path

import nbformat
import pytest
from jupyter_client.manager import KernelManager
from nbclient import NotebookClient

ROOT = Path(__file__).parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
EXECUTED = ROOT / "docs" / "notebooks"


def test_there_are_notebooks():
    assert NOTEBOOKS, "notebooks/ is empty"


#: what each notebook starts from in the shared kernel: an empty namespace, matplotlib's
#: defaults, the working directory of the notebooks
_RESET = (
    "%reset -f\n"
    "import matplotlib as _mpl, os as _os\n"
    "_mpl.rcdefaults(); _os.chdir({cwd!r})\n"
    "del _mpl, _os\n"
    "_FRESH = ('In', 'Out', 'exit', 'quit', 'get_ipython', 'open')\n"
)


@pytest.fixture(scope="module")
def kernel():
    km = KernelManager(kernel_name="python3")
    km.start_kernel(cwd=str(ROOT / "notebooks"))
    try:
        yield km
    finally:
        km.shutdown_kernel(now=True)


def _reset(km: KernelManager) -> None:
    """The shared kernel back to a fresh one's state (checked: no name of the notebook before
    is left)."""
    kc = km.client()
    kc.start_channels()
    printed: list[str] = []

    def run(code: str) -> None:
        reply = kc.execute_interactive(
            code, timeout=60, output_hook=lambda m: printed.append(m["content"].get("text", ""))
        )
        assert reply["content"]["status"] == "ok", reply["content"]

    try:
        kc.wait_for_ready(timeout=60)
        run(_RESET.format(cwd=str(ROOT / "notebooks")))
        run("print(sorted(n for n in dir() if n[0] != '_' and n not in _FRESH))")
    finally:
        kc.stop_channels()
    assert "".join(printed).strip() == "[]", printed


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_executes(path, tmp_path, kernel):
    _reset(kernel)
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb, km=kernel, timeout=600, resources={"metadata": {"path": str(path.parent)}}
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
