"""FMU ``WheelController``: ESO-ASMC (31)-(42), SMC (45) or RATSMC (46) for the four wheels of one robot (its
interface: ``fmus.models``)."""

from _mwmr_WheelController_fceebef5b908.fmus.adapter import BlockSlave
from _mwmr_WheelController_fceebef5b908.fmus.models import MODELS


class WheelController(BlockSlave):
    MODEL = MODELS["WheelController"]
