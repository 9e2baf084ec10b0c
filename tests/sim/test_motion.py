"""Physical translation, the emergency routine, never ending inside an obstacle, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import room, wall

from teseo_bullet.errors import ConfigError, WorldError
from teseo_bullet.sim import MotionConfig, Odometry, OdometryConfig, Pose, SimConfig, Simulation
from teseo_bullet.sim.robot import rotation_time
from teseo_bullet.world import Obstacle

R = 0.23


def clutter_room():
    """A room with a concave corner, a pillar and a thin pole the IR rays can slip past."""
    extra = (
        wall("l_long", 3.0, 1.0, 4.5, 1.0),  # an L: concave corner at (3, 1)-(3, 2.5)
        wall("l_short", 3.0, 1.0, 3.0, 2.5),
        Obstacle("pillar", "furniture", "cylinder", (1.5, 3.0), (0.4, 0.4), 1.0, 0.0),
        Obstacle("pole", "door_frame", "box", (5.0, 3.0), (0.05, 0.05), 1.0, 0.3),
    )
    return room(6.0, 4.0, extra, start=(1.0, 1.0, 0.0))


@pytest.fixture(scope="module")
def sim():
    s = Simulation(clutter_room())
    yield s
    s.close()


def test_straight_drive_in_free_space(sim) -> None:
    h = 0.7
    sim.reset(Pose(1.0, 0.8, h), 0.0)
    out = sim.move(0.0, 0.0, 0.25)
    p = sim.true_pose()
    assert out.distance == pytest.approx(0.25, abs=0.003)
    assert not out.emergency and not out.collision and out.bumpers == 0
    lateral = -(p.x - 1.0) * math.sin(h) + (p.y - 0.8) * math.cos(h)
    assert abs(lateral) < 1e-9  # a straight line: both axes ramp together
    # Trapezoid rest to rest: d / v + v / a, plus at most a few substeps of settling.
    t_min = 0.25 / 0.3 + 0.3 / 0.76
    assert t_min - 1e-9 <= out.elapsed <= t_min + 4 / 128
    assert sim.time == pytest.approx(out.elapsed)


def test_speed_never_exceeds_the_cruise_speed_and_acceleration_is_limited(sim) -> None:
    sim.reset(Pose(0.5, 0.5, 0.0), 0.0)
    x_prev, v_prev = 0.5, 0.0
    sim._set_velocity(0.3, 0.0, *sim._forces(1.0, 0.0))
    for _ in range(40):
        sim._step(1)
        x = sim.true_pose().x
        v = (x - x_prev) * 128
        assert v <= 0.3 + 1e-9
        assert (v - v_prev) * 128 <= 0.76 + 1e-6
        x_prev, v_prev = x, v


def test_rotation_is_kinematic_and_timed_by_the_rate_limits(sim) -> None:
    sim.reset(Pose(1.0, 3.0, 0.0), 0.0)
    out = sim.move(math.radians(90), math.radians(-30), 0.0)
    assert sim.true_pose().heading == pytest.approx(math.radians(90))
    assert sim.turret_angle() == pytest.approx(math.radians(-30))
    # 90 deg at 45 deg/s and 30 deg/s^2: 90/45 + 45/30 = 3.5 s; the turret's 30 deg is shorter.
    assert out.elapsed == pytest.approx(3.5)
    assert rotation_time(math.radians(30), math.radians(45), math.radians(30)) == pytest.approx(2 * math.sqrt(1.0))
    assert (sim.true_pose().x, sim.true_pose().y) == (1.0, 3.0)


def test_emergency_stops_short_of_a_wall_and_retracts_to_clearance(sim) -> None:
    # Heading west at the west wall (x = 0) from 0.55 m: the first step ends 0.3 m off it,
    # the second is stopped by the IR facing the wall.
    sim.reset(Pose(R + 0.55, 3.5, math.pi), math.pi)
    first = sim.move(0.0, 0.0, 0.25)
    assert not first.emergency
    out = sim.move(0.0, 0.0, 0.25)
    assert out.emergency and not out.collision
    gap = sim.true_pose().x - R
    assert 0.15 <= gap <= 0.15 + 0.02 + 0.01  # retracted to the safety distance + margin
    assert sim.sense(None).ir[0] == pytest.approx(gap, abs=0.003)


def test_pushing_into_a_pole_fires_the_bumper_arc_and_retracts(sim) -> None:
    # The 5 cm pole sits between two IR rays: the bumper, not a range sensor, stops the robot.
    sim.reset(Pose(4.5, 3.0 - 0.06, 0.0), 0.0)
    out = sim.move(0.0, 0.0, 0.25)
    assert out.emergency and out.collision
    # Contact ~10 deg left of +x: arc 0 (-9..9 deg) or arc 1 (9..27 deg).
    assert out.bumpers & ~0b11 == 0 and out.bumpers != 0
    assert sim.penetration()[0] > 0.05 and sim.sense(None).bumpers == 0


def test_a_hundred_drives_at_walls_and_corners_never_end_inside(sim) -> None:
    rng = np.random.default_rng(2024)
    world = sim.world
    targets = np.array([[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0], [3.0, 2.5], [3.0, 1.0], [4.5, 1.0],
                        [1.5, 3.0], [5.0, 3.0]])
    emergencies = collisions = 0
    for _ in range(100):
        while True:  # a random pose clear of everything
            x, y = rng.uniform(0.3, 5.7), rng.uniform(0.3, 3.7)
            if world.signed_distance(np.array([[x, y]]))[0] > R + 0.05:
                break
        tx, ty = targets[rng.integers(len(targets))]
        heading = math.atan2(ty - y, tx - x) + rng.normal(0.0, 0.2)
        sim.reset(Pose(x, y, heading), float(rng.uniform(-math.pi, math.pi)))
        for _ in range(int(rng.integers(4, 12))):
            out = sim.move(0.0, float(rng.normal(0.0, 0.3)), 0.25)
            emergencies += out.emergency
            collisions += out.collision
            depth, name = sim.penetration()
            assert depth > -0.002, f"inside {name} by {-depth:.4f} m"  # 2 mm: contact slop
    assert emergencies > 50 and collisions > 0  # the drives really did meet the obstacles


def test_same_seed_same_bytes_and_two_simulations_do_not_interfere() -> None:
    def script(sim, rng, other=None):
        out = []
        sim.reset(Pose(1.0, 0.5, 0.3), 0.0)
        for _ in range(12):
            r = sim.sense(rng)
            m = sim.move(float(rng.normal(0, 0.8)), float(rng.normal(0, 0.3)), 0.25)
            if other is not None:  # interleave work in a second simulation
                other.sense(None)
                other.move(0.5, 0.0, 0.25)
            out.append(np.concatenate([r.ir, r.sonar, [r.bumpers, m.distance, m.elapsed, m.bumpers, sim.time]]))
        p = sim.true_pose()
        out.append(np.array([p.x, p.y, p.heading, sim.turret_angle()]))
        return np.concatenate(out).tobytes()

    a = Simulation(clutter_room())
    b = Simulation(clutter_room())
    c = Simulation(room())
    try:
        first = script(a, np.random.default_rng(11))
        assert script(b, np.random.default_rng(11), other=c) == first
        assert script(a, np.random.default_rng(11)) == first  # reset really resets
        assert script(a, np.random.default_rng(12)) != first
    finally:
        for s in (a, b, c):
            s.close()


def test_odometry_without_noise_equals_the_true_pose(sim) -> None:
    sim.reset(Pose(1.0, 0.5, 0.2), 0.0)
    odo = Odometry(sim.true_pose(), OdometryConfig(distance_noise_rel=0.0, heading_noise_deg=0.0),
                   np.random.default_rng(0))
    for steer in (0.3, -0.5, 0.4, 0.0, -0.2):
        out = sim.move(steer, 0.0, 0.25)
        odo.update(steer, out.distance)
        true = sim.true_pose()
        assert odo.pose.x == pytest.approx(true.x, abs=1e-9) and odo.pose.y == pytest.approx(true.y, abs=1e-9)
        assert abs((odo.pose.heading - true.heading + math.pi) % (2 * math.pi) - math.pi) < 1e-9


def test_odometry_noise_is_seeded_and_sized() -> None:
    cfg = OdometryConfig(distance_noise_rel=0.01, heading_noise_deg=0.5)
    a = Odometry(Pose(0.0, 0.0, 0.0), cfg, np.random.default_rng(5))
    b = Odometry(Pose(0.0, 0.0, 0.0), cfg, np.random.default_rng(5))
    for _ in range(10):
        assert a.update(0.1, 0.25) == b.update(0.1, 0.25)
    e = np.random.default_rng(5).standard_normal(2)
    c = Odometry(Pose(0.0, 0.0, 0.0), cfg, np.random.default_rng(5))
    p = c.update(0.1, 0.25)
    h = 0.1 + math.radians(0.5) * e[0]
    d = 0.25 * (1 + 0.01 * e[1])
    assert (p.x, p.y, p.heading) == pytest.approx((d * math.cos(h), d * math.sin(h), h))


def test_placing_the_robot_inside_an_obstacle_is_refused(sim) -> None:
    with pytest.raises(WorldError, match="pillar"):
        sim.reset(Pose(1.5, 3.0, 0.0), 0.0)
    with pytest.raises(ValueError, match="distance"):
        sim.move(0.0, 0.0, float("nan"))


def test_config_validation() -> None:
    with pytest.raises(ConfigError, match="check_substeps"):
        MotionConfig(physics_rate_hz=128.0, check_substeps=16)  # 8 Hz < 10 Hz
    with pytest.raises(ConfigError, match="cruise_speed"):
        SimConfig.from_dict({"robot": {"cruise_speed": 0.6}})
    with pytest.raises(ConfigError, match="unknown key 'sonar_ray'"):
        SimConfig.from_dict({"sensing": {"sonar_ray": 3}})
    with pytest.raises(ConfigError, match="side_half_angle_deg"):
        MotionConfig(side_half_angle_deg=200.0)
    with pytest.raises(ConfigError, match="side_margin"):
        MotionConfig(side_margin=-0.01)
    cfg = SimConfig()
    assert SimConfig.from_dict(cfg.to_dict()) == cfg


def test_every_engine_call_advances_exactly_its_substeps(sim) -> None:
    # At a constant speed (reached first), the distance covered over calls of 1, 5, 12, 7
    # and 52 substeps must be speed x substeps x dt: no substep dropped or carried, and the
    # force limit (re-sent per call size) keeps the speed where it is.
    sim.reset(Pose(0.5, 0.5, 0.0), 0.0)
    sim._set_velocity(0.1, 0.0, *sim._forces(1.0, 0.0))
    sim._step(24)  # reach 0.1 m/s (0.13 s at 0.76 m/s^2)
    x0, n_total = sim.true_pose().x, 0
    for n in (1, 5, 12, 7, 52):
        sim._step(n)
        n_total += n
        assert sim.true_pose().x - x0 == pytest.approx(0.1 * n_total / 128, abs=1e-9)


# ------------------------------------------------------------------ bumpers and direction
# The west wall's inner face is x = 0; a robot touching it presses arc 10 (world 180 deg).
WEST_ARC = 1 << 10


@pytest.mark.parametrize("travel_deg,turret_offset_deg", [(0.0, 0.0), (45.0, 0.0), (-45.0, 0.0), (80.0, 0.0),
                                                          (90.0, 11.25), (-90.0, -11.25)])
def test_touching_a_wall_the_robot_moves_away_or_along_it_without_an_emergency(
        sim, travel_deg: float, turret_offset_deg: float) -> None:
    # Travel 0 deg = directly away from the wall (east), 90 deg = along it (beside). At 90 deg
    # the turret is turned half a sensor spacing so that no facing IR ray meets the wall
    # within the safety distance: only the bumper rule is under test there.
    heading = math.radians(travel_deg)
    sim.reset(Pose(R + 0.0005, 2.0, heading), heading + math.radians(turret_offset_deg))
    assert sim.sense(None).bumpers == WEST_ARC  # the contact is real
    out = sim.move(0.0, 0.0, 0.25)
    assert not out.emergency
    assert out.distance == pytest.approx(0.25, abs=0.003)
    assert out.collision and out.bumpers == WEST_ARC  # the pressed arc is still reported
    p = sim.true_pose()
    assert p.x - R == pytest.approx(0.0005 + 0.25 * math.cos(heading), abs=0.003)
    assert sim.penetration()[0] > -0.002


@pytest.mark.parametrize("travel_deg", [180.0, 135.0, -150.0])
def test_touching_a_wall_moving_into_it_is_an_emergency_and_ends_clear(sim, travel_deg: float) -> None:
    heading = math.radians(travel_deg)
    sim.reset(Pose(R + 0.0005, 2.0, heading), heading)
    out = sim.move(0.0, 0.0, 0.25)
    assert out.emergency and out.collision and out.bumpers & WEST_ARC
    assert sim.penetration()[0] > 0.0 and sim.sense(None).bumpers == 0  # clear, never inside
    if travel_deg == 180.0:  # straight back out: to the safety distance + margin
        assert 0.15 <= sim.true_pose().x - R <= 0.15 + 0.02 + 0.01


def test_the_retraction_never_drives_into_the_obstacle_behind() -> None:
    # A 0.5805 m wide corridor: the robot touches its east wall (0.5 mm) with its west wall
    # 0.12 m behind, nearer than the safety distance. Driving east is an emergency; backing
    # off 0.17 m, as the routine would in the open, would drive it into the west wall.
    width = 0.12 + 2 * R + 0.0005
    with Simulation(room(width, 3.0, start=(0.12 + R, 1.5, 0.0))) as s:
        s.reset(Pose(0.12 + R, 1.5, 0.0), 0.0)
        assert s.sense(None).bumpers == 1  # touching the east wall (arc 0)
        out = s.move(0.0, 0.0, 0.25)
        assert out.emergency and out.collision
        assert out.bumpers & WEST_ARC == 0  # the west wall was never touched
        assert s.true_pose().x - R >= 0.12 - 1e-3 and s.penetration()[0] > -0.002
    # With the west wall 0.3 m behind, the retraction starts and stops short of it.
    wide = 0.3 + 2 * R + 0.0005
    with Simulation(room(wide, 3.0, start=(0.3 + R, 1.5, 0.0))) as s:
        out = s.move(0.0, 0.0, 0.25)
        assert out.emergency and out.bumpers & WEST_ARC == 0
        back_gap = s.true_pose().x - R
        assert 0.0 < back_gap < 0.3 - 0.05  # it did retract, and stopped clear of the west wall
        assert s.penetration()[0] > 0.0


def test_a_bumper_stops_a_move_only_when_its_arc_faces_the_travel_direction() -> None:
    from teseo_bullet.sim import sensing

    def arcs(mask: int) -> list[int]:
        return [k for k in range(20) if mask >> k & 1]

    half = math.radians(90)
    # Arc k is centred at 18 k deg: travelling along +x, arcs -4..4 are within 90 deg
    # (arc 5 at exactly 90 deg is beside, not ahead).
    assert arcs(sensing.arcs_facing(0.0, 20, half)) == [0, 1, 2, 3, 4, 16, 17, 18, 19]
    assert arcs(sensing.arcs_facing(math.pi, 20, half)) == list(range(6, 15))
    # 5.73 deg: centres -72 .. 90 deg are 77.7 .. 84.3 deg off at most: arcs -4 .. 5.
    assert arcs(sensing.arcs_facing(0.1, 20, half)) == [0, 1, 2, 3, 4, 5, 16, 17, 18, 19]
    assert arcs(sensing.arcs_facing(-7.0 * math.pi, 20, half)) == list(range(6, 15))  # any angle, wrapped
    assert sensing.arcs_facing(1.0, 20, math.pi) == (1 << 20) - 1  # 180 deg: every arc
    with pytest.raises(ConfigError, match="bumper_stop_half_angle_deg"):
        MotionConfig(bumper_stop_half_angle_deg=0.0)


# ------------------------------------------------------------------ the approach rule
# 3 cm from the west wall (x = 0), with the turret's sensors on the travel direction: the IR
# 45 deg off a move along the wall reads it at 0.14 m, under the 0.15 m safety distance.
GAP = 0.03


@pytest.mark.parametrize("travel_deg", [90.0, -90.0, 45.0, -45.0, 0.0])
def test_a_move_along_or_away_from_a_near_wall_is_not_stopped_by_it(sim, travel_deg: float) -> None:
    heading = math.radians(travel_deg)
    sim.reset(Pose(R + GAP, 2.0, heading), heading)
    facing = [r for k, r in enumerate(sim.sense(None).ir)
              if abs((k * 22.5 + 180.0) % 360.0 - 180.0) <= 45.0]
    if abs(travel_deg) == 90.0:
        assert min(facing) < 0.15  # along the wall, the literal rule stops this move
    out = sim.move(0.0, 0.0, 0.25)
    assert not out.emergency and not out.collision
    assert out.distance == pytest.approx(0.25, abs=0.003)
    assert sim.true_pose().x - R == pytest.approx(GAP + 0.25 * math.cos(heading), abs=0.003)


@pytest.mark.parametrize("travel_deg", [180.0, 135.0, -135.0, 112.5])
def test_a_move_towards_a_near_wall_is_refused_before_it_starts(sim, travel_deg: float) -> None:
    heading = math.radians(travel_deg)
    sim.reset(Pose(R + GAP, 2.0, heading), heading)
    out = sim.move(0.0, 0.0, 0.25)
    assert out.emergency and not out.collision  # stopped by the range check, never touched
    assert sim.penetration()[0] > 0.0
    assert sim.true_pose().x - R >= GAP - 0.002  # it did not come nearer


def test_the_literal_rule_stops_the_move_along_the_wall() -> None:
    cfg = SimConfig(motion=MotionConfig(approach_tolerance=None))
    with Simulation(clutter_room(), cfg) as s:
        s.reset(Pose(R + GAP, 2.0, math.pi / 2), math.pi / 2)
        out = s.move(0.0, 0.0, 0.25)
        assert out.emergency and out.distance < 0.05


def test_approaching_from_afar_the_robot_stops_near_the_safety_distance(sim) -> None:
    # Straight at the west wall from 0.3 m: stopped once inside 0.15 m, retracted to clear.
    sim.reset(Pose(R + 0.3, 2.0, math.pi), math.pi)
    out = sim.move(0.0, 0.0, 0.25)
    assert out.emergency and not out.collision
    assert 0.15 <= sim.true_pose().x - R <= 0.15 + 0.02 + 0.01



def box_room():
    """A room with one 0.6 m box: its south-west corner at (2.7, 1.7)."""
    box = Obstacle("box", "furniture", "box", (3.0, 2.0), (0.6, 0.6), 1.0, 0.0)
    return room(6.0, 4.0, (box,), start=(1.0, 1.0, 0.0))


SIDE_GUARD = SimConfig(motion=MotionConfig(side_half_angle_deg=90.0, side_margin=0.0))


def _east(world, config: SimConfig, y: float):
    with Simulation(world, config) as s:
        s.reset(Pose(2.5, y, 0.0), 0.0)
        out = s.move(0.0, 0.0, 0.25)
        return out, s.penetration()[0]


def test_the_side_guard_stops_a_graze_that_the_front_sensors_miss() -> None:
    # Heading east, the disc overlaps the box's south face by 1 cm: no ray within 45 deg of the
    # travel direction reads the corner under 0.15 m before the side of the bumper ring hits it.
    # With the side guard, a side ray's hit on the corner lies 0.22 m from the travel line,
    # inside the 0.23 m the disc sweeps: the move stops before touching.
    out, _ = _east(box_room(), SimConfig(), 1.7 - R + 0.01)
    assert out.collision and out.emergency
    out, clear = _east(box_room(), SIDE_GUARD, 1.7 - R + 0.01)
    assert out.emergency and not out.collision and clear > 0.0
    # 1 cm clear of the face, the corner lies outside the swept path: the move goes on
    out, _ = _east(box_room(), SIDE_GUARD, 1.7 - R - 0.01)
    assert not out.emergency and not out.collision and out.distance == pytest.approx(0.25, abs=0.003)


@pytest.mark.parametrize("travel_deg", [90.0, -90.0])
def test_the_side_guard_lets_a_move_along_a_near_wall_pass(travel_deg: float) -> None:
    heading = math.radians(travel_deg)
    with Simulation(clutter_room(), SIDE_GUARD) as s:
        s.reset(Pose(R + GAP, 2.0, heading), heading)   # 3 cm from the west wall, as above
        out = s.move(0.0, 0.0, 0.25)
        assert not out.emergency and not out.collision and out.distance == pytest.approx(0.25, abs=0.003)
