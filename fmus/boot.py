"""The Python half of the native layer's Python binding (``fmus/csrc/mwmr_pyslave.c``): the build copies this file
into every FMU as ``resources/mwmr_boot.py``; the binding executes it in a fresh namespace at every
``fmi2Instantiate`` (nothing of it is kept per process or per binary, so an unloaded binary loses nothing), calls
:func:`load` (the slave interface's ``create``), and :func:`drain` after every operation that logged.

Nothing here is imported by the project itself; it runs in the host's Python (or the one the layer started), with
the FMU's resources folder as the only thing it knows about the FMU.
"""

import importlib
import importlib.util
import os
import sys


def _import_package(resources: str, package: str):
    """The FMU's private package (``resources/<package>``), imported by its path: no ``sys.path`` entry is added,
    and an FMU of other sources (another package name) never runs this one's code.  The package is one per process
    (its name carries the hash of its sources); when the folder it was first imported from is gone (a host that
    extracts the FMU afresh for every run and removes the folder after it), it and its subpackages import what they
    have not imported yet from this instance's folder (:func:`_rebase`)."""
    folder = f"{resources}/{package}"
    if package in sys.modules:
        module = sys.modules[package]
        if not all(os.path.isdir(p) for p in getattr(module, "__path__", ())):
            _rebase(package, folder)
        return module
    spec = importlib.util.spec_from_file_location(package, f"{folder}/__init__.py",
                                                  submodule_search_locations=[folder])
    if spec is None or spec.loader is None:
        raise ImportError(f"the FMU's code resources/{package}/__init__.py is missing (an incomplete extraction of "
                          f"the .fmu?)")
    module = importlib.util.module_from_spec(spec)
    sys.modules[package] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[package]
        raise
    return module


def _rebase(package: str, folder: str) -> None:
    """Point the search paths of ``package`` and its imported subpackages at ``folder`` (the same sources)."""
    old = sys.modules[package].__path__[0]
    for name, module in list(sys.modules.items()):
        if name == package or name.startswith(package + "."):
            path = getattr(module, "__path__", None)
            if path is not None:
                path[:] = [folder + p[len(old):] if p.startswith(old) else p for p in path]


def _python() -> str:
    """The Python the FMU runs in, for messages."""
    where = sys.executable or f"embedded, prefix {sys.prefix}"
    return f"{where}, Python {sys.version.split()[0]}"


def _remedy(model: str, pip_requirements: str) -> str:
    quoted = " ".join(f"'{r}'" for r in pip_requirements.split())
    return (f"install them into that Python (pip install {quoted}), or name a Python that has them: PYTHONPATH for "
            f"its packages, MWMR_FMU_LIBPYTHON for its shared libpython in a host without Python (the {model}.fmu "
            f"documentation, 'What a host needs')")


def load(resources: str, package: str, model: str, requirements: str, pip_requirements: str, instance_name: str,
         visible: bool):
    """A new slave of the FMU's class ``<package>.fmus.<model>.<model>`` (:meth:`fmus.slave.Slave.create`).  A
    missing requirement is named here, at instantiation, with what to install or set."""
    if importlib.util.find_spec("pythonfmu") is None:  # the host has none: the copy pythonfmu's builder put in the FMU
        _import_package(resources, "pythonfmu")
    missing = [r for r in requirements.split() if importlib.util.find_spec(r) is None]
    if missing:
        raise ImportError(f"{model}.fmu needs the Python package(s) {', '.join(missing)} in the Python it runs in "
                          f"({_python()}): {_remedy(model, pip_requirements)}")
    try:
        _import_package(resources, package)
        cls = getattr(importlib.import_module(f"{package}.fmus.{model}"), model)
    except ImportError as exc:
        raise ImportError(f"{model}.fmu: its Python code cannot be imported ({exc}) in the Python it runs in "
                          f"({_python()}): {_remedy(model, pip_requirements)}") from None
    return cls.create(instance_name, resources, visible)


def drain(queue: list) -> list:
    """The queued log messages of a slave as ``(status, category, message)`` tuples; the queue is emptied."""
    out = [(int(getattr(m.status, "value", m.status)), str(m.category or ""), str(m.msg)) for m in queue]
    queue.clear()
    return out
