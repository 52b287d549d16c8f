"""Export a :class:`~orchestration.systems.system.System` as an SSP 1.0 archive (``SystemStructure.ssd`` and the
FMUs under ``resources/``), with the OSP annotations that libcosim reads.

The .ssd holds: one component per instance (source ``resources/<FMU>.fmu``), its input and output connectors
with units (and a connector for each bound parameter), its parameters as an inline ``ssv:ParameterSet``,
its communication step as an ``osp:StepSizeHint`` annotation; the connections (component to component
only: libcosim rejects system-level connectors); the SI units; and the ``DefaultExperiment`` with the
``osp:FixedStepAlgorithm`` base step (without it libcosim's loader crashes the interpreter).
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

from orchestration.atomic import atomic_file
from orchestration.systems.system import System, interface

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
OSP_ANNOTATION = "com.opensimulationplatform"
FMU_MIME = "application/x-fmu-sharedlibrary"

for prefix, uri in (("ssd", SSD), ("ssc", SSC), ("ssv", SSV), ("osp", OSP)):
    ET.register_namespace(prefix, uri)


#: The name of every component's inline parameter set (the OSP convention): ecos applies one named set, at
#: ``init(parameter_set=...)``, to every component that holds a set of that name; libcosim applies them all.
PARAMETER_SET = "initialValues"


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def _value(kind: str, value) -> tuple[str, str]:
    if kind == "string":
        return "String", str(value)
    if kind == "integer":
        return "Integer", str(int(value))
    return "Real", repr(float(value))


def system_structure(system: System) -> str:
    """The SystemStructure.ssd text of ``system``."""
    from fmus.variables import UNITS

    root = ET.Element(_q(SSD, "SystemStructureDescription"), {"version": "1.0", "name": system.name})
    sys_el = ET.SubElement(root, _q(SSD, "System"), {"name": system.name})
    elements = ET.SubElement(sys_el, _q(SSD, "Elements"))
    used_units: set[str] = set()
    for c in system.components:
        comp = ET.SubElement(elements, _q(SSD, "Component"),
                             {"name": c.name, "source": f"resources/{c.fmu}.fmu", "type": FMU_MIME})
        vars_ = interface(c.fmu)
        connectors = ET.SubElement(comp, _q(SSD, "Connectors"))
        for name, meta in vars_.items():
            if meta["causality"] == "parameter" and name not in c.parameters:
                continue
            conn = ET.SubElement(connectors, _q(SSD, "Connector"), {"name": name, "kind": meta["causality"]})
            if meta["kind"] == "real":
                ET.SubElement(conn, _q(SSC, "Real"), {"unit": meta["unit"]})
                used_units.add(meta["unit"])
            else:
                ET.SubElement(conn, _q(SSC, "String" if meta["kind"] == "string" else "Integer"))
        if c.parameters:
            bindings = ET.SubElement(comp, _q(SSD, "ParameterBindings"))
            values = ET.SubElement(ET.SubElement(bindings, _q(SSD, "ParameterBinding")), _q(SSD, "ParameterValues"))
            pset = ET.SubElement(values, _q(SSV, "ParameterSet"), {"version": "1.0", "name": PARAMETER_SET})
            params = ET.SubElement(pset, _q(SSV, "Parameters"))
            for name, value in c.parameters.items():
                tag, text = _value(vars_[name]["kind"], value)
                p = ET.SubElement(params, _q(SSV, "Parameter"), {"name": name})
                attrs = {"value": text}
                if tag == "Real":
                    attrs["unit"] = vars_[name]["unit"]
                    used_units.add(vars_[name]["unit"])
                ET.SubElement(p, _q(SSV, tag), attrs)
        annotations = ET.SubElement(comp, _q(SSD, "Annotations"))
        ann = ET.SubElement(annotations, _q(SSC, "Annotation"), {"type": OSP_ANNOTATION})
        ET.SubElement(ann, _q(OSP, "StepSizeHint"), {"value": repr(float(system.component_step(c)))})
    connections = ET.SubElement(sys_el, _q(SSD, "Connections"))
    for k in system.connections:
        ET.SubElement(connections, _q(SSD, "Connection"), {"startElement": k.src, "startConnector": k.src_var,
                                                          "endElement": k.dst, "endConnector": k.dst_var})
    units = ET.SubElement(root, _q(SSD, "Units"))
    for unit in sorted(used_units):
        u = ET.SubElement(units, _q(SSC, "Unit"), {"name": unit})
        ET.SubElement(u, _q(SSC, "BaseUnit"), {k: str(v) for k, v in UNITS[unit].items()})
    exp = ET.SubElement(root, _q(SSD, "DefaultExperiment"),
                        {"startTime": repr(float(system.start_time)), "stopTime": repr(float(system.stop_time))})
    ann = ET.SubElement(ET.SubElement(exp, _q(SSD, "Annotations")), _q(SSC, "Annotation"), {"type": OSP_ANNOTATION})
    ET.SubElement(ET.SubElement(ann, _q(OSP, "Algorithm")), _q(OSP, "FixedStepAlgorithm"),
                  {"baseStepSize": repr(float(system.step)), "startTime": repr(float(system.start_time))})
    return parseString(ET.tostring(root, encoding="unicode")).toprettyxml(indent="  ")


def export_ssp(system: System, out_file: Path | str, fmu_dir: Path | str | None = None) -> Path:
    """Write ``out_file`` (.ssp): SystemStructure.ssd and the FMUs the system uses (built when stale)."""
    from fmus.build import archive_entry, ensure_built

    fixed = [f"{c.name}.{n}" for c in system.components for n in c.inputs]
    if fixed:  # not written into the SSD yet: refuse rather than export a different system
        raise ValueError(f"{system.source}: constant inputs ({', '.join(fixed)}) cannot be exported to SSP yet; "
                         f"connect them instead")
    out = Path(out_file)
    out.parent.mkdir(parents=True, exist_ok=True)
    paths = ensure_built(fmu_dir)
    # written under a temporary name beside it, flushed and renamed into place: a full disk or a kill during the
    # write leaves the archive that was there (or none), never a truncated one
    with atomic_file(out, "wb") as fh:
        with zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(archive_entry("SystemStructure.ssd"), system_structure(system))  # (0644, as the FMUs' entries)
            for fmu in sorted({c.fmu for c in system.components}):
                z.writestr(archive_entry(f"resources/{fmu}.fmu"), Path(paths[fmu]).read_bytes())
    return out
