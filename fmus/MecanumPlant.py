"""FMU ``MecanumPlant``: one robot, wheel dynamics (29)-(30) and kinematics (4)."""

from fmus.adapter import BlockSlave, Group
from mwmr_blocks.params import DisturbanceParams, PlantParams, RobotParams
from mwmr_blocks.plant import Plant


class MecanumPlant(BlockSlave):
    DESCRIPTION = ("Mecanum robot of Wang et al. 2021: wheel dynamics (29) with torque saturation (30), "
                   "disturbance f_dis and world kinematics (4); true parameters may differ from nominal. Any "
                   "communication step: integrated by method (euler / rk4) in substeps equal sub-steps")
    GROUPS = (Group("robot", RobotParams), Group("plant", PlantParams), Group("disturbance", DisturbanceParams, "dist_"))
    BLOCK = Plant

    @classmethod
    def make_block(cls, params):
        return Plant(params["robot"], params["plant"], params["disturbance"])
