"""The README's Python example runs, and its documented JSON keys are the CLI's."""

import json
import re
from pathlib import Path

from inspro import cli

README = (Path(__file__).parent.parent / "README.md").read_text()


def test_readme_python_example_runs(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert blocks
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "after 4 h:" in out and "'eps_gz': 'quadratic (third kind)'" in out


def test_readme_documents_every_json_key(capsys):
    assert cli.main(["drift", "--duration", "1 h", "--step", "60 s", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    keys = set(data) | set(data["earth"]) | set(data["sources"][0]) | set(data["total"])
    section = README.split("`--json` keys:")[1].split("## ")[0]
    missing = [k for k in sorted(keys) if f"`{k}`" not in section]
    assert not missing, missing


def test_api_reference_is_current_and_complete():
    from pathlib import Path

    from inspro import _apidoc

    committed = (Path(__file__).parent.parent / "docs" / "api.md").read_text()
    assert committed == _apidoc.generate(), (
        "docs/api.md is stale: run python -m inspro._apidoc > docs/api.md"
    )
    import importlib

    for name in _apidoc.MODULES:
        mod = importlib.import_module(name)
        for public in getattr(mod, "__all__", ()):
            obj = getattr(mod, public)
            typing_alias = getattr(obj, "__module__", "") == "typing"  # Literal[...] aliases
            if callable(obj) and not isinstance(obj, type(mod)) and not typing_alias:
                assert (obj.__doc__ or "").strip(), f"{name}.{public} has no docstring"
