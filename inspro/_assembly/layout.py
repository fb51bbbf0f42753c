"""Where each state lives: the navigation error vector and a run's truth and filter vectors.

Every index into a state vector outside this module goes through a name here: the full
10-state navigation error vector that measurement rows are written on (:data:`POSITION`,
:data:`VELOCITY`, :data:`ATTITUDE`, :data:`BARO`), and a run's :class:`Layout`: the truth
(navigation states, the IMU spec's sensor states, the aids' states) and the filter
(navigation states, one bias per gyro and accelerometer axis, the aids' states).
"""

from __future__ import annotations

from typing import NamedTuple

from ..local_level.dynamics import STATE_INDEX

#: The full navigation error vector: dr N E D [m], dv N E D [m/s], psi N E D [rad], and the
#: baro loop's state; its length and named parts.
N_FULL = 10
POSITION = slice(0, 3)
VELOCITY = slice(3, 6)
ATTITUDE = slice(6, 9)
BARO = 9
POSITION_N, POSITION_E, POSITION_D = 0, 1, 2
VELOCITY_D = 5
#: Horizontal position N, E among a run's navigation states (first, whatever the vertical).
HORIZONTAL = slice(0, 2)


def horizontal_variance(p):
    """N + E position variance of (..., n, n) navigation-state covariances [m^2]."""
    return p[..., 0, 0] + p[..., 1, 1]


class Layout(NamedTuple):
    """The state layout of one run (hashable: part of a compiled program's structure).

    Truth: ``[navigation | sensor states | aid states]`` (``n`` states); filter:
    ``[navigation | gyro bias x y z | accel bias x y z | aid states]`` (``m`` states). The
    navigation states are those the vertical option keeps (``STATE_INDEX``), horizontal
    position N, E first.
    """

    vertical: str
    n_sensor: int  # the truth's sensor states (the IMU spec's error sources)
    n_aid: int  # the aids' own error states (truth and filter carry them alike)

    @property
    def nav_index(self) -> tuple[int, ...]:
        """Indices in the full 10-state vector of the navigation states kept."""
        return STATE_INDEX[self.vertical]

    @property
    def n_nav(self) -> int:
        return len(self.nav_index)

    @property
    def n_core(self) -> int:
        """The truth's states before the aids': navigation and sensor states."""
        return self.n_nav + self.n_sensor

    @property
    def n(self) -> int:
        """The truth's states."""
        return self.n_core + self.n_aid

    @property
    def m(self) -> int:
        """The filter's states."""
        return self.n_nav + 6 + self.n_aid

    @property
    def nav(self) -> slice:
        """The navigation states (truth and filter alike)."""
        return slice(0, self.n_nav)

    @property
    def horizontal(self) -> slice:
        """Horizontal position N, E (truth and filter alike)."""
        return HORIZONTAL

    @property
    def sensors(self) -> slice:
        """The truth's sensor states."""
        return slice(self.n_nav, self.n_core)

    @property
    def truth_aids(self) -> slice:
        """The aids' states in the truth."""
        return slice(self.n_core, self.n)

    @property
    def gyro_bias(self) -> slice:
        """The filter's gyro bias states x, y, z."""
        return slice(self.n_nav, self.n_nav + 3)

    @property
    def accel_bias(self) -> slice:
        """The filter's accelerometer bias states x, y, z."""
        return slice(self.n_nav + 3, self.n_nav + 6)

    @property
    def biases(self) -> slice:
        """The filter's six bias states (gyro x y z, accel x y z)."""
        return slice(self.n_nav, self.n_nav + 6)

    @property
    def filter_aids(self) -> slice:
        """The aids' states in the filter."""
        return slice(self.n_nav + 6, self.m)

    @property
    def filter_extra(self) -> slice:
        """The filter's states after the navigation ones (biases, then aids)."""
        return slice(self.n_nav, self.m)
