"""Build the four FMUs with pythonfmu and complete their modelDescription.xml.

pythonfmu 0.7 leaves out what FMI 2.0 hosts rely on; :func:`complete_model_description` adds it:

- ``unit`` on every Real and the ``UnitDefinitions`` (SI base-unit exponents) of the units used;
- ``ModelStructure/Outputs`` with ``dependencies=""``: no output depends on an input of the same instant
  (every output passes through a state or a sample), so hosts see no algebraic loop;
- ``ModelStructure/InitialUnknowns``: the outputs, whose initial values are calculated from parameters;
- ``DefaultExperiment`` (0 .. 80 s, the FMU's natural communication step).

Each FMU carries ``mwmr_blocks`` and the adapter in ``resources/``, a ``requirements.txt`` for
``pythonfmu deploy``, and ``resources/mwmr_build.json`` with a hash of the sources it was built from (used
to rebuild stale FMUs).
"""

from __future__ import annotations

import hashlib
import importlib
import json
import shutil
import tempfile
import zipfile
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

from . import FMU_NAMES
from .variables import UNITS

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
BLOCKS_DIR = ROOT / "mwmr_blocks"
DEFAULT_OUT = Path("build") / "fmus"
#: Adapter modules copied into every FMU (the four FMU scripts each go in as the FMU's own module).
ADAPTER_FILES = ("__init__.py", "adapter.py", "variables.py")
#: What a host's Python needs to run the FMUs (``pythonfmu deploy`` installs it).
REQUIREMENTS = ("numpy>=1.24", "scipy>=1.10", "osqp>=1.0", "cvxpy>=1.5", "clarabel>=0.7")
BUILD_INFO = "resources/mwmr_build.json"
_XSD_INF = {"inf": "INF", "-inf": "-INF"}
#: Order of the children of fmiModelDescription in the FMI 2.0 schema.
_ORDER = ("ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions", "LogCategories",
          "DefaultExperiment", "VendorAnnotations", "ModelVariables", "ModelStructure")


def source_hash() -> str:
    """SHA-256 of the sources an FMU is built from (blocks, adapter, FMU scripts, this build)."""
    import pythonfmu

    h = hashlib.sha256(f"pythonfmu {pythonfmu.__version__}\n".encode())
    for path in sorted([*BLOCKS_DIR.glob("*.py"), *HERE.glob("*.py")]):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def slave_class(name: str):
    if name not in FMU_NAMES:
        raise ValueError(f"FMU name {name!r} is invalid: must be one of {', '.join(FMU_NAMES)}")
    return getattr(importlib.import_module(f"fmus.{name}"), name)


def complete_model_description(xml_text: bytes | str, cls) -> str:
    """modelDescription.xml of pythonfmu completed with units, dependencies, initial unknowns and the
    default experiment (see the module docstring)."""
    root = ET.fromstring(xml_text)
    units = cls(instance_name="build").units()
    variables = root.find("ModelVariables")
    used: list[str] = []
    output_indices = []
    for index, sv in enumerate(variables.findall("ScalarVariable"), start=1):
        real = sv.find("Real")
        if real is not None:
            start = real.get("start")
            if start in _XSD_INF:  # xs:double spells infinity INF
                real.set("start", _XSD_INF[start])
            unit = units[sv.get("name")]
            real.set("unit", unit)
            if unit not in used:
                used.append(unit)
        if sv.get("causality") == "output":
            output_indices.append(index)
    for old in root.findall("UnitDefinitions") + root.findall("DefaultExperiment"):
        root.remove(old)
    unit_defs = ET.Element("UnitDefinitions")
    for unit in sorted(used):
        u = ET.SubElement(unit_defs, "Unit", name=unit)
        if UNITS[unit]:
            ET.SubElement(u, "BaseUnit", {k: str(v) for k, v in UNITS[unit].items()})
    root.append(unit_defs)
    ET.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime=repr(float(cls.STOP_TIME)),
                  stepSize=repr(float(cls.STEP_SIZE)))
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    if output_indices:
        outputs = ET.SubElement(structure, "Outputs")
        initial = ET.SubElement(structure, "InitialUnknowns")
        for index in output_indices:
            ET.SubElement(outputs, "Unknown", index=str(index), dependencies="")
            # the initial outputs are calculated from parameters only (no dependencies attribute: all knowns)
            ET.SubElement(initial, "Unknown", index=str(index))
    children = sorted(list(root), key=lambda e: _ORDER.index(e.tag))
    for child in list(root):
        root.remove(child)
    root.extend(children)
    return parseString(ET.tostring(root, encoding="unicode")).toprettyxml(indent="  ")


def _rewrite(fmu: Path, replacements: dict[str, bytes]) -> None:
    tmp = fmu.with_suffix(".tmp")
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            if item.filename not in replacements:
                dst.writestr(item, src.read(item.filename))
        for name, data in replacements.items():
            dst.writestr(name, data)
    tmp.replace(fmu)


def build_fmu(name: str, out_dir: Path | str = DEFAULT_OUT) -> Path:
    """Build ``out_dir/<name>.fmu`` and complete its model description."""
    from pythonfmu.builder import FmuBuilder

    cls = slave_class(name)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="mwmr_fmu_") as tmp:
        stage = Path(tmp)
        (stage / "fmus").mkdir()
        for f in ADAPTER_FILES:
            shutil.copy2(HERE / f, stage / "fmus" / f)
        script = stage / "script" / f"{name}.py"
        script.parent.mkdir()
        shutil.copy2(HERE / f"{name}.py", script)
        blocks = stage / "mwmr_blocks"
        shutil.copytree(BLOCKS_DIR, blocks, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        req = stage / "requirements.txt"
        req.write_text("\n".join(REQUIREMENTS) + "\n")
        fmu = FmuBuilder.build_FMU(script, dest=out_dir, project_files=[stage / "fmus", blocks, req],
                                   canGetAndSetFMUstate=True, canSerializeFMUstate=True)
    fmu = Path(fmu)
    with zipfile.ZipFile(fmu) as z:
        xml = z.read("modelDescription.xml")
    info = json.dumps({"model": name, "source_hash": source_hash()}, indent=1).encode()
    _rewrite(fmu, {"modelDescription.xml": complete_model_description(xml, cls).encode("utf-8"), BUILD_INFO: info})
    return fmu


def build_all(out_dir: Path | str = DEFAULT_OUT) -> list[Path]:
    return [build_fmu(name, out_dir) for name in FMU_NAMES]


def is_stale(fmu: Path | str, current_hash: str | None = None) -> bool:
    """True when ``fmu`` is missing or was built from other sources than the current ones
    (``current_hash``: :func:`source_hash`, when the caller has it already)."""
    fmu = Path(fmu)
    if not fmu.is_file():
        return True
    try:
        with zipfile.ZipFile(fmu) as z:
            info = json.loads(z.read(BUILD_INFO))
    except (KeyError, zipfile.BadZipFile, ValueError):
        return True
    return info.get("source_hash") != (current_hash or source_hash())


def ensure_built(out_dir: Path | str = DEFAULT_OUT) -> dict[str, Path]:
    """Build the FMUs in ``out_dir`` that are missing or stale; return the path of each."""
    out_dir = Path(out_dir)
    paths = {}
    current = source_hash()  # once for the four FMUs
    for name in FMU_NAMES:
        path = out_dir / f"{name}.fmu"
        if is_stale(path, current):
            build_fmu(name, out_dir)
        paths[name] = path
    return paths
