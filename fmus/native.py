"""The FMUs' native FMI layer: the project's own FMI 2.0 co-simulation binary (C sources in ``fmus/csrc``), compiled
for each FMU when it is built.

For each FMU, :func:`model_table` turns its final modelDescription.xml into ``mwmr_model_table.c`` (GUID, value
references with type, causality, variability, initial and start, log categories, the private package and the
packages its code imports), and :func:`compile_layer` compiles it with the layer's sources into
``binaries/linux64/<Model>.so`` with the system C compiler (``$CC``, else ``cc``), warnings as errors, the FMI 2.0
headers from the fmpy package.  The binary is linked against no libpython: it binds the Python C-API at run time
(``csrc/mwmr_python.c``), from the host process or from the libpython that :func:`python_record` writes to
``resources/mwmr_python.txt``.  What the layer checks is in the header comment of ``csrc/mwmr_fmi2.c``.
"""

from __future__ import annotations

import os
import site
import sys
import sysconfig
import tempfile
from pathlib import Path
from xml.etree import ElementTree as ET

from mwmr_blocks import toolchain

CSRC = Path(__file__).resolve().parent / "csrc"
#: The layer's C sources (the model table is generated beside them per FMU).
SOURCES = ("mwmr_fmi2.c", "mwmr_fmi2_values.c", "mwmr_glue.c", "mwmr_pyslave.c", "mwmr_python.c",
           "mwmr_platform_posix.c")
#: The process library (csrc/mwmr_process.c): the state every mwmr binary of a process shares, loaded once per
#: process by its soname and never unloaded; each FMU carries a copy beside its binary.
PROCESS_SOURCE = "mwmr_process.c"
PROCESS_SONAME = "libmwmr_process.so.1"
PROCESS_BINARY = f"binaries/{{platform}}/{PROCESS_SONAME}"
#: Where the native library sits in an FMU, and the platform it is built for here.
PLATFORM = "linux64"
LINUX_BINARY = f"binaries/{PLATFORM}/{{model}}.so"
#: The record of the Python the FMU was built with, for hosts without one (read by csrc/mwmr_python.c).
PYTHON_RECORD = "resources/mwmr_python.txt"
#: The start-up code of the Python binding (fmus/boot.py), executed by csrc/mwmr_pyslave.c at each instantiation.
BOOT_FILE = "resources/mwmr_boot.py"
#: What the layer's message of a call that a KeyboardInterrupt in the FMU's code failed says (fmi2Error; the interrupt
#: is handed back to the host's Python): hosts of this project report such a run as interrupted, not failed.
INTERRUPTED_TEXT = "interrupted (KeyboardInterrupt"
#: The environment variable naming another libpython for hosts without Python (csrc/mwmr_python.c).
LIBPYTHON_ENV = "MWMR_FMU_LIBPYTHON"
#: Compiler flags: the project's toolchain (mwmr_blocks.toolchain; only the fmi2 functions are exported).
CFLAGS = toolchain.CFLAGS
#: Linked so: the C library's loader, threads, maths.  The binary may be unloaded (FMPy's freeInstance dlcloses it):
#: it keeps nothing per process that a later load would need (its tables are constants; what the Python binding
#: makes is referenced by each slave; an interpreter it started stays in its own never-unloaded libpython), and it
#: has no destructor, so nothing of it runs at exit.
LIBS = ("-ldl", "-lpthread", "-lm")

_CAUSALITY = {"parameter": "MWMR_PARAMETER", "calculatedParameter": "MWMR_CALCULATED_PARAMETER", "input": "MWMR_INPUT",
              "output": "MWMR_OUTPUT", "local": "MWMR_LOCAL", "independent": "MWMR_INDEPENDENT"}
_VARIABILITY = {"constant": "MWMR_CONSTANT", "fixed": "MWMR_FIXED", "tunable": "MWMR_TUNABLE",
                "discrete": "MWMR_DISCRETE", "continuous": "MWMR_CONTINUOUS"}
_INITIAL = {None: "MWMR_INITIAL_NONE", "exact": "MWMR_EXACT", "approx": "MWMR_APPROX", "calculated": "MWMR_CALCULATED"}
_TYPE = {"Real": "MWMR_REAL", "Integer": "MWMR_INTEGER", "Boolean": "MWMR_BOOLEAN", "String": "MWMR_STRING"}


class NativeBuildError(toolchain.ToolchainError):
    """The native layer cannot be built here (the message says what is missing)."""


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _c_double(text: str | None) -> str:
    if text is None:
        return "0.0"
    value = float({"INF": "inf", "-INF": "-inf"}.get(text, text))
    return "HUGE_VAL" if value == float("inf") else "-HUGE_VAL" if value == -float("inf") else repr(value)


def _default_initial(causality: str, variability: str) -> str | None:
    """FMI 2.0.4 table of section 2.2.7: the initial a variable has when the attribute is left out."""
    if causality in ("parameter",) and variability in ("fixed", "tunable"):
        return "exact"
    if causality == "output" or (causality == "local" and variability != "constant"):
        return "calculated"
    if causality == "calculatedParameter":
        return "calculated"
    if variability == "constant":
        return "exact"
    return None


def model_table(xml_text: str, package: str, requirements: list[str], pip_requirements: list[str] = ()) -> str:
    """``mwmr_model_table.c`` for the FMU of ``xml_text`` (its final modelDescription.xml): ``requirements`` are the
    import names its code needs, ``pip_requirements`` the lines of its requirements.txt (named in messages)."""
    root = ET.fromstring(xml_text)
    model = root.find("CoSimulation").get("modelIdentifier")
    rows, index, lists = [], {}, {"inputs": [], "real_outputs": [], "int_outputs": []}
    for i, sv in enumerate(root.find("ModelVariables").findall("ScalarVariable")):
        (tv,) = [e for e in sv if e.tag in _TYPE]
        vr = int(sv.get("valueReference"))
        if vr in index:
            raise NativeBuildError(f"{model}: value reference {vr} is used twice ({sv.get('name')}); the layer needs "
                                   f"one value reference per variable")
        index[vr] = i
        causality = sv.get("causality", "local")
        variability = sv.get("variability", "continuous" if tv.tag == "Real" else "discrete")
        initial = sv.get("initial") or _default_initial(causality, variability)
        if causality == "input":
            lists["inputs"].append(i)
        elif causality == "output" and tv.tag in ("Real", "Integer"):
            lists["real_outputs" if tv.tag == "Real" else "int_outputs"].append(i)
        start = tv.get("start")
        start_int = int(start) if tv.tag == "Integer" and start is not None else 0
        start_real = _c_double(start) if tv.tag == "Real" else "0.0"
        rows.append(f"    {{{vr}u, {_c_string(sv.get('name'))}, {_TYPE[tv.tag]}, {_CAUSALITY[causality]}, "
                    f"{_VARIABILITY[variability]}, {_INITIAL[initial]}, {start_real}, {start_int}}},")
    n_index = max(index) + 1 if index else 0
    vr_index = ", ".join(str(index.get(vr, -1)) for vr in range(n_index)) or "-1"
    categories = [c.get("name") for c in root.iter("Category")]
    cats = ", ".join(_c_string(c) for c in categories) or "NULL"
    arrays = "".join(f"static const int {k.upper()}[] = {{{', '.join(map(str, v)) or '-1'}}};\n"
                     for k, v in lists.items())
    return f"""/* Generated by fmus/native.py from the modelDescription.xml of {model}: do not edit. */
#include <math.h>
#include <stddef.h>

#include "mwmr_model.h"

static const mwmr_var VARS[] = {{
{chr(10).join(rows) or "    {0u, NULL, MWMR_REAL, MWMR_LOCAL, MWMR_CONSTANT, MWMR_INITIAL_NONE, 0.0, 0},"}
}};
static const int VR_INDEX[] = {{{vr_index}}};
static const char *const CATEGORIES[] = {{{cats}}};
{arrays}
const mwmr_model MWMR_MODEL = {{
    {_c_string(model)}, {_c_string(root.get("guid"))}, {_c_string(package)}, {_c_string(" ".join(requirements))},
    {_c_string(" ".join(pip_requirements))},
    {len(rows)}, VARS, {n_index}u, VR_INDEX, {len(categories)}, CATEGORIES,
    {len(lists["inputs"])}, {len(lists["real_outputs"])}, {len(lists["int_outputs"])}, INPUTS, REAL_OUTPUTS, INT_OUTPUTS,
}};
"""


def fmi_headers() -> Path:
    """The folder of FMPy's copy of the FMI 2.0 headers (``fmi2Functions.h``)."""
    import fmpy

    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (folder / "fmi2Functions.h").is_file():
        raise NativeBuildError(f"the FMI 2.0 headers are not in the fmpy package ({folder}): reinstall fmpy")
    return folder


def compiler() -> list[str]:
    """The C compiler command of the project's toolchain (``$CC``, else ``cc``)."""
    try:
        return toolchain.compiler()
    except toolchain.ToolchainError as exc:
        raise NativeBuildError(f"{exc}; the FMUs' native FMI layer is compiled when they are built") from None


def names_header() -> str:
    """``mwmr_names.h``: the names the C layer shares with this side, generated from it (one source)."""
    names = {"MWMR_PLATFORM_FOLDER": PLATFORM, "MWMR_LIBPYTHON_ENV": LIBPYTHON_ENV,
             "MWMR_PYTHON_RECORD": Path(PYTHON_RECORD).name, "MWMR_BOOT_FILE": Path(BOOT_FILE).name,
             "MWMR_INTERRUPTED_TEXT": INTERRUPTED_TEXT, "MWMR_PROCESS_SONAME": PROCESS_SONAME}
    lines = [f"#define {k} {_c_string(v)}" for k, v in names.items()]
    return ("/* Generated by fmus/native.py: the names the layer shares with the Python side. */\n#ifndef MWMR_NAMES_H\n"
            "#define MWMR_NAMES_H\n" + "\n".join(lines) + "\n#endif\n")


def compile_layer(table_source: str, out: Path) -> Path:
    """Compile the layer with ``table_source`` (:func:`model_table`) into the shared library ``out``."""
    compiler()  # (its message when there is none)
    with tempfile.TemporaryDirectory(prefix="mwmr_native_") as tmp:
        table = Path(tmp) / "mwmr_model_table.c"
        table.write_text(table_source)
        (Path(tmp) / "mwmr_names.h").write_text(names_header())
        try:
            return toolchain.compile_shared([*(CSRC / s for s in SOURCES), table], out,
                                            [CSRC, Path(tmp), fmi_headers()], LIBS, "the native FMI layer")
        except toolchain.ToolchainError as exc:
            raise NativeBuildError(str(exc)) from None


def compile_process_library(out: Path) -> Path:
    """Compile the process library (:data:`PROCESS_SOURCE`, soname :data:`PROCESS_SONAME`) into ``out``."""
    compiler()
    try:
        return toolchain.compile_shared([CSRC / PROCESS_SOURCE], out, [CSRC], ("-lpthread", f"-Wl,-soname,{PROCESS_SONAME}"),
                                        "the native layer's process library")
    except toolchain.ToolchainError as exc:
        raise NativeBuildError(str(exc)) from None


def libpython() -> str | None:
    """The shared libpython of this interpreter, or None if it was built without one."""
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    for name in (sysconfig.get_config_var("INSTSONAME"), sysconfig.get_config_var("LDLIBRARY")):
        if name and (".so" in name or name.endswith(".dylib")):
            path = Path(libdir) / name
            if path.is_file():
                return str(path)
    return None


def python_record() -> str:
    """``resources/mwmr_python.txt``: the libpython, home and site folders of the Python building the FMU, which a
    host without Python uses (unless ``MWMR_FMU_LIBPYTHON`` names another libpython)."""
    lines = ["# The Python this FMU was built with, for hosts that have none (fmus/native.py).",
             f"# Another one: set {LIBPYTHON_ENV} to its shared libpython (and PYTHONPATH to the packages of",
             "# requirements.txt, if they are not in its own site-packages).",
             f"version={sys.version.split()[0]}"]
    lib = libpython()
    if lib:
        lines.append(f"libpython={lib}")
    lines.append(f"home={sys.base_prefix}")
    lines += [f"site={d}" for d in site.getsitepackages() if os.path.isdir(d)]
    return "\n".join(lines) + "\n"
