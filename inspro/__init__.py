"""inspro: differentiable error budgets and sensitivities for inertial navigation systems.

Importing inspro turns on JAX's float64 mode (see :mod:`inspro._config`). Every public module
is an attribute; the heavier ones (the analyses, the budget layer with cvxpy, the plots with
matplotlib) are loaded on first use.
"""

import itertools as _itertools
import os as _os
import sys as _sys

if _os.path.basename((getattr(_sys, "argv", None) or [""])[0]) == "inspro" or any(
    a == "-m" and b in ("inspro", "inspro.cli")
    for a, b in _itertools.pairwise(getattr(_sys, "orig_argv", ()))
):
    # The `inspro` command (or `python -m inspro.cli`): a Ctrl-C while the libraries load
    # (before the command's own handling starts) ends it with one line and status 130, not
    # a traceback.
    import signal as _signal

    def _interrupted_while_loading(_signum, _frame):
        _os.write(2, b"inspro: interrupted\n")
        _os._exit(130)

    _signal.signal(_signal.SIGINT, _interrupted_while_loading)

from . import _config  # noqa: F401  (float64 first, before any array is made)
from . import catalog as catalog
from . import earth as earth
from . import local_level as local_level
from . import progress as progress
from . import scenario as scenario
from . import schuler as schuler
from . import sensors as sensors
from . import sources as sources
from . import units as units
from ._growth import Growth as Growth
from .earth import MEAN_SPHERE as MEAN_SPHERE
from .earth import WGS84 as WGS84
from .earth import Earth as Earth
from .local_level import compare_models as compare_models
from .scenario import Scenario as Scenario


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("inspro")  # pyproject.toml's, the one version number
    except PackageNotFoundError:  # run from a source tree that is not installed
        return "0+unknown"


__version__ = _version()

__all__ = [
    "MEAN_SPHERE",
    "WGS84",
    "Earth",
    "Growth",
    "Scenario",
    "aided",
    "allan",
    "budget",
    "catalog",
    "compare_models",
    "earth",
    "formats",
    "local_level",
    "progress",
    "scenario",
    "schuler",
    "sensors",
    "sources",
    "units",
]


#: The public modules loaded on first use (each imports more: cvxpy, matplotlib, SciPy).
_ON_FIRST_USE = (
    "aided", "allan", "budget", "cli", "covariance", "explore", "formats", "montecarlo",
    "plots", "report", "sweep",
)  # fmt: skip


def __getattr__(name):
    if name in _ON_FIRST_USE:
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'inspro' has no attribute {name!r}")
