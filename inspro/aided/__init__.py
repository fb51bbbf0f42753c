"""Aided navigation: linear covariance analysis of a Kalman-filtered INS on a trajectory.

How far does the INS drift through a GNSS outage after the filter has estimated what it
could, what does each error source contribute, and which aid buys more than a better gyro?
The truth is the 3D error model with every error source of an IMU spec; the filter is a
design with its own states and tuning (:class:`FilterDesign`); the aids are measurement
models (:mod:`.measurements`) with rates, noise and outages. :func:`aided_covariance` gives
the true covariance of the estimation error, the filter's own, each source's contribution
(they add) and the statistics of every outage.
"""

from ..covariance import InitialUncertainty as InitialUncertainty
from .design import FilterDesign as FilterDesign
from .lincov import AidedCovariance as AidedCovariance
from .lincov import Outage as Outage
from .lincov import aided_covariance as aided_covariance
from .measurements import AidState as AidState
from .measurements import BaroAltitude as BaroAltitude
from .measurements import GNSSPosition as GNSSPosition
from .measurements import GNSSVelocity as GNSSVelocity
from .measurements import Heading as Heading
from .measurements import Measurement as Measurement
from .measurements import NonHolonomic as NonHolonomic
from .measurements import Odometer as Odometer
from .measurements import ZeroVelocity as ZeroVelocity
from .montecarlo import AidedMonteCarlo as AidedMonteCarlo
from .montecarlo import aided_monte_carlo as aided_monte_carlo
from .tuning import tuning_sensitivity as tuning_sensitivity

__all__ = [
    "AidState",
    "AidedCovariance",
    "AidedMonteCarlo",
    "BaroAltitude",
    "FilterDesign",
    "GNSSPosition",
    "GNSSVelocity",
    "Heading",
    "InitialUncertainty",
    "Measurement",
    "NonHolonomic",
    "Odometer",
    "Outage",
    "ZeroVelocity",
    "aided_covariance",
    "aided_monte_carlo",
    "tuning_sensitivity",
]
