"""Every obstacle of a world is in the PyBullet scene, for the rays and for the contacts.

Regression: PyBullet's ``createCollisionShapeArray`` silently keeps only its first 16
children, so a world's obstacles from the 17th on (in the office: the table and every
corridor door frame; in office-box also the box) were missing from the scene.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import room

from teseo_bullet._resources import builtin_worlds
from teseo_bullet.sim import Pose, Simulation
from teseo_bullet.sim.robot import RAY_GROUP, ROBOT_COLLISION_GROUP, ROBOT_MASK
from teseo_bullet.sim.scene import MAX_CHILDREN, build_scene
from teseo_bullet.world import Obstacle, World, load_world

R = 0.23  # m, base and sensor ring radius
PROBE_R = 0.004  # m, radius of the contact probe sphere


def _exclusive_point(world: World, i: int) -> tuple[np.ndarray, float]:
    """A point inside obstacle i and outside every other obstacle by > 2 probe radii, and its depth in i."""
    ob = world.obstacles[i]
    u = np.linspace(-0.49, 0.49, 41)
    gx, gy = np.meshgrid(u * ob.size[0], u * ob.size[1])
    c, s = math.cos(ob.yaw), math.sin(ob.yaw)
    pts = np.column_stack([ob.center[0] + c * gx.ravel() - s * gy.ravel(),
                           ob.center[1] + s * gx.ravel() + c * gy.ravel()])
    depth = -ob.signed_distance(pts)
    others = [o.signed_distance(pts) for j, o in enumerate(world.obstacles) if j != i]
    clear = np.min(others, axis=0) if others else np.full(len(pts), np.inf)
    ok = (depth > PROBE_R + 1e-3) & (clear > 2 * PROBE_R)
    assert ok.any(), f"{world.name}: obstacle {ob.name!r} has no point of its own (fully covered by others)"
    k = int(np.argmax(np.where(ok, depth, -np.inf)))
    return pts[k], float(depth[k])


@pytest.mark.parametrize("name", builtin_worlds())
def test_every_obstacle_of_every_builtin_world_is_in_the_scene(name: str) -> None:
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

    world = load_world(name)
    client = BulletClient(connection_mode=pybullet.DIRECT)
    try:
        scene = build_scene(client, world)
        assert len(scene.bodies) == math.ceil(len(world.obstacles) / MAX_CHILDREN)
        probe_shape = client.createCollisionShape(pybullet.GEOM_SPHERE, radius=PROBE_R)
        probe = client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=probe_shape, basePosition=[0, 0, -5])
        client.setCollisionFilterGroupMask(probe, -1, ROBOT_COLLISION_GROUP, ROBOT_MASK)  # meets what the robot meets
        for i, ob in enumerate(world.obstacles):
            (px, py), depth = _exclusive_point(world, i)
            # Rays: a vertical ray down through a point only this obstacle covers hits its top.
            hit = client.rayTestBatch([[px, py, ob.height + 1.0]], [[px, py, -0.1]], collisionFilterMask=RAY_GROUP)[0]
            assert hit[0] in scene.bodies, f"{name}: no ray hits obstacle {ob.name!r}"
            assert hit[3][2] == pytest.approx(ob.height, abs=1e-6), ob.name
            # Contacts: a small sphere in the robot's collision group, inside this obstacle
            # only, at mid-height, is in contact with the scene by its depth in the obstacle
            # (to the nearest side face, or to the top and bottom) plus its radius.
            client.resetBasePositionAndOrientation(probe, [px, py, 0.5 * ob.height], [0, 0, 0, 1])
            client.performCollisionDetection()
            contacts = client.getContactPoints(bodyA=probe)
            assert contacts, f"{name}: the robot's collision group meets no obstacle {ob.name!r}"
            assert min(c[8] for c in contacts) == pytest.approx(-(min(depth, 0.5 * ob.height) + PROBE_R), abs=1e-3), ob.name
    finally:
        client.disconnect()


def test_office_box_the_box_is_seen_and_stops_the_robot() -> None:
    # The reported case: the box (centre (6.5, 4.25), 0.5 m square) is the office-box's last
    # obstacle; from (5.5, 4.25) facing east its west face (x = 6.25) is 0.52 m from the sensors.
    with Simulation(load_world("office-box")) as sim:
        sim.reset(Pose(5.5, 4.25, 0.0), 0.0)
        r = sim.sense(None)
        assert r.ir[0] == pytest.approx(6.25 - 5.5 - R, abs=1e-6)
        assert r.sonar[0] == pytest.approx(6.25 - 5.5 - R, abs=1e-6)
        first = sim.move(0.0, 0.0, 0.25)
        assert not first.emergency and first.distance == pytest.approx(0.25, abs=0.003)
        out = sim.move(0.0, 0.0, 0.25)
        assert out.emergency
        gap = 6.25 - (sim.true_pose().x + R)
        assert 0.15 <= gap <= 0.15 + 0.02 + 0.01  # stopped and retracted short of the box


def _pillar_world(n: int) -> World:
    """n pillars (boxes and cylinders, alternately) 1.5 m apart in rows of 7."""
    obstacles = []
    for k in range(n):
        cx, cy = 1.5 * (k % 7), 1.5 * (k // 7)
        if k % 2:
            obstacles.append(Obstacle(f"p{k}", "furniture", "cylinder", (cx, cy), (0.3, 0.3), 1.0, 0.0))
        else:
            obstacles.append(Obstacle(f"p{k}", "box", "box", (cx, cy), (0.3, 0.4), 1.0, 0.0))
    return World(name=f"pillars{n}", source="<tests>", sha256="0" * 64, bounds=(-1.0, -1.0, 10.0, 5.0),
                 obstacles=tuple(obstacles), start=(-0.75, -0.75, 0.0), goal=(9.5, 4.5), goal_radius=0.25, regions={})


@pytest.mark.parametrize("n", [1, 2, MAX_CHILDREN, MAX_CHILDREN + 1, 21])
def test_a_world_of_n_obstacles_has_all_of_them(n: int) -> None:
    world = _pillar_world(n)
    with Simulation(world) as sim:
        for ob in world.obstacles:
            face = ob.center[0] - 0.15  # west face of the box, or the cylinder's westmost point
            # Facing it from 0.3 m: both the IR and the sonar on the axis read 0.3 m.
            sim.reset(Pose(face - R - 0.3, ob.center[1], 0.0), 0.0)
            r = sim.sense(None)
            assert r.ir[0] == pytest.approx(0.3, abs=1e-4), ob.name
            assert r.sonar[0] == pytest.approx(0.3, abs=1e-4), ob.name
            # Touching it (0.5 mm gap): the bumper arc facing it, arc 0 (world +x), is pressed.
            sim.reset(Pose(face - R - 0.0005, ob.center[1], 0.0), 0.0)
            assert sim.sense(None).bumpers == 1, ob.name
            # Pushing into it: the emergency routine stops the robot, which ends clear of it.
            out = sim.move(0.0, 0.0, 0.25)
            assert out.emergency and out.collision, ob.name
            assert sim.penetration()[0] > 0.0, ob.name
            assert 0.15 <= face - (sim.true_pose().x + R) <= 0.18, ob.name


def test_the_obstacle_bodies_never_collide_with_each_other() -> None:
    # Obstacles overlap (door frames set into walls); contacts between the static bodies
    # would be computed at every substep for nothing (they cost ~7 us per substep).
    with Simulation(load_world("office")) as sim:
        assert len(sim.scene.bodies) == 2
        sim.move(0.0, 0.0, 0.25)
        c = sim._client
        for a in sim.scene.bodies:
            assert all(pt[2] == sim.robot.body for pt in c.getContactPoints(bodyA=a)), "static-static contact"


def test_a_world_without_obstacles_has_an_empty_scene() -> None:
    empty = World(name="empty", source="<tests>", sha256="0" * 64, bounds=(-5.0, -5.0, 5.0, 5.0), obstacles=(),
                  start=(0.0, 0.0, 0.0), goal=(4.0, 4.0), goal_radius=0.25, regions={})
    with Simulation(empty) as sim:
        assert sim.scene.bodies == ()
        assert sim.sense(None).ir.tolist() == [0.6] * 16
        assert sim.move(0.0, 0.0, 0.25).distance == pytest.approx(0.25, abs=0.003)
        assert sim.penetration() == (0.1, "")


def test_room_scene_is_one_body() -> None:
    # Worlds of up to MAX_CHILDREN obstacles stay a single compound body (the cheap case).
    with Simulation(room()) as sim:
        assert len(sim.scene.bodies) == 1 and sim.scene.names == tuple(o.name for o in sim.world.obstacles)
