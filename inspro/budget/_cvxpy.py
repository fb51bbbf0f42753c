"""cvxpy, imported without loading SciPy's statistics package on the way.

cvxpy (1.9) imports ``scipy.stats.entropy`` as it loads, for one atom (the quantum relative
entropy) that inspro never builds, and SciPy 1.17's ``scipy.stats`` re-writes ~600
docstrings as it loads (its array-API capability notes): 0.6-0.8 s of an ``inspro budget``
run of ~3 s on a 2-core VM, and of every process of the test suite that budgets (measured
2026-12-25). So cvxpy is imported here with a stand-in ``scipy.stats`` in ``sys.modules``
whose ``entropy`` (and any other name, on first use) loads the real package; the stand-in
leaves ``sys.modules`` as soon as cvxpy is in, so any later ``import scipy.stats`` is
SciPy's own. Where ``scipy.stats`` or cvxpy is loaded already, it is a plain import.

``inspro.budget`` imports this module first, so its modules' ``import cvxpy`` find cvxpy
loaded.
"""

from __future__ import annotations

import importlib
import sys
import types

__all__: list[str] = []

_NAME = "scipy.stats"


def _real():
    """The real ``scipy.stats`` (imported now if only the stand-in is there)."""
    if isinstance(sys.modules.get(_NAME), _StandIn):
        del sys.modules[_NAME]
    return importlib.import_module(_NAME)


class _StandIn(types.ModuleType):
    """``scipy.stats`` until something uses it: each name is the real module's."""

    def __getattr__(self, name: str):
        if name.startswith("__"):  # what the import system asks of a module (``__path__``)
            raise AttributeError(name)
        return getattr(_real(), name)


def _deferred(name: str):
    def call(*args, **kwargs):
        return getattr(_real(), name)(*args, **kwargs)

    call.__name__ = call.__qualname__ = name
    call.__doc__ = f"``scipy.stats.{name}``, the package loaded on the first call."
    return call


def _import_cvxpy() -> None:
    if _NAME in sys.modules or "cvxpy" in sys.modules:
        return
    stand_in = _StandIn(_NAME)
    # the one name cvxpy imports from it (cvxpy.atoms.quantum_rel_entr)
    stand_in.__dict__.update(entropy=_deferred("entropy"))
    sys.modules[_NAME] = stand_in
    try:
        import cvxpy  # noqa: F401
    finally:
        if sys.modules.get(_NAME) is stand_in:
            del sys.modules[_NAME]


_import_cvxpy()
