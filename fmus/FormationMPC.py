"""FMU ``FormationMPC``: one follower's formation MPC, Eqs. (14)-(28) (its interface: ``fmus.models``).

A failed QP is logged as a warning with the solver's reason: the note the block's step returns."""

from fmus.adapter import BlockSlave
from fmus.models import MODELS


class FormationMPC(BlockSlave):
    MODEL = MODELS["FormationMPC"]
