"""mwmr_blocks: the mathematics of Wang et al. (2021) as reusable discrete-time blocks.

Pure numpy/scipy/osqp (cvxpy only for the reference QP back end); nothing here imports an FMI package.
Every block follows the protocol of :mod:`mwmr_blocks.block`.
"""

from .block import Block, state_from_json, state_to_json
from .controllers import ESO, LAWS, WheelController
from .leader import Leader
from .mpc import FormationMPC, StackedFormationMPC, build_problem
from .params import (
    ControllerParams, DisturbanceParams, ESOASMCParams, ESOParams, LeaderParams, MPCParams, PlantParams,
    RATSMCParams, RobotParams, SMCParams,
)
from .plant import Plant
from .qp import BACKENDS, MPCProblem, QPResult, make_backend

__version__ = "0.1.0"

__all__ = [
    "Block", "state_from_json", "state_to_json", "ESO", "LAWS", "WheelController", "Leader",
    "FormationMPC", "StackedFormationMPC", "build_problem", "ControllerParams", "DisturbanceParams",
    "ESOASMCParams", "ESOParams", "LeaderParams", "MPCParams", "PlantParams", "RATSMCParams",
    "RobotParams", "SMCParams", "Plant", "BACKENDS", "MPCProblem", "QPResult", "make_backend",
]
