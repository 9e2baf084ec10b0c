"""Top-down maps of a world, with trajectories (matplotlib, object API, Agg-safe).

Plot functions take data and return a :class:`matplotlib.figure.Figure`; they never call
``plt.show`` and never read files.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from teseo_bullet.world import World

# fill colour per obstacle kind; walls dark, the thin door frames stand out in red
KIND_COLOURS = {"wall": "#3b3b45", "door_frame": "#d1352b", "furniture": "#b08850", "box": "#e0a82e"}
KIND_LABELS = {"wall": "wall", "door_frame": "door frame", "furniture": "furniture", "box": "box"}

# default style per marker class of a trajectory point (see Trajectory.marks)
MARK_STYLES: dict[str, dict[str, Any]] = {
    "reflex": {"marker": "o", "s": 10, "color": "#1f77b4", "label": "reflex step"},
    "network": {"marker": "o", "s": 10, "color": "#2ca02c", "label": "network step"},
    "collision": {"marker": "x", "s": 40, "color": "#d62728", "label": "collision"},
    "emergency": {"marker": "^", "s": 30, "color": "#ff7f0e", "label": "emergency stop"},
}


@dataclass
class Trajectory:
    """A path to draw: (N, 2) points, plus optional per-point marker classes.

    ``marks`` maps a class name (e.g. ``"reflex"``, ``"network"``, ``"collision"``) to a
    boolean mask or an index array over the points; each class is scattered with its
    style from :data:`MARK_STYLES` (or ``styles``), unknown classes get matplotlib defaults.
    """

    xy: np.ndarray
    label: str | None = None
    color: str | None = None
    marks: Mapping[str, np.ndarray] = field(default_factory=dict)
    styles: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    linewidth: float = 1.2


def draw_world(ax: Axes, world: World, *, show_goal: bool = True, show_start: bool = True,
               legend_kinds: bool = True) -> None:
    """Draw the world's obstacles (filled by kind), start and goal on ``ax``, in metres."""
    seen: set[str] = set()
    for kind, poly in world.footprints():
        label = KIND_LABELS.get(kind, kind) if legend_kinds and kind not in seen else None
        seen.add(kind)
        ax.add_patch(Polygon(poly, closed=True, facecolor=KIND_COLOURS.get(kind, "grey"),
                             edgecolor="none" if kind != "door_frame" else "#7a0f08",
                             linewidth=0.6, zorder=2, label=label))
    if show_start:
        x, y, heading = world.start
        ax.plot([x], [y], marker="s", markersize=7, color="#1f3fbf", zorder=5, linestyle="none", label="start")
        ax.annotate("", xy=(x + 0.4 * np.cos(heading), y + 0.4 * np.sin(heading)), xytext=(x, y),
                    arrowprops={"arrowstyle": "->", "color": "#1f3fbf", "lw": 1.2}, zorder=5)
    if show_goal:
        gx, gy = world.goal
        ax.add_patch(Circle((gx, gy), world.goal_radius, facecolor="#2ca02c", alpha=0.25,
                            edgecolor="#2ca02c", zorder=3))
        ax.plot([gx], [gy], marker="*", markersize=12, color="#1a7a1a", zorder=5, linestyle="none", label="goal")
    xmin, ymin, xmax, ymax = world.bounds
    pad = 0.1
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def draw_trajectory(ax: Axes, traj: Trajectory | np.ndarray) -> None:
    """Draw one trajectory (line plus its marker classes) on ``ax``."""
    if not isinstance(traj, Trajectory):
        traj = Trajectory(np.asarray(traj))
    xy = np.asarray(traj.xy, dtype=float).reshape(-1, 2)
    line = ax.plot(xy[:, 0], xy[:, 1], color=traj.color, linewidth=traj.linewidth, zorder=4, label=traj.label)[0]
    for cls, sel in traj.marks.items():
        pts = xy[np.asarray(sel)]
        if len(pts) == 0:
            continue
        style = dict(MARK_STYLES.get(cls, {"label": cls}))
        style.update(traj.styles.get(cls, {}))
        style.setdefault("color", line.get_color())
        ax.scatter(pts[:, 0], pts[:, 1], zorder=6, **style)


def plot_world(world: World, *, trajectories: Sequence[Trajectory | np.ndarray] | None = None,
               path: np.ndarray | None = None, title: str | None = None, show_goal: bool = True,
               show_start: bool = True, legend: bool = True, width_in: float = 9.0) -> Figure:
    """A top-down map of ``world`` with optional trajectories and a reference path (e.g. the shortest one).

    Returns the Figure (one Axes); the caller saves it.
    """
    xmin, ymin, xmax, ymax = world.bounds
    aspect = (ymax - ymin) / (xmax - xmin)
    # the legend sits right of the axes and takes about 2 inches
    fig = Figure(figsize=(width_in, max(2.5, (width_in - 2.2) * aspect + 1.0)), layout="constrained")
    ax = fig.add_subplot()
    draw_world(ax, world, show_goal=show_goal, show_start=show_start)
    if path is not None:
        p = np.asarray(path, dtype=float)
        ax.plot(p[:, 0], p[:, 1], linestyle="--", color="#555555", linewidth=1.0, zorder=3, label="shortest path")
    for traj in trajectories or ():
        draw_trajectory(ax, traj)
    ax.set_title(title if title is not None else world.name)
    if legend:
        # deduplicate labels (marker classes repeat across trajectories)
        handles, labels = ax.get_legend_handles_labels()
        uniq = dict(zip(labels, handles))
        ax.legend(uniq.values(), uniq.keys(), loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
                  frameon=False)
    return fig


def plot_world_grid(worlds: Sequence[World], *, paths: Sequence[np.ndarray | None] | None = None,
                    titles: Sequence[str] | None = None, ncols: int = 4, hatch_below: float | None = None,
                    panel_in: float = 4.0) -> Figure:
    """Several worlds side by side, one small map each (no legend), e.g. a family of generated worlds.

    ``paths`` gives each world a reference path (dashed) or None; ``hatch_below`` (m) hatches the
    obstacles lower than that height (say the IR ring's, for the ones only the bumpers feel).
    """
    n = len(worlds)
    nrows = max(1, -(-n // ncols))
    fig = Figure(figsize=(panel_in * ncols, 0.975 * panel_in * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for i, (ax, world) in enumerate(zip(axes, worlds)):
        draw_world(ax, world, legend_kinds=False)
        if hatch_below is not None:
            for ob in world.obstacles:
                if ob.height < hatch_below:
                    ax.add_patch(Polygon(ob.footprint(), closed=True, fill=False, hatch="////",
                                         edgecolor="#333333", linewidth=0.0, zorder=2.5))
        path = paths[i] if paths is not None else None
        if path is not None:
            p = np.asarray(path, dtype=float)
            ax.plot(p[:, 0], p[:, 1], linestyle="--", color="#555555", linewidth=1.0, zorder=3)
        ax.set_title(titles[i] if titles is not None else world.name, fontsize=10)
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.tick_params(labelsize=7)
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig
