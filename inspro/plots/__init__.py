"""Figures (each function returns a :class:`matplotlib.figure.Figure`; nothing is shown or saved).

Figures are built without pyplot, so they work the same in scripts, notebooks and the CLI.
Save one with ``fig.savefig(path)`` (or the CLI's ``--plot``, which writes atomically).

Three rules hold in every figure: a source has one colour wherever it is drawn
(:func:`source_color`, by name, not by rank); the time axis is in s, min or h by the span
drawn (:func:`time_axis`); legends stand beside the axes, never over the curves.
"""

from .aided import aided_errors as aided_errors
from .aided import filter_tuning as filter_tuning
from .aided import motion_design as motion_design
from .allan import allan_fit as allan_fit
from .free import budget_allocation as budget_allocation
from .free import channel_responses as channel_responses
from .free import error_budget as error_budget
from .free import model_comparison as model_comparison
from .free import monte_carlo_check as monte_carlo_check
from .free import ned_errors as ned_errors
from .free import position_errors as position_errors
from .free import study_errors as study_errors
from .style import source_color as source_color
from .style import time_axis as time_axis
from .sweep import sweep_map as sweep_map

__all__ = [
    "aided_errors",
    "allan_fit",
    "budget_allocation",
    "channel_responses",
    "error_budget",
    "filter_tuning",
    "model_comparison",
    "monte_carlo_check",
    "motion_design",
    "ned_errors",
    "position_errors",
    "source_color",
    "study_errors",
    "sweep_map",
    "time_axis",
]
