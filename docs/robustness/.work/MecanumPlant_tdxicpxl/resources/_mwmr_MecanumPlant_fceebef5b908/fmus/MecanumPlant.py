"""FMU ``MecanumPlant``: one robot, wheel dynamics (29)-(30) and kinematics (4) (its interface: ``fmus.models``)."""

from _mwmr_MecanumPlant_fceebef5b908.fmus.adapter import BlockSlave
from _mwmr_MecanumPlant_fceebef5b908.fmus.models import MODELS


class MecanumPlant(BlockSlave):
    MODEL = MODELS["MecanumPlant"]
