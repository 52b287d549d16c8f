"""FMU ``WheelController``: ESO-ASMC (31)-(42), SMC (45) or RATSMC (46) for the four wheels of one robot (its
interface: ``fmus.models``)."""

from fmus.adapter import BlockSlave
from fmus.models import MODELS


class WheelController(BlockSlave):
    MODEL = MODELS["WheelController"]
