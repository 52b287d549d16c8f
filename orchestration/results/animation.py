"""The formation moving: ``DIR/figures/formation.gif`` from a recorded run (``mwmr plot DIR --animate``).

Each robot is drawn as its footprint, the rectangle through its wheel centres (+-L, +-l of Table 1, from its own
parameters), with its four wheels (2R long) and its heading (Eq. (4)'s theta); the leader's path so far and each
follower's desired place, the leader's pose with the MPC's offset (lx_d, ly_d) of Eq. (23) added in the leader's
frame (the inverse of Eq. (14)), are drawn with them; a robot whose pose is NaN or infinite in a frame (a run that
diverged) is left out of it and named as lost.  The run is decimated to at most :data:`MAX_FRAMES` frames
at :data:`FPS` frames per second (about 20 s of GIF for any run length).  matplotlib's animation writes it with
its Pillow writer (no ffmpeg), drawing the still parts once and the moving ones at each frame; each frame is
reduced to a palette as it is grabbed, so the memory is a fraction of the RGBA frames', and the file is renamed
into place when it is whole.
"""

from __future__ import annotations

import io
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
from matplotlib import animation
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from PIL import Image  # matplotlib's own dependency

from mwmr_blocks.plant import POSE
from orchestration.systems.chains import followers, formation_offset

#: Frames per second of the GIF.
FPS = 10
#: The most frames an animation has: :data:`FPS` x 20 s.
MAX_FRAMES = 200
#: Size of the GIF, inches, and its resolution, dots per inch (600 x 600 pixels).
FIGSIZE, DPI = (6.0, 6.0), 100
#: Colours of the palette each frame is reduced to (the figure uses a handful).
PALETTE_COLOURS = 64
#: zlib level of the PNG bytes a frame is kept as until the GIF is written (1: fastest; the frames are flat colours).
PNG_LEVEL = 1
#: The name of the animation in a run's figures folder.
GIF_NAME = "formation.gif"
#: Wheel width as a fraction of the wheel's length 2R.
WHEEL_ASPECT = 0.5

LEADER_COLOUR = "black"
FOLLOWER_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:pink",
                    "tab:olive", "tab:cyan", "tab:gray")


def frame_indices(n_rows: int, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """The recorded rows drawn: every row when there are at most ``max_frames``, else ``max_frames`` rows evenly
    spread from the first to the last."""
    if n_rows <= max_frames:
        return np.arange(n_rows)
    return np.unique(np.linspace(0, n_rows - 1, max_frames).round().astype(int))


def _rotation(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def footprint(x: float, y: float, theta: float, L: float, l: float, R: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """The body rectangle through the wheel centres (+-L along the heading, +-l across) and the four wheels
    (2R long along the heading) of a robot at pose (x, y, theta), as polygons in the world frame."""
    rot, centre = _rotation(theta), np.array([x, y])
    body = np.array([[L, l], [-L, l], [-L, -l], [L, -l]])
    half = np.array([[R, WHEEL_ASPECT * R], [-R, WHEEL_ASPECT * R], [-R, -WHEEL_ASPECT * R], [R, -WHEEL_ASPECT * R]])
    wheels = [(half + np.array(c)) @ rot.T + centre for c in ((L, l), (L, -l), (-L, l), (-L, -l))]
    return body @ rot.T + centre, wheels


class _PaletteWriter(animation.PillowWriter):
    """matplotlib's Pillow writer that redraws only what moves: the figure without its ``moving`` artists is drawn
    once and kept; each frame restores it and draws the moving artists on it (what blitting does on screen; a
    full redraw of every tick label and legend entry cost five times as much), and is reduced to a palette image
    as it is grabbed (a GIF holds palette images; the RGBA frames of a long animation would take hundreds of
    MB)."""

    def __init__(self, fig, moving, **kwargs):
        super().__init__(**kwargs)
        self.moving = moving
        for a in moving:
            a.set_animated(True)  # left out of the full draw of the background
        fig.canvas.draw()
        self.background = fig.canvas.copy_from_bbox(fig.bbox)

    def grab_frame(self, **savefig_kwargs):
        canvas = self.fig.canvas
        canvas.restore_region(self.background)
        for a in self.moving:
            self.fig.draw_artist(a)
        frame = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
        # fast octree: 3.5 ms a frame against median cut's 20 ms (measured), the same few flat colours; kept as PNG
        # bytes (a few kB; the palette frames themselves took 72 MB for 200 frames, and Pillow copies each again
        # as it writes the GIF)
        png = io.BytesIO()
        frame.convert("RGB").quantize(colors=PALETTE_COLOURS, method=Image.Quantize.FASTOCTREE).save(
            png, "PNG", compress_level=PNG_LEVEL)
        self._frames.append(png.getvalue())

    def finish(self):
        """The GIF from the kept frames, each decoded as Pillow reaches it (matplotlib's PillowWriter.finish, fed
        lazily)."""
        frames = (Image.open(io.BytesIO(data)) for data in self._frames)
        first = next(frames)
        first.save(self.outfile, save_all=True, append_images=frames, duration=int(1000 / self.fps), loop=0)


def animate(result, path: Path | str, max_frames: int = MAX_FRAMES, fps: int = FPS) -> Path:
    """Write the formation of ``result`` (a :class:`orchestration.results.result.RunResult`, from a run or
    :func:`orchestration.results.files.load_run`) as a GIF at ``path``; returns the path.  ValueError when the run
    holds no leader-follower chain to draw."""
    chains = [f for f in followers(result.system) if f["plant"] and f"{f['plant']}.{POSE[0]}" in result.columns]
    leader = next((f["leader"] for f in chains if f["leader"]), None)
    if not chains or leader is None:
        raise ValueError(f"{result.system.name}: no leader and follower to animate (the run records no chain "
                         f"leader -> MPC -> wheel controller -> plant)")
    rows = frame_indices(len(result.time), max_frames)
    t = result.time[rows]
    pose = {inst: np.column_stack([result[f"{inst}.{v}"][rows] for v in POSE])
            for inst in [leader, *(f["plant"] for f in chains)]}
    geometry = {inst: result.system.component(inst).params()["robot"] for inst in pose}
    offsets = {f["plant"]: np.array(formation_offset(result.parameters, f["mpc"])) if f["mpc"] else None
               for f in chains}
    reach = max(math.hypot(g.L, g.l) + g.R for g in geometry.values())
    xy = np.vstack([p[:, :2] for p in pose.values()])
    xy = xy[np.all(np.isfinite(xy), axis=1)]  # (a robot whose pose is not finite is drawn as lost: below)
    if not len(xy):
        raise ValueError(f"{result.system.name}: no frame holds a finite pose of any robot: nothing to animate")
    lo, hi = xy.min(axis=0) - reach, xy.max(axis=0) + reach
    centre, half = (lo + hi) / 2, max(hi - lo) / 2

    # a figure on its own Agg canvas, not pyplot's: no window, whatever the user's backend (a notebook's inline one)
    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="tight")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    colour = {leader: LEADER_COLOUR, **{f["plant"]: FOLLOWER_COLOURS[i % len(FOLLOWER_COLOURS)]
                                        for i, f in enumerate(chains)}}
    path_line, = ax.plot([], [], color=LEADER_COLOUR, lw=1.2, label=f"{leader} path")
    artists = {}
    for inst in pose:
        trail, = ax.plot([], [], color=colour[inst], lw=0.8, alpha=0.5) if inst != leader else (None,)
        body = ax.add_patch(Polygon(np.zeros((4, 2)), closed=True, fill=True, alpha=0.15, color=colour[inst],
                                    label=inst if inst != leader else f"{leader} (leader)"))
        outline = ax.add_patch(Polygon(np.zeros((4, 2)), closed=True, fill=False, color=colour[inst], lw=1.0))
        wheels = [ax.add_patch(Polygon(np.zeros((4, 2)), closed=True, color=colour[inst])) for _ in range(4)]
        heading, = ax.plot([], [], color=colour[inst], lw=1.5)
        target = ax.plot([], [], "x", color=colour[inst], ms=8)[0] if offsets.get(inst) is not None else None
        artists[inst] = (trail, body, outline, wheels, heading, target)
    ax.plot([], [], "x", color="gray", label="desired place (offset in the leader's frame)")
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top")
    moving = [path_line, label, *(a for group in artists.values() for a in (group[0], group[1], group[2], *group[3],
                                                                          group[4], group[5]) if a is not None)]
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize="small")  # below: nothing moves there
    ax.set_title(f"{result.system.name}: the formation")
    fig.canvas.draw()  # laid out once (tight), then frozen: the frames only move artists inside the axes
    fig.set_layout_engine("none")

    def draw(k: int):
        lp = pose[leader]
        path_line.set_data(lp[: k + 1, 0], lp[: k + 1, 1])  # (matplotlib breaks a line at a NaN)
        lost = []
        for inst, (trail, body, outline, wheels, heading, target) in artists.items():
            x, y, th = pose[inst][k]
            finite = math.isfinite(x) and math.isfinite(y) and math.isfinite(th)
            for a in (body, outline, *wheels, heading):
                a.set_visible(finite)
            if trail is not None:
                trail.set_data(pose[inst][: k + 1, 0], pose[inst][: k + 1, 1])
            if target is not None:
                target.set_visible(finite and bool(np.all(np.isfinite(lp[k]))))
            if not finite:  # a robot whose pose is NaN or infinite here: shown as lost, not drawn
                lost.append(inst)
                continue
            g = geometry[inst]
            poly, wheel_polys = footprint(x, y, th, g.L, g.l, g.R)
            body.set_xy(poly)
            outline.set_xy(poly)
            for w, p in zip(wheels, wheel_polys):
                w.set_xy(p)
            heading.set_data([x, x + g.L * math.cos(th)], [y, y + g.L * math.sin(th)])
            if target is not None and target.get_visible():
                xl, yl, thl = lp[k]
                desired = np.array([xl, yl]) + _rotation(thl) @ offsets[inst]
                target.set_data([desired[0]], [desired[1]])
        label.set_text(f"t = {t[k]:.2f} s" + (f"; lost (pose not finite): {', '.join(lost)}" if lost else ""))
        return moving

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=f".{path.stem}-", dir=path.parent))  # same file system: atomic rename
    try:
        partial = scratch / path.name  # the Pillow writer takes the format from the name's suffix
        writer = _PaletteWriter(fig, moving, fps=fps)
        with writer.saving(fig, partial, DPI):  # (Animation.save would redraw the whole figure at every frame)
            for k in range(len(rows)):
                draw(k)
                writer.grab_frame()
        os.replace(partial, path)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return path
