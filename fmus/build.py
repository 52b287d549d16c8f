"""Build the four FMUs with pythonfmu and complete their modelDescription.xml.

pythonfmu 0.7 leaves out what FMI 2.0 hosts rely on; :func:`complete_model_description` adds it:

- ``unit`` on every Real and the ``UnitDefinitions`` (SI base-unit exponents) of the units used;
- ``ModelStructure/Outputs`` with ``dependencies=""``: no output depends on an input of the same instant
  (every output passes through a state or a sample), so hosts see no algebraic loop;
- ``ModelStructure/InitialUnknowns``: the outputs, whose initial values are calculated from parameters, with
  ``dependencies`` listing the parameters (never an input: no algebraic loop at initialisation either);
- ``DefaultExperiment`` (0 .. the model's stop time, the FMU's natural communication step);
- ``min``/``max`` from the parameter dataclasses' ranges, display units (deg, rpm) and the log categories.

Each FMU carries ``mwmr_blocks`` and its adapter in a private package of ``resources/``
(:func:`private_package`), a ``requirements.txt`` for ``pip install -r``, the project's own native FMI layer
compiled for it (:mod:`fmus.native`: ``binaries/linux64/<Model>.so``, ``resources/mwmr_boot.py`` and the record of
the building Python ``resources/mwmr_python.txt``; pythonfmu's native libraries and the files only they read are
left out), its documentation (:mod:`fmus.documentation`: ``documentation/index.html``, the licence, ``model.png``),
and ``resources/mwmr_build.json`` with a hash of the sources it was built from (used to rebuild stale FMUs).
pythonfmu writes the model description and the archive at build time; at run time only its ``Fmi2Slave`` base
class is used (the FMU carries a copy for a host that has no pythonfmu).
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
import py_compile
import re
import shutil
import sys
import tempfile
import time
import tomllib
import zipfile
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

from mwmr_blocks import condense

from . import FMU_NAMES, documentation, native
from .models import MODELS, Model, interface
from .variables import DISPLAY_UNITS, UNITS, display_unit

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
BLOCKS_DIR = ROOT / "mwmr_blocks"
#: Environment variable naming the FMU folder (overrides the per-user cache, see :func:`default_fmu_dir`).
FMU_DIR_ENV = "MWMR_FMU_DIR"
#: Adapter modules copied into every FMU (the four FMU scripts each go in as the FMU's own module).
ADAPTER_FILES = ("__init__.py", "adapter.py", "models.py", "slave.py", "variables.py")
#: The distributions the FMUs' code imports in the host's Python; their version bounds are the project's own
#: (pyproject.toml, the one source), written to ``resources/requirements.txt`` for ``pythonfmu deploy``.  The
#: optional QP back ends (``qp = "cvxpy"``: cvxpy and clarabel; ``qp = "daqp"``: daqp) need their package in the
#: host's Python too; without it the FMU's initialisation fails with a message that says which to install.
FMU_RUNTIME_PACKAGES = ("numpy", "scipy", "osqp")


def fmu_requirements() -> list[str]:
    """The project's requirement lines of :data:`FMU_RUNTIME_PACKAGES`: from pyproject.toml in a source checkout,
    else from the installed distribution's metadata; each in one canonical form (:func:`canonical_requirement`), so
    that a checkout and an installed copy of the same sources make the same source hash (the metadata writes
    ``osqp<1.2,>=1.0`` for pyproject's ``osqp>=1.0,<1.2``: an installed copy once took the checkout's FMUs for stale
    and rebuilt them under another name while the tests read them)."""
    pyproject = ROOT / "pyproject.toml"
    if pyproject.is_file():
        deps = tomllib.loads(pyproject.read_text())["project"]["dependencies"]
    else:
        from importlib.metadata import requires

        deps = [r for r in requires("mwmr-fmi") or [] if ";" not in r]
    reqs = [canonical_requirement(d.split("#")[0]) for d in deps]
    return [r for r in reqs if requirement_name(r) in FMU_RUNTIME_PACKAGES]


def requirement_name(req: str) -> str:
    """The distribution name of a requirement line, lower case."""
    return re.split(r"[<>=!~\[ ;]", req, maxsplit=1)[0].strip().lower()


def canonical_requirement(req: str) -> str:
    """A requirement without marker or extras (what the FMU runtime's lines are) as ``name`` and its version
    specifiers sorted, comma-separated, no spaces: the form the packaging library, and so the installed metadata,
    gives it."""
    req = req.strip()
    name = re.split(r"[<>=!~ ]", req, maxsplit=1)[0].strip()
    specs = sorted(s.strip().replace(" ", "") for s in req[len(name):].split(",") if s.strip())
    return name + ",".join(specs)


BUILD_INFO = "resources/mwmr_build.json"
_XSD_INF = {"inf": "INF", "-inf": "-INF"}
#: Order of the children of fmiModelDescription in the FMI 2.0 schema.
_ORDER = ("ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions", "LogCategories",
          "DefaultExperiment", "VendorAnnotations", "ModelVariables", "ModelStructure")


def source_hash() -> str:
    """SHA-256 of the sources an FMU is built from (blocks, adapter, FMU scripts, this build)."""
    import pythonfmu

    # the record of the building Python is part of the FMU (hosts without Python load that one)
    h = hashlib.sha256(f"pythonfmu {pythonfmu.__version__}\n{fmu_requirements()}\n{native.python_record()}".encode())
    for path in sorted([*BLOCKS_DIR.glob("*.py"), *HERE.glob("*.py"), *native.CSRC.glob("*.[ch]"),
                        *(BLOCKS_DIR / "csrc").glob("*.[ch]")]):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def default_fmu_dir() -> Path:
    """Where the FMUs are built and found unless a caller names a folder: ``$MWMR_FMU_DIR`` if set, else the
    per-user cache ``${XDG_CACHE_HOME:-~/.cache}/mwmr-fmi/fmus/<16 hex digits of the source hash>``, so that
    every checkout and every working folder with the same sources shares one set."""
    if os.environ.get(FMU_DIR_ENV):
        return Path(os.environ[FMU_DIR_ENV]).expanduser()
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return cache / "mwmr-fmi" / "fmus" / source_hash()[:16]


def resolve_fmu_dir(fmu_dir: Path | str | None) -> Path:
    """``fmu_dir`` as a Path, or :func:`default_fmu_dir` when it is None."""
    return default_fmu_dir() if fmu_dir is None else Path(fmu_dir)


def complete_model_description(xml_text: bytes | str, model: Model) -> str:
    """modelDescription.xml of pythonfmu completed with units, dependencies, initial unknowns and the
    default experiment (see the module docstring)."""
    root = ET.fromstring(xml_text)
    table = interface(model.name)
    units = {v.name: v.unit for v in table.values() if v.kind == "real"}
    variables = root.find("ModelVariables")
    used: list[str] = []
    output_indices, known_parameters = [], []
    for index, sv in enumerate(variables.findall("ScalarVariable"), start=1):
        real = sv.find("Real")
        if real is not None:
            start = real.get("start")
            if start in _XSD_INF:  # xs:double spells infinity INF
                real.set("start", _XSD_INF[start])
            unit = units[sv.get("name")]
            real.set("unit", unit)
            shown = display_unit(unit, sv.get("description") or "")
            if shown:
                real.set("displayUnit", shown)
            if unit not in used:
                used.append(unit)
        param = table[sv.get("name")].parameter
        typed = real if real is not None else sv.find("Integer")
        if param is not None and typed is not None:  # the dataclass range, the one source of the checks
            cast = float if param.kind == "real" else int
            for attr, bound in (("min", param.lo), ("max", param.hi)):
                if bound is not None:
                    typed.set(attr, repr(cast(bound)) if cast is float else str(cast(bound)))
        if sv.get("causality") == "output":
            output_indices.append(index)
        if sv.get("causality") == "parameter" and sv.get("initial", "exact") == "exact":
            known_parameters.append(index)
    root.set("variableNamingConvention", "flat")  # every name is a flat identifier (check_name)
    for old in root.findall("UnitDefinitions") + root.findall("DefaultExperiment"):
        root.remove(old)
    unit_defs = ET.Element("UnitDefinitions")
    for unit in sorted(used):
        u = ET.SubElement(unit_defs, "Unit", name=unit)
        if UNITS[unit]:
            ET.SubElement(u, "BaseUnit", {k: str(v) for k, v in UNITS[unit].items()})
        for name, factor in DISPLAY_UNITS.get(unit, ()):
            ET.SubElement(u, "DisplayUnit", name=name, factor=repr(factor))
    root.append(unit_defs)
    ET.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime=repr(float(model.stop_time)),
                  stepSize=repr(float(model.step_size)))
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    if output_indices:
        outputs = ET.SubElement(structure, "Outputs")
        initial = ET.SubElement(structure, "InitialUnknowns")
        for index in output_indices:
            ET.SubElement(outputs, "Unknown", index=str(index), dependencies="")
            # the initial outputs are calculated from the parameters, never from an input: their dependencies are
            # the parameters (knowns with initial = exact), said so (without the attribute an initial unknown
            # depends on every known, the inputs too, and OMSimulator reports an algebraic loop)
            ET.SubElement(initial, "Unknown", index=str(index),
                          dependencies=" ".join(map(str, known_parameters)))
    children = sorted(list(root), key=lambda e: _ORDER.index(e.tag))
    for child in list(root):
        root.remove(child)
    root.extend(children)
    return parseString(ET.tostring(root, encoding="unicode")).toprettyxml(indent="  ")


#: The modes of the archive's entries (Unix, as Info-ZIP and Python's zipfile extract them): readable by every user,
#: the binary and the folders executable (an FMU extracted by root in a container build is used by another user).
FILE_MODE, EXECUTABLE_MODE, FOLDER_MODE = 0o644, 0o755, 0o755
_UNIX = 3  # ZipInfo.create_system: the external attributes hold a Unix mode


def archive_entry(name: str, date_time: tuple | None = None) -> zipfile.ZipInfo:
    """The ZipInfo of an archive entry with its mode (:data:`FILE_MODE` ...), dated now unless ``date_time`` is
    given (hosts that cache what they extract, ecos among them, tell archives apart by their entries' dates)."""
    info = zipfile.ZipInfo(name, date_time=date_time or time.localtime()[:6])
    info.create_system = _UNIX
    if name.endswith("/"):
        info.external_attr = (0o040000 | FOLDER_MODE) << 16 | 0x10  # (0x10: the MS-DOS directory flag)
    else:
        mode = EXECUTABLE_MODE if name.startswith("binaries/") else FILE_MODE
        info.external_attr = (0o100000 | mode) << 16
        info.compress_type = zipfile.ZIP_DEFLATED
    return info


def _rewrite(fmu: Path, replacements: dict[str, bytes], drop=lambda name: False) -> None:
    """Rewrite the archive ``fmu`` with ``replacements`` (added or replacing) and without the entries ``drop``
    selects; every entry, and an entry for every folder, with its mode (:func:`archive_entry`)."""
    tmp = fmu.with_suffix(".tmp")
    with zipfile.ZipFile(fmu) as src:
        files = {i.filename: (src.read(i.filename), i.date_time) for i in src.infolist()
                 if not i.is_dir() and i.filename not in replacements and not drop(i.filename)}
    files.update({name: (data, None) for name, data in replacements.items()})
    folders = sorted({name[:i + 1] for name in files for i, ch in enumerate(name) if ch == "/"})
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for folder in folders:
            dst.writestr(archive_entry(folder), b"")
        for name, (data, date_time) in files.items():
            dst.writestr(archive_entry(name, date_time), data)
    tmp.replace(fmu)


class BuildError(RuntimeError):
    """The FMU cannot be built as specified (the message says what and why)."""


class BuildInterrupted(BuildError):
    """The build was asked to stop (``should_stop`` returned a signal number): what was built stays, whole."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(f"the FMU build was interrupted (signal {signum})")


def _checkpoint(should_stop) -> None:
    """Raise :class:`BuildInterrupted` when ``should_stop`` (a callable returning a signal number or None; the
    run's :func:`orchestration.interrupt.pending`) asks to stop."""
    signum = should_stop() if should_stop is not None else None
    if signum is not None:
        raise BuildInterrupted(signum)


#: Top-level packages of this project that FMU code must not import by name (see :func:`private_package`).
PROJECT_PACKAGES = ("fmus", "mwmr_blocks", "orchestration")
_ABSOLUTE_IMPORT = re.compile(r"^(\s*from\s+)(fmus|mwmr_blocks)(?=[.\s])", re.MULTILINE)


def private_package(name: str, digest: str) -> str:
    """The package an FMU carries its code in: ``_mwmr_<Model>_<12 hex digits of the source hash>``.

    pythonfmu imports FMU code into the host's interpreter.  Under the project's own names (``mwmr_blocks``,
    ``fmus``) an FMU would run whatever copy the host had imported already; under a private name it always
    runs the copy it ships (an FMU of other sources has another name)."""
    return f"_mwmr_{name}_{digest[:12]}"


def _privatise(source: str, package: str, where: str) -> str:
    """``source`` with its absolute imports of ``fmus``/``mwmr_blocks`` moved under ``package``; refuses
    (:class:`BuildError`) a file that still imports a project package by name afterwards."""
    out = _ABSOLUTE_IMPORT.sub(lambda m: f"{m.group(1)}{package}.{m.group(2)}", source)
    for node in ast.walk(ast.parse(out, where)):
        names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                 [node.module or ""] if isinstance(node, ast.ImportFrom) and node.level == 0 else [])
        bad = [n for n in names if n.split(".")[0] in PROJECT_PACKAGES]
        if bad:
            raise BuildError(f"{where}:{node.lineno}: import of {bad[0]!r} cannot be moved into the FMU's private "
                             f"package {package} (write it as 'from {bad[0]} import ...' or relative)")
    return out


def _stage_package(stage: Path, name: str, package: str) -> Path:
    """``stage/<package>/`` holding ``mwmr_blocks`` and this FMU's adapter modules, imports privatised."""
    root = stage / package
    blocks = root / "mwmr_blocks"
    shutil.copytree(BLOCKS_DIR, blocks, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.so"))
    # the MPC's compiled condensing, built here with the project's toolchain: the FMU needs no compiler where it runs
    condense.build(blocks / condense.PREBUILT.name)
    (root / "fmus").mkdir()
    (root / "__init__.py").write_text(f'"""Private copy of mwmr_blocks and the {name} adapter (see fmus.build)."""\n')
    for src in [HERE / f for f in ADAPTER_FILES] + [HERE / f"{name}.py"]:
        (root / "fmus" / src.name).write_text(_privatise(src.read_text(), package, str(src)))
    for py in blocks.glob("*.py"):
        py.write_text(_privatise(py.read_text(), package, str(py)))
    return root


def _bytecode(root: Path) -> dict[str, bytes]:
    """The private package's bytecode, ``resources/<package>/**/__pycache__/*.pyc`` (pythonfmu's builder leaves
    ``__pycache__`` out): every instantiation in the building Python's version then loads instead of compiling
    (a quarter of a cold instantiation; under valgrind seconds).  The files are checked-hash pycs, used only
    while the source beside them hashes the same, so an edited resources folder is compiled afresh; another
    Python version ignores them (the file names carry its tag)."""
    out = {}
    for py in sorted(root.rglob("*.py")):
        # the standard place beside the source, whatever PYTHONPYCACHEPREFIX says in the building process
        pyc = py.parent / "__pycache__" / f"{py.stem}.{sys.implementation.cache_tag}.pyc"
        try:
            py_compile.compile(str(py), cfile=str(pyc), doraise=True,
                               invalidation_mode=py_compile.PycInvalidationMode.CHECKED_HASH)
        except py_compile.PyCompileError as exc:
            raise BuildError(f"the FMU code does not compile: {exc.msg}") from None
        out[f"resources/{pyc.relative_to(root.parent).as_posix()}"] = pyc.read_bytes()
    return out


def build_fmu(name: str, out_dir: Path | str | None = None, digest: str | None = None, should_stop=None) -> Path:
    """Build ``out_dir/<name>.fmu``: its code in a private package (:func:`private_package`), the model
    description completed, the native FMI layer compiled for it (:mod:`fmus.native`).  ``should_stop`` is asked
    between the stages (:func:`_checkpoint`); a compiler killed by the same Ctrl-C is an interruption too."""
    try:
        return _build_fmu(name, out_dir, digest, should_stop)
    except (BuildError, native.NativeBuildError, OSError):
        _checkpoint(should_stop)  # (the compiler died of the user's Ctrl-C: interrupted, not a broken build)
        raise


def _build_fmu(name: str, out_dir, digest, should_stop) -> Path:
    from pythonfmu.builder import FmuBuilder

    model = MODELS[name]
    digest = digest or source_hash()
    package = private_package(name, digest)
    out_dir = resolve_fmu_dir(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="mwmr_fmu_") as tmp:
        stage = Path(tmp)
        _checkpoint(should_stop)
        root = _stage_package(stage, name, package)
        _checkpoint(should_stop)
        script = stage / "script" / f"{name}.py"  # the project's module: pythonfmu introspects it at build time
        script.parent.mkdir()
        shutil.copy2(HERE / f"{name}.py", script)
        req = stage / "requirements.txt"
        req.write_text("\n".join(fmu_requirements()) + "\n")
        fmu = Path(FmuBuilder.build_FMU(script, dest=stage / "out", project_files=[root, req],
                                        canGetAndSetFMUstate=True, canSerializeFMUstate=True,
                                        canHandleVariableCommunicationStepSize=model.variable_step))
        _checkpoint(should_stop)
        binary = native.LINUX_BINARY.format(model=name)
        with zipfile.ZipFile(fmu) as z:
            xml = complete_model_description(z.read("modelDescription.xml"), model)
        process_library = native.compile_process_library(stage / native.PROCESS_SONAME).read_bytes()
        library = native.compile_layer(native.model_table(xml, package, list(FMU_RUNTIME_PACKAGES),
                                                               fmu_requirements()),
                                       stage / f"{name}.so").read_bytes()
        info = json.dumps({"model": name, "source_hash": digest, "package": package,
                           "native_layer": "mwmr-fmi FMI 2.0 co-simulation layer (fmus/csrc)"}, indent=1).encode()
        # pythonfmu's own binaries and the files only they read (the slave module's name, its copy of the script)
        pythonfmu_only = {f"resources/{name}.py", "resources/slavemodule.txt"}
        version = ET.fromstring(xml).get("version") or ""
        docs = {"documentation/index.html": documentation.index_html(model, ET.fromstring(xml).get("guid"), version,
                                                                      fmu_requirements()).encode("utf-8"),
                "documentation/licenses/LICENSE.txt": documentation.license_text().encode("utf-8"),
                "model.png": documentation.pictogram_png(model)}
        _rewrite(fmu, {"modelDescription.xml": xml.encode("utf-8"), BUILD_INFO: info, binary: library,
                       native.PROCESS_BINARY.format(platform=native.PLATFORM): process_library, **docs,
                       "resources/mwmr_boot.py": (HERE / "boot.py").read_bytes(),
                       native.PYTHON_RECORD: native.python_record().encode(), **_bytecode(root)},
                 drop=lambda entry: entry.startswith("binaries/") or entry in pythonfmu_only)
        target = out_dir / fmu.name
        partial = out_dir / f".{fmu.name}.{os.getpid()}.tmp"  # same file system: the rename is atomic
        shutil.copyfile(fmu, partial)
        os.replace(partial, target)
    return target


def build_all(out_dir: Path | str | None = None, should_stop=None) -> list[Path]:
    digest = source_hash()
    return [build_fmu(name, out_dir, digest, should_stop) for name in FMU_NAMES]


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


def ensure_built(out_dir: Path | str | None = None, should_stop=None) -> dict[str, Path]:
    """Build the FMUs in ``out_dir`` that are missing or stale; return the path of each (``should_stop``: see
    :func:`build_fmu`)."""
    out_dir = resolve_fmu_dir(out_dir)
    paths = {}
    current = source_hash()  # once for the four FMUs
    for name in FMU_NAMES:
        path = out_dir / f"{name}.fmu"
        if is_stale(path, current):
            build_fmu(name, out_dir, current, should_stop)
        paths[name] = path
    return paths
