"""The reflexes get out of traps the range sensors cannot show (felt obstacles, the approach rule).

A stool lower than the turret's sensors stands 0.5 m from a wall, on the straight line to
the goal: only the bumpers feel it, and the gap between it and the wall is narrower than
the robot plus twice the safety distance. With the chapter's literal emergency rule and no
memory of what was felt, the robot wedges itself into that gap and stays there.
"""

from __future__ import annotations

import pytest

from teseo_bullet.envs.cli import run_trial
from teseo_bullet.envs.office import OfficeEnv, OfficeEnvConfig
from teseo_bullet.sim.config import MotionConfig, SimConfig
from teseo_bullet.task.reflexes import ReflexConfig
from teseo_bullet.world import load_world_text

WALLS = """
[[obstacle]]
name = "wall_s"
kind = "wall"
center = [2.5, -0.05]
size = [5.2, 0.1]

[[obstacle]]
name = "wall_n"
kind = "wall"
center = [2.5, 4.05]
size = [5.2, 0.1]

[[obstacle]]
name = "wall_w"
kind = "wall"
center = [-0.05, 2.0]
size = [0.1, 4.0]

[[obstacle]]
name = "wall_e"
kind = "wall"
center = [5.05, 2.0]
size = [0.1, 4.0]
"""

STOOL_LAB = """
name = "stool-lab"
bounds = [-0.1, -0.1, 5.1, 4.1]

[start]
x = 0.6
y = 3.3
heading_deg = 0.0

[goal]
x = 4.4
y = 3.5

[regions]
office = [0.0, 0.0, 5.0, 4.0]

[[obstacle]]
name = "stool"       # 0.6 m tall: below the IR (0.67 m) and the sonar; 0.5 m from the north wall
kind = "furniture"
shape = "cylinder"
center = [2.5, 3.3]
diameter = 0.4
height = 0.6

[[obstacle]]
name = "desk"
kind = "furniture"
center = [2.5, 1.8]
size = [2.0, 0.8]
""" + WALLS

# A divider with a 0.5 m gap on the straight line to the goal (the robot is 0.46 m wide) and
# a 1.1 m opening at its north end.
NARROW_GAP = """
name = "narrow-gap"
bounds = [-0.1, -0.1, 5.1, 4.1]

[start]
x = 1.0
y = 2.0
heading_deg = 0.0

[goal]
x = 4.2
y = 2.0

[regions]
office = [0.0, 0.0, 5.0, 4.0]

[[obstacle]]
name = "divider_south"
kind = "wall"
center = [2.5, 0.875]
size = [0.1, 1.75]

[[obstacle]]
name = "divider_north"
kind = "wall"
center = [2.5, 2.575]
size = [0.1, 0.65]
""" + WALLS

LITERAL = OfficeEnvConfig(sim=SimConfig(motion=MotionConfig(approach_tolerance=None)),
                          reflexes=ReflexConfig(felt_memory_steps=0))


def trial(text: str, name: str, config: OfficeEnvConfig = OfficeEnvConfig(), seed: int = 0, max_steps: int = 300):
    env = OfficeEnv(world=load_world_text(text, name), config=config)
    try:
        return run_trial(env, seed=seed, max_steps=max_steps, random_start=False)
    finally:
        env.close()


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_the_reflexes_get_away_from_an_invisible_stool_beside_a_wall(seed: int) -> None:
    rec = trial(STOOL_LAB, "stool-lab", seed=seed)
    assert rec["reached"] and rec["steps"] <= 40  # the straight line is 15 steps
    assert rec["longest_emergency_run"] <= 2
    assert rec["collisions"] <= 4  # the stool is found by touch only


def test_with_the_literal_rules_the_robot_wedges_itself_beside_the_stool() -> None:
    rec = trial(STOOL_LAB, "stool-lab", LITERAL, seed=0)
    assert not rec["reached"] and rec["longest_emergency_run"] >= 100


@pytest.mark.parametrize("seed", [0, 1])
def test_a_gap_the_emergency_routine_refuses_is_left_for_the_opening(seed: int) -> None:
    rec = trial(NARROW_GAP, "narrow-gap", seed=seed)
    assert rec["reached"] and rec["steps"] <= 60
    assert rec["longest_emergency_run"] <= 2 and rec["collisions"] == 0
