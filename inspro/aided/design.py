"""The filter is a design: its states, its assumed IMU and initial uncertainty, its assumed
measurement noise. The truth is a model: every error source of the IMU spec."""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import _assembly
from .._uncertainty import InitialUncertainty
from ..sensors import IMUSpec

__all__ = ["FilterDesign"]


@dataclasses.dataclass(frozen=True)
class FilterDesign:
    """A navigation Kalman filter: the navigation error states of the 3D model (7 with the
    vertical channel aided, 9 with it) and one bias state per gyro and accelerometer axis
    (the common 13 / 15-state filter). It computes its gains from its own model:

    - each bias state has variance bias^2 + instability^2 of the assumed IMU; it is a
      Gauss-Markov process of the instability's correlation time when the assumed IMU gives
      an instability and no turn-on bias, a random constant otherwise, with process noise
      2 instability^2 / tau (when both are given: the usual tuning that lets the filter
      follow the in-run drift) plus rate random walk K^2;
    - the assumed angle / velocity random walks drive its attitude and velocity errors;
    - scale factors and misalignments are not states (their effect is what the truth model
      shows the filter misses).

    Attributes:
        imu: the assumed IMU (default: the true one).
        initial: the assumed initial uncertainty (default: the true one).
        measurement_sigma: ``{measurement name: sigma}`` assumed where it differs from the
            true noise (default: the true sigmas).
    """

    imu: IMUSpec | None = None
    initial: InitialUncertainty | None = None
    measurement_sigma: dict | None = None

    def __post_init__(self):
        if self.imu is not None and not isinstance(self.imu, IMUSpec):
            raise ValueError(f"FilterDesign.imu must be an IMUSpec, got {type(self.imu).__name__}")
        if self.initial is not None and not isinstance(self.initial, InitialUncertainty):
            raise ValueError(
                f"FilterDesign.initial must be an InitialUncertainty, got {type(self.initial).__name__}"
            )
        for name, sigma in (self.measurement_sigma or {}).items():
            sig = np.atleast_1d(np.asarray(sigma, dtype=float))
            if not np.all(np.isfinite(sig) & (sig > 0)):  # a zero would make the gain singular
                raise ValueError(
                    f"FilterDesign.measurement_sigma[{name!r}]={sigma!r} must be positive (a "
                    "filter that trusts an aid exactly cannot weigh it)"
                )

    @staticmethod
    def bias_model(imu: IMUSpec):
        """Per filter bias state (gyro x y z, accel x y z): (P0, decay 1/tau [1/s], q)."""
        return _assembly.bias_model(imu)
