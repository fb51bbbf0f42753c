"""mkdocs hook: the site shows the notebooks with their outputs.

Before a build, every ``notebooks/*.ipynb`` whose executed copy ``docs/notebooks/NAME`` is
missing or older than the notebook is executed (nbclient, the project's kernel) and written
there; the test run's notebook tests write the same copies, so ``make test`` builds the site
without running them twice. A notebook that raises fails the build.

The docstrings name objects with Sphinx roles (``:class:`Trajectory```, read as they are in
``help()``); on the site the role is dropped and the name kept as code.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SOURCE = ROOT / "notebooks"
EXECUTED = ROOT / "docs" / "notebooks"


def stale() -> list[Path]:
    """The notebooks whose executed copy is missing or older than them."""
    out = []
    for src in sorted(SOURCE.glob("*.ipynb")):
        dst = EXECUTED / src.name
        if not dst.exists() or dst.stat().st_mtime < src.stat().st_mtime:
            out.append(src)
    return out


def on_pre_build(config, **kwargs) -> None:
    todo = stale()
    if not todo:
        return
    import nbformat
    from nbclient import NotebookClient

    EXECUTED.mkdir(exist_ok=True)
    for src in todo:
        print(f"executing {src.name} for the site")
        nb = nbformat.read(src, as_version=4)
        NotebookClient(
            nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(SOURCE)}}
        ).execute()
        tmp = EXECUTED / (src.name + ".part")
        nbformat.write(nb, tmp)
        tmp.replace(EXECUTED / src.name)  # whole or not at all


_ROLE = re.compile(r":(?:class|func|meth|attr|data|mod|obj|exc):(<code>)")


def on_page_content(html: str, **kwargs) -> str:
    return _ROLE.sub(r"\1", html)
