"""The command line over a corpus of bad inputs: every one exits 2 (a user error) with a one-line message that
names the input, and none ends in a traceback.  Grow it with each bug found."""

from __future__ import annotations

import os

import pytest

from orchestration import cli


@pytest.fixture
def paths(tmp_path):
    d = tmp_path
    (d / "afile").write_text("x")
    os.mkfifo(d / "fifo")
    (d / "empty.toml").write_text("")
    run1 = d / "run1"
    run1.mkdir()
    (run1 / "results.csv").write_text("time,a\n0,1\n")
    (run1 / "run.json").write_text("{}")
    (d / "header-only").mkdir()
    (d / "header-only" / "results.csv").write_text("time,plant1.x\n")
    (d / "spec.toml").write_text("[sweep]\nname = 'x'\nbase = 'paper'\nsamples = 2\n[vary]\n"
                                 "mass_scale = { uniform = [0.9, 1.1] }\n")
    (d / "notacase.toml").write_text("[sweep]\nname = 'x'\nbase = 'paper'\n[vary]\nmass_scale = 'heavy'\n")
    return d


def _corpus(d):
    long = str(d / ("a" * 300))
    fast = ["--engine", "direct", "--stop-time", "0.1", "--quiet"]
    return [
        (["run", "paper", "--stop-time", "nan"], "system.stop_time: nan"),
        (["run", "paper", "--stop-time", "inf"], "system.stop_time: inf"),
        (["run", "paper", "--stop-time", "-1"], "system.stop_time: -1.0"),
        (["run", "paper", "--stop-time", "abc"], "--stop-time"),
        (["run", "paper", "--stop-time", "1e300"], "system.stop_time: 1e+300"),
        (["run", "paper", "--stop-time", "0.004"], "system.stop_time: 0.004"),
        (["run", "paper", "--output-interval", "0"], "--output-interval 0.0"),
        (["run", "paper", "--output-interval", "nan"], "--output-interval nan"),
        (["run", "paper", "--output-interval", "inf"], "--output-interval inf"),
        (["run", "paper", "--output-interval", "0.015"], "--output-interval 0.015"),
        (["run", "paper", *fast, "--out", str(d / "afile")], "afile is a file"),
        (["run", "paper", *fast, "--out", str(d / "fifo")], "fifo is a file"),
        (["run", "paper", *fast, "--out", long], "aaaa"),
        (["run", "paper", *fast, "--out", str(d / "afile" / "below")], "below cannot be made"),
        (["run", "paper", "--stop-time", "0.1", "--quiet", "--fmu-dir", str(d / "afile"), "--out", str(d / "o1")],
         "afile"),
        (["run", "nonexistent-scenario"], "nonexistent-scenario"),
        (["run", str(d / "empty.toml")], "empty.toml"),
        (["run", str(d / "afile")], "afile"),
        (["plot", str(d / "nothing")], "nothing"),
        (["plot", str(d / "run1")], "run1"),
        (["plot", str(d / "header-only")], "header-only"),
        (["build-fmus", "--out", str(d / "afile")], "afile"),
        (["export-ssp", "paper", "--out", str(d / "afile" / "x.ssp")], "x.ssp"),
        (["export-ssp", "paper", "--out", str(d)], "not written"),
        (["sweep", str(d / "spec.toml"), "--workers", "0", "--out", str(d / "s1"), "--quiet"], "--workers 0"),
        (["sweep", str(d / "spec.toml"), "--limit", "0", "--out", str(d / "s2"), "--quiet"], "--limit 0"),
        (["sweep", str(d / "notacase.toml"), "--out", str(d / "s3"), "--quiet"], "mass_scale"),
        (["sweep", str(d / "spec.toml"), "--scheduler", "not-an-address", "--out", str(d / "s4"), "--quiet"],
         "--scheduler not-an-address"),
        (["sweep", str(d / "nothing.toml")], "nothing.toml"),
    ]


def test_bad_inputs_exit_2_with_a_message_and_no_traceback(paths, capsys):
    failures = []
    for argv, named in _corpus(paths):
        try:
            code = cli.main(argv)
        except SystemExit as exc:  # argparse's own errors
            code = exc.code
        except BaseException as exc:  # a traceback a user would see
            failures.append(f"{argv}: {type(exc).__name__}: {exc}")
            continue
        err = capsys.readouterr().err.strip()
        if code != 2 or not err or named not in err or "Traceback" in err:
            failures.append(f"{argv}: exit {code}, stderr {err[-300:]!r}")
    assert not failures, "\n".join(failures)


def test_a_utf8_bom_is_no_error(tmp_path):
    """Some editors start a file with a UTF-8 byte-order mark: a sweep spec or a system file reads all the same."""
    from orchestration.campaigns.sweep import load_spec

    spec = tmp_path / "bom.toml"
    spec.write_bytes(b"\xef\xbb\xbf" + b"[sweep]\nname = 'bom'\nbase = 'paper'\nsamples = 1\n[vary]\n"
                     b"mass_scale = { uniform = [0.9, 1.1] }\n")
    assert load_spec(spec).name == "bom"


def test_output_into_a_closed_pipe_is_no_traceback(tmp_path):
    """`mwmr run ... | head -1`: the run's files are complete, no traceback, exit 141 (as after SIGPIPE)."""
    import subprocess
    import sys

    out = tmp_path / "o"
    cmd = [sys.executable, "-m", "orchestration.cli", "run", "paper", "--engine", "direct", "--stop-time", "0.5",
           "--out", str(out), "--quiet", "--no-figures"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # the reader goes away before the summary is printed (as head -1 does after its line)
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == cli.EXIT_BROKEN_PIPE and "Traceback" not in err, err
    assert (out / "run.json").exists() and (out / "results.csv").exists()


@pytest.mark.parametrize("how, code", [("sigint", 130), ("sigterm", 143)])
def test_a_signal_outside_the_run_exits_128_plus_its_number_without_a_traceback(monkeypatch, capsys, how, code):
    """Ctrl-C or SIGTERM while a command imports, extracts FMUs or draws (outside a run's own handling): the
    command unwinds (its cleanup runs) and exits 130/143 with one line."""
    import signal
    import time

    def interrupted(args):
        if how == "sigint":
            raise KeyboardInterrupt
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler raises here
        raise AssertionError("SIGTERM was not handled")

    monkeypatch.setattr(cli, "_plot", interrupted)
    assert cli.main(["plot", "anything"]) == code
    err = capsys.readouterr().err
    assert "interrupted by SIG" in err and "Traceback" not in err
    assert signal.getsignal(signal.SIGTERM) is not cli._raise_terminated  # restored


@pytest.mark.parametrize("kind", ["refuses", "silent"])
def test_a_scheduler_that_refuses_or_never_answers_is_one_line_exit_2(tmp_path, kind):
    """On 127.0.0.1 only: a port nobody listens on, or a local socket that accepts and stays silent (dask's connect
    timeout shortened to 2 s for the test): exit 2 naming the address, no traceback."""
    import socket
    import subprocess
    import sys
    import threading

    spec = tmp_path / "spec.toml"
    spec.write_text("[sweep]\nname = 'x'\nbase = 'paper'\nsamples = 1\n[vary]\nmass_scale = { uniform = [0.9, 1.1] }\n")
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    port = server.getsockname()[1]
    accepted = []
    if kind == "silent":
        server.listen(4)
        threading.Thread(target=lambda: accepted.append(server.accept()), daemon=True).start()
    else:
        server.close()  # nobody listens on it now
    env = {**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "2s"}
    address = f"tcp://127.0.0.1:{port}"
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "sweep", str(spec), "--scheduler", address,
                           "--out", str(tmp_path / "s"), "--quiet"], capture_output=True, text=True, timeout=120,
                          env=env)
    server.close()
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr[-1500:]
    assert f"--scheduler {address}" in proc.stderr.strip().splitlines()[-1]


def test_an_fmu_whose_binary_is_garbage_is_named_before_anything_runs(tmp_path, fmu_paths, monkeypatch, capsys):
    """A valid archive with a garbage binary: exit 2 naming the FMU and the binary (it used to fail inside FMPy,
    in a run), and no extracted folder left."""
    import shutil
    import tempfile
    import zipfile

    fmus = tmp_path / "fmus"
    shutil.copytree(next(iter(fmu_paths.values())).parent, fmus)
    src = fmus / "MecanumPlant.fmu"
    with zipfile.ZipFile(src) as z:
        items = [(i, z.read(i.filename)) for i in z.infolist()]
    with zipfile.ZipFile(src, "w") as z:
        for info, data in items:
            z.writestr(info, b"garbage, not an ELF" if info.filename.startswith("binaries/") else data)
    work = tmp_path / "tmp"
    work.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(work))
    monkeypatch.setenv("MWMR_FMU_DIR", str(fmus))
    code = cli.main(["run", "paper", "--stop-time", "0.1", "--quiet", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "MecanumPlant.fmu: binaries/linux64/MecanumPlant.so is missing or not a shared library" in err
    assert list(work.iterdir()) == []
