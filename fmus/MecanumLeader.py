"""FMU ``MecanumLeader``: the leader reference, Eqs. (47), (1), (4) (its interface: ``fmus.models``)."""

from fmus.adapter import BlockSlave
from fmus.models import MODELS


class MecanumLeader(BlockSlave):
    MODEL = MODELS["MecanumLeader"]
