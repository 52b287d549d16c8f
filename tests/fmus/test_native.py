"""The FMUs in any host: no heap damage at exit (pythonfmu's use-after-free, PythonFMU issue 229, fixed by
the build), a C host gets FMPy's numbers, and instantiation cycles leak neither memory nor sys.path entries.

The heap checks use valgrind's memcheck: a read or write in a freed block ("Address ... free'd") or an invalid
free anywhere in the process, at exit included.  Before the fix each of them reports the invalid read in
``finalizePythonInterpreter`` called from ``_dl_fini``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest

from fmus import FMU_NAMES, native
from fmus.build import BUILD_INFO
from orchestration.fmu import FMUComponent
from tests.golden.regenerate import WALL_CLOCK

ROOT = Path(__file__).resolve().parents[2]
HOST_SOURCE = Path(__file__).with_name("c_host.c")
#: Communication steps the C host makes with each FMU.
HOST_STEPS = 100
#: Cycles and steps per cycle of the leak test; the growth is measured after the first LEAK_WARMUP cycles.
LEAK_CYCLES, LEAK_STEPS, LEAK_WARMUP = 300, 100, 50
#: The bound of the issue: RSS growth per cycle after the warm-up, bytes.
LEAK_BOUND = 2048


def libpython() -> str:
    """The shared libpython a non-Python host preloads (README, "The FMUs")."""
    return os.path.join(sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LDLIBRARY"))


def host_env() -> dict:
    """The environment the README tells a C tool to give our FMUs: libpython preloaded, PYTHONPATH."""
    import site

    env = dict(os.environ)
    env["LD_PRELOAD"] = libpython()
    env["PYTHONPATH"] = os.pathsep.join(site.getsitepackages())
    return env


def memcheck_errors(log: str) -> list[str]:
    """The use-after-free and invalid-free reports of a memcheck log (other reports, such as ld.so's
    word-wise string reads, are not heap damage)."""
    blocks = re.split(r"\n==\d+== \n", log)
    return [b for b in blocks if re.search(r"Invalid (read|write|free)", b) and
            ("free'd" in b or "Invalid free" in b)]


@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("gcc is not installed: the C host cannot be compiled")
    import fmpy

    headers = Path(fmpy.__file__).parent / "c-code"
    exe = tmp_path_factory.mktemp("c_host") / "c_host"
    subprocess.run([gcc, "-O1", "-Wall", "-Werror", "-o", str(exe), str(HOST_SOURCE), f"-I{headers}", "-ldl"],
                   check=True, capture_output=True, text=True)
    return exe


def _spec(archive) -> tuple[list[str], list]:
    md = archive.md
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"
               and v.name not in WALL_CLOCK]
    binary = Path(archive.unzip_dir) / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    uri = Path(archive.unzip_dir, "resources").as_uri()
    step = md.defaultExperiment.stepSize
    return [str(binary), md.coSimulation.modelIdentifier, md.guid, uri, step,
            ",".join(str(v.valueReference) for v in outputs)], outputs


def _run_c_host(exe, archives, names, wrapper=()):
    args = [str(exe), str(HOST_STEPS)]
    for name in names:
        args += _spec(archives[name])[0]
    return subprocess.run([*wrapper, *args], capture_output=True, text=True, env=host_env(), timeout=600)


def _fmpy_reference(archive, outputs) -> np.ndarray:
    """The C host's sequence through FMPy (the project's FMU2Slave wrapper): default parameters and inputs,
    HOST_STEPS steps."""
    h = float(archive.md.defaultExperiment.stepSize)
    c = FMUComponent(archive, f"ref-{archive.md.coSimulation.modelIdentifier}")
    vrs = [v.valueReference for v in outputs]
    c.instantiate()
    try:
        c.setup(0.0)
        c.enter_initialization()
        c.exit_initialization()
        rows = [[0.0, *c.get_real(vrs)]]
        for k in range(HOST_STEPS):
            c.do_step(k * h, h)
            rows.append([(k + 1) * h, *c.get_real(vrs)])
        c.terminate()
    finally:
        c.free()
    return np.array(rows)


def test_build_patches_the_native_library(fmu_paths):
    import zipfile

    for name, path in fmu_paths.items():
        with zipfile.ZipFile(path) as z:
            lib = z.read(native.LINUX_BINARY.format(model=name))
            info = json.loads(z.read(BUILD_INFO))
        patch = native.PATCHES[0]
        assert native._sha(lib) == patch.patched_sha256
        assert lib[patch.offset:patch.offset + len(patch.new)] == patch.new
        assert info["native_patch"] == patch.what
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("binutils' nm is not installed: the symbol address is not cross-checked")
    # an independent reading of the symbol table: onLibraryUnload starts with endbr64, then ret
    with zipfile.ZipFile(next(iter(fmu_paths.values()))) as z:
        lib = z.read(native.LINUX_BINARY.format(model=next(iter(fmu_paths))))
    tmp = Path(os.environ.get("TMPDIR", "/tmp")) / f"mwmr-nm-{os.getpid()}.so"
    tmp.write_bytes(lib)
    try:
        table = subprocess.run([nm, str(tmp)], capture_output=True, text=True, check=True).stdout
    finally:
        tmp.unlink()
    address = int(next(line.split()[0] for line in table.splitlines() if line.endswith(patch.symbol)), 16)
    assert lib[address:address + 5] == bytes.fromhex("f30f1efac3")


def test_patch_refuses_unknown_binaries():
    patch = native.PATCHES[0]
    with pytest.raises(native.NativePatchError, match="unknown pythonfmu native library"):
        native.patched(b"\x7fELF not a known library")
    wrong = bytearray(patch.offset + 16)
    with pytest.raises(native.NativePatchError, match="expected e937dcffff"):
        native._apply(patch, bytes(wrong))


def test_c_host_runs_each_fmu_like_fmpy(c_host, archives):
    """A plain C host (dlopen, libpython preloaded, PYTHONPATH) gets FMPy's numbers to 1e-12."""
    proc = _run_c_host(c_host, archives, FMU_NAMES)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = [line.split(",") for line in proc.stdout.splitlines()]
    for name in FMU_NAMES:
        got = np.array([row[1:] for row in lines if row[0] == name], dtype=float)
        _, outputs = _spec(archives[name])
        expected = _fmpy_reference(archives[name], outputs)
        assert got.shape == expected.shape == (HOST_STEPS + 1, 1 + len(outputs))
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12, err_msg=name)


@pytest.fixture(scope="module")
def valgrind():
    exe = shutil.which("valgrind")
    if exe is None:
        pytest.skip("valgrind is not installed (apt-get install -y valgrind): the heap is not checked")
    # what is checked is addressability (reads, writes and frees of freed blocks); definedness tracking and the
    # leak scan at exit are off (about a quarter of memcheck's time; leaks are measured by RSS below)
    return [exe, "--tool=memcheck", "--error-limit=no", "--undef-value-errors=no", "--leak-check=no"]


@pytest.fixture(scope="module")
def memcheck(c_host, archives, fmu_paths, valgrind, tmp_path_factory):
    """Both heap checks, run side by side (about 30 s each under memcheck): the C host with all four FMUs in
    one process (torn down at its exit), and a short FMU-engine ``mwmr run``.  Returns, per check, the
    process, its stderr and the use-after-free reports of its memcheck log."""
    tmp = tmp_path_factory.mktemp("memcheck")
    host = [str(c_host), str(HOST_STEPS)]
    for name in FMU_NAMES:
        host += _spec(archives[name])[0]
    fmu_dir = next(iter(fmu_paths.values())).parent
    run = [sys.executable, "-m", "orchestration.cli", "run", "paper", "--stop-time", "0.1", "--no-figures",
           "--out", str(tmp / "run"), "--fmu-dir", str(fmu_dir), "--quiet"]
    procs = {}
    for key, cmd, env in (("c_host", host, host_env()), ("fmu_engine", run, dict(os.environ))):
        env = {**env, "PYTHONMALLOC": "malloc"}  # memcheck sees every Python object as a heap block
        log = tmp / f"{key}.log"
        procs[key] = (subprocess.Popen([*valgrind, f"--log-file={log}", *cmd], stdout=subprocess.DEVNULL,
                                       stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT), log)
    out = {}
    for key, (proc, log) in procs.items():
        _, err = proc.communicate(timeout=900)
        out[key] = (proc.returncode, err, memcheck_errors(log.read_text()))
    return out


UAF_SOURCE = """#include <stdio.h>
#include <stdlib.h>
int main(void) { int *p = malloc(64); p[1] = 1; free(p); printf("%d\\n", p[1]); return 0; }
"""


def test_memcheck_as_configured_reports_a_use_after_free(valgrind, tmp_path):
    """The heap check can fail: with the options above, memcheck still reports a read of a freed block, and
    memcheck_errors picks it out."""
    src, exe, log = tmp_path / "uaf.c", tmp_path / "uaf", tmp_path / "uaf.log"
    src.write_text(UAF_SOURCE)
    subprocess.run(["gcc", "-O0", "-o", str(exe), str(src)], check=True)
    subprocess.run([*valgrind, f"--log-file={log}", str(exe)], check=True, capture_output=True)
    assert memcheck_errors(log.read_text()), log.read_text()[-2000:]


@pytest.mark.xdist_group("memcheck")
@pytest.mark.parametrize("check", ["c_host", "fmu_engine"])
def test_no_heap_damage_at_exit(memcheck, check):
    """No use-after-free or invalid free, at exit included: in a C host loading all four FMUs, and in an
    FMU-engine ``mwmr run`` (Python host, FMPy)."""
    returncode, stderr, errors = memcheck[check]
    assert returncode == 0, stderr[-2000:]
    assert not errors, errors[0]


@pytest.mark.parametrize("name", FMU_NAMES)
def test_instantiation_cycles_leak_neither_memory_nor_sys_path(fmu_paths, name):
    proc = subprocess.run([sys.executable, "-m", "tests.fmus.leak_cycles", str(fmu_paths[name]), str(LEAK_CYCLES),
                           str(LEAK_STEPS)], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads(proc.stdout.splitlines()[-1])
    assert res["sys_path_unchanged"], res["added"]
    k, rss = np.array([s for s in res["samples"] if s[0] >= LEAK_WARMUP], dtype=float).T
    slope = np.polyfit(k, rss, 1)[0]  # bytes per cycle, least squares over the samples after the warm-up
    assert slope < LEAK_BOUND, f"{name}: RSS grows {slope:.0f} B per cycle"


def test_a_missing_requirement_is_reported_at_instantiation(c_host, archives, tmp_path):
    """A C host whose Python cannot import numpy: fmi2Instantiate fails and the FMU says why on stderr (pythonfmu
    would tell only a host with logging on)."""
    fake = tmp_path / "site" / "numpy"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ImportError('numpy is not installed here (test)')\n")
    env = host_env()
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path / "site"), env["PYTHONPATH"]])
    args = [str(c_host), "1", *_spec(archives["MecanumPlant"])[0]]
    proc = subprocess.run(args, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 1 and "fmi2Instantiate returned NULL" in proc.stderr
    assert "FMU MecanumPlant: its Python code cannot be imported (numpy is not installed here (test))" in proc.stderr
    assert "requirements.txt" in proc.stderr
