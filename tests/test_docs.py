"""The documentation: every Python example on its pages runs, the documented JSON keys are the
CLI's, every public module has its API page and every public callable a docstring, the
README's links lead somewhere, and there is one version number. (``make test`` then builds
the site in strict mode: a broken link, reference or docstring fails it.)"""

import importlib
import json
import re
import tomllib
from pathlib import Path

import pytest

import inspro
from inspro import cli

ROOT = Path(__file__).parent.parent
PAGES = sorted((ROOT / "docs").rglob("*.md"))
README = (ROOT / "README.md").read_text()

#: The public modules; each has a page under docs/api/ (``::: module``).
MODULES = (
    "inspro", "inspro.scenario", "inspro.units", "inspro.earth", "inspro.schuler", "inspro.local_level",
    "inspro.sensors", "inspro.sources", "inspro.allan", "inspro.formats", "inspro.covariance",
    "inspro.montecarlo", "inspro.aided", "inspro.aided.measurements", "inspro.budget",
    "inspro.catalog", "inspro.plots", "inspro.report", "inspro.progress", "inspro.explore",
    "inspro.sweep",
)  # fmt: skip


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT / "docs")))
def test_every_python_example_on_the_pages_runs(page, capsys):
    blocks = re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)
    for code in blocks:
        exec(compile(code, str(page), "exec"), {})
    if page.name == "drift.md":
        out = capsys.readouterr().out
        assert "after 4 h:" in out and "'eps_gz': 'quadratic (third kind)'" in out


def test_the_pages_have_python_examples():
    with_code = [p.name for p in PAGES if "```python" in p.read_text()]
    assert {"drift.md", "3d-model.md", "aided.md", "allan.md"} <= set(with_code), with_code


def test_the_command_line_page_documents_every_json_key(capsys):
    assert cli.main(["drift", "--duration", "1 h", "--step", "60 s", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    keys = set(data) | set(data["earth"]) | set(data["sources"][0]) | set(data["total"])
    page = (ROOT / "docs" / "guides" / "command-line.md").read_text()
    section = page.split("`--json` keys:")[1].split("## ")[0]
    missing = [k for k in sorted(keys) if f"`{k}`" not in section]
    assert not missing, missing


def test_every_public_module_has_an_api_page_and_every_callable_a_docstring():
    api = "\n".join(p.read_text() for p in (ROOT / "docs" / "api").glob("*.md"))
    documented = set(re.findall(r"^::: ([\w.]+)", api, flags=re.M))
    assert documented == set(MODULES), set(MODULES) ^ documented
    nav = (ROOT / "mkdocs.yml").read_text()
    for page in (ROOT / "docs" / "api").glob("*.md"):
        assert f"api/{page.name}" in nav, f"docs/api/{page.name} is not in mkdocs.yml's nav"
    for name in MODULES:
        mod = importlib.import_module(name)
        for public in getattr(mod, "__all__", ()):
            obj = getattr(mod, public)
            typing_alias = getattr(obj, "__module__", "") == "typing"  # Literal[...] aliases
            if callable(obj) and not isinstance(obj, type(mod)) and not typing_alias:
                assert (obj.__doc__ or "").strip(), f"{name}.{public} has no docstring"


def test_every_page_is_in_the_site_navigation():
    nav = (ROOT / "mkdocs.yml").read_text()
    for page in PAGES:
        rel = page.relative_to(ROOT / "docs").as_posix()
        assert rel in nav, f"docs/{rel} is not in mkdocs.yml's nav"
    for nb in (ROOT / "notebooks").glob("*.ipynb"):
        assert f"notebooks/{nb.name}" in nav, f"{nb.name} is not in mkdocs.yml's nav"


def test_the_readme_is_a_front_page_whose_links_lead_somewhere():
    assert len(README) < 6000, "the README is a front page; the rest belongs on the site"
    links = re.findall(r"\]\(([^)#]+)\)", README)
    assert links
    for link in links:
        assert (ROOT / link).exists(), f"README links to {link}, which does not exist"


def test_one_version_number():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert inspro.__version__ == project
    newest = re.search(r"^## (\S+)", (ROOT / "CHANGELOG.md").read_text(), flags=re.M)
    assert newest is not None and newest.group(1) == project
