"""The private linear-systems engine every model and analysis of inspro runs on.

Models (:mod:`inspro.schuler`, :mod:`inspro.local_level`) hand it their error dynamics as
matrices; analyses (:mod:`inspro.covariance`, :mod:`inspro.montecarlo`, the budget rows)
call it. Nothing here knows about navigation:

- :mod:`.propagation`: output grids and exact zero-order-hold propagation of augmented
  systems z' = M z (blocked powers on a uniform grid, one transition per interval otherwise);
- :mod:`.van_loan`: exact discrete transition and process noise (Van Loan, with doubling);
- :mod:`.system`: the typed description of a linear stochastic system (:class:`LinearSystem`);
- :mod:`.simulation`: exact discrete simulation with noise, K steps per matrix product;
- :mod:`.recursion`: the covariance recursion, blocked on uniform grids, run source group by
  source group so the contributions add (the error budget);
- :mod:`.series`: the same exact discretisation by series, batched over steps and groups;
- :mod:`.update`: the measurement update (Kalman gain, Joseph form, the masked rows of a
  step) and the Gauss-Markov rule q_c = 2 sigma^2 / tau;
- :mod:`.filtered`: the true covariance of a (suboptimal) Kalman filter's estimation error,
  truth and filter models side by side, per source group.

Modules of the package import each other's public names; the rest of inspro imports from
here (``from ._linear import scan_uniform``), never a module's underscore names.
"""

from .filtered import FilteredSteps as FilteredSteps
from .filtered import StepProducts as StepProducts
from .filtered import advance as advance
from .filtered import initial as initial
from .filtered import report as report
from .filtered import restricted as restricted
from .filtered import restricted_covariance as restricted_covariance
from .filtered import restricted_map as restricted_map
from .filtered import step_products as step_products
from .propagation import Grid as Grid
from .propagation import grid_for as grid_for
from .propagation import grid_indices as grid_indices
from .propagation import interval_lengths as interval_lengths
from .propagation import powers as powers
from .propagation import propagate_outputs as propagate_outputs
from .propagation import scan_intervals as scan_intervals
from .propagation import scan_uniform as scan_uniform
from .recursion import constant_group_covariances as constant_group_covariances
from .recursion import noisy_group_covariance as noisy_group_covariance
from .recursion import responses as responses
from .recursion import source_covariances as source_covariances
from .series import discretize_series as discretize_series
from .series import expm as expm
from .series import series_plan as series_plan
from .simulation import block_matrix as block_matrix
from .simulation import cholesky_factor as cholesky_factor
from .simulation import psd_factor as psd_factor
from .system import LinearSystem as LinearSystem
from .system import as_f64 as as_f64
from .system import skew as skew
from .update import filter_update as filter_update
from .update import gauss_markov_psd as gauss_markov_psd
from .update import joseph_update as joseph_update
from .update import kalman_gain as kalman_gain
from .update import masked as masked
from .van_loan import doublings as doublings
from .van_loan import van_loan as van_loan

__all__ = [
    "FilteredSteps",
    "Grid",
    "LinearSystem",
    "StepProducts",
    "advance",
    "as_f64",
    "block_matrix",
    "cholesky_factor",
    "constant_group_covariances",
    "discretize_series",
    "doublings",
    "expm",
    "filter_update",
    "gauss_markov_psd",
    "grid_for",
    "grid_indices",
    "initial",
    "interval_lengths",
    "joseph_update",
    "kalman_gain",
    "masked",
    "noisy_group_covariance",
    "powers",
    "propagate_outputs",
    "psd_factor",
    "report",
    "responses",
    "restricted",
    "restricted_covariance",
    "restricted_map",
    "scan_intervals",
    "scan_uniform",
    "series_plan",
    "skew",
    "source_covariances",
    "step_products",
    "van_loan",
]
