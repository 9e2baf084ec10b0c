"""The Nomad 200 in PyBullet: load ``urdf/nomad200.urdf``, name->index maps, the sensor layout.

Joint and link indices are looked up once, by name, when the URDF loads; nothing else in the
simulation uses a bare index. The sensor frames (``ir_00``...``sonar_15``) are fixed links,
which PyBullet merges into the turret (``URDF_MERGE_FIXED_LINKS``: 7 moving links instead of
40, which makes a physics substep 2.5x cheaper); their poses are therefore read from the URDF
file itself, so the sensor order and geometry still come from the robot description.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from teseo_bullet.errors import ConfigError

if TYPE_CHECKING:
    from pybullet_utils.bullet_client import BulletClient

T = TypeVar("T")

N_RING = 16  # sensors per ring (paper)
# The links and joints the simulation drives or reads; a URDF missing one cannot be used.
REQUIRED_JOINTS = ("translate_x", "translate_y", "steer", "turret")
REQUIRED_LINKS = ("base_link", "turret_link", "steer_link")
WHEEL_JOINTS = ("wheel_0_axle", "wheel_1_axle", "wheel_2_axle")
# Collision groups, set explicitly (PyBullet's defaults put static bodies in group 2).
# Measured behaviour of rayTestBatch(collisionFilterMask=m): a body is *reported* only if
# its group shares a bit with m, but it is *tested* (the costly narrow phase) whenever its
# mask shares a bit with m. A robot whose mask holds the rays' bit costs ~7x more per batch,
# its rays starting on its own surface. So the rays use RAY_GROUP, the obstacles carry that
# bit in their group, and the robot's group and mask both leave it out; the robot and the
# obstacles still collide through OBSTACLE_BIT and ROBOT_COLLISION_GROUP.
RAY_GROUP = 1
OBSTACLE_BIT = 2
ROBOT_COLLISION_GROUP = 4
OBSTACLE_COLLISION_GROUP = RAY_GROUP | OBSTACLE_BIT
OBSTACLE_MASK = RAY_GROUP | ROBOT_COLLISION_GROUP  # obstacles meet rays and the robot
ROBOT_MASK = OBSTACLE_BIT  # the robot meets obstacles only, and is never tested by a ray


@dataclass(frozen=True)
class SensorRing:
    """Geometry of one ring of range sensors, in the turret frame, in URDF order (_00 first)."""

    names: tuple[str, ...]
    xy: np.ndarray  # (16, 2) sensor positions in the turret frame, m
    yaw: np.ndarray  # (16,) beam directions in the turret frame, rad
    z: float  # m above the floor (the base frame sits on the floor)

    @property
    def radius(self) -> np.ndarray:
        """(16,) distance of each sensor from the turret axis, m."""
        return np.hypot(self.xy[:, 0], self.xy[:, 1])


@dataclass(frozen=True)
class RobotGeometry:
    """What the simulation needs to know about the robot description, read from the URDF."""

    ir: SensorRing
    sonar: SensorRing
    base_radius: float  # m, radius of the base's collision cylinder
    turret_origin: tuple[float, float, float]  # the turret joint in the base frame, m
    wheel_radius: float  # m


def _floats(text: str | None, n: int, where: str) -> tuple[float, ...]:
    values = tuple(float(v) for v in (text or " ".join(["0"] * n)).split())
    if len(values) != n:
        raise ConfigError(f"{where}: expected {n} numbers, got {text!r}")
    return values


def read_geometry(urdf: Path) -> RobotGeometry:
    """Parse the sensor frames, base radius and turret origin from a Nomad-style URDF."""
    try:
        root = ET.parse(urdf).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ConfigError(f"{urdf}: cannot read the robot description ({exc})") from None
    joints = {j.get("name"): j for j in root.findall("joint")}
    links = {lk.get("name"): lk for lk in root.findall("link")}
    for name in REQUIRED_JOINTS:
        if name not in joints:
            raise ConfigError(f"{urdf}: joint {name!r} is missing")

    def origin(joint: ET.Element) -> tuple[tuple[float, ...], tuple[float, ...]]:
        o = joint.find("origin")
        where = f"{urdf}: joint {joint.get('name')!r} origin"
        if o is None:
            return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        return _floats(o.get("xyz"), 3, where + " xyz"), _floats(o.get("rpy"), 3, where + " rpy")

    # The base must sit directly on the prismatic joints (no offsets or tilts) for the base
    # frame to be the robot's floor-level centre, which the sensing geometry assumes.
    for name in ("translate_x", "translate_y", "turret"):
        xyz, rpy = origin(joints[name])
        if any(abs(v) > 1e-12 for v in rpy) or (name != "turret" and any(abs(v) > 1e-12 for v in xyz)):
            raise ConfigError(f"{urdf}: joint {name!r} must have no rotation"
                              f"{'' if name == 'turret' else ' and no offset'} in its origin")
    turret_xyz, _ = origin(joints["turret"])
    turret_child = joints["turret"].find("child")
    turret_link = turret_child.get("link") if turret_child is not None else None

    def ring(kind: str) -> SensorRing:
        names, xy, yaw, z = [], [], [], []
        for k in range(N_RING):
            name = f"{kind}_{k:02d}"
            joint = joints.get(f"{name}_joint")
            if joint is None or name not in links:
                raise ConfigError(f"{urdf}: sensor frame {name!r} (link and joint {name}_joint) is missing")
            parent = joint.find("parent")
            if parent is None or parent.get("link") != turret_link:
                raise ConfigError(f"{urdf}: sensor frame {name!r} must be fixed to the turret link {turret_link!r}")
            xyz, rpy = origin(joint)
            if abs(rpy[0]) > 1e-9 or abs(rpy[1]) > 1e-9:
                raise ConfigError(f"{urdf}: sensor frame {name!r} must be level (only a yaw in its rpy)")
            names.append(name)
            xy.append(xyz[:2])
            yaw.append(rpy[2])
            z.append(turret_xyz[2] + xyz[2])
        if max(z) - min(z) > 1e-9:
            raise ConfigError(f"{urdf}: the {kind} sensors must all be at one height")
        return SensorRing(tuple(names), np.array(xy, dtype=float), np.array(yaw, dtype=float), float(z[0]))

    def cylinder_radius(link_name: str, section: str) -> float:
        link = links.get(link_name)
        cyl = link.find(f"{section}/geometry/cylinder") if link is not None else None
        if cyl is None:
            raise ConfigError(f"{urdf}: link {link_name!r} needs a cylinder {section} geometry")
        return float(cyl.get("radius", "nan"))

    wheel_r = cylinder_radius("wheel_0", "visual") if "wheel_0" in links else 0.04
    return RobotGeometry(ir=ring("ir"), sonar=ring("sonar"), base_radius=cylinder_radius("base_link", "collision"),
                         turret_origin=(turret_xyz[0], turret_xyz[1], turret_xyz[2]), wheel_radius=wheel_r)


class Robot:
    """The loaded robot body in one PyBullet client, with its joints and links by name."""

    def __init__(self, client: BulletClient, urdf: Path) -> None:
        import pybullet

        if not urdf.is_file():
            raise ConfigError(f"RobotConfig.urdf: no such file {str(urdf)!r}")
        self.urdf = urdf
        self.geometry = read_geometry(urdf)
        self.body = quiet(lambda: client.loadURDF(str(urdf), useFixedBase=True,
                                                       flags=pybullet.URDF_MERGE_FIXED_LINKS | pybullet.URDF_USE_INERTIA_FROM_FILE))
        self.joint: dict[str, int] = {}
        self.link: dict[str, int] = {}
        for i in range(client.getNumJoints(self.body)):
            info = client.getJointInfo(self.body, i)
            self.joint[info[1].decode()] = i
            self.link[info[12].decode()] = i  # a joint's child link has the joint's index
        for name in REQUIRED_JOINTS:
            if name not in self.joint:
                raise ConfigError(f"{urdf}: joint {name!r} did not load")
        for name in REQUIRED_LINKS:
            if name not in self.link:
                raise ConfigError(f"{urdf}: link {name!r} did not load")
        self.wheel_joints = tuple(self.joint[n] for n in WHEEL_JOINTS if n in self.joint)
        self.links = tuple(range(-1, client.getNumJoints(self.body)))
        # Masses carried by each prismatic axis: translate_x moves every link below it,
        # translate_y every link below the carriage. The force limits are mass x acceleration.
        mass = {i: client.getDynamicsInfo(self.body, i)[0] for i in self.links if i >= 0}
        self.mass_x = sum(mass.values())
        self.mass_y = self.mass_x - mass[self.joint["translate_x"]]
        for i in self.links:
            # Own collision group: obstacles still collide with the robot, but the range
            # rays (RAY_GROUP) never test it (see sensing.py).
            client.setCollisionFilterGroupMask(self.body, i, ROBOT_COLLISION_GROUP, ROBOT_MASK)
            client.changeDynamics(self.body, i, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0)


def quiet(call: Callable[[], T]) -> T:
    """Run ``call`` with the C-level stdout silenced (pybullet prints from C, e.g. one line per merged link).

    Best effort: text pybullet keeps in its own C buffer (its build-time banner) may still
    be written when the process exits.
    """
    import sys

    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
            return call()
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def rotation_time(angle: float, rate: float, accel: float) -> float:
    """Seconds to turn ``|angle|`` rad from rest to rest with a rate cap and an acceleration limit."""
    a = abs(angle)
    if a == 0.0:
        return 0.0
    if a >= rate * rate / accel:  # trapezoid: accelerate, cruise at the cap, decelerate
        return a / rate + rate / accel
    return 2.0 * math.sqrt(a / accel)  # triangle: the cap is never reached
