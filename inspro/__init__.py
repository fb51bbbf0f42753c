"""inspro: differentiable error budgets and sensitivities for inertial navigation systems.

Importing inspro turns on JAX's float64 mode (see :mod:`inspro._config`).
"""

from . import _config  # noqa: F401  (float64 first, before any array is made)
from . import earth as earth
from . import schuler as schuler
from . import units as units
from ._growth import Growth as Growth
from .earth import MEAN_SPHERE as MEAN_SPHERE
from .earth import WGS84 as WGS84
from .earth import Earth as Earth

__version__ = "0.1.0"

__all__ = ["MEAN_SPHERE", "WGS84", "Earth", "Growth", "earth", "schuler", "units"]
