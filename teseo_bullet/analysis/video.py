"""One trial of a dataset, replayed as frames: the robot in 3-D (PyBullet, headless) or on the map.

Frame k shows the robot where it stood before decision k (the steps table's true pose);
the last frame shows it after the last move (the trials table's ``final_x, final_y``), so a
trial of n steps gives n + 1 frames. Nothing is simulated: the recorded poses are placed,
the turret turned to face the goal, and the picture taken
(:meth:`~teseo_bullet.sim.simulation.Simulation.render_rgb`, TinyRenderer, no display).

The map mode draws the world with :func:`~teseo_bullet.plotting.draw_world` and grows the
path over it: each decision's point coloured by who took it (the network or the reflexes,
the steps' ``source``), emergency stops and collisions marked where the move ended.

Frames are written, by the file suffix, as MP4 through imageio and its ffmpeg plugin (the
``video`` extra; H.264, yuv420p) or as GIF through Pillow (which matplotlib brings), into a
scratch file renamed into place when complete.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from teseo_bullet.errors import ConfigError, DatasetError

VIEWS = ("follow", "top", "overview")
SUFFIXES = (".mp4", ".gif")
MAX_FPS = 60


@dataclass(frozen=True)
class TrialPoses:
    """A trial's n + 1 recorded poses and what happened at each decision."""

    run: int
    trial: int
    world: str
    x: np.ndarray  # (n + 1,) m
    y: np.ndarray
    heading: np.ndarray  # rad
    goal: tuple[float, float]
    source: list[str]  # (n,) "network" / "reflex" / ...
    emergency: np.ndarray  # (n,) bool, of the move of step i (it ends at pose i + 1)
    collision: np.ndarray  # (n,) bool
    reward: np.ndarray  # (n,) z
    reached: bool

    @property
    def frames(self) -> int:
        return len(self.x)


def trial_poses(ds: Any, run: int, trial: int) -> TrialPoses:
    """The recorded poses of ``trial`` of ``run``; DatasetError naming --run / --trial when absent."""
    if run not in ds.runs:
        raise DatasetError(f"--run {run}: {ds.path} has no complete run {run} (complete runs: {ds.runs})")
    trials = ds.trials(run)
    row = trials[trials["trial"] == trial]
    if row.empty:
        known = sorted(int(t) for t in trials["trial"])
        span = f"trials {known[0]}..{known[-1]}" if known else "no trials"
        raise DatasetError(f"--trial {trial}: run {run} of {ds.path} has {span}")
    row = row.iloc[0]
    steps = ds.steps(runs=[run], trials=[trial], columns=["step", "x", "y", "heading", "goal_x", "goal_y", "source",
                                                         "emergency", "collision", "reward"])
    steps = steps.sort_values("step")
    if len(steps) != int(row["steps"]):
        raise DatasetError(f"{ds.path}: run {run} trial {trial}: {len(steps)} step rows, the trials table says {int(row['steps'])}")
    x = np.append(steps["x"].to_numpy(np.float64), float(row["final_x"]))
    y = np.append(steps["y"].to_numpy(np.float64), float(row["final_y"]))
    heading = steps["heading"].to_numpy(np.float64)
    # the final heading is not stored: the steer points along the last move (or stays put)
    dx, dy = x[-1] - x[-2], y[-1] - y[-2]
    last = math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-3 else float(heading[-1])
    return TrialPoses(run=run, trial=trial, world=str(row["world"]), x=x, y=y, heading=np.append(heading, last),
                      goal=(float(row["goal_x"]), float(row["goal_y"])), source=[str(s) for s in steps["source"]],
                      emergency=steps["emergency"].to_numpy(bool), collision=steps["collision"].to_numpy(bool),
                      reward=steps["reward"].to_numpy(np.float64), reached=bool(row["reached"]))


def frame_indices(n_frames: int, max_frames: int | None) -> list[int]:
    """Which poses to draw: all of them, or at most ``max_frames`` evenly spread, first and last kept."""
    if max_frames is None or n_frames <= max_frames:
        return list(range(n_frames))
    return sorted({int(round(v)) for v in np.linspace(0, n_frames - 1, max_frames)})


def scene_frames(ds: Any, poses: TrialPoses, view: str, size: tuple[int, int],
                 indices: list[int]) -> Iterator[np.ndarray]:
    """The 3-D frames (height, width, 3) uint8 of the chosen poses, from one headless simulation."""
    from teseo_bullet.analysis.load import dataset_worlds
    from teseo_bullet.sim.config import SimConfig
    from teseo_bullet.sim.simulation import Simulation
    from teseo_bullet.sim.types import Pose

    world = dataset_worlds(ds)[poses.world]
    sim_config = SimConfig.from_dict(ds.manifest["config"]["env"]["sim"])
    with Simulation(world, sim_config) as sim:
        for k in indices:
            x, y = float(poses.x[k]), float(poses.y[k])
            turret = math.atan2(poses.goal[1] - y, poses.goal[0] - x)
            sim.reset(Pose(x, y, float(poses.heading[k])), turret, check=False)
            yield sim.render_rgb(size[0], size[1], view=view)


def map_frames(ds: Any, poses: TrialPoses, size: tuple[int, int], indices: list[int]) -> Iterator[np.ndarray]:
    """Top-down map frames: the path growing, decisions coloured by source, emergencies marked."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    from teseo_bullet.analysis.load import dataset_worlds
    from teseo_bullet.plotting import MARK_STYLES, draw_world
    from teseo_bullet.world import ROBOT_RADIUS

    world = dataset_worlds(ds)[poses.world]
    dpi = 100
    fig = Figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_world(ax, world, legend_kinds=False)
    ax.set_xlabel("")
    ax.set_ylabel("")
    ax.tick_params(labelsize=6)
    path, = ax.plot([], [], color="#444444", linewidth=1.0, zorder=4)
    styles = {cls: {k: v for k, v in MARK_STYLES[cls].items() if k != "label"} for cls in MARK_STYLES}
    marks = {cls: ax.scatter([], [], zorder=6, **styles[cls]) for cls in ("network", "reflex", "emergency", "collision")}
    body = Circle((poses.x[0], poses.y[0]), ROBOT_RADIUS, facecolor="#9aa7ff", edgecolor="#1f3fbf", alpha=0.8, zorder=7)
    ax.add_patch(body)
    nose, = ax.plot([], [], color="#1f3fbf", linewidth=1.5, zorder=8)
    handles = [Line2D([], [], linestyle="none", marker=MARK_STYLES[c]["marker"], color=MARK_STYLES[c]["color"],
                      label=MARK_STYLES[c]["label"]) for c in ("network", "reflex", "emergency", "collision")]
    ax.legend(handles=handles, loc="lower right", fontsize=6, framealpha=0.8)
    src = np.asarray(poses.source)
    n = len(src)
    xy = np.column_stack([poses.x, poses.y])

    def title(k: int) -> str:
        status = " (reached)" if k == len(poses.x) - 1 and poses.reached else ""
        return f"run {poses.run}, trial {poses.trial}: step {min(k, n)}/{n}, total z {float(poses.reward[:k].sum()):.2f}{status}"

    ax.set_title(title(len(poses.x) - 1), fontsize=8)  # room for the longest title
    fig.tight_layout(pad=0.5)  # laid out once: redoing it for every frame would be most of the time
    # Blitting: the world is drawn once into a background; each frame restores it and draws
    # only what moves (an "animated" artist is left out of canvas.draw).
    moving = [path, *marks.values(), body, nose, ax.title]
    for artist in moving:
        artist.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    for k in indices:
        done = np.arange(min(k, n))  # the decisions taken before frame k
        path.set_data(poses.x[:k + 1], poses.y[:k + 1])
        for cls in ("network", "reflex"):
            marks[cls].set_offsets(xy[done[src[done] == cls]].reshape(-1, 2))
        for cls, flags in (("emergency", poses.emergency), ("collision", poses.collision)):
            marks[cls].set_offsets(xy[done[flags[done]] + 1].reshape(-1, 2))  # where that move ended
        x, y, h = float(poses.x[k]), float(poses.y[k]), float(poses.heading[k])
        body.center = (x, y)
        nose.set_data([x, x + ROBOT_RADIUS * math.cos(h)], [y, y + ROBOT_RADIUS * math.sin(h)])
        ax.set_title(title(k), fontsize=8)
        canvas.restore_region(background)
        for artist in moving:
            ax.draw_artist(artist)
        rgba = np.asarray(canvas.buffer_rgba())
        yield rgba[:, :, :3].copy()


def import_imageio() -> Any:
    """imageio's v3 API, or a one-line ConfigError saying how to install it."""
    try:
        import imageio.v3 as iio
    except ImportError:
        raise ConfigError('teseo-bullet video needs imageio: pip install "teseo-bullet[video]"') from None
    return iio


def check_format(out: Path, size: tuple[int, int]) -> str:
    """The container from ``out``'s suffix; MP4 (yuv420p) needs even sizes and the ffmpeg plugin."""
    kind = out.suffix.lower()
    if kind not in SUFFIXES:
        raise ConfigError(f"--out: expected a .mp4 or .gif file name, got {str(out)!r}")
    if kind == ".mp4":
        if size[0] % 2 or size[1] % 2:
            raise ConfigError(f"--size {size[0]}x{size[1]}: an MP4 (H.264, yuv420p) needs an even width and height")
        import_imageio()
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise ConfigError('--out .mp4 needs imageio-ffmpeg: pip install "teseo-bullet[video]" (or write a .gif)') from None
    return kind


def write_gif(path: Path, frames: list[np.ndarray], fps: int) -> None:
    """An endlessly looping GIF through Pillow, every frame mapped to one palette.

    The palette (up to 255 colours, no dithering) comes from the last frame, which holds the
    whole path and every mark; one shared palette keeps the file small and the frames steady,
    and quantizing to it is several times faster than an adaptive palette per frame.
    """
    from PIL import Image

    if not frames:
        raise ConfigError(f"{path}: no frames to write")
    ref = Image.fromarray(frames[-1]).quantize(colors=255, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    images = [Image.fromarray(f).quantize(palette=ref, dither=Image.Dither.NONE) for f in frames]
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:], duration=round(1000 / fps),
                   loop=0, optimize=False, disposal=1)


def write_video(out: Path, frames: Iterator[np.ndarray], fps: int, total: int, *, progress: bool = True) -> int:
    """Write ``frames`` to ``out`` (MP4 or GIF by suffix) through a scratch file; returns the frame count."""
    from tqdm import tqdm

    kind = out.suffix.lower()
    fd, tmp_name = tempfile.mkstemp(prefix=f".{out.stem}-", suffix=kind, dir=out.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    count = 0
    try:
        bar = tqdm(frames, total=total, unit="frame", disable=not progress, dynamic_ncols=True, leave=False)
        if kind == ".mp4":
            import imageio.v2 as iio2

            # macro_block_size 2: keep the size asked for (even), no resizing; no threads: same bytes each run
            writer = iio2.get_writer(tmp, format="FFMPEG", mode="I", fps=fps, codec="libx264", quality=7,
                                     macro_block_size=2, ffmpeg_log_level="error",
                                     output_params=["-threads", "1"])
            try:
                for frame in bar:
                    writer.append_data(frame)
                    count += 1
            finally:
                writer.close()
        else:
            frames_list = []
            for frame in bar:
                frames_list.append(frame)
                count += 1
            write_gif(tmp, frames_list, fps)
        bar.close()
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's file is private; the video is an ordinary file
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    return count


def render_trial(ds: Any, run: int, trial: int, out: Path, *, view: str | None = "follow", use_map: bool = False,
                 fps: int = 4, size: tuple[int, int] = (640, 480), max_frames: int | None = None,
                 progress: bool = True) -> tuple[int, TrialPoses]:
    """Replay ``trial`` of ``run`` into ``out``; returns (frames written, poses)."""
    check_format(out, size)
    poses = trial_poses(ds, run, trial)
    indices = frame_indices(poses.frames, max_frames)
    if use_map:
        frames = map_frames(ds, poses, size, indices)
    else:
        frames = scene_frames(ds, poses, view or "follow", size, indices)
    return write_video(out, frames, fps, len(indices), progress=progress), poses
