r"""Sensor-specification budgets: from a mission drift bound to the cheapest specs (cvxpy).

The inverse problem. Given a mission (duration, latitude, alignment), a requirement (a bound
on the position error at every time of a grid, at a statistic) and a cost model per error
source, find the specification of every source that meets the bound at least cost.

Forward model: the error is linear in the sources, x(t) = sum_i S_i(t) e_i, with the
sensitivities S_i(t) of :func:`inspro.schuler.sensitivity` (autodiff through the exact
propagator). Two combination rules make the constraints convex:

- worst case: sum_i |S_i(t)| s_i <= b(t)                  (linear in the specs s_i)
- statistical, independent zero-mean sources with sigma s_i:
  k^2 sum_i S_i(t)^2 s_i^2 <= b(t)^2                       (linear in the squared specs)
  with k the Gaussian factor of the statistic (1-sigma: 1, 95 %: 1.96, CEP50: 0.674).

The single channel carries one horizontal error, so the statistic is that of a 1-D normal
error (95 % means P(|x| <= b) = 0.95). The 3D model (``Mission(model="local-level")``)
bounds the horizontal radial error: the rows are DRMS sensitivities and k the largest
quantile / DRMS ratio over all error ellipses (:data:`STATISTICS_RADIAL`: 1.960 for 95 %,
0.833 for CEP50), so the bound holds at the stated probability whatever the N/E correlation.

Cost per source: a power law c = c_ref (s_ref / s)^p (convex and decreasing in s); the
program is a DCP problem compiled once with cvxpy Parameters (DPP), so re-solving for another
bound (a Pareto front) only updates numbers. The catalog version (one grade per sensor slot)
is a mixed-integer linear program solved by HiGHS.

What comes back (:class:`Allocation`): the specs, the cost, each source's contribution at the
critical times, the active time constraints, shadow prices from the duals (marginal cost of
the bound), the margin, and — when the bound cannot be met — a diagnosis instead of a solver
status. :meth:`Allocator.cost_derivative` gives d cost*/d latitude and d cost*/d duration
by the envelope theorem (duals times JAX derivatives of the constraints).

cvxpy stays here: nothing in this module is jit-safe; the sensitivities it uses are computed
by the jitted propagator once per mission.

Alignment (single-channel physics): ``"given"`` keeps psi0 and psi_z0 as sources;
``"levelled"`` sets psi0 = -eps_a / g (stationary levelling on the accelerometer), which
cancels the accelerometer bias exactly in this model; ``"self"`` also gyrocompasses,
psi_z0 = -eps_g / (Omega cos lat), which cancels the level gyro's drift exactly. Both
cancellations are single-channel, stationary results: on a manoeuvring vehicle, and in the
3D model, they are only partial. Budgets under ``"self"`` therefore rest on eps_gz alone.
"""

from __future__ import annotations

from . import _cvxpy  # noqa: F401  (first: cvxpy without scipy.stats, see there)
from .aided import AidedBudget as AidedBudget
from .aided import GradeChoice as GradeChoice
from .aided import allocate_aided as allocate_aided
from .aided import choose_grades as choose_grades
from .allocate import CHECK_POINTS as CHECK_POINTS
from .allocate import FEASIBILITY_TOLERANCE as FEASIBILITY_TOLERANCE
from .allocate import Allocation as Allocation
from .allocate import Allocator as Allocator
from .allocate import allocate as allocate
from .milp import CatalogAllocation as CatalogAllocation
from .milp import allocate_catalog as allocate_catalog
from .milp import catalog_milp as catalog_milp
from .pipeline import StudyResult as StudyResult
from .pipeline import run_study as run_study
from .rows import NOISE_GROUPS as NOISE_GROUPS
from .rows import SOURCES_3D as SOURCES_3D
from .rows import combine_tied as combine_tied
from .rows import covariance_sensitivities as covariance_sensitivities
from .rows import noise_rows as noise_rows
from .rows import rows_at as rows_at
from .rows import sensitivity_rows as sensitivity_rows
from .specs import ALIGNMENTS as ALIGNMENTS
from .specs import MODELS as MODELS
from .specs import NOISE_SOURCES as NOISE_SOURCES
from .specs import SPEC_UNITS as SPEC_UNITS
from .specs import STATISTICS as STATISTICS
from .specs import STATISTICS_RADIAL as STATISTICS_RADIAL
from .specs import Alignment as Alignment
from .specs import Mission as Mission
from .specs import ModelName as ModelName
from .specs import Requirement as Requirement
from .specs import SourceBudget as SourceBudget
from .specs import Statistic as Statistic
from .specs import budget_sources as budget_sources
from .specs import display_spec as display_spec
from .study import DEFAULT_STUDY as DEFAULT_STUDY
from .study import Study as Study
from .study import load_study as load_study
from .sweep import Sweep as Sweep
from .sweep import sweep as sweep
from .sweep import what_if as what_if

__all__ = [
    "ALIGNMENTS",
    "CHECK_POINTS",
    "DEFAULT_STUDY",
    "FEASIBILITY_TOLERANCE",
    "MODELS",
    "NOISE_GROUPS",
    "NOISE_SOURCES",
    "SOURCES_3D",
    "SPEC_UNITS",
    "STATISTICS",
    "STATISTICS_RADIAL",
    "AidedBudget",
    "Alignment",
    "Allocation",
    "Allocator",
    "CatalogAllocation",
    "GradeChoice",
    "Mission",
    "ModelName",
    "Requirement",
    "SourceBudget",
    "Statistic",
    "Study",
    "StudyResult",
    "Sweep",
    "allocate",
    "allocate_aided",
    "allocate_catalog",
    "budget_sources",
    "catalog_milp",
    "choose_grades",
    "combine_tied",
    "covariance_sensitivities",
    "display_spec",
    "load_study",
    "noise_rows",
    "rows_at",
    "run_study",
    "sensitivity_rows",
    "sweep",
    "what_if",
]
