"""The assembly layer (private): between the linear engine and the analyses.

One run of the truth and filter error recursions of a moving or stationary INS, free-inertial
or aided: its state layout (:mod:`.layout`: every index into a state vector by name), its inputs
(:mod:`.inputs`: each step's environment, the aids' schedule, the filter's bias model), its
structure and numbers, each step's exact matrices, the scan (:mod:`.run`). The free-inertial
analyses of a moving vehicle (covariance, Monte Carlo) and every aided analysis run on it.
"""

from .inputs import bias_model as bias_model
from .inputs import environment as environment
from .inputs import outage_windows as outage_windows
from .inputs import run_bytes as run_bytes
from .inputs import schedule as schedule
from .layout import ATTITUDE as ATTITUDE
from .layout import BARO as BARO
from .layout import HORIZONTAL as HORIZONTAL
from .layout import N_FULL as N_FULL
from .layout import POSITION as POSITION
from .layout import POSITION_D as POSITION_D
from .layout import POSITION_E as POSITION_E
from .layout import POSITION_N as POSITION_N
from .layout import VELOCITY as VELOCITY
from .layout import VELOCITY_D as VELOCITY_D
from .layout import Layout as Layout
from .layout import horizontal_variance as horizontal_variance
from .run import Prepared as Prepared
from .run import RunArrays as RunArrays
from .run import Solution as Solution
from .run import Spec as Spec
from .run import merged as merged
from .run import prepare_run as prepare_run
from .run import run_jit as run_jit
from .run import run_steps as run_steps
from .run import solve as solve
from .run import step_matrices as step_matrices

__all__ = [
    "ATTITUDE",
    "BARO",
    "HORIZONTAL",
    "N_FULL",
    "POSITION",
    "POSITION_D",
    "POSITION_E",
    "POSITION_N",
    "VELOCITY",
    "VELOCITY_D",
    "Layout",
    "Prepared",
    "RunArrays",
    "Solution",
    "Spec",
    "bias_model",
    "environment",
    "horizontal_variance",
    "merged",
    "outage_windows",
    "prepare_run",
    "run_bytes",
    "run_jit",
    "run_steps",
    "schedule",
    "solve",
    "step_matrices",
]  # fmt: skip
