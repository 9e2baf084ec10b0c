"""The subsumption reflexes (SPEC §6) on hand-built 40-vectors."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teseo_bullet.errors import ConfigError
from teseo_bullet.task.reflexes import (
    AVOID_COLLISION,
    DIRECTIONS_DEG,
    LEFT,
    MOVE_TO_GOAL,
    RIGHT,
    TRACK_BOUNDARY,
    BoundaryMemory,
    ReflexConfig,
    Reflexes,
    closest_free,
    free_directions,
    obstacle_points,
)
from teseo_bullet.task.situation import SituationConfig, ranges_m, situation

SIT = SituationConfig()
BUG_ONLY = ReflexConfig(clear_leave_m=0.0)  # the Bug leave rule without the clear-view leave
VIEW_2M = ReflexConfig(clear_leave_m=2.0)  # a 2 m clear-view leave: round figures for its tests


def vector(ir=None, sonar=None, d=5.0):
    """A 40-vector from {sensor index: range m}; unspecified sensors see nothing."""
    ir_m, sonar_m = np.full(16, 0.6), np.full(16, 6.5)
    for k, r in (ir or {}).items():
        ir_m[k] = r
    for k, r in (sonar or {}).items():
        sonar_m[k] = r
    return situation(ir_m, sonar_m, d)


def test_directions_are_the_sixteen_sensor_directions():
    np.testing.assert_array_equal(DIRECTIONS_DEG[:9], [0, 22.5, 45, 67.5, 90, 112.5, 135, 157.5, -180])
    np.testing.assert_array_equal(DIRECTIONS_DEG[9:], [-157.5, -135, -112.5, -90, -67.5, -45, -22.5])


def test_free_space_moves_to_goal():
    p = Reflexes().propose(vector(), 5.0)
    assert (p.action_deg, p.behaviour) == (0.0, MOVE_TO_GOAL)


def test_swept_lane_geometry():
    # One IR hit at 0.3 m straight ahead: the point is 0.53 m from the centre on the axis.
    # Along 22.5°: 0.53 cos 22.5° = 0.490 < 0.23 + 0.25 + 0.2 and across 0.53 sin 22.5° = 0.203
    # < 0.23 + 0.04, so blocked; along 45°: across 0.375 > 0.27, free.
    cfg = ReflexConfig()
    pts = obstacle_points(np.r_[0.3, np.full(15, 0.6)], np.full(16, 6.5), SIT, cfg.robot_radius_m)
    np.testing.assert_allclose(pts, [[0.53, 0.0]])
    free, room = free_directions(pts, cfg)
    assert list(np.flatnonzero(~free)) == [0, 1, 15]
    assert room[0] == pytest.approx(0.53) and room[1] == pytest.approx(0.53 * math.cos(math.radians(22.5)))
    assert math.isinf(room[4])
    # The same hit at 0.5 m (0.73 m from the centre) is beyond the step's reach along 0°
    # (0.68 m) and out of the 22.5° lane (across 0.279 m > 0.27 m): every direction is free.
    pts = obstacle_points(np.r_[0.5, np.full(15, 0.6)], np.full(16, 6.5), SIT, cfg.robot_radius_m)
    assert free_directions(pts, cfg)[0].all()


def test_sonar_alone_blocks_too():
    # No IR sees the echo at 0.3 m straight ahead, so nothing explains it away: it blocks.
    p = Reflexes().propose(vector(sonar={0: 0.3}), 5.0)
    assert p.behaviour == AVOID_COLLISION and p.action_deg != 0.0


def test_sonar_echo_explained_by_a_neighbouring_ir_is_dropped():
    # A sonar echo at 0.3 m on axis 0 with IR 1 seeing 0.3 m: the IR point stays, the sonar one goes.
    pts = obstacle_points(np.r_[0.6, 0.3, np.full(14, 0.6)], np.r_[0.3, np.full(15, 6.5)], SIT, 0.23)
    np.testing.assert_allclose(pts, [[0.53 * math.cos(math.radians(22.5)), 0.53 * math.sin(math.radians(22.5))]])


def test_hit_point_turns_to_the_side_nearer_the_goal():
    # Obstacle ahead and ahead-left (IR 0 and 1 at 0.3 m). +45° is blocked by IR 1's point
    # (across 0.53 sin 22.5° = 0.203 m < 0.27 m); -45° is free (across 0.375 m), so the robot goes
    # round by the right and keeps the obstacle on its LEFT. -45° is not roomy (0.375 < 0.39 m);
    # -67.5°, one angular step later, is (across 0.49 m and 0.53 m), so avoid collision takes it.
    r = Reflexes()
    p = r.propose(vector(ir={0: 0.3, 1: 0.3}), 5.0)
    assert r.memory.tracking and r.memory.side == LEFT and r.memory.start_distance_m == 5.0
    assert (p.action_deg, p.behaviour) == (-67.5, AVOID_COLLISION)


def test_mirror_image_goes_round_by_the_left():
    r = Reflexes()
    p = r.propose(vector(ir={0: 0.3, 15: 0.3}), 5.0)
    assert r.memory.side == RIGHT
    assert (p.action_deg, p.behaviour) == (67.5, AVOID_COLLISION)


@pytest.mark.parametrize("roomy_half, side, action", [
    ("left", RIGHT, 90.0),    # the left half reads more room: turn left, obstacle on the right
    ("right", LEFT, -90.0),
])
def test_a_symmetric_hit_point_turns_to_the_roomier_half(roomy_half, side, action):
    # A wall square ahead (IR 15, 0, 1 at 0.3 m): ±45° are blocked and ±67.5° free on both sides,
    # a tie. Sonars 1 m away on the other half (beyond every lane) leave `roomy_half` the roomier
    # one. ±67.5° pass the ±22.5° points 0.375 m off, inside the 0.39 m a roomy lane needs, so
    # avoid collision takes ±90°, one step later on the same side.
    near = (10, 11, 12) if roomy_half == "left" else (4, 5, 6)
    x = vector(ir={15: 0.3, 0: 0.3, 1: 0.3}, sonar={k: 1.0 for k in near})
    r = Reflexes()
    p = r.propose(x, 5.0)
    assert r.memory.tracking and r.memory.side == side
    assert (p.action_deg, p.behaviour) == (action, AVOID_COLLISION)


def tracking(side=RIGHT, start=4.0, config=BUG_ONLY):
    """Reflexes that last moved straight at the goal from 5.25 m and now track a boundary (by
    default with the Bug leave rule alone: the clear-view leave has tests of its own)."""
    r = Reflexes(config)
    r.propose(vector(), 5.25)
    r.memory = BoundaryMemory(tracking=True, side=side, start_distance_m=start)
    return r


def test_tracking_hugs_a_near_boundary():
    # Boundary on the right, abeam at 0.4 m (point 0.63 m from the centre); heading 0°. The sweep
    # starts at -90° (blocked: along 0.63 < 0.68 m), -67.5° (across 0.241 < 0.27 m, blocked), and
    # takes -45° (across 0.445 m: free and roomy).
    r = tracking()
    assert r.heading_deg(5.0) == pytest.approx(0.0)
    p = r.propose(vector(sonar={12: 0.4}), 5.0)
    assert (p.action_deg, p.behaviour) == (-45.0, TRACK_BOUNDARY)


def test_tracking_bends_gently_towards_a_lost_boundary():
    # Nothing within 0.5 m on the tracked side: the sweep starts at -22.5°, not -90°.
    r = tracking()
    p = r.propose(vector(sonar={12: 0.8}), 5.0)
    assert (p.action_deg, p.behaviour) == (-22.5, TRACK_BOUNDARY)


def test_tracking_keeps_the_obstacle_on_the_left_too():
    r = tracking(side=LEFT)
    p = r.propose(vector(sonar={4: 0.4}), 5.0)
    assert (p.action_deg, p.behaviour) == (45.0, TRACK_BOUNDARY)


def test_avoid_collision_sidesteps_a_near_obstacle_on_the_way_to_the_goal():
    # An IR hit at -45°, 0.2 m (point (0.304, -0.304)): the goal lane is free (across 0.304 >
    # 0.27 m) but not roomy (< 0.39 m); +22.5° is roomy (across 0.43 sin 67.5° = 0.397 m).
    p = Reflexes().propose(vector(ir={14: 0.2}), 5.0)
    assert (p.action_deg, p.behaviour) == (22.5, AVOID_COLLISION)


def test_leave_rule_needs_progress_and_a_free_goal():
    r = tracking(start=5.0)
    x = vector(ir={12: 0.3})  # boundary abeam on the right, goal direction free
    p = r.propose(x, 4.98)  # not closer than the hit point by the 0.05 m margin: keep tracking
    assert r.memory.tracking and p.behaviour == TRACK_BOUNDARY
    p = r.propose(x, 4.9)
    assert not r.memory.tracking and (p.action_deg, p.behaviour) == (0.0, MOVE_TO_GOAL)


def test_clear_view_leaves_near_the_hit_points_distance():
    # Boundary abeam on the right, nothing in the goal lane (widened by the 0.16 m comfort
    # margin) for 2 m: 0.5 m farther than the hit point is less than half the view, so the
    # robot lets go; 1.0 m farther is not.
    x = vector(ir={12: 0.3})
    r = tracking(start=5.0, config=VIEW_2M)
    p = r.propose(x, 5.5)
    assert not r.memory.tracking and (p.action_deg, p.behaviour) == (0.0, MOVE_TO_GOAL)
    r = tracking(start=5.0, config=VIEW_2M)
    p = r.propose(x, 6.0)
    assert r.memory.tracking and p.behaviour == TRACK_BOUNDARY


@pytest.mark.parametrize("front_m, leaves", [(1.9, False), (2.1, True)])
def test_clear_view_needs_the_whole_reach_clear(front_m, leaves):
    # A sonar echo ahead at front_m from the surface is 0.23 + front_m from the centre, inside
    # or beyond the view's reach (0.23 + 2.0 m); either way the step itself is free.
    r = tracking(start=5.0, config=VIEW_2M)
    p = r.propose(vector(ir={12: 0.3}, sonar={0: front_m}), 5.5)
    assert r.memory.tracking is not leaves
    assert p.behaviour == (MOVE_TO_GOAL if leaves else TRACK_BOUNDARY)


def test_clear_view_lane_is_widened_by_the_comfort_margin():
    # An IR hit at 22.5°, 0.55 m (point 0.78 m from the centre: along 0.72, across 0.30 m) is
    # outside the step's lane (0.27 m) but inside the view's (0.39 m): no leave.
    r = tracking(start=5.0, config=VIEW_2M)
    p = r.propose(vector(ir={12: 0.3, 1: 0.55}), 5.5)
    assert r.memory.tracking and p.behaviour == TRACK_BOUNDARY


@pytest.mark.parametrize("hit_m, stays_on", [(4.0, True), (4.2, False)])
def test_a_clear_view_that_led_nowhere_turns_the_rule_off(hit_m, stays_on):
    # Left by a clear view 0.5 m past a hit point at 5.0 m, the robot must meet its next hit
    # point at least half the view (1.0 m) closer than 5.0 m; if it does not, the view was
    # wrong and from then on only the Bug rule lets go.
    r = tracking(start=5.0, config=VIEW_2M)
    r.propose(vector(ir={12: 0.3}), 5.5)
    assert not r.memory.tracking
    r.propose(vector(ir={0: 0.3, 1: 0.3}), hit_m)  # the goal blocked: a new hit point
    assert r.memory.tracking and r.memory.start_distance_m == hit_m
    p = r.propose(vector(ir={4: 0.3}), hit_m + 0.3)  # boundary on the left now, the view clear
    assert r.memory.tracking is not stays_on
    assert p.behaviour == (MOVE_TO_GOAL if stays_on else TRACK_BOUNDARY)
    r.reset()  # a new trial allows the rule again
    r.memory = BoundaryMemory(tracking=True, side=LEFT, start_distance_m=hit_m)
    r.propose(vector(ir={4: 0.3}), hit_m + 0.3)
    assert not r.memory.tracking


def test_closer_but_blocked_is_a_new_hit_point():
    r = tracking(start=5.0)
    p = r.propose(vector(ir={0: 0.3, 1: 0.3}), 4.9)
    assert r.memory.tracking and r.memory.start_distance_m == 4.9 and r.memory.side == LEFT
    assert p.behaviour == AVOID_COLLISION


def test_a_stopped_move_blocks_its_direction_next_time():
    # Open space, but the last move (0°) was stopped: 0° and ±22.5° count as blocked, so the
    # goal direction is a hit point; ±45° tie on room, so the robot turns left (+45°).
    # (Without the felt-obstacle memory, which the next test covers.)
    r = Reflexes(ReflexConfig(felt_memory_steps=0, clear_leave_m=0.0))
    r.propose(vector(), 5.25)
    r.note_action(0.0, stopped=True)
    p = r.propose(vector(), 5.25)
    assert (p.action_deg, p.behaviour) == (45.0, AVOID_COLLISION)
    # The block lasts one proposal: now tracking (not closer than the hit point) with the
    # boundary lost, the sweep bends 22.5° right of the ≈ 47° heading, onto 22.5°, which is
    # next to the stopped direction and would still be blocked.
    p = r.propose(vector(), 5.25)
    assert (p.action_deg, p.behaviour) == (22.5, TRACK_BOUNDARY)


def test_going_round_an_island_leaves_at_its_nearest_point():
    # The dead-reckoned position (4.75, 0) after moving 0.25 m at the goal from (5, 0) is where
    # the robot was more than loop_min_steps decisions ago: a loop. The leave distance becomes
    # the nearest goal distance on that loop (positions are goal-centred: (0, 4.2) is 4.2 m
    # away) plus twice the leave margin, 4.2 + 0.1. The point 3 m from the goal, held before
    # the loop (where the learner, say, had taken the robot), is not on it and does not count,
    # though it is the nearest of the whole tracking.
    # The robot arrives moving at the goal (course π in the goal-centred frame, the robot on
    # the +x axis); it held (4.75, 0) on the same course (same-course loop).
    r = Reflexes(BUG_ONLY)
    r.propose(vector(), 5.0)
    path = [(3.0, 0.0), (4.75, 0.0)] + [(0.0, 4.2)] + [(9.0, 9.0)] * 11
    r.memory = BoundaryMemory(tracking=True, side=RIGHT, start_distance_m=3.0, path=path,
                              courses=[math.pi] * len(path))
    r.propose(vector(ir={12: 0.3}), 4.75)
    assert r.memory.looped and r.memory.tracking
    assert r.memory.start_distance_m == pytest.approx(4.3)
    assert r.memory.leave_point == pytest.approx((0.0, 4.2))


@pytest.mark.parametrize("course_deg, looped", [(90.0, False), (180.0, True)])
def test_a_strip_retraced_backwards_is_no_loop(course_deg, looped):
    # The same return to (4.75, 0), but the robot held it moving away from the goal (course 0,
    # +x): it turned back at the end of a dead-end strip and retraces it. Same-course loop
    # (loop_course_deg 90°): no loop; with 180° (any return, the earlier rule) a loop.
    r = Reflexes(ReflexConfig(loop_course_deg=course_deg, clear_leave_m=0.0))
    r.propose(vector(), 5.0)
    path = [(3.0, 0.0), (4.75, 0.0)] + [(0.0, 4.2)] + [(9.0, 9.0)] * 11
    r.memory = BoundaryMemory(tracking=True, side=RIGHT, start_distance_m=3.0, path=path,
                              courses=[0.0] * len(path))
    r.propose(vector(ir={12: 0.3}), 4.75)
    assert r.memory.looped is looped and r.memory.tracking


def test_loop_course_deg_is_validated():
    with pytest.raises(ConfigError, match="loop_course_deg"):
        ReflexConfig(loop_course_deg=181.0)


@pytest.mark.parametrize("leave_point, leaves", [((4.6, 0.1), True), ((4.4, 0.0), False)])
def test_after_a_loop_the_leave_point_counts_as_closer(leave_point, leaves):
    # Looped, with a leave distance of 4.3 m that this lap's sampled distance (4.75 m) misses;
    # back within loop_radius_m (0.2 m) of the loop's nearest point, the goal lane free, the
    # robot leaves the boundary (leave point); 0.35 m from it, it keeps tracking.
    r = Reflexes(BUG_ONLY)
    r.propose(vector(), 5.0)
    r.memory = BoundaryMemory(tracking=True, side=RIGHT, start_distance_m=4.3, looped=True,
                              path=[(9.0, 9.0)], leave_point=leave_point)
    p = r.propose(vector(ir={12: 0.3}), 4.75)
    assert r.memory.tracking is not leaves
    assert p.behaviour == (MOVE_TO_GOAL if leaves else TRACK_BOUNDARY)


def test_heading_estimate_follows_the_goal_bearing():
    # After 90° at 1 m from the goal, the goal bearing turned by atan2(-0.25, 1) = -14.036°.
    r = Reflexes()
    r.propose(vector(), 1.0)
    r.note_action(90.0)
    assert r.heading_deg(1.0307764) == pytest.approx(90.0 + 14.036243, abs=1e-6)


def test_boxed_in_takes_the_direction_with_most_room():
    # Everything at 0.1 m but sensors 4-8 at 0.2 m. No lane is clear; along 135° the nearest
    # point in the lane is sensor 4's or 8's: 0.43 cos 45° = 0.304 m, the most room (along
    # 112.5° it is sensor 3's, 0.33 cos 45° = 0.233 m).
    ir = {k: (0.2 if 4 <= k <= 8 else 0.1) for k in range(16)}
    p = Reflexes().propose(vector(ir=ir), 5.0)
    assert (p.action_deg, p.behaviour) == (135.0, AVOID_COLLISION)


def test_closest_free_tie_break():
    free = np.zeros(16, dtype=bool)
    free[[2, 14]] = True
    room = np.zeros(16)
    assert closest_free(free, room, 0, +1) == 2
    assert closest_free(free, room, 0, -1) == 14


@settings(max_examples=150, deadline=None)
@given(
    ir=st.lists(st.floats(0.0, 0.7), min_size=16, max_size=16),
    sonar=st.lists(st.floats(0.0, 7.0), min_size=16, max_size=16),
    d=st.floats(0.0, 20.0),
)
def test_every_proposal_is_a_sensor_direction_and_free_when_one_is(ir, sonar, d):
    r = Reflexes()
    x = situation(np.array(ir), np.array(sonar), d)
    for _ in range(3):
        p = r.propose(x, d)
        assert p.action_deg in DIRECTIONS_DEG
        assert -180.0 <= p.action_deg < 180.0
        # the ranges exactly as the reflexes read them (float64; a float32 product can move a
        # point across a lane's edge)
        ir_m, sonar_m = ranges_m(x, SIT)
        free, _ = free_directions(obstacle_points(ir_m, sonar_m, SIT, 0.23), ReflexConfig())
        k = int(np.flatnonzero(DIRECTIONS_DEG == p.action_deg)[0])
        assert free[k] or not free.any()


def test_edge_points_sit_between_a_near_beam_and_a_clear_neighbour():
    from teseo_bullet.task.reflexes import edge_points

    cfg = ReflexConfig()
    # IR 15 (−22.5°) sees a post at 0.17 m; its neighbours 0 and 14 see nothing: the post's
    # edges lie somewhere towards each, so one point halfway to each, 0.23 + 0.17 = 0.40 m out.
    ir = np.full(16, 0.6)
    ir[15] = 0.17
    pts = edge_points(ir, np.full(16, 6.5), SIT, cfg)
    a = np.deg2rad([-11.25, -33.75])
    np.testing.assert_allclose(pts, np.stack([0.40 * np.cos(a), 0.40 * np.sin(a)], axis=1), atol=1e-12)
    # IR 0 at 0.25 m is within 0.15 m of IR 15's 0.17 m: no edge between them; IR 0 has one
    # towards IR 1 (11.25°, 0.48 m out), and IR 15 still one towards IR 14.
    ir[0] = 0.25
    pts = edge_points(ir, np.full(16, 6.5), SIT, cfg)
    a = np.deg2rad([11.25, -33.75])
    np.testing.assert_allclose(pts, np.stack([[0.48, 0.40] * np.cos(a), [0.48, 0.40] * np.sin(a)], axis=1),
                               atol=1e-12)
    # A sonar echo counts as a reading too; nothing nearer than edge_near_m, or the shield off: none.
    assert len(edge_points(np.full(16, 0.6), np.r_[np.full(15, 6.5), 0.17], SIT, cfg)) == 2
    assert len(edge_points(np.full(16, 0.6), np.r_[np.full(15, 6.5), 0.7], SIT, cfg)) == 0
    assert len(edge_points(ir, np.full(16, 6.5), SIT, ReflexConfig(edge_near_m=0.0))) == 0


def test_the_corner_shield_turns_away_from_a_post_between_the_beams():
    # The door post of the office: IR 15 sees it at 0.17 m, nothing else is near. The goal lane
    # is blocked by the sensed point (0.40 m at −22.5°: along 0.370, across 0.153 < 0.27), so
    # this is a hit point; 22.5° is free (across 0.40 sin 45° = 0.283 > 0.27) but not roomy,
    # as are 45° and −67.5°, so avoid collision takes the nearest free one, 22.5°. Its lane,
    # without margins, holds the edge point at −11.25° (33.75° off: along 0.333 < 0.48, across
    # 0.222 < 0.23): the post's unseen corner. The shield turns away from it, to the left: 45°
    # (the edge point 56.25° off, across 0.333; the sensed one 67.5° off, across 0.370).
    x = vector(ir={15: 0.17})
    p = Reflexes(ReflexConfig(edge_near_m=0.0)).propose(x, 5.0)
    assert (p.action_deg, p.behaviour) == (22.5, AVOID_COLLISION)
    p = Reflexes().propose(x, 5.0)
    assert (p.action_deg, p.behaviour) == (45.0, AVOID_COLLISION)


def test_after_three_stopped_moves_the_robot_backs_out_the_way_it_came():
    # One full move at the goal (0°), then every move is stopped where it began. The third stop
    # in a row triggers back out: the direction opposite the way in, 180°. When that is stopped
    # too, the direction nearest the heading (180°) whose lane without margins is clear of the
    # felt points and in which no move of this run was stopped: −157.5° holds the point felt
    # 0.38 m out at 180° (across 0.145 < 0.23), −135° does not (across 0.269).
    seqs = {}
    for n in (3, 0):
        r = Reflexes(ReflexConfig(back_out_after=n))
        r.propose(vector(), 5.0)
        r.note_action(0.0, moved_m=0.25)
        seq = []
        for _ in range(5):
            p = r.propose(vector(), 4.75)
            seq.append(p.action_deg)
            r.note_action(p.action_deg, stopped=True, moved_m=0.0)
        seqs[n] = seq
    assert seqs[3] == [0.0, 67.5, 135.0, -180.0, -135.0]
    assert seqs[0][:3] == [0.0, 67.5, 135.0] and seqs[0][3] != -180.0  # without the rule: tracking goes on
    # A move that is not stopped ends the run: two stops, a move, two stops is no run of three.
    r = Reflexes()
    r.propose(vector(), 5.0)
    r.note_action(0.0, moved_m=0.25)
    for moved in (0.0, 0.0, 0.25, 0.0, 0.0):
        r.propose(vector(), 4.75)
        r.note_action(r._last_action_deg, stopped=moved == 0.0, moved_m=moved)
    r.propose(vector(), 4.75)
    assert r._refusals == 2


def test_back_out_after_must_be_an_integer():
    with pytest.raises(ConfigError, match="back_out_after"):
        ReflexConfig(back_out_after=2.5)


def test_edge_fraction_is_validated():
    from teseo_bullet.errors import ConfigError

    for bad in (0.0, 1.5):
        with pytest.raises(ConfigError, match="edge_fraction"):
            ReflexConfig(edge_fraction=bad)


def _goal_frame(robot, goal, world_point):
    """A world point in the robot's goal-aligned frame (x towards the goal)."""
    t = math.atan2(goal[1] - robot[1], goal[0] - robot[0])
    dx, dy = world_point[0] - robot[0], world_point[1] - robot[1]
    return (math.cos(t) * dx + math.sin(t) * dy, -math.sin(t) * dx + math.cos(t) * dy)


def test_a_stopped_move_is_remembered_as_a_felt_obstacle_where_it_stopped():
    # Goal at the origin, robot at (5.25, 0). The move at the goal (0°) is stopped where it
    # began: a felt point 0.23 + 0.15 = 0.38 m ahead, world (4.87, 0). It blocks 0°, ±22.5°
    # and ±45° (0.38 sin 45° = 0.269 < 0.23 + 0.04), so the robot turns to +67.5° (tie: left).
    r = Reflexes()
    r.propose(vector(), 5.25)
    r.note_action(0.0, stopped=True, moved_m=0.0)
    p = r.propose(vector(), 5.25)
    assert (p.action_deg, p.behaviour) == (67.5, AVOID_COLLISION)
    np.testing.assert_allclose(r.felt, [[0.38, 0.0]], atol=1e-12)
    # After 0.25 m at 67.5° (world heading 180° + 67.5°), the point stays where it was felt.
    a = math.radians(180.0 + 67.5)
    robot = (5.25 + 0.25 * math.cos(a), 0.25 * math.sin(a))
    r.note_action(67.5, moved_m=0.25)
    r.propose(vector(), math.hypot(*robot))
    np.testing.assert_allclose(r.felt, [_goal_frame(robot, (0.0, 0.0), (4.87, 0.0))], atol=1e-9)


def test_felt_obstacles_are_forgotten_after_felt_memory_steps():
    r = Reflexes(ReflexConfig(felt_memory_steps=3))
    r.propose(vector(), 5.0)
    r.note_action(0.0, stopped=True, moved_m=0.0)
    counts = []
    for _ in range(4):
        r.propose(vector(), 5.0)
        counts.append(len(r.felt))
        r.note_action(180.0, moved_m=0.0)
    assert counts == [1, 1, 1, 0]


def test_a_pressed_bumper_is_remembered_and_steers_away_from_it():
    # Something invisible (below the sensors) touches the base at -45° (front right) and the
    # goal lane is blocked by a wall the IR sees: the hit point's turn must not go right,
    # into the contact; a point 0.25 m off at -45° blocks every lane within 90° of it.
    wall = {0: 0.3, 1: 0.3, 2: 0.3, 15: 0.3}  # more of it on the left: without memory, turn right
    without = Reflexes(ReflexConfig(felt_memory_steps=0))
    without.propose(vector(), 5.0)
    without.note_action(0.0, contacts_deg=(-45.0,), moved_m=0.25)
    assert without.propose(vector(ir=wall), 4.75).action_deg < 0  # turns right, into the contact
    r = Reflexes()
    r.propose(vector(), 5.0)
    r.note_action(0.0, contacts_deg=(-45.0,), moved_m=0.25)
    p = r.propose(vector(ir=wall), 4.75)
    np.testing.assert_allclose(r.felt, [[0.25 * math.cos(math.radians(-45)), 0.25 * math.sin(math.radians(-45))]])
    assert p.action_deg > 0 and p.behaviour == AVOID_COLLISION


def test_felt_memory_steps_must_be_an_integer():
    with pytest.raises(Exception, match="felt_memory_steps"):
        ReflexConfig(felt_memory_steps=2.5)
