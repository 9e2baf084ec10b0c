"""Headless rendering and the ``teseo-bullet snapshot`` command."""

from __future__ import annotations

import matplotlib.image as mpimg
import numpy as np
import pytest
from helpers import room

from teseo_bullet.cli import main as cli_main
from teseo_bullet.errors import ConfigError
from teseo_bullet.sim import Pose, Simulation
from teseo_bullet.sim.cli import parse_size


def turret_pixels(img: np.ndarray) -> int:
    """Pixels of the turret's blue (0.25, 0.35, 0.60), whatever the shading."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return int(np.count_nonzero((b > r + 40) & (b > g + 25)))

def test_render_shows_the_robot_where_it_is() -> None:
    with Simulation(room()) as sim:
        sim.reset(Pose(2.0, 2.0, 0.0), 0.0)
        follow = sim.render_rgb(160, 120, view="follow")
        assert follow.shape == (120, 160, 3) and follow.dtype == np.uint8
        assert turret_pixels(follow) > 50  # the robot is in front of the follow camera
        top = sim.render_rgb(160, 120, view="top")
        # Straight down on the room's centre (3, 2), 6 m wide: the robot at x = 2 is left of centre.
        ys, xs = np.nonzero(top[..., 2].astype(int) > top[..., 0].astype(int) + 40)
        assert xs.size > 0 and xs.mean() < 80
        sim.reset(Pose(4.0, 2.0, 0.0), 0.0)
        ys, xs = np.nonzero(sim.render_rgb(160, 120, view="top")[..., 2].astype(int) >
                             sim.render_rgb(160, 120, view="top")[..., 0].astype(int) + 40)
        assert xs.mean() > 80
        with pytest.raises(ConfigError, match="view"):
            sim.render_rgb(160, 120, view="side")

def test_snapshot_command_writes_a_png(tmp_path, capsys) -> None:
    out = tmp_path / "office.png"
    assert cli_main(["snapshot", "--out", str(out), "--size", "96x64", "--view", "follow"]) == 0
    img = mpimg.imread(out)
    assert img.shape[:2] == (64, 96)
    assert "wrote" in capsys.readouterr().out
    assert cli_main(["snapshot", "--out", str(out), "--size", "96by64"]) == 2
    assert "--size" in capsys.readouterr().err
    assert cli_main(["snapshot", "--out", str(out), "--pose", "1,2"]) == 2

def test_parse_size() -> None:
    assert parse_size("960x720") == (960, 720)
    with pytest.raises(ConfigError):
        parse_size("8x8")
    assert parse_size("16X16") == (16, 16)


def test_bench_sim_prints_its_figures(capsys) -> None:
    assert cli_main(["bench", "sim", "--steps", "10"]) == 0
    out = capsys.readouterr().out
    for line in ("decision steps per second", "share inside PyBullet calls", "rays per decision",
                 "substeps per decision"):
        assert line in out
    assert "(96 per sense" in out
    assert cli_main(["bench", "sim", "--steps", "3"]) == 2
