"""FMU ``FormationMPC``: one follower's formation MPC, Eqs. (14)-(28) (its interface: ``fmus.models``)."""

from pythonfmu.enums import Fmi2Status

from fmus.adapter import BlockSlave
from fmus.models import MODELS
from mwmr_blocks.qp import STATUS_FAILED


class FormationMPC(BlockSlave):
    MODEL = MODELS["FormationMPC"]

    def _after_step(self, current_time, out):
        if out["qp_status"] == STATUS_FAILED:
            result = self._block.last_result
            self.log(f"{self.instance_name}: QP failed at t = {current_time!r} ({result.status_text}); "
                     f"fallback du = 0 (u(k-1) held)", Fmi2Status.warning)
