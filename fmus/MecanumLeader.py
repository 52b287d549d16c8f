"""FMU ``MecanumLeader``: the leader reference, Eqs. (47), (1), (4)."""

from fmus.adapter import KINEMATIC_ROBOT, BlockSlave, Group
from mwmr_blocks.leader import Leader
from mwmr_blocks.params import LeaderParams, RobotParams


class MecanumLeader(BlockSlave):
    DESCRIPTION = ("Leader robot of Wang et al. 2021: wheel speeds (47) or a body-velocity profile; "
                   "outputs pose, body velocity and wheel speeds. Any communication step: the pose (4) is "
                   "integrated by method (euler / rk4) in substeps equal sub-steps")
    GROUPS = (Group("leader", LeaderParams), Group("robot", RobotParams, only=KINEMATIC_ROBOT))
    BLOCK = Leader

    @classmethod
    def make_block(cls, params):
        return Leader(params["leader"], params["robot"])
