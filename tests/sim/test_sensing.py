"""Range readings against analytic distances; specular sonar; bumper arcs; noise."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import room, wall
from hypothesis import given, settings
from hypothesis import strategies as st

from teseo_bullet._resources import urdf_path
from teseo_bullet.sim import Pose, SensingConfig, SimConfig, Simulation, sensing
from teseo_bullet.sim.robot import read_geometry
from teseo_bullet.world import World

R = 0.23  # m, sensor ring radius
TOL = 0.003  # m: noiseless readings agree with geometry within a few mm


def single_wall_world(obstacles) -> World:
    return World(name="walls", source="<tests>", sha256="0" * 64, bounds=(-10.0, -10.0, 10.0, 10.0),
                 obstacles=tuple(obstacles), start=(0.0, 0.0, 0.0), goal=(5.0, 5.0), goal_radius=0.25, regions={})


@pytest.fixture(scope="module")
def room_sim():
    sim = Simulation(room(6.0, 4.0))
    yield sim
    sim.close()


@pytest.mark.parametrize("cx,turret_deg", [(5.5, 0.0), (5.2, 10.0), (5.4, -20.0), (4.0, 5.0)])
def test_readings_match_analytic_distances_to_a_wall(room_sim, cx: float, turret_deg: float) -> None:
    """Sensor 0 faces the east wall (inner face x = 6) at angle phi off its normal."""
    phi = math.radians(turret_deg)
    room_sim.reset(Pose(cx, 2.0, 0.0), phi)
    r = room_sim.sense(None)
    px = cx + R * math.cos(phi)  # the sensor on the turret surface
    ir_expected = (6.0 - px) / math.cos(phi)
    assert r.ir[0] == pytest.approx(min(ir_expected, 0.6), abs=TOL)
    # Sonar: the ray of the cone nearest the normal (offsets -12.5, -6.25, 0, 6.25, 12.5 deg).
    offsets = np.radians([-12.5, -6.25, 0.0, 6.25, 12.5])
    psi = phi + offsets
    sonar_expected = float(np.min((6.0 - px) / np.cos(psi)))
    assert r.sonar[0] == pytest.approx(max(sonar_expected, 0.15), abs=TOL)
    # The opposite sensor (index 8) faces the west wall (inner face x = 0), while its cone
    # stays clear of the side walls.
    qx = cx - R * math.cos(phi)
    if abs(turret_deg) <= 10.0:
        assert r.sonar[8] == pytest.approx(float(np.min(qx / np.cos(psi))), abs=TOL)
    assert r.bumpers == 0


def test_every_sensor_in_its_ccw_slot(room_sim) -> None:
    """Centred in a square-ish room with turret 0: sensors 0, 4, 8, 12 face E, N, W, S."""
    room_sim.reset(Pose(3.0, 2.0, 1.0), 0.0)
    r = room_sim.sense(None)
    assert r.sonar[[0, 4, 8, 12]] == pytest.approx([3.0 - R, 2.0 - R, 3.0 - R, 2.0 - R], abs=TOL)
    assert np.all(r.ir == 0.6)  # nothing within 0.6 m
    room_sim.reset(Pose(3.0, 2.0, 1.0), math.pi / 2)  # turret north: sensor 0 now faces N
    assert room_sim.sense(None).sonar[0] == pytest.approx(2.0 - R, abs=TOL)


def test_sonar_reads_nothing_from_a_grazing_wall_but_sees_it_head_on() -> None:
    # One long wall whose surface makes 80 deg of incidence with sonar_00's axis: every ray
    # of its 25 deg cone meets it beyond 60 deg (67.5 .. 92.5), so no echo comes back.
    incidence = math.radians(80.0)
    sensor = np.array([R, 0.0])
    hit = sensor + np.array([2.0, 0.0])  # the axis meets the surface 2 m ahead
    yaw = math.pi / 2 - incidence  # wall direction: 10 deg off the beam axis
    n = np.array([-math.sin(yaw), math.cos(yaw)])  # unit normal of the wall line
    if n @ (sensor - hit) < 0:
        n = -n
    centre = hit - 0.05 * n  # wall 0.1 m thick, its face through `hit`
    grazing = wall("grazing", *(centre - 3 * np.array([math.cos(yaw), math.sin(yaw)])),
                   *(centre + 3 * np.array([math.cos(yaw), math.sin(yaw)])))
    with Simulation(single_wall_world([grazing])) as sim:
        sim.reset(Pose(0.0, 0.0, 0.0), 0.0)
        assert sim.sense(None).sonar[0] == 6.5
        # Turned to meet the same wall at 20 deg, the echo returns, at the nearest ray's range.
        sim.reset(Pose(0.0, 0.0, 0.0), -(math.radians(60.0)))
        r = sim.sense(None)
        p = np.array([R * math.cos(-math.radians(60.0)), R * math.sin(-math.radians(60.0))])
        d = float(n @ (p - hit))  # perpendicular distance sensor -> surface
        axis_incidence = math.radians(20.0)
        expected = d / math.cos(axis_incidence - math.radians(12.5))
        assert r.sonar[0] == pytest.approx(expected, abs=TOL)


def test_infrared_is_not_specular() -> None:
    # IR ray at 70 deg incidence, surface 0.5 m along the ray: IR reads 0.5 m. A 10 deg sonar
    # cone on the same axis (rays 65..75 deg, all beyond 60) reads nothing.
    incidence = math.radians(70.0)
    sensor = np.array([R, 0.0])
    hit = sensor + np.array([0.5, 0.0])
    yaw = math.pi / 2 - incidence
    n = np.array([-math.sin(yaw), math.cos(yaw)])
    if n @ (sensor - hit) < 0:
        n = -n
    centre = hit - 0.05 * n
    t = np.array([math.cos(yaw), math.sin(yaw)])
    grazing = wall("grazing", *(centre - 3 * t), *(centre + 3 * t))
    cfg = SimConfig(sensing=SensingConfig(sonar_cone_deg=10.0))
    with Simulation(single_wall_world([grazing]), cfg) as sim:
        sim.reset(Pose(0.0, 0.0, 0.0), 0.0)
        r = sim.sense(None)
        assert r.ir[0] == pytest.approx(0.5, abs=TOL)
        assert r.sonar[0] == 6.5


def test_one_batch_per_sensing_event() -> None:
    calls = []
    with Simulation(room()) as sim:
        real = sim._engine.rayTestBatch

        def counting(*args, **kwargs):
            calls.append(len(args[0]))
            return real(*args, **kwargs)

        sim._engine.rayTestBatch = counting
        sim.sense(np.random.default_rng(0))
    assert calls == [16 + 16 * 5]


@pytest.mark.parametrize("arc", [0, 1, 5, 9, 10, 14, 19])
def test_touching_a_wall_presses_the_arc_facing_it(arc: int) -> None:
    a = arc * 2 * math.pi / 20  # the wall's normal points back at the robot from this direction
    centre = np.array([0.0, 0.0]) + (R - 0.002 + 0.05) * np.array([math.cos(a), math.sin(a)])  # 2 mm overlap
    t = np.array([-math.sin(a), math.cos(a)])
    touching = wall("touching", *(centre - t), *(centre + t))
    with Simulation(single_wall_world([touching])) as sim:
        sim.reset(Pose(0.0, 0.0, 0.3), 1.0)
        assert sim.sense(None).bumpers == 1 << arc


def test_bumper_mask_from_contact_points() -> None:
    def contact(x: float, y: float, distance: float) -> tuple:
        return (0, 1, 2, 1, -1, (x, y, 0.1), (x, y, 0.1), (1.0, 0.0, 0.0), distance, 10.0)

    width = 2 * math.pi / 20
    pts = [contact(1.0 + math.cos(0.49 * width), 2.0 + math.sin(0.49 * width), -0.001),  # arc 0, edge
           contact(1.0 + math.cos(-0.51 * width), 2.0 + math.sin(-0.51 * width), 0.0),  # arc 19
           contact(1.0 + math.cos(math.pi), 2.0, 0.0005),  # arc 10
           contact(1.0, 3.0, 0.01)]  # arc 5, but not touching
    assert sensing.bumper_mask(pts, 1.0, 2.0, 20, 0.001) == (1 << 0) | (1 << 19) | (1 << 10)


def test_sonar_reduction_and_noise() -> None:
    hits = sensing.RayHits(hit=np.array([True, True, False, True, False, False]),
                           distance=np.array([1.0, 0.8, 6.5, 2.0, 6.5, 6.5]),
                           cos_incidence=np.array([0.9, 0.3, 0.0, 0.6, 0.0, 0.0]))
    # Sensor 0: ray at 0.8 m lost (cos 0.3 < cos 60), so 1.0; sensor 1: 2.0 (cos 0.6 >= 0.5).
    assert sensing.sonar_readings(hits, 2, 6.5, math.radians(60)).tolist() == [1.0, 2.0]
    cfg = SensingConfig()
    ir = np.array([0.3, 0.6])
    sonar = np.array([2.0, 6.5])
    a_ir, a_sonar = sensing.add_noise(ir, sonar, cfg, np.random.default_rng(7))
    b_ir, b_sonar = sensing.add_noise(ir, sonar, cfg, np.random.default_rng(7))
    e = np.random.default_rng(7).standard_normal(4)
    assert a_ir.tobytes() == b_ir.tobytes() and a_sonar.tobytes() == b_sonar.tobytes()
    assert a_ir[0] == pytest.approx(0.3 + 0.01 * e[0]) and a_ir[1] == 0.6  # nothing seen: no noise
    assert a_sonar[0] == pytest.approx(2.0 * (1 + 0.01 * e[2])) and a_sonar[1] == 6.5
    n_ir, n_sonar = sensing.add_noise(np.array([0.0]), np.array([0.05]), cfg, None)
    assert n_ir[0] == 0.0 and n_sonar[0] == 0.15  # clipped to the sonar's minimum range


def test_cone_offsets() -> None:
    assert np.allclose(np.degrees(sensing.cone_offsets(math.radians(25), 5)), [-12.5, -6.25, 0, 6.25, 12.5])
    assert sensing.cone_offsets(math.radians(25), 1).tolist() == [0.0]


def test_rays_skip_the_robot_but_the_robot_still_collides() -> None:
    # A ray cast from the robot's centre outwards must pass through the robot's own body and
    # report the wall beyond; the robot overlapping the wall must produce a contact.
    import pybullet

    from teseo_bullet.sim.robot import RAY_GROUP

    touching = wall("w", 0.5, -2.0, 0.5, 2.0)  # face at x = 0.45
    with Simulation(single_wall_world([touching])) as sim:
        sim.reset(Pose(0.223, 0.0, 0.0), 0.0)  # 3 mm overlap: allowed by reset, a contact
        hit = sim._engine.rayTestBatch([[0.0 + 0.223, 0.0, 0.67]], [[2.0, 0.0, 0.67]], collisionFilterMask=RAY_GROUP)[0]
        assert hit[0] in sim.scene.bodies and hit[3][0] == pytest.approx(0.45, abs=1e-6)
        assert sim.sense(None).bumpers == 1
        assert sim._engine.getContactPoints(bodyA=sim.robot.body, linkIndexA=sim.robot.link["base_link"])
        assert pybullet.isConnected(physicsClientId=sim._client._client)


_GEOMETRY = read_geometry(urdf_path())


@settings(max_examples=200, deadline=None)
@given(angle=st.floats(-10.0, 10.0), x=st.floats(-50, 50), y=st.floats(-50, 50))
def test_bumper_arc_of_any_contact_direction(angle: float, x: float, y: float) -> None:
    width = 2 * math.pi / 20
    frac = (angle / width + 0.5) % 1.0
    if min(frac, 1.0 - frac) < 1e-6:  # on an arc boundary: either neighbour is right
        return
    c = (0, 1, 2, 1, -1, (x + R * math.cos(angle), y + R * math.sin(angle), 0.1), (0, 0, 0), (1, 0, 0), 0.0, 1.0)
    expected = int(math.floor(angle / width + 0.5)) % 20
    assert sensing.bumper_mask([c], x, y, 20, 0.001) == 1 << expected


@settings(max_examples=100, deadline=None)
@given(x=st.floats(-20, 20), y=st.floats(-20, 20), turret=st.floats(-7.0, 7.0))
def test_ray_plan_geometry(x: float, y: float, turret: float) -> None:
    cfg = SensingConfig()
    plan = sensing.ring_plan(_GEOMETRY.sonar, sensing.cone_offsets(cfg.sonar_cone, 5), 0.0, cfg.sonar_max_range)
    starts, ends, unit = plan.segments(x, y, turret)
    # Rays start on the sensor ring, at the sensor of their index, and are 6.5 m long.
    assert np.allclose(np.hypot(starts[:, 0] - x, starts[:, 1] - y), R, atol=1e-9)
    k = plan.sensor
    assert np.allclose(starts[:, 0], x + R * np.cos(turret + k * math.pi / 8), atol=1e-9)
    assert np.allclose(np.linalg.norm(ends[:, :2] - starts[:, :2], axis=1), 6.5)
    assert np.allclose(np.hypot(unit[:, 0], unit[:, 1]), 1.0)
    # The centre ray of each cone points along its sensor's axis.
    centre = unit[2::5]
    a = turret + np.arange(16) * math.pi / 8
    assert np.allclose(centre, np.column_stack([np.cos(a), np.sin(a)]), atol=1e-9)
    assert np.all(starts[:, 2] == _GEOMETRY.sonar.z)


def test_a_side_guard_ray_reads_only_hits_inside_the_swept_path() -> None:
    # Travel along +x; a front ray on the axis and a side ray at 60 deg from the surface point
    # (0.23 cos 60, 0.23 sin 60). The side ray's hit at distance d lies 0.199 + 0.866 d from the
    # travel line: inside the 0.23 m swept path only for d < 0.0358 m.
    a = math.radians(60.0)
    origins = np.array([[0.23, 0.0], [0.23 * math.cos(a), 0.23 * math.sin(a)]])
    plan = sensing.RayPlan(sensor=np.array([0, 1]), origin_xy=origins,
                           direction=np.array([0.0, a]), start=np.zeros(2), length=np.full(2, 0.2),
                           z=np.full(2, 0.3), n_sensors=2)
    guard = sensing.GuardRays(plan, 0.0, 2, SensingConfig(), 0, (np.array([False, True]), (1.0, 0.0), 0.23))

    def batch(hits):
        return lambda starts, ends, collisionFilterMask: [(1, -1, d / 0.2, (0, 0, 0), (-1.0, 0.0, 0.0)) for d in hits]

    assert guard.readings(batch([0.1, 0.03]), 0.0, 0.0) == pytest.approx([0.1, 0.03])
    assert guard.readings(batch([0.1, 0.04]), 0.0, 0.0) == [pytest.approx(0.1), math.inf]
    # without the swept path (the default), the side ray reads whatever it hits
    plain = sensing.GuardRays(plan, 0.0, 2, SensingConfig(), 0)
    assert plain.readings(batch([0.1, 0.04]), 0.0, 0.0) == pytest.approx([0.1, 0.04])
