"""The Python half of the native FMI layer's start-up (``fmus/csrc``): the build copies this file into every FMU as
``resources/mwmr_boot.py``; the layer executes it once per process and FMU binary and calls :func:`load` at every
``fmi2Instantiate`` and ``fmi2Reset``, :func:`drain` after every call that logged.

Nothing here is imported by the project itself; it runs in the host's Python (or the one the layer started), with
the FMU's resources folder as the only thing it knows about the FMU.
"""

import importlib
import importlib.util
import sys


def _import_package(resources: str, package: str):
    """The FMU's private package (``resources/<package>``), imported by its path: no ``sys.path`` entry is added,
    and an FMU of other sources (another package name) never runs this one's code."""
    if package in sys.modules:
        return sys.modules[package]
    folder = f"{resources}/{package}"
    spec = importlib.util.spec_from_file_location(package, f"{folder}/__init__.py",
                                                  submodule_search_locations=[folder])
    if spec is None or spec.loader is None:
        raise ImportError(f"the FMU's code is missing: {folder}/__init__.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[package] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[package]
        raise
    return module


def load(resources: str, package: str, model: str, requirements: str, instance_name: str, visible: bool):
    """A new slave object of the FMU's class ``<package>.fmus.<model>.<model>`` (pythonfmu's ``Fmi2Slave`` API).
    A missing requirement is named here, at instantiation, with what to install."""
    if importlib.util.find_spec("pythonfmu") is None:  # the host has none: the copy pythonfmu's builder put in the FMU
        _import_package(resources, "pythonfmu")
    missing = [r for r in requirements.split() if importlib.util.find_spec(r) is None]
    if missing:
        raise ImportError(f"the FMU needs the Python package(s) {', '.join(missing)} in the Python it runs in "
                          f"({sys.executable or 'embedded'}, Python {sys.version.split()[0]}): "
                          f"pip install -r {resources}/requirements.txt")
    try:
        _import_package(resources, package)
        cls = getattr(importlib.import_module(f"{package}.fmus.{model}"), model)
    except ImportError as exc:
        raise ImportError(f"the FMU's Python code cannot be imported ({exc}): the Python it runs in "
                          f"({sys.executable or 'embedded'}) needs the packages of {resources}/requirements.txt "
                          f"(pip install -r {resources}/requirements.txt)") from None
    return cls(instance_name=instance_name, resources=resources, visible=visible)


def drain(queue: list) -> list:
    """The queued log messages of a slave as ``(status, category, message)`` tuples; the queue is emptied."""
    out = [(int(getattr(m.status, "value", m.status)), str(m.category or ""), str(m.msg)) for m in queue]
    queue.clear()
    return out
