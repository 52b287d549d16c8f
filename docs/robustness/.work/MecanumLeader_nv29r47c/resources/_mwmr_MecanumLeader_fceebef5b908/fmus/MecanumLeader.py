"""FMU ``MecanumLeader``: the leader reference, Eqs. (47), (1), (4) (its interface: ``fmus.models``)."""

from _mwmr_MecanumLeader_fceebef5b908.fmus.adapter import BlockSlave
from _mwmr_MecanumLeader_fceebef5b908.fmus.models import MODELS


class MecanumLeader(BlockSlave):
    MODEL = MODELS["MecanumLeader"]
