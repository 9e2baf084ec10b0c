"""The robot description loads in PyBullet and in a standalone parser, with every named frame."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pybullet
import yourdfpy
from pybullet_utils.bullet_client import BulletClient

from teseo_bullet._resources import urdf_path
from teseo_bullet.sim.robot import read_geometry

SENSORS = [f"{kind}_{k:02d}" for kind in ("ir", "sonar") for k in range(16)]
LINKS = ["world", "x_carriage", "base_link", "bumper_ring", "steer_link", "wheel_0", "wheel_1", "wheel_2",
         "turret_link", *SENSORS]
MOVING = {"translate_x": "prismatic", "translate_y": "prismatic", "steer": "revolute", "turret": "revolute",
          "wheel_0_axle": "continuous", "wheel_1_axle": "continuous", "wheel_2_axle": "continuous"}


def test_urdf_loads_in_pybullet_with_every_named_link_and_joint() -> None:
    client = BulletClient(connection_mode=pybullet.DIRECT)
    try:
        body = client.loadURDF(str(urdf_path()), useFixedBase=True)  # unmerged: every frame is a link
        joints = {client.getJointInfo(body, i)[1].decode(): client.getJointInfo(body, i)
                  for i in range(client.getNumJoints(body))}
        links = {info[12].decode() for info in joints.values()}
        assert set(LINKS) - {"world"} == links
        types = {pybullet.JOINT_PRISMATIC: "prismatic", pybullet.JOINT_REVOLUTE: "revolute"}
        for name, kind in MOVING.items():
            assert types[joints[name][2]] == ("revolute" if kind == "continuous" else kind)
        # Limits per SPEC section 2: 0.51 m/s, 45 deg/s.
        assert joints["translate_x"][11] == 0.51 and joints["translate_y"][11] == 0.51
        assert math.isclose(joints["steer"][11], math.radians(45.0), rel_tol=1e-9)
        assert math.isclose(joints["turret"][11], math.radians(45.0), rel_tol=1e-9)
        # Total mass ~59 kg (SPEC section 2).
        mass = sum(client.getDynamicsInfo(body, i)[0] for i in range(client.getNumJoints(body)))
        assert abs(mass - 59.0) < 0.5
        # Sensor frames on the turret surface, 22.5 deg apart CCW from the turret front.
        client.resetJointState(body, joints["turret"][0], 0.3)
        for kind in ("ir", "sonar"):
            for k in range(16):
                i = joints[f"{kind}_{k:02d}_joint"][0]
                pos, orn = client.getLinkState(body, i, computeForwardKinematics=True)[4:6]
                a = 0.3 + k * math.pi / 8
                assert np.allclose(pos[:2], [0.23 * math.cos(a), 0.23 * math.sin(a)], atol=1e-6)
                yaw = client.getEulerFromQuaternion(orn)[2]
                assert abs((yaw - a + math.pi) % (2 * math.pi) - math.pi) < 1e-6
    finally:
        client.disconnect()


def test_urdf_loads_in_yourdfpy() -> None:
    robot = yourdfpy.URDF.load(str(urdf_path()), build_scene_graph=True, load_meshes=False)
    assert set(robot.link_map) == set(LINKS)
    for name, kind in MOVING.items():
        assert robot.joint_map[name].type == kind
    assert robot.joint_map["translate_x"].limit.velocity == 0.51
    # Forward kinematics through a standalone parser: sonar_04 points at +90 deg of the turret.
    robot.update_cfg({"turret": 0.5, "translate_x": 1.0, "translate_y": 2.0})
    t = robot.get_transform("sonar_04", "world")
    a = 0.5 + math.pi / 2
    assert np.allclose(t[:2, 3], [1.0 + 0.23 * math.cos(a), 2.0 + 0.23 * math.sin(a)], atol=1e-6)
    assert np.allclose(t[:2, 0], [math.cos(a), math.sin(a)], atol=1e-6)


def test_geometry_read_from_the_urdf() -> None:
    g = read_geometry(urdf_path())
    assert g.ir.names == tuple(f"ir_{k:02d}" for k in range(16))
    assert np.allclose(np.diff(g.sonar.yaw), math.pi / 8)
    assert np.allclose(g.ir.radius, 0.23) and g.base_radius == 0.23
    # the one radius the planner, the reflexes and the worlds use is the URDF's
    from teseo_bullet.nomad import ROBOT_RADIUS_M

    assert g.base_radius == ROBOT_RADIUS_M
    assert math.isclose(g.ir.z, 0.67) and math.isclose(g.sonar.z, 0.73)


def test_generated_urdf_is_up_to_date() -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_nomad200", urdf_path("make_nomad200.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.build() == urdf_path().read_text()
    ET.fromstring(module.build())  # well-formed XML
