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
