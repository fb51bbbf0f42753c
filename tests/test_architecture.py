"""The architecture holds: no module of inspro reaches into another module's underscore names
(the private engine ``inspro._linear`` may use its own), the big concerns are packages of
small modules, and every public name is exported and documented."""

import ast
import importlib
import importlib.util
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "inspro"
ENGINE = "inspro._linear"


def _module_name(path: Path) -> str:
    parts = path.relative_to(PKG.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _resolve(module: str, is_package: bool, level: int, target: str | None) -> str:
    base = module.split(".") if is_package else module.split(".")[:-1]
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join(base + ([target] if target else []))


def _is_module(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:
        return False


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _from(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    """The module a ``from ... import`` reads from, absolute."""
    if node.level:
        return _resolve(module, is_package, node.level, node.module)
    return node.module or ""


def _violations(source: str, module: str, is_package: bool) -> list[str]:
    """Imports of another module's underscore name, and ``mod._name`` on an imported module
    (a private *module*, such as ``inspro._linear``, imported for its public names is fine)."""
    tree = ast.parse(source)
    found, aliases = [], {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            src = _from(node, module, is_package)
            for a in node.names:
                full = f"{src}.{a.name}"
                if _is_module(full):
                    aliases[a.asname or a.name] = full
                elif _private(a.name) and src != module and src.startswith("inspro"):
                    found.append(f"{module}: from {src} import {a.name}")
        elif isinstance(node, ast.Import):
            for a in node.names:
                aliases[a.asname or a.name.split(".")[0]] = a.name
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in aliases
            and aliases[node.value.id].startswith("inspro")  # not the standard library's
            and _private(node.attr)
            and not _is_module(f"{aliases[node.value.id]}.{node.attr}")
        ):
            found.append(f"{module}: {node.value.id}.{node.attr}")
    return found


def _sources():
    for path in sorted(PKG.rglob("*.py")):
        yield path, _module_name(path), path.name == "__init__.py"


def test_no_module_reaches_into_another_modules_private_names():
    bad = []
    for path, module, is_package in _sources():
        found = _violations(path.read_text(), module, is_package)
        if module.startswith(ENGINE):  # the engine's own internals may share private names
            found = [f for f in found if f"from {ENGINE}" not in f]
        bad += found
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        (
            "from .covariance import _van_loan\n",
            ["inspro.x: from inspro.covariance import _van_loan"],
        ),
        ("from . import local_level\nlocal_level._core(1)\n", ["inspro.x: local_level._core"]),
        ("from . import _linear\n_linear.van_loan\n", []),  # a private module's public name
        ("import inspro.schuler as s\ns._propagate_jit\n", ["inspro.x: s._propagate_jit"]),
        ("from ._config import DTYPE\n", []),
        ("from . import __version__\n", []),
        ("import os\nos._exit(1)\n", []),  # the standard library's names are not ours
    ],
)
def test_the_check_finds_what_it_should(source, expected):
    """The rule above is itself tested, so it cannot pass by finding nothing."""
    assert _violations(source, "inspro.x", False) == expected


def test_the_big_concerns_are_packages_of_small_modules():
    for pkg in ("local_level", "budget", "cli", "_linear"):
        assert (PKG / pkg / "__init__.py").is_file(), pkg
        assert not (PKG / f"{pkg}.py").exists(), pkg
    sizes = {
        p.relative_to(PKG).as_posix(): len(p.read_text().splitlines()) for p in PKG.rglob("*.py")
    }
    assert max(sizes.values()) <= 600, sorted(sizes.items(), key=lambda kv: -kv[1])[:3]


def test_public_import_paths_are_kept():
    from inspro import budget, cli, local_level

    assert callable(cli.main) and budget.Allocator and budget.run_study
    assert local_level.propagate and local_level.Trajectory and budget.load_study


def test_every_public_name_is_exported_and_documented():
    from test_docs import MODULES  # the modules with an API page

    for name in MODULES:
        mod = importlib.import_module(name)
        exported = set(getattr(mod, "__all__", ()))
        for attr in dir(mod):
            obj = getattr(mod, attr)
            defined_here = getattr(obj, "__module__", "") or ""
            if (
                not attr.startswith("_")
                and (callable(obj) or isinstance(obj, type))
                and defined_here.startswith(name)
                and not isinstance(obj, type(mod))
            ):
                assert attr in exported, f"{name}.{attr} is public but not in __all__"


# --- the import graph: layers and no cycles -------------------------------------------------

#: Each top-level module or package of inspro, by layer: the foundations (units, Earth, the
#: private linear engine and file helpers), the models and what the analyses share, the
#: assembly of a run (state layout, truth and filter, each step), the analyses, the budget
#: layer over them, the faces. An import may go down or sideways
#: (within a layer, without a cycle), never up.
LAYERS = {
    "foundation": ("inspro._config", "inspro._pytree", "inspro.earth", "inspro._checks",
                   "inspro.units", "inspro._files", "inspro._io", "inspro._table",
                   "inspro._growth", "inspro._rng", "inspro.progress", "inspro._linear", "inspro.sources",
                   "inspro._programs", "inspro._executors"),
    "models": ("inspro.schuler", "inspro.local_level", "inspro.sensors", "inspro.catalog",
               "inspro._cost", "inspro._uncertainty", "inspro.scenario"),
    "assembly": ("inspro._assembly",),
    "analyses": ("inspro.aided", "inspro.covariance", "inspro.montecarlo", "inspro.allan"),
    "budget": ("inspro.budget", "inspro.sweep"),
    "faces": ("inspro.cli", "inspro.plots", "inspro.report", "inspro.explore", "inspro.formats"),
}  # fmt: skip


def _imports(source: str, module: str, is_package: bool) -> set[str]:
    """Every inspro module ``source`` imports, at the top or inside a function (an import
    placed in a function to dodge a cycle is still an edge)."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom):
            src = _from(node, module, is_package)
            for a in node.names:
                found.add(f"{src}.{a.name}" if _is_module(f"{src}.{a.name}") else src)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
    return {m for m in found if m.startswith("inspro.") and m != module}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one member (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _graph() -> dict[str, set[str]]:
    return {module: _imports(path.read_text(), module, pkg) for path, module, pkg in _sources()}


def _unit(module: str) -> str:
    return ".".join(module.split(".")[:2])


def test_the_import_graph_has_no_cycle():
    graph = _graph()
    assert not _cycles(graph), _cycles(graph)


def test_no_import_goes_up_a_layer_and_every_module_has_one():
    rank = {unit: i for i, units in enumerate(LAYERS.values()) for unit in units}
    graph = _graph()
    placed = {_unit(m) for m in graph} - {"inspro"}
    assert placed <= set(rank), f"give these a layer in LAYERS: {sorted(placed - set(rank))}"
    up = sorted(
        f"{m} -> {t}"
        for m, targets in graph.items()
        for t in targets
        if m != "inspro" and rank[_unit(t)] > rank[_unit(m)]
    )
    assert not up, "\n".join(up)


@pytest.mark.parametrize(
    ("graph", "expected"),
    [
        ({"a": {"b"}, "b": {"c"}, "c": set()}, []),
        ({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}, [["a", "b", "c"]]),
        ({"a": {"b"}, "b": {"a"}, "c": {"d"}, "d": {"c"}}, [["a", "b"], ["c", "d"]]),
    ],
)
def test_the_cycle_check_finds_what_it_should(graph, expected):
    assert sorted(_cycles(graph)) == expected


def test_a_lazy_import_is_an_edge():
    src = "def f():\n    from ..budget.study import parse_source\n"
    assert _imports(src, "inspro.aided.mission", False) == {"inspro.budget.study"}


def test_every_public_module_is_an_attribute_of_the_package():
    """``import inspro; inspro.sensors`` (it raised AttributeError unless another module had
    imported it), in a fresh interpreter so that nothing is loaded yet."""
    import subprocess
    import sys

    names = sorted(
        p.stem if p.suffix == ".py" else p.name
        for p in PKG.iterdir()
        if not p.name.startswith("_") and (p.suffix == ".py" or (p / "__init__.py").is_file())
    )
    code = (
        "import inspro\n"
        f"for n in {names!r}:\n"
        "    assert getattr(inspro, n).__name__ == 'inspro.' + n, n\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]


def test_no_analysis_runs_on_another_analysis_engine():
    """The free-inertial analyses of a moving vehicle run on the assembly layer, not through
    the aided analysis (issue 25): among the analyses only the Monte Carlo reads the
    covariance (its statistics' reference)."""
    analyses = set(LAYERS["analyses"])
    sideways = sorted(
        f"{m} -> {t}"
        for m, targets in _graph().items()
        for t in targets
        if _unit(m) in analyses and _unit(t) in analyses and _unit(t) != _unit(m)
    )
    assert sideways == ["inspro.montecarlo -> inspro.covariance"], sideways


def test_state_vectors_are_indexed_by_name_in_the_measurement_models():
    """The measurement rows are written on the named parts of the navigation error vector
    (inspro._assembly.layout), not on literal column numbers."""
    import re

    src = (PKG / "aided" / "measurements.py").read_text()
    literal = re.findall(r"\.at\[[^\]]*\b\d+(?::\d+)?\]", src) + re.findall(r"h\[:, \d+\]", src)
    assert not literal, literal
