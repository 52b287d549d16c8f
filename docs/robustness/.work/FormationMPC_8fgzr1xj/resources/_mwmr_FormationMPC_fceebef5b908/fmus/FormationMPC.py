"""FMU ``FormationMPC``: one follower's formation MPC, Eqs. (14)-(28) (its interface: ``fmus.models``).

A failed QP is logged as a warning with the solver's reason: the note the block's step returns."""

from _mwmr_FormationMPC_fceebef5b908.fmus.adapter import BlockSlave
from _mwmr_FormationMPC_fceebef5b908.fmus.models import MODELS


class FormationMPC(BlockSlave):
    MODEL = MODELS["FormationMPC"]
