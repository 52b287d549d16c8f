"""FMU ``FormationMPC``: one follower's formation MPC, Eqs. (14)-(28)."""

from pythonfmu.enums import Fmi2Status

from fmus.adapter import KINEMATIC_ROBOT, BlockSlave, Group
from mwmr_blocks.mpc import FormationMPC as FormationMPCBlock
from mwmr_blocks.params import MPCParams, RobotParams
from mwmr_blocks.qp import STATUS_FAILED


class FormationMPC(BlockSlave):
    DESCRIPTION = ("Formation MPC of Wang et al. 2021 for one follower (the stacked problem (17) is separable): "
                   "linear model (16)-(18), increments, bounds (20), QP (24) by osqp, the delayed projection "
                   "network (25)-(28) or cvxpy. Communication step: a fixed h with Ts / h a whole number (h = Ts, "
                   "or h = Ts / r in a host that steps every FMU at one rate: it samples every Ts and holds its "
                   "outputs in between); any other step is refused (fmi2Discard, with a message)")
    #: the step must stay one divisor of Ts for the whole run (the sample count is kept in the state)
    VARIABLE_STEP = False
    GROUPS = (Group("mpc", MPCParams), Group("robot", RobotParams, only=KINEMATIC_ROBOT))
    BLOCK = FormationMPCBlock
    STEP_SIZE = 0.1

    @classmethod
    def make_block(cls, params):
        return FormationMPCBlock(params["mpc"], params["robot"])

    def _after_step(self, current_time, out):
        if out["qp_status"] == STATUS_FAILED:
            result = self._block.last_result
            self.log(f"{self.instance_name}: QP failed at t = {current_time!r} ({result.status_text}); "
                     f"fallback du = 0 (u(k-1) held)", Fmi2Status.warning)
