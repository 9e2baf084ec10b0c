"""Plot functions draw the numbers they are given (checked on the artists), and return Figures."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import PathCollection
from matplotlib.figure import Figure
from matplotlib.quiver import Quiver

from teseo_bullet.analysis import plots, transforms
from teseo_bullet.world import load_world


def _line(ax, label):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
    return line


def test_trajectory_tells_reflex_from_network_steps_and_marks_collisions():
    path = pd.DataFrame(
        {
            "x": [0.0, 1.0, 2.0, 3.0, 4.0], "y": [0.0, 0.5, 1.0, 1.5, 2.0],
            "source": ["reflex", "network", "network", "reflex", "end"],
            "collision": [False, True, False, False, False], "emergency": [False, False, False, True, False],
        }
    )
    fig = plots.plot_trajectories({"t1": path, "t2": path}, load_world("office"))
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert _line(ax, "network step").get_xdata().tolist() == [1.0, 2.0]
    assert _line(ax, "reflex step").get_xdata().tolist() == [0.0, 3.0]
    assert _line(ax, "collision").get_xdata().tolist() == [1.0]
    assert _line(ax, "emergency stop").get_xdata().tolist() == [3.0]
    assert _line(ax, "end").get_xdata().tolist() == [4.0]
    assert [a.get_title() for a in fig.axes if a.get_visible()] == ["t1", "t2"]
    assert len(fig.legends) == 1
    # one world per panel, e.g. another goal: each panel shows its own goal
    office = load_world("office")
    other = office.with_goal((1.0, 1.0))
    fig = plots.plot_trajectories({"a": path, "b": path}, [office, other])
    goals = [_line(ax, "goal").get_xdata().tolist() for ax in fig.axes if ax.get_visible()]
    assert goals == [[office.goal[0]], [1.0]]
    with pytest.raises(ValueError, match="2 paths but 1 worlds"):
        plots.plot_trajectories({"a": path, "b": path}, [office])


def test_learning_curves_draw_the_means_and_the_paper_marks():
    trials = pd.DataFrame(
        {"run": [0, 0, 1, 1], "trial": [1, 2, 1, 2], "total_reinforcement": [-16.0, -8.0, -14.0, -6.0],
         "steps": [60, 45, 58, 41], "n_exemplars": [20, 40, 22, 44], "n_modules": [10, 20, 12, 22]}
    )
    curves = transforms.learning_curves(trials, phase=None)
    fig = plots.plot_learning_curves(curves, one_run=trials[trials["run"] == 0])
    ax = fig.axes[0]
    assert _line(ax, "mean of 2 run(s)").get_ydata().tolist() == [-15.0, -7.0]
    assert _line(ax, "one run").get_ydata().tolist() == [-16.0, -8.0]
    band = ax.collections[0].get_paths()[0].vertices
    assert band[:, 1].min() == -16.0 and band[:, 1].max() == -6.0  # mean ± population std (1.0)
    paper = [c for c in ax.containers if c.get_label() == "paper, Table 1"][0]
    assert paper[0].get_ydata().tolist() == [-6.52]
    assert [a.get_ylabel() for a in fig.axes] == ["Total reinforcement", "Steps", "Exemplars", "Modules"]


def test_situation_action_map_draws_one_arrow_per_network_location():
    sa = pd.DataFrame(
        {"x": [0.5, 0.75, 1.0], "y": [0.5, 0.5, 0.5], "reflex": [False, True, False],
         "u": [1.0, np.nan, 0.0], "v": [0.0, np.nan, 1.0]}
    )
    fig = plots.plot_situation_action_map(sa, load_world("office"))
    (quiver,) = [c for c in fig.axes[0].collections if isinstance(c, Quiver)]
    np.testing.assert_allclose(quiver.U, [1.0, 0.0])
    np.testing.assert_allclose(quiver.V, [0.0, 1.0])
    np.testing.assert_allclose(quiver.X, [0.5, 1.0])
    assert quiver.scale == 1.0 / (0.8 * 0.25)  # arrows 0.8 of the 0.25 m probe step
    assert _line(fig.axes[0], "reflexes act (1)").get_xdata().tolist() == [0.75]


def test_module_territories_one_panel_per_snapshot_one_colour_per_module():
    t = pd.DataFrame({"trial": [1, 1, 1, 5, 5, 5], "x": [0.5, 1.0, 1.5] * 2, "y": [0.5] * 6, "module": [-1, 0, 0, 0, 1, 2]})
    fig = plots.plot_module_territories(t)
    panels = [a for a in fig.axes if a.get_visible()]
    assert len(panels) == 2
    (dots,) = [c for c in panels[1].collections if isinstance(c, PathCollection)]
    np.testing.assert_allclose(dots.get_facecolors()[:, :3], [plots.module_colour(m) for m in (0, 1, 2)])
    assert plots.module_colour(-1) == (0.75, 0.75, 0.75)
    assert len({plots.module_colour(m) for m in range(48)}) == 48


def test_phase_curves_one_line_per_phase():
    rows = [{"run": 0, "trial": k, "phase": p, "steps": 10 * k, "total_reinforcement": -k}
            for k, p in enumerate(["learn", "learn", "goal2", "goal1"], start=1)]
    fig = plots.plot_phase_curves(transforms.phase_summary(pd.DataFrame(rows)))
    ax = fig.axes[1]
    assert _line(ax, "goal2").get_xdata().tolist() == [3.0]
    assert _line(ax, "learn").get_ydata().tolist() == [10.0, 20.0]
