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

# A 4.5 x 4.55 m office (after gen:44): a U pocket on the straight line to the goal, faces the
# start; shelves make a 0.83 m dead-end strip along the north wall; the goal is in a second room
# through a door in the south wall. Tracking from the pocket runs into the strip, turns back
# at its end and retraces it. Counted as a loop (any return), that sent the robot back to the
# pocket from 7.7 m instead of on round the boundary, and it went strip - pocket - strip for
# 300 steps (gen:44, start 0); the same-course loop does not count it.
STRIP_ROOM = """
name = "strip-room"
bounds = [-0.1, -4.7, 6.3, 4.7]

[start]
x = 3.15
y = 2.55
heading_deg = 180.0

[goal]
x = 4.55
y = -3.5

[regions]
office = [0.0, 0.0, 4.5, 4.55]

[[obstacle]]
name = "wall_n"
kind = "wall"
center = [2.25, 4.6]
size = [4.7, 0.1]

[[obstacle]]
name = "wall_e"         # solid east of the office
kind = "wall"
center = [5.4, 2.3]
size = [1.8, 4.6]

[[obstacle]]
name = "room2_wall_e"
kind = "wall"
center = [6.2, -2.35]
size = [0.1, 4.6]

[[obstacle]]
name = "wall_w"
kind = "wall"
center = [-0.05, 2.275]
size = [0.1, 4.55]

[[obstacle]]
name = "door_wall_e"
kind = "wall"
center = [3.55, -0.05]
size = [1.9, 0.1]

[[obstacle]]
name = "door_wall_w"
kind = "wall"
center = [0.8, -0.05]
size = [1.6, 0.1]

[[obstacle]]
name = "room2_wall_s"
kind = "wall"
center = [3.5, -4.65]
size = [5.4, 0.1]

[[obstacle]]
name = "room2_solid_w"
kind = "wall"
center = [0.4, -2.4]
size = [1.0, 4.6]

[[obstacle]]
name = "pocket_back"
kind = "furniture"
center = [3.73, 0.29]
size = [1.55, 0.58]

[[obstacle]]
name = "pocket_arm_w"
kind = "furniture"
center = [3.11, 1.04]
size = [0.3, 0.92]

[[obstacle]]
name = "pocket_arm_e"
kind = "furniture"
center = [4.35, 1.04]
size = [0.3, 0.92]

[[obstacle]]
name = "shelves_w"
kind = "furniture"
center = [0.59, 3.47]
size = [0.34, 2.15]

[[obstacle]]
name = "shelves_n"     # with the north wall, a 0.83 m dead-end strip
kind = "furniture"
center = [2.18, 3.55]
size = [1.56, 0.34]
"""

# A crate lower than the sensors 0.7 m from the north wall (after gen:68, start 3): the robot
# starts in the gap, 0.09 m above the crate and 0.15 m from the wall, the goal to the
# south-west, beyond the crate's west end. The gap is narrower than the robot plus twice the safety distance, the
# crate is felt only by the bumpers, and its felt contact points block every lane within 90°,
# so nothing is free: without the back-out rule the most-room choice returned, 30-32 times
# in a row, to moves the emergency routine refuses.
WEDGE = """
name = "wedge"
bounds = [-0.1, -0.1, 5.1, 4.1]

[start]
x = 2.3
y = 3.62
heading_deg = 0.0

[goal]
x = 0.5
y = 1.0

[regions]
office = [0.0, 0.0, 5.0, 4.0]

[[obstacle]]
name = "crate"       # 0.45 m tall: below the sensors; its top face 0.7 m from the north wall
kind = "box"
center = [2.5, 2.95]
size = [0.7, 0.7]
height = 0.45
""" + WALLS

# The chapter's literal emergency rule, no felt obstacles, no back out (which alone gets the
# robot out of the stool's gap too: 77 steps, longest emergency run 3, seed 0) and no clear-view leave.
LITERAL = OfficeEnvConfig(sim=SimConfig(motion=MotionConfig(approach_tolerance=None)),
                          reflexes=ReflexConfig(felt_memory_steps=0, back_out_after=0, clear_leave_m=0.0))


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


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_a_dead_end_strip_retraced_is_no_loop_and_the_robot_goes_on_round(seed: int) -> None:
    rec = trial(STRIP_ROOM, "strip-room", seed=seed)
    assert rec["reached"] and rec["steps"] <= 130  # 38-109 steps measured over seeds 0-5
    assert rec["longest_emergency_run"] <= 2 and rec["collisions"] == 0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_wedged_between_a_low_crate_and_a_wall_the_robot_backs_out(seed: int) -> None:
    rec = trial(WEDGE, "wedge", seed=seed)
    assert rec["reached"] and rec["steps"] <= 80  # 43-57 steps measured over seeds 0-2
    assert rec["longest_emergency_run"] <= 5


def test_without_backing_out_the_wedge_repeats_its_emergency() -> None:
    rec = trial(WEDGE, "wedge", OfficeEnvConfig(reflexes=ReflexConfig(back_out_after=0)), seed=0)
    assert rec["longest_emergency_run"] > 20  # 32 measured
