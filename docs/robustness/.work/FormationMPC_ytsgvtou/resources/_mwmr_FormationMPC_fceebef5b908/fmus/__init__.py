"""FMI 2.0 co-simulation FMUs (pythonfmu) wrapping the blocks of :mod:`mwmr_blocks`.

``MecanumLeader``, ``MecanumPlant``, ``FormationMPC`` and ``WheelController`` are thin adapters (no math);
:mod:`fmus.build` turns them into ``.fmu`` files and completes their modelDescription.xml.
"""

#: The FMUs, by model name, and the module (file in this folder) that defines each.
FMU_NAMES = ("MecanumLeader", "MecanumPlant", "FormationMPC", "WheelController")
