"""``mwmr plot DIR --animate`` and ``orchestration.api.animate``: DIR/figures/formation.gif with the expected frames
(every row, or at most MAX_FRAMES evenly spread) and size, the footprints where the poses put them."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from orchestration import api as mwmr
from orchestration.results import animation as A


def test_frames_are_every_row_or_at_most_max_frames_from_first_to_last():
    assert list(A.frame_indices(5)) == [0, 1, 2, 3, 4]
    rows = A.frame_indices(8001)  # the paper's 80 s at h = 0.01 s
    assert len(rows) == A.MAX_FRAMES == A.FPS * 20 and rows[0] == 0 and rows[-1] == 8000
    assert np.all(np.diff(rows) > 0) and np.ptp(np.diff(rows)) <= 1  # evenly spread


def test_a_footprint_turns_with_the_heading():
    body, wheels = A.footprint(1.0, 2.0, math.pi / 2, L=0.8, l=0.5, R=0.05)
    # the front-left corner (+L along the heading, +l to the left) of a robot heading +y lies at (x - l, y + L)
    assert body[0] == pytest.approx([1.0 - 0.5, 2.0 + 0.8])
    assert np.mean(wheels[0], axis=0) == pytest.approx([1.0 - 0.5, 2.0 + 0.8])
    assert np.ptp(wheels[0][:, 1]) == pytest.approx(2 * 0.05)  # a wheel is 2R long along the heading


def _gif(path):
    im = Image.open(path)
    return im.n_frames, im.size, im.info.get("duration")


@pytest.fixture(scope="module")
def formation_run():
    return mwmr.run(mwmr.scenario("formation").with_overrides(stop_time=3.0), engine="direct", progress=False)


def test_a_short_run_has_a_frame_per_row_and_the_declared_size(formation_run, tmp_path):
    short = mwmr.run(mwmr.scenario("paper").with_overrides(stop_time=0.5), engine="direct", progress=False)
    path = mwmr.animate(short, tmp_path / "a.gif")
    assert _gif(path) == (51, (round(A.FIGSIZE[0] * A.DPI), round(A.FIGSIZE[1] * A.DPI)), 1000 // A.FPS)
    assert [p.name for p in tmp_path.iterdir()] == ["a.gif"]  # no scratch folder left


def test_a_long_run_is_decimated_and_every_follower_is_drawn(formation_run, tmp_path):
    path = mwmr.animate(formation_run, tmp_path / "f.gif", max_frames=12)
    n, size, _ = _gif(path)
    assert n == 12 and size == (600, 600)
    frames = []
    im = Image.open(path)
    for k in (0, 11):
        im.seek(k)
        frames.append(np.asarray(im.convert("RGB"), dtype=int))
    # the robots moved between the first and the last frame: the frames differ (inside the axes, not only the time)
    assert np.abs(frames[1] - frames[0]).max(axis=2).astype(bool).sum() > 1000


def test_mwmr_plot_animate_writes_the_gif_into_the_run_folder(tmp_path, fmu_paths):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "orchestration.cli"]
    subprocess.run([*cmd, "run", "paper", "--engine", "direct", "--stop-time", "0.5", "--out", str(out), "--quiet",
                    "--no-figures"], check=True, capture_output=True)
    proc = subprocess.run([*cmd, "plot", str(out), "--animate"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "formation.gif" in proc.stdout and _gif(out / "figures" / "formation.gif")[0] == 51
    assert "figures/formation.gif" in json.loads((out / "run.json").read_text())["files"]
    again = subprocess.run([*cmd, "run", "paper", "--engine", "direct", "--stop-time", "0.5", "--out", str(out),
                            "--quiet", "--no-figures"], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr  # the run's own figure: replaced, not refused as a user's file


def test_a_run_without_a_formation_is_a_clear_error(tmp_path):
    spec = tmp_path / "plant.toml"
    spec.write_text('[system]\nstop_time = 0.1\n\n[[components]]\nname = "p"\nfmu = "MecanumPlant"\n'
                    'inputs = { tau1 = 0.0, tau2 = 0.0, tau3 = 0.0, tau4 = 0.0 }\n')
    out = tmp_path / "o"
    cmd = [sys.executable, "-m", "orchestration.cli"]
    subprocess.run([*cmd, "run", str(spec), "--engine", "direct", "--out", str(out), "--quiet", "--no-figures"],
                   check=True, capture_output=True)
    proc = subprocess.run([*cmd, "plot", str(out), "--animate"], capture_output=True, text=True)
    assert proc.returncode == 2 and "no leader and follower to animate" in proc.stderr
    assert "Traceback" not in proc.stderr


def _paper_folder(tmp_path, stop_time):
    from orchestration.results.files import write_run

    out = tmp_path / "run"
    write_run(mwmr.run(mwmr.scenario("paper").with_overrides(stop_time=stop_time), engine="direct", progress=False),
              out, figures=False)
    return out


def _set_pose(out, rows, value):
    """results.csv with plant1's x set to ``value`` in ``rows``."""
    lines = (out / "results.csv").read_text().splitlines()
    col = lines[0].split(",").index("plant1.x")
    for r in rows:
        fields = lines[1 + r].split(",")
        fields[col] = value
        lines[1 + r] = ",".join(fields)
    (out / "results.csv").write_text("\n".join(lines) + "\n")


def test_animate_draws_through_a_robot_whose_pose_is_not_finite(tmp_path, capsys):
    """A run whose follower's pose is NaN in some rows and infinite in one (a divergence): the GIF is made, every
    frame, the robot left out of those frames (the static plots cope too); with no finite pose at all the command
    says so in one line."""
    from orchestration import cli

    out = _paper_folder(tmp_path, 1.0)
    _set_pose(out, range(40, 60), "nan")
    _set_pose(out, [70], "inf")
    assert cli.main(["plot", str(out), "--animate"]) == 0, capsys.readouterr().err
    frames, size, _ = _gif(out / "figures" / A.GIF_NAME)
    assert frames == 101 and size == (600, 600)
    lines = (out / "results.csv").read_text().splitlines()
    col = [i for i, c in enumerate(lines[0].split(",")) if c in ("plant1.x", "leader.x")]
    for r in range(1, len(lines)):  # no robot anywhere: nothing to animate
        fields = lines[r].split(",")
        for i in col:
            fields[i] = "nan"
        lines[r] = ",".join(fields)
    (out / "results.csv").write_text("\n".join(lines) + "\n")
    capsys.readouterr()
    assert cli.main(["plot", str(out), "--animate"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no frame holds a finite pose" in err[0]


def test_plot_reads_a_long_run_as_every_kth_row_and_the_last(tmp_path, capsys, monkeypatch):
    """More values than ``mwmr plot`` reads (PLOT_MAX_VALUES, lowered here): it reads every k-th row from the first
    and the last one, says so, and draws its figures and the GIF from them."""
    from orchestration import cli
    from orchestration.results.files import load_run

    out = _paper_folder(tmp_path, 20.0)
    full = load_run(out)
    width = 1 + len(full.columns)
    monkeypatch.setattr(cli, "PLOT_MAX_VALUES", 200 * width)
    assert cli.main(["plot", str(out), "--animate"]) == 0
    printed = capsys.readouterr().out
    stride = math.ceil(2001 / (200 - 1))  # (room for the last row)
    kept = len(range(0, 2001, stride)) + (2000 % stride != 0)
    assert kept <= 200
    assert f"holds 2,001 rows: {kept} of them are read (one row in {stride} from the first, and the last)" in printed
    part = load_run(out, max_values=200 * width)
    assert len(part.time) == kept and np.array_equal(part.data[0], full.data[0])
    assert np.array_equal(part.data[-1], full.data[-1]) and np.array_equal(part.data[1], full.data[stride])
    assert _gif(out / "figures" / A.GIF_NAME)[0] == kept


def test_reading_every_kth_row_allocates_what_it_keeps(tmp_path):
    """The memory of a strided read is that of the rows kept, not of the file (numpy's allocations as tracemalloc
    sees them: the strided read of 1 % of a file allocates less than a tenth of the full read)."""
    import tracemalloc

    from orchestration.results.files import count_rows, read_results

    path = tmp_path / "results.csv"
    rows, width = 50_000, 10
    data = np.column_stack([np.arange(rows) * 0.01, np.random.default_rng(0).normal(size=(rows, width))])
    with open(path, "w") as fh:
        fh.write(",".join(["time", *(f"c{i}" for i in range(width))]) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.17g")
    assert count_rows(path) == rows
    peaks = []
    for stride in (1, 100):
        tracemalloc.start()
        _, got = read_results(path, stride)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
        assert np.array_equal(got[:-1], data[::stride][: len(got) - 1]) and np.array_equal(got[-1], data[-1])
    assert peaks[1] < peaks[0] / 10, peaks
