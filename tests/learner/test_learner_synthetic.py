"""The synthetic navigation task: analytic geometry, sensing, motion, reflexes, and learning runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

import dataclasses

from teseo_bullet.learner import Controller, LearnerConfig
from teseo_bullet.learner.config import LEARNER_PRESETS
from teseo_bullet.learner.synthetic import (SyntheticTask, SyntheticWorld, convex_world, ray_box_distances,
                                            run, wall_world)


def test_ray_box_distances_are_analytic():
    box = np.array([[1.0, -1.0, 2.0, 1.0]])
    dirs = np.array([[1.0, 0.0], [-1.0, 0.0], [math.sqrt(0.5), math.sqrt(0.5)], [0.0, 1.0]])
    d = ray_box_distances(np.array([0.0, 0.0]), dirs, box)
    assert d[0] == pytest.approx(1.0)
    assert d[1] == math.inf
    assert d[2] == pytest.approx(math.sqrt(2.0))          # grazes the corner (1, 1)
    assert d[3] == math.inf
    assert ray_box_distances(np.array([1.5, 0.0]), dirs[:1], box)[0] == 0.0   # starting inside


def test_situation_of_the_start_is_the_40_vector_of_analytic_ranges():
    task = SyntheticTask()
    x, info = task.reset()                                 # at (1, 3), goal (7.2, 3) straight east
    assert x.shape == (40,)
    # front: the cup's back wall at x = 4.3 → 3.3 m from the centre, 3.1 m from the surface
    assert x[16] == pytest.approx(3.1 / 6.5, abs=1e-6) and x[0] == 1.0
    # back: the west wall at x = 0 → 0.8 m from the surface (beyond the IR's 0.6 m)
    assert x[8] == 1.0 and x[24] == pytest.approx(0.8 / 6.5, abs=1e-6)
    assert info["goal_distance"] == pytest.approx(6.2)
    assert info["b_estimate"] == pytest.approx(-0.15 * 6.2 / 0.25 - (1 - 3.1 / 6.5), abs=1e-6)
    g = math.exp(-6.2 / 3.0) * 7                           # goal coding: units k/7, half-width 1/7
    expected = np.maximum(0.0, 1.0 - np.abs(g - np.arange(8)))
    np.testing.assert_allclose(x[32:], expected, atol=1e-6)


def test_a_step_moves_a_quarter_metre_and_a_blocked_step_stays_with_worst_reinforcement():
    task = SyntheticTask(SyntheticWorld(boxes=((2.0, 0.0, 2.5, 6.0),)))   # a wall 1 m east of the start
    task.reset()
    _, z, reached, info = task.step(0.0)                   # to (1.25, 3): 0.55 m from the surface
    np.testing.assert_allclose(task.state.position, [1.25, 3.0])
    assert not reached and info["collision"] == 0.0 and z == 0.0
    _, z, _, info = task.step(0.0)                         # to (1.5, 3): 0.3 m, the clearance: no proximity yet
    assert info["min_range"] == pytest.approx(0.3) and z == 0.0
    _, z, _, info = task.step(0.0)                         # to (1.75, 3): 0.05 m < safety 0.15 m
    np.testing.assert_allclose(task.state.position, [1.75, 3.0])
    assert info["collision"] == 0.0 and z == -3.0
    _, z, _, info = task.step(0.0)                         # 0.05 m of free travel < 0.25 m: stopped
    np.testing.assert_allclose(task.state.position, [1.75, 3.0])
    assert info["collision"] == 1.0 and z == -3.0
    _, z, _, info = task.step(180.0)                       # backing off is free; |α| = 180° costs 1,
    np.testing.assert_allclose(task.state.position, [1.5, 3.0])
    assert z == -1.0                                       # and the wall behind the move costs nothing


def test_reflexes_alone_reach_the_goal_from_everywhere():
    for world in (SyntheticWorld(), convex_world(), wall_world()):
        for sx in np.arange(0.5, 7.6, 1.0):
            for sy in np.arange(0.5, 5.6, 1.0):
                task = SyntheticTask(SyntheticWorld(boxes=world.boxes, start=(sx, sy)))
                if task.clearance(np.array([[sx, sy]]))[0] < 0.3:
                    continue
                task.reset()
                for _ in range(300):
                    reflex_deg, _ = task.reflex()
                    _, _, reached, info = task.step(reflex_deg)
                    assert info["collision"] == 0.0
                    if reached:
                        break
                assert reached, (world.boxes, sx, sy)


def test_learning_runs_hand_control_from_reflexes_to_the_network_without_getting_lost():
    """Ten runs of 15 trials on the convex world with memoryless reflexes.

    What holds: every trial reaches the goal, and the network takes over — the share of
    reflex steps falls by more than half from trial 1 to trials 10–15 — while the trials stay
    within 1.5× the first one's length. (Memoryless reflexes on convex blocks are already
    near the shortest path, so there is little to cut here; the ≥ 30 % test is the wall world's.)
    """
    steps, reflex = [], []
    for seed in range(10):
        ctl = Controller(LearnerConfig(), np.random.default_rng(seed))
        results = run(ctl, 15, task=SyntheticTask(convex_world(), memory=False))
        assert all(r.reached for r in results), seed
        steps.append([r.steps for r in results])
        reflex.append([r.reflex_steps for r in results])
    steps, reflex = np.array(steps, float), np.array(reflex, float)
    share_first = (reflex[:, 0] / steps[:, 0]).mean()
    share_late = (reflex[:, 9:] / steps[:, 9:]).mean()
    assert share_first > 0.5
    assert share_late < 0.5 * share_first
    assert steps[:, 9:].mean() < 1.5 * steps[:, 0].mean()


def test_in_the_wall_world_the_reflexes_go_the_long_way_round():
    task = SyntheticTask(wall_world())
    task.reset()
    ys = []
    for n in range(1, 301):
        _, _, reached, info = task.step(task.reflex()[0])
        assert info["collision"] == 0.0
        ys.append(task.state.position[1])
        if reached:
            break
    assert reached and n == 82
    # north along the wall to the room's north side, then round the west half of the room
    assert max(ys) > 5.4 and min(ys) < 0.6


def test_the_learner_cuts_steps_to_goal_by_30_percent_over_ten_seeds():
    """The issue's learning test: trial 1 against the mean of trials 10–15, averaged over 10 seeds.

    The wall world with the Bug reflexes, learner preset ``ours``. The seed drives the learner's
    generator and moves the start by up to 0.1 m in x and y (``ours`` has σ = 0, so without a
    moved start the ten runs would be one). Trial 1 is the reflexes' long way round (77–83
    steps); the way through the opening is 26.
    """
    steps, reached, collisions = [], [], []
    for seed in range(10):
        offset = np.random.default_rng(seed).uniform(-0.1, 0.1, 2)
        world = wall_world()
        world = dataclasses.replace(world, start=(world.start[0] + offset[0], world.start[1] + offset[1]))
        ctl = Controller(LearnerConfig(**LEARNER_PRESETS["ours"]), np.random.default_rng(seed))
        results = run(ctl, 15, task=SyntheticTask(world))
        steps.append([r.steps for r in results])
        reached.append([r.reached for r in results])
        collisions.append([r.collisions for r in results])
    steps = np.array(steps, float)
    assert np.all(reached) and not np.any(collisions)
    assert steps[:, 0].min() >= 75                        # trial 1: the long way, for every seed
    late = steps[:, 9:].mean(axis=1)
    assert late.mean() <= 0.70 * steps[:, 0].mean()       # ≥ 30 % fewer steps, seeds averaged
    assert (late / steps[:, 0]).mean() <= 0.70            # and per seed, averaged
    assert np.median(steps[:, 14]) <= 45                  # most runs end on the short way


def test_a_world_file_flattens_to_its_rectangles():
    from teseo_bullet.world import load_world

    world = load_world("office-v1")  # facts of the first office, kept as office-v1
    flat = SyntheticWorld.from_world(world, start_offset=(0.05, -0.02))
    assert len(flat.boxes) == len(world.obstacles)
    by_name = dict(zip((ob.name for ob in world.obstacles), flat.boxes))
    # office-v1.toml: desk centre (3.7, 2.25), size 1.6 x 0.7; table a cylinder of diameter 0.7 at (1.65, 2.0)
    assert by_name["desk"] == pytest.approx((2.9, 1.9, 4.5, 2.6))
    assert by_name["table"] == pytest.approx((1.3, 1.65, 2.0, 2.35))
    assert flat.bounds == world.bounds and flat.goal == world.goal and flat.goal_radius == world.goal_radius
    assert flat.start == pytest.approx((world.start[0] + 0.05, world.start[1] - 0.02))
    assert flat.robot_radius == 0.23


def test_the_robots_own_reflexes_drive_the_flattened_office_to_the_goal():
    from teseo_bullet.world import load_world

    world = load_world("office-v1")  # the first office's dead-end pocket, kept as office-v1
    lengths = []
    for offset in ((0.0, 0.0), (0.1, 0.0), (0.0, 0.1), (-0.1, -0.05)):
        task = SyntheticTask(SyntheticWorld.from_world(world, start_offset=offset), reflexes="robot")
        x, info = task.reset()
        for n in range(1, 301):
            action, behaviour = task.reflex()
            assert behaviour in ("avoid_collision", "move_to_goal", "track_boundary")
            x, z, reached, info = task.step(action)
            if reached:
                break
        assert reached, offset
        lengths.append(n)
    # the reflexes' loop through the dead-end pocket, as in the PyBullet office (≈ 80 steps)
    assert all(70 <= n <= 200 for n in lengths), lengths
    # noise-free: a second task from the same start repeats the first trial exactly
    again = SyntheticTask(SyntheticWorld.from_world(world), reflexes="robot")
    again.reset()
    for n in range(1, 301):
        _, _, reached, _ = again.step(again.reflex()[0])
        if reached:
            break
    assert n == lengths[0]
    with pytest.raises(ValueError, match="reflexes must be"):
        SyntheticTask(reflexes="bug")
