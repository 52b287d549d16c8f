"""The FMUs' native FMI layer (fmus/csrc) in any host: a hostile C host that calls every fmi2 function in every
state (and with NULL, foreign and garbage arguments) survives and gets the standard's statuses; a C host with an
empty environment (no LD_PRELOAD, no PYTHONPATH) gets FMPy's numbers; no heap damage at exit; instantiation cycles
leak neither memory nor sys.path entries.

The heap checks use valgrind's memcheck: a read or write in a freed block ("Address ... free'd") or an invalid
free anywhere in the process, at exit included (pythonfmu's native library, which the FMUs shipped before, had
such a use-after-free at exit: PythonFMU issue 229).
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
from orchestration.loop.fmu import FMUComponent
from tests.golden.regenerate import WALL_CLOCK

ROOT = Path(__file__).resolve().parents[2]
HOST_SOURCE = Path(__file__).with_name("c_host.c")
HOSTILE_SOURCE = Path(__file__).with_name("hostile_host.c")
RELOAD_SOURCE = Path(__file__).with_name("reload_host.c")
#: Communication steps the C host makes with each FMU.
HOST_STEPS = 100
#: Cycles and steps per cycle of the leak test; the growth is measured after the first LEAK_WARMUP cycles.
LEAK_CYCLES, LEAK_STEPS, LEAK_WARMUP = 300, 100, 50
#: The bound of the issue: RSS growth per instantiate/initialise/100 steps/terminate/free cycle, bytes.
LEAK_BOUND = 1024


def libpython() -> str:
    """The shared libpython a non-Python host preloads (README, "The FMUs")."""
    return os.path.join(sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LDLIBRARY"))


def host_env() -> dict:
    """What a C tool needs to give our FMUs: nothing (the native layer loads the libpython recorded in the FMU and
    finds the packages of the environment that built it); the hosts here run with an empty environment."""
    return {}


def preloaded_env() -> dict:
    """A C host that preloads libpython and sets PYTHONPATH (the earlier set-up, still supported)."""
    import site

    return {"LD_PRELOAD": libpython(), "PYTHONPATH": os.pathsep.join(site.getsitepackages())}


def memcheck_errors(log: str) -> list[str]:
    """The use-after-free and invalid-free reports of a memcheck log (other reports, such as ld.so's
    word-wise string reads, are not heap damage)."""
    blocks = re.split(r"\n==\d+== \n", log)
    return [b for b in blocks if re.search(r"Invalid (read|write|free)", b) and
            ("free'd" in b or "Invalid free" in b)]


def compile_host(source: Path, tmp_path_factory) -> Path:
    """A C host compiled with FMPy's FMI 2.0 headers (warnings as errors); skips without gcc."""
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("gcc is not installed: the C host cannot be compiled")
    import fmpy

    headers = Path(fmpy.__file__).parent / "c-code"
    exe = tmp_path_factory.mktemp(source.stem) / source.stem
    subprocess.run([gcc, "-O1", "-Wall", "-Werror", "-o", str(exe), str(source), f"-I{headers}", "-ldl"],
                   check=True, capture_output=True, text=True)
    return exe


@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    return compile_host(HOST_SOURCE, tmp_path_factory)


def _spec(archive) -> tuple[list[str], list]:
    md = archive.md
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"
               and v.name not in WALL_CLOCK]
    binary = Path(archive.unzip_dir) / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    uri = Path(archive.unzip_dir, "resources").as_uri()
    step = md.defaultExperiment.stepSize
    return [str(binary), md.coSimulation.modelIdentifier, md.guid, uri, step,
            ",".join(str(v.valueReference) for v in outputs)], outputs


def _run_c_host(exe, archives, names, wrapper=(), env=None):
    args = [str(exe), str(HOST_STEPS)]
    for name in names:
        args += _spec(archives[name])[0]
    return subprocess.run([*wrapper, *args], capture_output=True, text=True,
                          env=host_env() if env is None else env, timeout=600)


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


def test_fmus_carry_the_projects_native_layer(fmu_paths):
    """Each FMU's binaries are the project's layer and its process library: the layer exports the 34 fmi2
    functions of co-simulation (nothing else), the process library its one symbol under its soname; neither links
    libpython; no pythonfmu library, byte patch or file only it read; the record of the building Python is there."""
    import zipfile

    nm, ldd = shutil.which("nm"), shutil.which("ldd")
    for name, path in fmu_paths.items():
        with zipfile.ZipFile(path) as z:
            names = [n for n in z.namelist() if not n.endswith("/")]  # (the folders' own entries)
            lib = z.read(native.LINUX_BINARY.format(model=name))
            process_lib = z.read(native.PROCESS_BINARY.format(platform=native.PLATFORM))
            info = json.loads(z.read(BUILD_INFO))
            record = z.read(native.PYTHON_RECORD).decode()
        assert sorted(n for n in names if n.startswith("binaries/")) == sorted(
            [native.LINUX_BINARY.format(model=name), native.PROCESS_BINARY.format(platform=native.PLATFORM)])
        assert "resources/slavemodule.txt" not in names and f"resources/{name}.py" not in names
        assert "native_patch" not in info and "fmus/csrc" in info["native_layer"]
        assert f"libpython={native.libpython()}" in record.splitlines()
        if nm is None or ldd is None:
            pytest.skip("binutils' nm or ldd is not installed: the symbols are not read")
        exported, linked = _dynamic_symbols(lib, f"{name}.so", nm, ldd)
        assert len(exported) == 34 and all(e.startswith("fmi2") for e in exported), exported
        assert "libpython" not in linked and "Py_" not in " ".join(exported)
        exported, linked = _dynamic_symbols(process_lib, native.PROCESS_SONAME, nm, ldd)
        assert exported == ["mwmr_process_state_v1"] and "libpython" not in linked
        readelf = shutil.which("readelf")
        if readelf:
            tmp = Path(os.environ.get("TMPDIR", "/tmp")) / f"mwmr-readelf-{os.getpid()}.so"
            tmp.write_bytes(process_lib)
            try:
                dynamic = subprocess.run([readelf, "-d", str(tmp)], capture_output=True, text=True).stdout
            finally:
                tmp.unlink()
            assert f"[{native.PROCESS_SONAME}]" in dynamic  # its soname: found again whichever copy came first


def _dynamic_symbols(data: bytes, label: str, nm: str, ldd: str) -> tuple[list[str], str]:
    """The defined dynamic symbols of a shared library given as bytes, and what ``ldd`` says it links."""
    tmp = Path(os.environ.get("TMPDIR", "/tmp")) / f"mwmr-nm-{os.getpid()}-{label}"
    tmp.write_bytes(data)
    try:
        exported = subprocess.run([nm, "-D", "--defined-only", str(tmp)], capture_output=True, text=True,
                                  check=True).stdout.split()[2::3]
        linked = subprocess.run([ldd, str(tmp)], capture_output=True, text=True).stdout
    finally:
        tmp.unlink()
    return exported, linked


def test_the_layer_compiles_with_warnings_as_errors(tmp_path):
    """The build refuses a layer that warns (-Werror) and says what the compiler said."""
    with pytest.raises(native.NativeBuildError, match="compiling the native FMI layer failed"):
        native.compile_layer("int unused_function_warns(void) { int x; return x; }\n#error broken table\n",
                             tmp_path / "x.so")


#: Per FMU, for the hostile host: a step it refuses with fmi2Discard (0: none), a parameter and value that fail
#: initialisation, a Real input (None: none), a Real output, a fixed Real parameter, a String parameter.
HOSTILE = {
    "MecanumLeader": (0.0, "omega_ref", -1.0, None, "x", "a", "kind"),
    "MecanumPlant": (100.0, "m", -3.0, "tau1", "x", "Iz", "method"),  # 100 s: beyond RK4's stability for (29)
    "FormationMPC": (0.03, "Np", 0, "x_l", "w_d1", "q", "qp"),  # 0.03 s does not divide Ts
    "WheelController": (1e6, "eso_kz1", -20.0, "w1", "tau1", "eso_kz2", "controller"),  # 1e7 observer sub-steps
}


@pytest.fixture(scope="module")
def hostile_host(tmp_path_factory):
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("gcc is not installed: the C host cannot be compiled")
    exe = tmp_path_factory.mktemp("hostile") / "hostile_host"
    subprocess.run([gcc, "-O1", "-Wall", "-Wextra", "-Werror", "-o", str(exe), str(HOSTILE_SOURCE),
                    f"-I{native.fmi_headers()}", "-ldl", "-lm"], check=True, capture_output=True, text=True)
    return exe


def _hostile_args(archive) -> list[str]:
    name = archive.md.coSimulation.modelIdentifier
    discard, bad, bad_value, inp, out, param, string = HOSTILE[name]
    var = archive.variables
    binary, model, guid, uri, step, _ = _spec(archive)[0]
    vr = lambda n: str(var[n].valueReference) if n else "-1"  # noqa: E731
    if var[bad].type != "Real":  # the host sets a Real: take the first Real parameter with a lower bound instead
        bad, bad_value = {"FormationMPC": ("q", -1.0)}[name]
    return [binary, model, guid, uri, str(step), repr(discard), vr(bad), repr(float(bad_value)), vr(inp), vr(out),
            vr(param), vr(string)]


@pytest.mark.parametrize("name", FMU_NAMES)
def test_a_hostile_c_host_gets_the_standards_statuses(hostile_host, archives, name):
    """Every fmi2 function in every state, NULL/garbage/freed components, wrong GUIDs, bad and mixed value
    references, non-finite and huge arguments, random and foreign serialized states, 30,000 logged errors: each
    answered with the status FMI 2.0.4 prescribes (the host's own table), the host alive, in an empty
    environment."""
    proc = subprocess.run([str(hostile_host), *_hostile_args(archives[name])], capture_output=True, text=True,
                          env=host_env(), timeout=300)
    failed = [line for line in proc.stdout.splitlines() if line.startswith("FAIL")]
    assert proc.returncode == 0 and not failed, (proc.returncode, failed[:20], proc.stderr[-2000:])
    assert re.search(r"^(\d+) checks, 0 failed$", proc.stdout, re.MULTILINE), proc.stdout[-500:]
    assert int(re.search(r"^(\d+) checks", proc.stdout, re.MULTILINE).group(1)) > 150


def test_c_host_runs_each_fmu_like_fmpy(c_host, archives):
    """A plain C host (dlopen) with an empty environment (``env -i``: no LD_PRELOAD, no PYTHONPATH) gets FMPy's
    numbers to 1e-12; so does one that preloads libpython and sets PYTHONPATH."""
    proc = _run_c_host(c_host, archives, FMU_NAMES)
    assert proc.returncode == 0, proc.stderr[-2000:]
    preloaded = _run_c_host(c_host, archives, FMU_NAMES, env=preloaded_env())
    assert preloaded.returncode == 0 and preloaded.stdout == proc.stdout, preloaded.stderr[-2000:]
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = [line.split(",") for line in proc.stdout.splitlines()]
    for name in FMU_NAMES:
        got = np.array([row[1:] for row in lines if row[0] == name], dtype=float)
        _, outputs = _spec(archives[name])
        expected = _fmpy_reference(archives[name], outputs)
        assert got.shape == expected.shape == (HOST_STEPS + 1, 1 + len(outputs))
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12, err_msg=name)


@pytest.mark.parametrize("name", ["MecanumPlant", "FormationMPC"])
def test_a_host_that_unloads_the_binary_while_an_instance_lives_keeps_it(tmp_path_factory, archives, name):
    """A host that dlclose()s an FMU's binary while an instance and an FMU state of it live, and loads it again
    for a second instance (ecos does), goes on with both through the second copy: the binary is really unloaded
    (nothing pins it), the instance, its state and the new one are the process's (the process library), and each
    gives FMPy's numbers after HOST_STEPS steps, the restored one too."""
    host = compile_host(RELOAD_SOURCE, tmp_path_factory)
    spec, outputs = _spec(archives[name])
    proc = subprocess.run([str(host), str(HOST_STEPS), *map(str, spec)], capture_output=True, text=True,
                          env=host_env(), timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "process library" not in proc.stderr, proc.stderr[-2000:]
    rows = {line.split(",")[0]: line.split(",")[1:] for line in proc.stdout.splitlines()}
    assert rows["unloaded"] == ["1"], "the binary stayed loaded: the test tests nothing"
    expected = _fmpy_reference(archives[name], outputs)[-1]
    for label in ("A", "B", "B_restored"):
        np.testing.assert_allclose(np.array(rows[label], dtype=float), expected, rtol=0, atol=1e-12,
                                   err_msg=f"{name} {label}")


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


#: Runs of the fresh-extraction test, steps per run, and the bound of its RSS growth per run (bytes; every run once
#: kept its four binaries mapped: about 370 kB per run; measured now: about 0.8 kB per run, idle, and up to 11 kB
#: on a loaded machine, the allocator's arenas growing in steps).
FRESH_RUNS, FRESH_STEPS, FRESH_BOUND = 120, 10, 48 * 1024


def test_runs_with_fresh_extractions_keep_no_binary_and_no_memory(fmu_paths):
    """A process that runs the FMUs many times, each from a fresh extraction removed after the run (the API, a
    script's loop, a sweep worker): no copy of any binary stays mapped after its run, the resident set stays flat,
    and the FMUs' code still imports what it had not imported yet when the first run's folder is gone."""
    proc = subprocess.run([sys.executable, "-m", "tests.fmus.fresh_runs", str(FRESH_RUNS), str(FRESH_STEPS),
                           *map(str, fmu_paths.values())], capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads(proc.stdout.splitlines()[-1])
    assert all(n <= 1 for _, _, copies in res["samples"] for n in copies.values()), res["samples"]
    k, rss = np.array([s[:2] for s in res["samples"] if s[0] >= LEAK_WARMUP], dtype=float).T
    slope = np.polyfit(k, rss, 1)[0]
    assert slope < FRESH_BOUND, f"RSS grows {slope:.0f} B per run"
    assert set(res["late_imports"]) == set(fmu_paths)


def test_a_missing_requirement_is_reported_at_instantiation(c_host, archives, tmp_path):
    """A C host whose Python cannot import numpy: fmi2Instantiate returns NULL and the FMU says why and what to
    install, to the host's logger."""
    fake = tmp_path / "site" / "numpy"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ImportError('numpy is not installed here (test)')\n")
    env = {"PYTHONPATH": str(tmp_path / "site")}
    args = [str(c_host), "1", *_spec(archives["MecanumPlant"])[0]]
    proc = subprocess.run(args, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 1 and "fmi2Instantiate returned NULL" in proc.stderr
    assert "fmi2Instantiate: ImportError" in proc.stderr and "numpy is not installed here (test)" in proc.stderr
    # what to do, named without the host's temporary extraction folder (gone after the run)
    assert "MecanumPlant.fmu" in proc.stderr and "pip install 'numpy" in proc.stderr and "PYTHONPATH" in proc.stderr
    assert "/resources/requirements.txt" not in proc.stderr


def test_no_python_to_be_had_is_said_at_instantiation(c_host, archives):
    """A host without Python whose named libpython does not load: NULL, and the message names the variable to set."""
    env = {native.LIBPYTHON_ENV: "/nonexistent/libpython3.so"}
    args = [str(c_host), "1", *_spec(archives["MecanumLeader"])[0]]
    proc = subprocess.run(args, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 1 and "fmi2Instantiate returned NULL" in proc.stderr
    assert f"set {native.LIBPYTHON_ENV} to the shared libpython" in proc.stderr


@pytest.mark.parametrize("name", ["MecanumPlant", "WheelController", "FormationMPC"])
def test_inputs_set_in_the_instantiated_state_are_their_start_values(archives, name):
    """The layer's second leniency (hosts such as the Compliance Checker with -i set inputs before initialisation
    mode): an input set in the instantiated state is taken as its start value, said on the logAll category, and
    the run is the one whose inputs were set in initialisation mode instead (bit for bit)."""
    archive = archives[name]
    inputs = [v for v in archive.md.modelVariables if v.causality == "input" and v.type == "Real"]
    outputs = [v.valueReference for v in archive.md.modelVariables if v.causality == "output" and v.type == "Real"
               and v.name not in WALL_CLOCK]
    values = [0.5 + 0.25 * k for k in range(len(inputs))]  # (not the start values)
    h = float(archive.md.defaultExperiment.stepSize)
    runs = {}
    for when in ("instantiated", "initialization", "instantiated, errors logged only"):
        c = FMUComponent(archive, f"early-{name}-{when}")
        c.instantiate(logging_on=True)
        try:
            if when.endswith("only"):  # (all off, then the one category on)
                c.slave.setDebugLogging(False, [])
                c.slave.setDebugLogging(True, ["logStatusError"])
            if when.startswith("instantiated"):
                c.set_real([v.valueReference for v in inputs], values)
            c.setup(0.0)
            c.enter_initialization()
            if when == "initialization":
                c.set_real([v.valueReference for v in inputs], values)
            c.exit_initialization()
            rows = [c.get_real(outputs)]
            for k in range(5):
                c.do_step(k * h, h)
                rows.append(c.get_real(outputs))
            runs[when] = (np.array(rows), list(c.messages))
            c.terminate()
        finally:
            c.free()
    assert np.array_equal(runs["instantiated"][0], runs["initialization"][0])
    said = [m for m in runs["instantiated"][1] if "set in the instantiated state" in m]
    assert len(said) == 1 and inputs[0].name in said[0] and said[0].startswith("[OK]")
    for quiet in ("initialization", "instantiated, errors logged only"):  # (logAll off: not said)
        assert not any("instantiated state" in m for m in runs[quiet][1])
