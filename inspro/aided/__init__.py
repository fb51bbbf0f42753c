"""Aided navigation: linear covariance analysis of a Kalman-filtered INS on a trajectory.

How far does the INS drift through a GNSS outage after the filter has estimated what it
could, what does each error source contribute, and which aid buys more than a better gyro?
The truth is the 3D error model with every error source of an IMU spec; the filter is a
design with its own states and tuning (:class:`FilterDesign`); the aids are measurement
models (:mod:`.measurements`) with rates, noise and outages. :func:`aided_covariance` gives
the true covariance of the estimation error, the filter's own, each source's contribution
(they add) and the statistics of every outage. Mission files (:mod:`.mission`) hold a whole
study: trajectory, IMU, aids, filter design and requirements (``inspro aided``).
"""

from .._uncertainty import InitialUncertainty as InitialUncertainty
from .aiding import Aiding as Aiding
from .design import FilterDesign as FilterDesign
from .gradient import motion_statistic as motion_statistic
from .knobs import KNOBS as KNOBS
from .lincov import AidedCovariance as AidedCovariance
from .lincov import Outage as Outage
from .lincov import aided_covariance as aided_covariance
from .manoeuvre import FREE_FIELDS as FREE_FIELDS
from .manoeuvre import MotionDesign as MotionDesign
from .manoeuvre import design_motion as design_motion
from .measurements import AidState as AidState
from .measurements import BaroAltitude as BaroAltitude
from .measurements import GNSSPosition as GNSSPosition
from .measurements import GNSSVelocity as GNSSVelocity
from .measurements import Heading as Heading
from .measurements import Measurement as Measurement
from .measurements import NonHolonomic as NonHolonomic
from .measurements import Odometer as Odometer
from .measurements import ZeroVelocity as ZeroVelocity
from .mission import AIDED_SOURCES as AIDED_SOURCES
from .mission import AidedMission as AidedMission
from .mission import MissionRequirement as MissionRequirement
from .mission import RequirementCheck as RequirementCheck
from .mission import check_requirements as check_requirements
from .mission import describe_aid as describe_aid
from .mission import load_mission as load_mission
from .montecarlo import AidedMonteCarlo as AidedMonteCarlo
from .montecarlo import aided_monte_carlo as aided_monte_carlo
from .tune import FilterTuning as FilterTuning
from .tune import TruthResult as TruthResult
from .tune import tune_filter as tune_filter
from .tuning import tuning_sensitivity as tuning_sensitivity

__all__ = [
    "AIDED_SOURCES",
    "FREE_FIELDS",
    "KNOBS",
    "AidState",
    "AidedCovariance",
    "AidedMission",
    "AidedMonteCarlo",
    "Aiding",
    "BaroAltitude",
    "FilterDesign",
    "FilterTuning",
    "GNSSPosition",
    "GNSSVelocity",
    "Heading",
    "InitialUncertainty",
    "Measurement",
    "MissionRequirement",
    "MotionDesign",
    "NonHolonomic",
    "Odometer",
    "Outage",
    "RequirementCheck",
    "TruthResult",
    "ZeroVelocity",
    "aided_covariance",
    "aided_monte_carlo",
    "check_requirements",
    "describe_aid",
    "design_motion",
    "load_mission",
    "motion_statistic",
    "tune_filter",
    "tuning_sensitivity",
]
