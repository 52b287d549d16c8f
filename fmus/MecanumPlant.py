"""FMU ``MecanumPlant``: one robot, wheel dynamics (29)-(30) and kinematics (4) (its interface: ``fmus.models``)."""

from fmus.adapter import BlockSlave
from fmus.models import MODELS


class MecanumPlant(BlockSlave):
    MODEL = MODELS["MecanumPlant"]
