"""The route probe on a hand-built room where every outcome can be counted by hand.

An empty 7 × 4 m room; the robot starts 3.6 m west of the goal, on the same line. The reflexes
drive straight at it: after 13 steps it is 0.35 m away, after 14 it is 0.1 m away, inside the
0.25 m goal radius. Holding α = 180° (straight away from the goal) for n decisions takes it n
steps further, so it needs 14 + 2n; α = 0° is what the reflexes do anyway.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from teseo_bullet.envs.office import OfficeEnv
from teseo_bullet.envs.route_probe import COLUMNS, follow_path, reflex_trial, route_probe, shorter_share
from teseo_bullet.errors import ConfigError
from teseo_bullet.world import load_world_text

ROOM = """
name = "probe-room"
bounds = [-0.1, -0.1, 7.1, 4.1]

[start]
x = 2.0
y = 2.0
heading_deg = 0.0

[goal]
x = 5.6
y = 2.0

[regions]
office = [0.0, 0.0, 7.0, 4.0]

[[obstacle]]
name = "wall_s"
kind = "wall"
center = [3.5, -0.05]
size = [7.2, 0.1]

[[obstacle]]
name = "wall_n"
kind = "wall"
center = [3.5, 4.05]
size = [7.2, 0.1]

[[obstacle]]
name = "wall_w"
kind = "wall"
center = [-0.05, 2.0]
size = [0.1, 4.0]

[[obstacle]]
name = "wall_e"
kind = "wall"
center = [7.05, 2.0]
size = [0.1, 4.0]
"""


@pytest.fixture(scope="module")
def env():
    e = OfficeEnv(world=load_world_text(ROOM, "probe-room"), sensor_noise=0.0, odometry_noise=0.0)
    yield e
    e.close()


def test_reflexes_alone_take_14_steps_with_nothing_in_ir_range(env) -> None:
    ref = reflex_trial(env)
    assert ref.reached and ref.steps == 14 and ref.collisions == 0 and ref.emergencies == 0
    assert ref.ir_share == 0.0  # the walls are 1.77 m from the robot's side, beyond the IR's 0.6 m
    assert ref.total_reinforcement == pytest.approx(0.0)  # straight at the goal, nothing near: z = 0


def test_holding_180_deg_for_n_steps_costs_2n_steps_and_0_deg_costs_nothing(env) -> None:
    table = route_probe(env, deviations=[0.0, 180.0], holds=[1, 2, 4], at_steps=[0, 5])
    assert list(table.columns) == list(COLUMNS)
    assert len(table) == 2 * 3 * 2  # one row per (α, n, K)
    assert table["reached"].all() and (table["collisions"] == 0).all() and (table["emergencies"] == 0).all()
    for _, row in table.iterrows():
        expected = 14 if row["deviation_deg"] == 0.0 else 14 + 2 * row["hold"]
        assert row["steps"] == expected, row.to_dict()
    away = table[table["deviation_deg"] == 180.0]
    # each step straight away costs z = −|α|/180° = −1 (nothing near); the way back costs 0
    np.testing.assert_allclose(away["total_reinforcement"], -away["hold"].astype(float))
    np.testing.assert_allclose(away["path_length_m"], 0.25 * (14 + 2 * away["hold"]), atol=0.03)
    # no probe is shorter than the reflexes' 14 steps here (it is the shortest path already)
    assert shorter_share(table, reflex_steps=14, shortest_steps=13.4) == 0.0


def test_follow_path_drives_a_polyline(env) -> None:
    # a dog-leg through (3.8, 3.0): √(1.8² + 1²) · 2 = 4.12 m, about 16 steps
    driven = follow_path(env, np.array([[2.0, 2.0], [3.8, 3.0], [5.6, 2.0]]))
    assert driven.reached and 15 <= driven.steps <= 18 and driven.emergencies == 0
    assert driven.path_length_m > 3.9


def test_bad_grids_are_config_errors(env) -> None:
    with pytest.raises(ConfigError, match="not before the reflexes' arrival"):
        route_probe(env, deviations=[45.0], holds=[1], at_steps=[14])
    with pytest.raises(ConfigError, match="deviation must be a number of degrees in"):
        route_probe(env, deviations=[200.0], holds=[1])
    with pytest.raises(ConfigError, match="hold must be an integer"):
        route_probe(env, deviations=[45.0], holds=[0])
    with pytest.raises(ConfigError, match="at least one value"):
        route_probe(env, deviations=[], holds=[1])


@pytest.mark.parametrize("argv, message", [
    (["--deviations", "45,abc"], "--deviations: expected comma-separated numbers"),
    (["--hold", "3..1"], "--hold: expected comma-separated integers or LO..HI"),
    (["--at-step", "-1"], "at-step must be an integer in [0, 299]"),
    (["--path-clearance", "-0.1"], "--path-clearance: expected a number of metres >= 0"),
    (["--waypoints", "1,2 3"], "--waypoints: expected at least two space-separated x,y points"),
])
def test_cli_input_errors_are_one_line_exit_2_and_write_nothing(tmp_path, argv, message) -> None:
    csv = tmp_path / "probe.csv"
    proc = subprocess.run([sys.executable, "-m", "teseo_bullet.cli", "route-probe", *argv, "--csv", str(csv)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert not csv.exists()


def test_cli_prints_the_table_and_writes_the_csv(tmp_path, capsys) -> None:
    import argparse

    import pandas as pd

    from teseo_bullet.envs import route_probe as rp

    world = tmp_path / "room.toml"
    world.write_text(ROOM)
    csv = tmp_path / "probe.csv"
    parser = argparse.ArgumentParser()
    rp.configure(parser)
    args = parser.parse_args(["--world", str(world), "--deviations=0,180", "--hold", "1..2", "--csv", str(csv),
                              "--waypoints", "2,2 3.8,3 5.6,2"])
    assert rp.main(args) == 0
    out = capsys.readouterr().out
    assert "reflexes alone" in out and "shortest path      3.60 m = 14.4 steps" in out and "+180.0" in out
    assert "given waypoints    4.12 m" in out
    back = pd.read_csv(csv)
    assert len(back) == 4 and set(COLUMNS) <= set(back.columns) and (back["world"] == "probe-room").all()


def test_revisits_counts_places_left_another_way():
    from teseo_bullet.envs.cli import revisits

    out = [(0.25 * k, 0.0) for k in range(9)]            # decisions at x = 0 … 1.75 going east, ends at 2
    back = [(2.0 - 0.25 * k, 0.0) for k in range(1, 9)]  # decisions at x = 2 … 0.25 going west
    # the decisions at x = 1.5 … 0.25 lie on an earlier decision at least 3 before; x = 1.75
    # is 0.25 m from x = 1.5 (not nearer) and its own x = 1.75 decision is only 2 before
    assert revisits(np.array(out + back)) == 6
    # the same way back 0.3 m to the side, or the same place passed again the same way: none
    beside = [(2.0 - 0.25 * k, 0.3) for k in range(0, 9)]
    assert revisits(np.array(out + beside)) == 0
    loop = out + [(2.0, 0.5), (0.0, 0.5), (0.0, 0.0), (0.25, 0.0), (0.5, 0.0)]
    assert revisits(np.array(loop)) == 0
    with pytest.raises(ValueError, match="shape"):
        revisits(np.zeros((4, 3)))
