"""FMU ``WheelController``: ESO-ASMC (31)-(42), SMC (45) or RATSMC (46) for the four wheels of one robot."""

import dataclasses

from fmus.adapter import BlockSlave, Group
from mwmr_blocks.controllers import WheelController as WheelControllerBlock
from mwmr_blocks.params import (ControllerParams, ESOASMCParams, ESOParams, RATSMCParams, RobotParams,
                                SMCParams)


class WheelController(BlockSlave):
    DESCRIPTION = ("Wheel dynamics controller of Wang et al. 2021: parameter controller = eso-asmc | smc | ratsmc; "
                   "nominal robot parameters; outputs the commanded torque (unsaturated), f_hat, s, e1, e2. Any "
                   "communication step: the command holds over it and the observer and integrals advance in "
                   "forward-Euler sub-steps of at most max_substep (default 0.1 s; the ESO is unstable above 0.134 s)")
    GROUPS = (
        Group("controller", ControllerParams),
        Group("eso", ESOParams, "eso_"),
        Group("asmc", ESOASMCParams, "asmc_"),
        Group("smc", SMCParams, "smc_"),
        Group("ratsmc", RATSMCParams, "ratsmc_"),
        Group("robot", RobotParams),
    )
    BLOCK = WheelControllerBlock

    @classmethod
    def make_block(cls, params):
        p = dataclasses.replace(params["controller"], eso=params["eso"], asmc=params["asmc"], smc=params["smc"],
                                ratsmc=params["ratsmc"], robot=params["robot"])
        return WheelControllerBlock(p)
