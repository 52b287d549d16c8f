"""The command line a newcomer meets: help, version, run summary and figures, plot, progress, FMU folder."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestration import cli
from orchestration.loop.master import run
from orchestration.loop.progress import Progress
from orchestration.results.figures import RUN_FIGURES, run_figures
from orchestration.results.files import load_run, write_run
from orchestration.systems.chains import followers, formation_error
from orchestration.systems.scenarios import BUILT_IN, formation

ROOT = Path(__file__).resolve().parents[2]

#: this module's tests share its module-scoped fixture on one pytest-xdist worker
pytestmark = pytest.mark.xdist_group("test_cli")


def _actions(parser):
    import argparse

    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for name, sub in a.choices.items():
                yield from ((name, x) for x in sub._actions)


def test_every_subcommand_option_has_help_and_compare_lists_the_scenarios(capsys):
    parser = cli.make_parser()
    missing = [(cmd, a.dest) for cmd, a in _actions(parser) if a.dest != "help" and not (a.help or "").strip()]
    assert not missing, missing
    with pytest.raises(SystemExit):
        parser.parse_args(["compare", "--help"])
    text = capsys.readouterr().out
    assert all(name in text for name in BUILT_IN)
    with pytest.raises(SystemExit):
        parser.parse_args(["--help"])
    top = capsys.readouterr().out
    assert "examples:" in top and "``" not in top
    with pytest.raises(SystemExit):
        parser.parse_args(["--version"])
    assert capsys.readouterr().out.startswith("mwmr 0.")


@pytest.fixture(scope="module")
def formation_run(archives):
    r = run(formation(3).with_overrides(stop_time=3.0), engine="fmpy", archives=archives, progress=False)
    assert r.ok, r.status
    return r


def test_run_figures_draw_every_follower_from_the_results(formation_run):
    r = formation_run
    fs = followers(r.system)
    made = dict(run_figures(r))
    assert list(made) == list(RUN_FIGURES)
    # trajectories: the leader and each follower's path, start and end marked
    ax = made["trajectories"]().axes[0]
    paths = [ln for ln in ax.lines if len(ln.get_xdata()) > 1]
    assert len(paths) == 1 + len(fs)
    for ln, g in zip(paths[1:], fs):
        np.testing.assert_array_equal(ln.get_xdata(), r[f"{g['plant']}.x"])
        np.testing.assert_array_equal(ln.get_ydata(), r[f"{g['plant']}.y"])
    markers = [ln for ln in ax.lines if len(ln.get_xdata()) == 1]
    assert len(markers) == 2 * (1 + len(fs))
    # formation error: one line per follower, equal to the metric's series
    lines = made["formation_error"]().axes[0].lines
    assert len(lines) == len(fs)
    for ln, g in zip(lines, fs):
        np.testing.assert_array_equal(ln.get_ydata(), formation_error(r, g))
    # torques: a panel per wheel, a line per follower (applied torque)
    axes = made["torques"]().axes
    assert len(axes) == 4
    np.testing.assert_array_equal(axes[2].lines[1].get_ydata(), r[f"{fs[1]['plant']}.tau_sat3"][1:])
    # QP status and iterations per MPC
    status, iters = made["qp"]().axes
    assert len(status.lines) == len(iters.lines) == len(fs)


def test_cli_run_prints_the_table_and_where_it_wrote(tmp_path, fmu_paths):
    out = tmp_path / "run"
    fmu_dir = next(iter(fmu_paths.values())).parent
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "run", "formation", "--stop-time", "2",
                           "--out", str(out), "--fmu-dir", str(fmu_dir)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    text = proc.stdout
    for i in range(1, 5):
        assert f"follower {i} (mpc{i}, ctrl{i}, plant{i}; eso-asmc)" in text
    assert "metric" in text and "unit" in text and "wheel 4" in text and "rad^2 s" in text
    assert "formation error: final" in text and "max applied torque" in text
    assert text.rstrip().endswith(f"wrote {out} (results.csv, run.json, metrics.json, figures/)")
    assert sorted(p.name for p in (out / "figures").iterdir()) == sorted(f"{n}.png" for n in RUN_FIGURES)
    info = json.loads((out / "run.json").read_text())
    assert set(info["files"]) == {"results.csv", "metrics.json", *(f"figures/{n}.png" for n in RUN_FIGURES)}
    assert json.loads((out / "metrics.json").read_text())["run_id"] == info["run_id"]


def test_plot_redraws_a_results_folder_also_an_older_one(formation_run, tmp_path):
    write_run(formation_run, tmp_path / "r", figures=False)
    info = json.loads((tmp_path / "r" / "run.json").read_text())
    for key in ("run_id", "files"):  # what older runs did not write
        info.pop(key)
    (tmp_path / "r" / "run.json").write_text(json.dumps(info))
    back = load_run(tmp_path / "r")
    np.testing.assert_array_equal(back.data, formation_run.data)
    assert cli.main(["plot", str(tmp_path / "r"), "--out", str(tmp_path / "figs")]) == 0
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == sorted(f"{n}.png" for n in RUN_FIGURES)
    assert cli.main(["plot", str(tmp_path / "nothing-here")]) == 2


class _Pipe:
    def __init__(self):
        self.lines = []

    def isatty(self):
        return False

    def write(self, text):
        self.lines.append(text)

    def flush(self):
        pass


def test_progress_prints_lines_when_not_on_a_terminal_and_nothing_when_quiet(monkeypatch):
    import orchestration.loop.progress as P

    monkeypatch.setattr(P, "LINE_INTERVAL", 0.0)
    pipe = _Pipe()
    bar = Progress(10, "paper", "step", None, stream=pipe)
    for _ in range(10):
        bar.update(1)
    bar.close()
    text = "".join(pipe.lines)
    assert "paper: 10/10 steps (100 %)" in text
    quiet = _Pipe()
    bar = Progress(10, "paper", "step", False, stream=quiet)
    bar.update(10)
    bar.close()
    assert quiet.lines == []


def test_fmu_folder_is_per_user_and_keyed_by_the_sources(monkeypatch, tmp_path):
    from fmus import build

    monkeypatch.delenv(build.FMU_DIR_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    assert build.default_fmu_dir() == tmp_path / "cache" / "mwmr-fmi" / "fmus" / build.source_hash()[:16]
    monkeypatch.setenv(build.FMU_DIR_ENV, str(tmp_path / "mine"))
    assert build.default_fmu_dir() == tmp_path / "mine"
    assert build.resolve_fmu_dir("elsewhere") == build.Path("elsewhere")


def test_a_run_interrupted_before_its_first_step_names_only_the_files_it_wrote(tmp_path, capsys, monkeypatch):
    """A signal pending when the loop starts: the run ends interrupted at t = 0 with its initial row; no figure is
    drawn from one row, and the "wrote" line does not claim figures/ (it names what run.json lists)."""
    import signal

    from orchestration import cli, interrupt

    monkeypatch.setattr(interrupt, "pending", lambda: signal.SIGINT)
    out = tmp_path / "run"
    code = cli.main(["run", "paper", "--engine", "direct", "--stop-time", "1", "--out", str(out), "--quiet"])
    captured = capsys.readouterr()
    assert code == interrupt.exit_code(signal.SIGINT)
    assert f"wrote {out} (results.csv, run.json, metrics.json)" in captured.out
    assert "figures" not in captured.out and not (out / "figures").exists()
    assert "interrupted by SIGINT at t = 0 s" in captured.err


def test_a_run_without_figures_imports_no_matplotlib(tmp_path, fmu_paths):
    """matplotlib (a quarter of a short run's start-up) is imported only by a command that draws: `mwmr run
    --no-figures` through the FMUs ends with none of it loaded, `mwmr --help` too; a run with figures selects Agg."""
    fmu_dir = str(next(iter(fmu_paths.values())).parent)
    code = ("import sys; from orchestration.cli import main; code = main(sys.argv[1:]); "
            "print(code, 'matplotlib' in sys.modules)")
    base = ["run", "paper", "--stop-time", "0.1", "--quiet", "--fmu-dir", fmu_dir]
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    quiet = subprocess.run([sys.executable, "-c", code, *base, "--no-figures", "--out", str(tmp_path / "a")],
                           capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)
    assert quiet.stdout.split()[-2:] == ["0", "False"], quiet.stdout[-500:] + quiet.stderr[-2000:]
    drawn = subprocess.run([sys.executable, "-c", code + "; import matplotlib; print(matplotlib.get_backend())",
                            *base, "--out", str(tmp_path / "b")], capture_output=True, text=True, env=env, cwd=ROOT,
                           timeout=300)
    assert [w.lower() for w in drawn.stdout.split()[-3:]] == ["0", "true", "agg"], drawn.stdout[-500:] + drawn.stderr[-2000:]
    helped = subprocess.run([sys.executable, "-c", "import sys; from orchestration.cli import main\ntry:\n    "
                             "main(['--help'])\nexcept SystemExit:\n    pass\nprint('matplotlib' in sys.modules)"],
                            capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)
    assert helped.stdout.strip().splitlines()[-1] == "False"
