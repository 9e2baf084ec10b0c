"""Top-down map: a Figure with one patch per obstacle, start, goal and trajectory markers."""

from __future__ import annotations

import io

import numpy as np
import pytest
from matplotlib.collections import PathCollection
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from teseo_bullet.plotting import KIND_COLOURS, Trajectory, draw_world, plot_world
from teseo_bullet.world import load_world


@pytest.fixture(scope="module")
def office():
    return load_world("office-box")


def test_plot_world_draws_every_obstacle_coloured_by_kind(office):
    fig = plot_world(office)
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    polys = [p for p in ax.patches if isinstance(p, Polygon)]
    assert len(polys) == len(office.obstacles)
    for patch, ob in zip(polys, office.obstacles):
        assert patch.get_facecolor() == pytest.approx(to_rgba(KIND_COLOURS[ob.kind]))
        np.testing.assert_allclose(patch.get_xy()[:-1], ob.footprint())  # closed: first vertex repeated
    goal = [p for p in ax.patches if isinstance(p, Circle)]
    assert len(goal) == 1 and goal[0].center == office.goal and goal[0].radius == office.goal_radius
    assert ax.get_aspect() == 1.0
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    assert x0 < office.bounds[0] and x1 > office.bounds[2] and y0 < office.bounds[1] and y1 > office.bounds[3]
    labels = ax.get_legend().get_texts()
    assert {"wall", "door frame", "furniture", "box", "start", "goal"} <= {t.get_text() for t in labels}


def test_trajectory_markers_by_class(office):
    xy = np.array([[0.6, 0.6], [0.8, 0.8], [1.0, 1.0], [1.2, 1.1], [1.4, 1.2]])
    reflex = np.array([True, True, False, False, True])
    traj = Trajectory(xy, label="trial 1", marks={"reflex": reflex, "network": ~reflex, "collision": np.array([3]),
                                                  "emergency": np.array([], dtype=int)})
    fig = plot_world(office, trajectories=[traj, xy[::-1] + 0.1], path=xy)
    (ax,) = fig.axes
    scatters = [c for c in ax.collections if isinstance(c, PathCollection)]
    assert len(scatters) == 3  # an empty class draws nothing
    np.testing.assert_allclose(scatters[0].get_offsets(), xy[reflex])
    np.testing.assert_allclose(scatters[1].get_offsets(), xy[~reflex])
    np.testing.assert_allclose(scatters[2].get_offsets(), xy[[3]])
    lines = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_allclose(lines["trial 1"].get_xydata(), xy)
    np.testing.assert_allclose(lines["shortest path"].get_xydata(), xy)
    texts = {t.get_text() for t in ax.get_legend().get_texts()}
    assert {"reflex step", "network step", "collision", "trial 1", "shortest path"} <= texts
    assert "emergency stop" not in texts


def test_draw_world_on_a_given_axes_and_savefig_without_pyplot(office):
    fig = Figure()
    ax = fig.add_subplot()
    draw_world(ax, office, show_goal=False, show_start=False)
    assert not [p for p in ax.patches if isinstance(p, Circle)]
    assert ax.get_lines() == []
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=50)
    assert buf.getvalue()[:4] == b"\x89PNG"
