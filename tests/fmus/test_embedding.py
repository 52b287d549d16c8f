"""The native layer's embedding never takes its host down, in hosts as they are found on other machines: another
libpython already loaded, a Python tree moved elsewhere, a Python too old, no UTF-8 locale with a non-ASCII path,
several different FMUs instantiated at the same moment from threads, a Ctrl-C inside the FMU's code, an archive
extracted by root and used by another user, and inputs that once gave misleading messages.  Each case: the host
process survives (exit 0 or 1, never a signal) and gets a message that names the cause."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import sysconfig
import tempfile
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fmus import FMU_NAMES, native
from fmus.build import EXECUTABLE_MODE, FILE_MODE, FOLDER_MODE

from .test_native import HOST_STEPS, _run_c_host, _spec, c_host  # noqa: F401 - (c_host: the fixture)

ROOT = Path(__file__).resolve().parents[2]
PYENV = Path(os.environ.get("PYENV_ROOT", Path.home() / ".pyenv")) / "versions"
THREADS_SOURCE = Path(__file__).with_name("threads_host.c")
#: Processes per case of the threaded start (the defect it guards against crashed 21 of 21).
THREAD_RUNS = 20
#: Steps each thread makes after its instantiation.
THREAD_STEPS = 3


def other_python(minor: int) -> Path | None:
    """The shared libpython of a pyenv CPython 3.minor other than this one, if installed."""
    for version in sorted(PYENV.glob(f"3.{minor}.*")) if PYENV.is_dir() else ():
        lib = version / "lib" / f"libpython3.{minor}{'m' if minor < 8 else ''}.so"
        if lib.is_file():
            return lib
    return None


def survived(proc) -> bool:
    """The host ended by itself: exit 0 or 1, not killed by a signal (negative) or abort (134)."""
    return proc.returncode in (0, 1)


def _one_host(c_host, archives, name, env, steps=1):  # noqa: F811
    args = [str(c_host), str(steps), *_spec(archives[name])[0]]
    return subprocess.run(args, capture_output=True, text=True, env=env, timeout=300)


@pytest.mark.parametrize("minor", [9, 6])
def test_a_python_too_old_is_named_before_any_python_runs(c_host, archives, minor):  # noqa: F811
    lib = other_python(minor)
    if lib is None:
        pytest.skip(f"no shared libpython 3.{minor} here (pyenv)")
    proc = _one_host(c_host, archives, "MecanumLeader", {native.LIBPYTHON_ENV: str(lib)})
    assert survived(proc) and proc.returncode == 1, proc.stderr[-2000:]
    assert "MecanumLeader.fmu needs Python 3.10 to 3.13" in proc.stderr and f"Python 3.{minor}." in proc.stderr
    assert "SyntaxError" not in proc.stderr and "numpy" not in proc.stderr.lower()


def test_another_libpython_preloaded_is_used_with_its_own_home(c_host, archives):  # noqa: F811
    """A host that has loaded another Python (here 3.12, the FMU was built with this one): it starts with its own
    standard library (no 'Failed to import encodings'), not with the record's site folders (another version's
    numpy), and says what that Python lacks."""
    lib = other_python(12 if sys.version_info[:2] != (3, 12) else 13)
    if lib is None:
        pytest.skip("no other shared libpython 3.12/3.13 here (pyenv)")
    proc = _one_host(c_host, archives, "MecanumPlant", {"LD_PRELOAD": str(lib)})
    assert survived(proc), (proc.returncode, proc.stderr[-2000:])
    assert "Fatal Python error" not in proc.stderr
    if proc.returncode == 1:  # that Python has not the packages: named, with what to install or set
        assert "MecanumPlant.fmu needs the Python package(s)" in proc.stderr, proc.stderr[-2000:]
        assert f"Python {lib.parent.parent.name}" in proc.stderr and "PYTHONPATH" in proc.stderr


def _moved_python(tmp: Path) -> Path:
    """This Python's library and standard library in another folder (the library copied, the standard library
    hard-linked where it can be), as if moved: the record names the original."""
    prefix = Path(sys.base_prefix)
    minor = f"python{sys.version_info[0]}.{sys.version_info[1]}"
    lib = Path(native.libpython())
    (tmp / "lib").mkdir(parents=True)
    shutil.copy2(lib, tmp / "lib" / lib.name)

    def link(src, dst):
        try:
            os.link(src, dst)
        except OSError:
            shutil.copy2(src, dst)

    shutil.copytree(prefix / "lib" / minor, tmp / "lib" / minor, copy_function=link,
                    ignore=shutil.ignore_patterns("site-packages", "test", "__pycache__", "idlelib", "tkinter"))
    return tmp / "lib" / lib.name


def test_a_moved_python_named_by_the_variable_runs_the_fmus(c_host, archives, tmp_path):  # noqa: F811
    """MWMR_FMU_LIBPYTHON names a libpython in another tree (PYTHONPATH the packages): its home follows from its own
    location, and the C host gets the numbers of the usual run."""
    if native.libpython() is None:
        pytest.skip("this Python has no shared libpython")
    import site

    lib = _moved_python(tmp_path / "moved python")
    env = {native.LIBPYTHON_ENV: str(lib), "PYTHONPATH": os.pathsep.join(site.getsitepackages())}
    moved = _run_c_host(c_host, archives, FMU_NAMES, env=env)
    usual = _run_c_host(c_host, archives, FMU_NAMES)
    assert moved.returncode == 0 and usual.returncode == 0, moved.stderr[-2000:]
    assert moved.stdout == usual.stdout


def test_no_utf8_locale_and_a_non_ascii_path(c_host, fmu_paths, archives, tmp_path):  # noqa: F811
    """LANG=C (a service unit, env -i) and an FMU extracted under a folder with spaces and non-ASCII characters:
    the embedded interpreter runs in UTF-8 mode, the path reaches Python intact."""
    from orchestration.loop.fmu import FMUArchive

    where = tmp_path / "Ordner mit Leerzeichen – ü ß é 機"
    where.mkdir()
    odd = {name: FMUArchive(fmu_paths[name], where) for name in ("MecanumPlant", "FormationMPC")}
    try:
        env = {"LANG": "C", "LC_ALL": "C"}
        got = _run_c_host(c_host, odd, list(odd), env=env)
        usual = _run_c_host(c_host, archives, list(odd))
        assert got.returncode == 0, got.stderr[-2000:]
        assert got.stdout == usual.stdout
    finally:
        for a in odd.values():
            a.cleanup()


@pytest.fixture(scope="module")
def threads_host(tmp_path_factory):
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("gcc is not installed: the C host cannot be compiled")
    folder = tmp_path_factory.mktemp("threads")
    out = {}
    for kind, flags in (("plain", []), ("asan", ["-fsanitize=address", "-fno-omit-frame-pointer"])):
        exe = folder / f"threads_host_{kind}"
        done = subprocess.run([gcc, "-O1", "-g", "-Wall", "-Wextra", "-Werror", *flags, "-o", str(exe),
                               str(THREADS_SOURCE), f"-I{native.fmi_headers()}", "-ldl", "-lpthread"],
                              capture_output=True, text=True)
        if done.returncode == 0:
            out[kind] = exe
        elif kind == "plain":
            pytest.fail(done.stderr)
    return out


@pytest.mark.parametrize("kind", ["plain", "asan"])
@pytest.mark.parametrize("n", [2, 3, 4])
def test_different_fmus_instantiated_at_once_from_threads(threads_host, archives, kind, n):
    """The first instantiation in a process without Python starts the interpreter; with two, three and four
    different FMUs instantiated at the same moment from threads of a C host, one of them starts it and the others
    wait (a guard per process, shared by every mwmr binary).  THREAD_RUNS processes each."""
    if kind not in threads_host:
        pytest.skip("this compiler cannot build with AddressSanitizer")
    args = [str(threads_host[kind]), str(THREAD_STEPS)]
    for name in FMU_NAMES[:n]:
        binary, model, guid, uri, step, _ = _spec(archives[name])[0]
        args += [binary, model, guid, uri, str(step)]
    env = {"ASAN_OPTIONS": "detect_leaks=0"} if kind == "asan" else {}
    bad = []
    procs = []
    for _ in range(THREAD_RUNS):
        procs.append(subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env))
        if len(procs) == 2:  # two at a time on two cores
            bad += [p for p in procs if p.communicate(timeout=300) and p.returncode != 0]
            procs = []
    bad += [p for p in procs if p.communicate(timeout=300) and p.returncode != 0]
    assert not bad, (len(bad), bad[0].returncode, bad[0].stderr[-3000:])


INTERRUPTED_SCRIPT = textwrap.dedent("""
    import json, sys, zipfile
    from orchestration.loop.fmu import ComponentError, FMUArchive, FMUComponent

    archive = FMUArchive(sys.argv[1])
    c = FMUComponent(archive, "plant")
    c.instantiate()
    c.setup(0.0)
    c.enter_initialization()
    c.exit_initialization()
    # the FMU's own private package (its build record names it: this script may import another copy of the project)
    package = json.loads(zipfile.ZipFile(sys.argv[1]).read("resources/mwmr_build.json"))["package"]
    plant = sys.modules[package + ".mwmr_blocks.plant"].Plant

    def ctrl_c(*args, **kwargs):
        raise KeyboardInterrupt  # as Python's SIGINT handler raises it inside the FMU's code
    plant.update = ctrl_c
    failed = 0
    try:
        for k in range(200):
            try:
                c.do_step(k * 0.01, 0.01)
            except ComponentError as exc:
                failed += 1
                print("component error:", exc.messages[-1], flush=True)
                for spin in range(100000):  # the host's own Python code after the failed call
                    pass
    except KeyboardInterrupt:
        print("KeyboardInterrupt reached the script after", failed, "failed call(s) at step", k, flush=True)
        print("the FMU said:", c.messages[-1], flush=True)
        sys.exit(130)
    print("the loop went on", flush=True)
""")


def test_a_ctrl_c_inside_the_fmus_code_stops_the_script(fmu_paths, tmp_path):
    """A KeyboardInterrupt raised inside an FMU call (a Python host with the default SIGINT handler) fails the call
    (fmi2Error naming the interrupt) and reaches the host's own Python code, so a loop of calls stops."""
    script = tmp_path / "interrupted.py"
    script.write_text(INTERRUPTED_SCRIPT)
    proc = subprocess.run([sys.executable, str(script), str(fmu_paths["MecanumPlant"])], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 130, (proc.stdout, proc.stderr[-2000:])
    # the interrupt reaches the host's Python at its next code: while FMPy reports the failed call, or just after
    assert "KeyboardInterrupt reached the script after" in proc.stdout and "at step 0" in proc.stdout
    assert "fmi2DoStep interrupted (KeyboardInterrupt" in proc.stdout
    assert "the loop went on" not in proc.stdout


LOADER = """#include <dlfcn.h>
#include <stdio.h>
int main(int argc, char **argv) {
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    const char *(*version)(void) = lib ? (const char *(*)(void))dlsym(lib, "fmi2GetVersion") : 0;
    if (!version) { fprintf(stderr, "%s\\n", dlerror()); return 1; }
    printf("%s\\n", version());
    return argc > 1 ? 0 : 1;
}
"""


def test_archive_entries_are_readable_by_every_user(fmu_paths, tmp_path):
    """Every entry 0644, the binary and the folders 0755; extracted with Info-ZIP by root (a container build), the
    FMU is read and its binary loaded by an unprivileged user."""
    for path in fmu_paths.values():
        with zipfile.ZipFile(path) as z:
            for info in z.infolist():
                mode = (info.external_attr >> 16) & 0o777
                want = FOLDER_MODE if info.is_dir() else EXECUTABLE_MODE if info.filename.startswith("binaries/") \
                    else FILE_MODE
                assert mode == want, (path.name, info.filename, oct(mode))
    unzip, gcc = shutil.which("unzip"), shutil.which("gcc")
    if os.geteuid() != 0 or unzip is None or gcc is None:
        pytest.skip("the extraction by root and use by another user needs root, unzip and gcc")
    shared = Path(tempfile.mkdtemp(prefix="mwmr-shared-"))  # outside pytest's 0700 folders
    try:
        shared.chmod(0o755)
        loader = shared / "loader"
        (shared / "loader.c").write_text(LOADER)
        subprocess.run([gcc, "-o", str(loader), str(shared / "loader.c"), "-ldl"], check=True)
        for name, path in fmu_paths.items():
            subprocess.run([unzip, "-q", str(path), "-d", str(shared / name)], check=True)
            as_nobody = dict(user=65534, group=65534, extra_groups=[], capture_output=True, text=True)
            read = subprocess.run(["find", str(shared / name), "-type", "f", "-exec", "cat", "{}", "+"],
                                  **{**as_nobody, "text": False, "capture_output": False, "stdout": subprocess.DEVNULL,
                                     "stderr": subprocess.PIPE})
            assert read.returncode == 0, read.stderr[-1000:].decode()
            loaded = subprocess.run([str(loader), str(shared / name / native.LINUX_BINARY.format(model=name))],
                                    **as_nobody)
            assert loaded.returncode == 0 and loaded.stdout.strip() == "2.0", loaded.stderr
    finally:
        shutil.rmtree(shared)


class _Callbacks:
    """fmi2CallbackFunctions for ctypes, with a logger that keeps the messages."""

    def __init__(self):
        import ctypes

        self.messages: list[str] = []
        logger_type = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                       ctypes.c_char_p)

        class Functions(ctypes.Structure):
            _fields_ = [("logger", logger_type), ("allocateMemory", ctypes.c_void_p),
                        ("freeMemory", ctypes.c_void_p), ("stepFinished", ctypes.c_void_p),
                        ("componentEnvironment", ctypes.c_void_p)]

        self._logger = logger_type(lambda env, name, status, cat, msg: self.messages.append(msg.decode("utf-8",
                                                                                                       "replace")))
        self.struct = Functions(self._logger, None, None, None, None)


def _library(archive):
    import ctypes

    lib = ctypes.CDLL(_spec(archive)[0][0])
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_void_p,
                                    ctypes.c_int, ctypes.c_int]
    lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    lib.fmi2SetString.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                                  ctypes.POINTER(ctypes.c_char_p)]
    return lib


def test_messages_name_the_real_cause(archives):
    """Inputs that once gave misleading messages, or were accepted once a first instance had loaded: each refused
    with its cause named (in one process, after a good instance)."""
    import ctypes

    archive = archives["FormationMPC"]
    lib = _library(archive)
    cb = _Callbacks()
    _, model, guid, uri, _, _ = _spec(archive)[0]

    def instantiate(name=b"mpc", location=uri.encode()):
        cb.messages.clear()
        return lib.fmi2Instantiate(name, 1, guid.encode(), location, ctypes.byref(cb.struct), 0, 1)

    good = instantiate()
    assert good, cb.messages
    cases = {
        "a name that is not UTF-8": (dict(name=b"mpc\xff\xfe"), "instance name is not UTF-8"),
        "a query": (dict(location=(uri + "?x=1").encode()), "has a query"),
        "a fragment": (dict(location=(uri + "#top").encode()), "has a fragment"),
        "a bad escape": (dict(location=(uri + "%0").encode()), "not two hex digits"),
        "a NUL escape": (dict(location=(uri + "%00x").encode()), "a NUL byte"),
        "a control-character escape": (dict(location=(uri + "%05").encode()), "does not exist"),
        "a missing folder": (dict(location=(uri + "-gone").encode()), "does not exist"),
        "another scheme": (dict(location=b"http://example.invalid/resources"), "no file URI"),
    }
    for what, (kwargs, expected) in cases.items():
        assert not instantiate(**kwargs), what
        assert any(expected in m for m in cb.messages), (what, cb.messages)
    cb.messages.clear()
    vr = (ctypes.c_uint * 1)(archive.variables["qp"].valueReference)
    value = (ctypes.c_char_p * 1)(b"osqp\xff")
    assert lib.fmi2SetString(good, vr, 1, value) == 3  # fmi2Error, not an exception in the C-API
    assert any("qp" in m and "not UTF-8" in m for m in cb.messages), cb.messages
    lib.fmi2FreeInstance(good)


FMPY_HOST = textwrap.dedent("""
    # the C host's sequence through plain FMPy, in the host venv of the second machine (nothing of the project)
    import sys
    from fmpy.fmi2 import FMU2Slave
    n = int(sys.argv[1])
    args = sys.argv[2:]
    for i in range(0, len(args), 6):
        binary, model, guid, uri, step, vrs = args[i:i + 6]
        unzip = uri[len("file://"):].rsplit("/resources", 1)[0]
        from urllib.parse import unquote
        s = FMU2Slave(guid=guid, unzipDirectory=unquote(unzip), modelIdentifier=model, instanceName=model)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        vr = [int(v) for v in vrs.split(",")]
        h = float(step)
        for k in range(n + 1):
            if k:
                s.doStep((k - 1) * h, h)
            print(",".join([model, repr(k * h)] + [repr(x) for x in s.getReal(vr)]))
        s.terminate()
        s.freeInstance()
""")


@pytest.fixture(scope="module")
def second_machine(tmp_path_factory):
    """Another machine, imitated on this one: the host set-up of the FMUs' documentation (a venv of Debian's
    Python with the requirements, and FMPy for the Python host), and a runner of commands in a mount namespace in
    which the building interpreter's prefix, every venv, the checkout and HOME are hidden, with an empty
    environment but the documented variables."""
    from fmus.build import fmu_requirements
    from fmus.documentation import HOST_LIBPYTHON, HOST_VENV, host_setup

    debian = Path("/usr/bin/python3")
    if os.geteuid() != 0 or not shutil.which("unshare") or not debian.is_file() or not Path(HOST_LIBPYTHON).is_file():
        pytest.skip("needs root, unshare, Debian's python3 and libpython3.11 (apt-get install libpython3.11)")
    version = subprocess.run([str(debian), "-c", "import sys; print(sys.version_info[1])"], capture_output=True,
                             text=True).stdout.strip()
    if version != "11":
        pytest.skip(f"the documented set-up is Debian 12's Python 3.11; /usr/bin/python3 is 3.{version}")
    folder = tmp_path_factory.mktemp("second-machine")
    venv = folder / "mwmr-python"
    steps = host_setup(fmu_requirements())
    make_venv = steps[1][1].replace(HOST_VENV, str(venv))  # the documented command, in a folder of the test's
    done = subprocess.run(f"{make_venv} fmpy --quiet", shell=True, capture_output=True, text=True, timeout=900,
                          env={**os.environ, "PATH": f"{debian.parent}:/bin"})  # python3: Debian's
    if done.returncode != 0:
        pytest.skip(f"the host venv cannot be made here (no registry?): {done.stderr[-500:]}")
    exports = steps[2][1].removeprefix("export ").replace(HOST_VENV, str(venv)).split()
    env = dict(item.split("=", 1) for item in exports)
    empty = folder / "empty"
    empty.mkdir()
    hidden = []
    for p in sorted({Path.home(), Path(sys.base_prefix), Path(sys.prefix), ROOT, Path(sysconfig.get_paths()["purelib"])}):
        if p.exists() and not any(p.is_relative_to(h) for h in hidden):
            hidden.append(p)
    mounts = " && ".join(f"mount --bind {empty} '{h}'" for h in hidden)

    def run(cmd: list[str]):
        script = f"mount --make-rprivate / && {mounts} && exec \"$@\""
        env_args = ["env", "-i", "PATH=/usr/bin:/bin", *(f"{k}={v}" for k, v in env.items())]
        return subprocess.run(["unshare", "-m", "--", "sh", "-c", script, "sh", *env_args, *cmd],
                              capture_output=True, text=True, timeout=600)

    probe = run(["sh", "-c", " && ".join(f"[ -z \"$(ls -A '{h}')\" ]" for h in hidden)])  # each one empty
    if probe.returncode != 0:
        pytest.skip(f"mount namespaces are not available here: {probe.stderr[-300:]}")
    return run, venv, hidden


def test_the_documented_set_up_runs_the_fmus_on_a_second_machine(second_machine, c_host, archives):  # noqa: F811
    """What the FMUs' documentation says a host without Python needs, and nothing of this machine's Python: the C
    host of the tests and FMPy (in that venv) both match the in-process run to 1e-12."""
    from .test_native import _fmpy_reference

    run, venv, hidden = second_machine
    spec = [a for name in FMU_NAMES for a in _spec(archives[name])[0]]
    c = run([str(c_host), str(HOST_STEPS), *spec])
    assert c.returncode == 0, c.stderr[-3000:]
    script = Path(str(c_host) + "-fmpy.py")
    script.write_text(FMPY_HOST)
    py = run([str(venv / "bin" / "python"), str(script), str(HOST_STEPS), *spec])
    assert py.returncode == 0, py.stderr[-3000:]
    for out in (c.stdout, py.stdout):
        lines = [line.split(",") for line in out.splitlines()]
        for name in FMU_NAMES:
            got = np.array([row[1:] for row in lines if row[0] == name], dtype=float)
            _, outputs = _spec(archives[name])
            expected = _fmpy_reference(archives[name], outputs)
            assert got.shape == expected.shape, name
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12, err_msg=name)


RUN_INTERRUPTED_SCRIPT = textwrap.dedent("""
    import json, sys, zipfile
    from pathlib import Path
    from orchestration import api as mwmr

    fmu_dir = sys.argv[1]
    system = mwmr.scenario("paper").with_overrides(stop_time=1.0)
    try:
        for run in range(3):
            if run == 1:  # the second run's plant FMU meets a Ctrl-C inside its code (Python's default handler)
                record = zipfile.ZipFile(Path(fmu_dir) / "MecanumPlant.fmu").read("resources/mwmr_build.json")
                plant = sys.modules[json.loads(record)["package"] + ".mwmr_blocks.plant"].Plant
                update = plant.update
                def ctrl_c(*args, **kwargs):
                    raise KeyboardInterrupt
                plant.update = ctrl_c
            result = mwmr.run(system, engine="fmpy", fmu_dir=fmu_dir, progress=False)
            if run == 1:
                plant.update = update
            print("run", run, result.status.status, result.status.message, flush=True)
    except KeyboardInterrupt:
        print("KeyboardInterrupt stopped the script", flush=True)
        sys.exit(130)
""")


def test_a_ctrl_c_inside_an_fmu_interrupts_the_run(fmu_paths, tmp_path):
    """Through the API's FMU engine: the run that met the Ctrl-C inside an FMU's code is interrupted (not failed:
    fmi2DoStep: KeyboardInterrupt), as a Ctrl-C anywhere in a run outside stop_on_signals is (the API returns the
    interrupted result), or the interrupt stops the script; it never leaks into the next run."""
    script = tmp_path / "runs.py"
    script.write_text(RUN_INTERRUPTED_SCRIPT)
    fmu_dir = next(iter(fmu_paths.values())).parent
    proc = subprocess.run([sys.executable, str(script), str(fmu_dir)], capture_output=True, text=True, cwd=ROOT,
                          timeout=300)
    lines = proc.stdout.splitlines()
    assert lines and lines[0].startswith("run 0 ok"), (proc.stdout, proc.stderr[-2000:])
    assert not any(line.startswith("run 1 failed") for line in lines), proc.stdout
    if proc.returncode == 130:
        assert lines[-1] == "KeyboardInterrupt stopped the script", proc.stdout
    else:
        assert proc.returncode == 0 and lines[1].startswith("run 1 interrupted interrupted by SIGINT"), proc.stdout
        assert lines[2].startswith("run 2 ok"), proc.stdout


def test_the_readme_shows_the_documented_set_up():
    """The README's steps for a host without Python on another machine are the FMUs' own (one table)."""
    from fmus.build import fmu_requirements
    from fmus.documentation import host_setup

    readme = (ROOT / "README.md").read_text()
    for _, command in host_setup(fmu_requirements()):
        assert f"    {command}\n" in readme, command
